"""``pybullet``: a wheeled robot with a panoramic camera and a compass in a textured 3-D world.

The paper's real-robot set-up (Section V): a Koala (30 cm wide) with a panoramic camera learns a
route in a room of about 10 x 7 m, or outdoors a 200 m loop. Here the robot is a PyBullet
multibody built from a description (``robots/koala.yaml``): a box chassis, two driven wheels on
revolute joints (velocity control) and a frictionless spherical caster. A (linear, angular)
command becomes wheel speeds by differential-drive kinematics,
``w_left = (v - omega * track / 2) / r`` and ``w_right = (v + omega * track / 2) / r``.

The world (a ``pybullet`` world file, schema :class:`World`) is built once per device: walls with
distinct procedural textures (:mod:`neurosim.devices.textures`), a mildly textured floor, boxes,
cylinders and trees; outdoors no walls and a large ground. ``reset`` only moves bodies.

The camera (:mod:`neurosim.devices.panorama`) renders ``views`` pinhole images with
``ER_TINY_RENDERER`` and remaps them to a cylinder: column ``c`` of the panorama looks at relative
azimuth ``(c + 0.5) * 360 / W - 180`` degrees counter-clockwise from the heading. The camera is
kept horizontal (the paper's stabilised platform), at ``camera_height`` above the robot's origin.

Batch: ``B`` robots share one physics world. They never touch each other (robots are in collision
group 2 with mask 1: they collide with the world, group 1, and not with each other), and they are
invisible to every camera (their visual shapes get alpha 0 while panoramas are rendered; a robot's
own body would be below the camera's field of view anyway).
"""
from __future__ import annotations

import math
import zlib
from pathlib import Path
from typing import Annotated, Literal, Optional, Union, get_args, get_origin

import numpy as np
from pydantic import field_validator, model_validator

from neurosim.device import Device
from neurosim.devices.panorama import Panorama
from neurosim.devices.textures import box_polygon, circle_polygon, prism_mesh, texture_file, texture_size
from neurosim.devices.worldfile import load_world, resolve
from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params, validate
from neurosim.registry import device_type
from neurosim.route import LapCounter, Route
from neurosim.yamlio import closest, load_file, loc_of

Point = tuple[float, float]
Positive = Annotated[float, Field(gt=0)]
ROBOTS_DIR = Path(__file__).resolve().parents[2] / "robots"
WORLD_GROUP, ROBOT_GROUP = 1, 2           # collision filter groups


# -- world file schema -------------------------------------------------------------------------------
class RoomSpec(Params):
    size: tuple[Positive, Positive] = Field(..., description="extent [x, y] in metres; the room (or, outdoors, the "
                                                             "mapped area) spans [0, x] x [0, y]")
    wall_height: float = Field(2.5, gt=0, le=100, description="height of the walls, m")
    wall_thickness: float = Field(0.1, gt=0, le=5, description="thickness of the walls, m (outside the room)")
    texture_seed: int = Field(0, ge=0, description="seed of the textures: floor (or ground) seed, walls seed * 16 + "
                                                   "0..3 (south, north, west, east), objects without their own "
                                                   "seed * 16 + 4 + index")


class ObjectSpec(Params):
    shape: Literal["box", "cylinder", "tree"] = Field(..., description="box; cylinder; tree (a trunk and a "
                                                                       "spherical crown)")
    position: Point = Field(..., description="x, y of the object's centre on the ground, m")
    size: tuple[Positive, Positive, Positive] = Field(
        ..., description="bounding box, m: box [x, y, height]; cylinder [diameter, diameter, height]; tree "
                         "[crown diameter, crown diameter, total height] (the trunk is 0.15 crown diameters wide)")
    yaw: float = Field(0.0, description="rotation about the vertical, degrees counter-clockwise (boxes)")
    texture_seed: Optional[int] = Field(None, ge=0, description="seed of its texture (default: from the room's "
                                                                "seed and the object's index)")

    @model_validator(mode="after")
    def _round(self):
        if self.shape != "box" and abs(self.size[0] - self.size[1]) > 1e-9:
            raise ValueError(f"a {self.shape} is round: its size is [diameter, diameter, height], "
                             f"got different diameters {self.size[0]} and {self.size[1]}")
        return self


class RouteSpec(Params):
    closed: bool = Field(True, description="a loop (false: an open path from the first to the last point)")
    points: list[Point] = Field(..., min_length=2, description="waypoints [x, y] in metres")


class RobotSection(Params):
    file: str = Field("koala.yaml", description="robot description, relative to robots/ (the parent of the "
                                                "worlds folder)")
    speed: float = Field(0.4, gt=0, le=5, description="forward speed, m/s (the paper's 0.4 m/s)")
    max_turn: float = Field(60.0, gt=0, le=720, description="maximum turn rate, degrees per second")
    turn_gain: float = Field(3.0, gt=0, le=50, description="heading controller: turn rate = turn_gain x "
                                                           "heading error (1/s), saturated at max_turn")
    compass_noise: float = Field(0.0, ge=0, le=180, description="standard deviation of the sensed heading, deg")


class CameraSpec(Params):
    width: int = Field(720, ge=16, le=4096, description="panorama columns (360 degrees)")
    height: int = Field(96, ge=4, le=1024, description="panorama rows (square pixels at the horizon)")
    views: int = Field(6, ge=3, le=16, description="pinhole views stitched into the panorama (6 renders "
                                                   "faster than 4: less vertical stretch at the view edges)")
    margin: float = Field(4.0, ge=0, le=60, description="extra horizontal field of each view, degrees")
    every: int = Field(2, ge=1, description="perception period: render once every this many ticks")
    near: float = Field(0.05, gt=0, description="near clipping distance, m")
    far: Optional[float] = Field(None, gt=0, description="far clipping distance, m (default: 3 x the world's "
                                                         "largest side)")


class PhysicsSpec(Params):
    time_step: float = Field(1.0 / 240.0, gt=0, le=0.05, description="physics substep, s")
    solver_iterations: int = Field(50, ge=1, le=1000, description="constraint solver iterations")


class World(Params):
    """The schema of a ``pybullet`` world file."""

    type: Literal["pybullet"] = Field("pybullet", description="world type")
    room: RoomSpec = Field(..., description="the room (outdoors: the area of the route)")
    objects: list[ObjectSpec] = Field(default_factory=list, description="furniture and landmarks")
    outdoor: bool = Field(False, description="no walls, a large ground, distant objects")
    route: RouteSpec = Field(..., description="the reference route")
    start: Optional[tuple[float, float, float]] = Field(
        None, description="x, y (m), heading (deg) at reset (default: the first route point, heading along "
                          "the first segment)")
    robot: RobotSection = Field(default_factory=RobotSection, description="the robot and its motion")
    camera: CameraSpec = Field(default_factory=CameraSpec, description="the panoramic camera")
    physics: PhysicsSpec = Field(default_factory=PhysicsSpec, description="the physics simulation")

    @field_validator("objects", mode="before")
    @classmethod
    def _no_objects(cls, v):
        return [] if v is None else v                # "objects:" with nothing under it


class RobotFile(Params):
    """The schema of a robot description (``robots/koala.yaml``): a differential-drive robot whose
    origin is the middle of its axle, on the ground, +x forward."""

    type: Literal["differential_drive"] = Field("differential_drive", description="robot type")
    name: str = Field("robot", description="its name")
    width: float = Field(..., gt=0, description="overall width, wheels included, m")
    length: float = Field(..., gt=0, description="chassis length, m")
    body_height: float = Field(..., gt=0, description="chassis height, m")
    clearance: float = Field(0.03, ge=0, description="chassis bottom above the ground, m")
    body_x: float = Field(0.0, description="chassis centre ahead of the axle, m (negative: behind)")
    wheel_radius: float = Field(..., gt=0, description="m")
    wheel_width: float = Field(0.03, gt=0, description="m")
    axle_track: float = Field(..., gt=0, description="distance between the wheel centres, m")
    caster_radius: float = Field(..., gt=0, description="radius of the spherical caster, m")
    caster_x: float = Field(..., description="caster centre ahead of the axle, m (negative: behind)")
    mass: float = Field(..., gt=0, description="chassis mass, kg")
    wheel_mass: float = Field(0.2, gt=0, description="kg, each")
    wheel_torque: float = Field(5.0, gt=0, description="maximum torque of each wheel motor, N m")
    wheel_friction: float = Field(1.0, gt=0, description="wheel-ground friction coefficient")
    max_wheel_speed: float = Field(25.0, gt=0, description="wheel speed limit, rad/s")
    camera_height: float = Field(..., gt=0, description="height of the panoramic camera above the ground, m")
    color: tuple[float, float, float, float] = Field((0.25, 0.25, 0.3, 1.0), description="RGBA of the chassis")

    @model_validator(mode="after")
    def _fits(self):
        if self.axle_track + self.wheel_width > self.width + 1e-9:
            raise ValueError(f"axle_track + wheel_width ({self.axle_track + self.wheel_width:g}) exceeds the "
                             f"width ({self.width:g})")
        if self.caster_radius > self.wheel_radius:
            raise ValueError("the caster must not be larger than the wheels")
        return self


# -- reading files -----------------------------------------------------------------------------------
def _submodel(annotation):
    """The Params model inside an annotation (``X``, ``Optional[X]``, ``list[X]``), or None."""
    if isinstance(annotation, type) and issubclass(annotation, Params):
        return annotation, False
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is list and args:
        m, _ = _submodel(args[0])
        return (m, True) if m else (None, False)
    if origin is Union:
        for a in args:
            m, many = _submodel(a)
            if m:
                return m, many
    return None, False


def check_keys(model: type[Params], data, what: str, prefix: str = "") -> None:
    """Unknown keys at any depth, with a did-you-mean (``validate`` checks only the top level)."""
    if not isinstance(data, dict):
        return
    fields = model.model_fields
    for key, value in data.items():
        if key not in fields:
            raise NetworkError(f"unknown key of {what}{closest(key, fields)}", loc_of(data, key),
                               key=f"{prefix}{key}")
        sub, many = _submodel(fields[key].annotation)
        if sub is None:
            continue
        if many and isinstance(value, list):
            for i, item in enumerate(value):
                check_keys(sub, item, f"{what} ({key}[{i}])", f"{prefix}{key}.{i}.")
        elif not many:
            check_keys(sub, value, f"{what} ({key})", f"{prefix}{key}.")


def read_world(path) -> World:
    """Load and check a ``pybullet`` world file (errors name the file, line and key)."""
    data = load_file(path)
    check_keys(World, data, "world file (pybullet)")
    world = load_world(path, World, "pybullet")
    sx, sy = world.room.size
    places = [("route", "points", i, p) for i, p in enumerate(world.route.points)]
    if world.start is not None:
        places.append((None, "start", None, world.start[:2]))
    for section, key, i, (x, y) in places:
        if not (0 <= x <= sx and 0 <= y <= sy):
            node = data[section] if section else data
            loc = node[key].where(i) if i is not None else node.where(key)
            name = ".".join(str(k) for k in (section, key, i) if k is not None)
            raise NetworkError(f"{name} [{x:g}, {y:g}] is outside the room [0, {sx:g}] x [0, {sy:g}]", loc, key=name)
    return world


def find_world_file(base_dir, file: str, device: str) -> Path:
    """A world file named in a network file: relative to that file, else in robots/worlds/."""
    path = resolve(base_dir, file)
    if path.exists():
        return path
    if (ROBOTS_DIR / "worlds" / file).exists():
        return ROBOTS_DIR / "worlds" / file
    known = sorted(p.name for p in (ROBOTS_DIR / "worlds").glob("*.yaml"))
    raise NetworkError(f"device {device!r}: world file not found: {file} (looked in {Path(base_dir)} and "
                       f"{ROBOTS_DIR / 'worlds'}){closest(Path(file).name, known)}", Loc(str(path)), key="file")


def find_robot_file(world_path: Path, name: str) -> Path:
    """``robot.file`` is relative to robots/: the world file's parent folder, else the package's robots/."""
    p = Path(name)
    if p.is_absolute():
        return p
    for base in (world_path.parent.parent, world_path.parent, ROBOTS_DIR):
        if (base / p).exists():
            return base / p
    return world_path.parent.parent / p


def read_robot(path) -> RobotFile:
    data = load_file(path)
    check_keys(RobotFile, data, "robot file")
    return validate(RobotFile, data, "robot file", loc_of(data, default=Loc(str(path), 1, 1)))


def wrap180(a):
    """Angle difference in [-180, 180)."""
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def _yaw(orn) -> float:
    x, y, z, w = orn
    return math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _quat_yaw(deg: float):
    h = math.radians(deg) / 2
    return (0.0, 0.0, math.sin(h), math.cos(h))


# -- the device --------------------------------------------------------------------------------------
@device_type("pybullet")
class PyBulletRobot(Device):
    """A differential-drive robot with a panoramic camera and a compass in a PyBullet world (DESIGN.md §5).

    ``sense()`` -> ``{"panorama": (B, H, W) float32 grey levels in [0, 1], "heading": (B,) compass deg,
    "azimuth_ego": (B, N) each object's azimuth from the heading, deg in (-180, 180]}``.
    ``act(commands)`` takes, in order of precedence, ``{"wheels": (B, 2)}`` left/right wheel speeds in
    rad/s; ``{"linear": (B,) m/s, "angular": (B,) deg/s}``; or ``{"heading": (B,) desired absolute
    heading, deg}`` (turn rate ``clip(turn_gain * error, +-max_turn)`` deg/s, forward at ``speed`` times
    ``max(cos(error), 0)``, so it turns on the spot beyond 90 degrees, or
    at ``{"speed": (B,)}`` if given). A command is held until the next; after a reset the robot goes
    straight on at ``speed``.
    """

    WorldSchema = World          # the world file's schema, listed by ``neurosim groups pybullet``

    class Params(Params):
        file: str = Field(..., description="the world file (relative to the network file's directory, "
                                           "else to robots/worlds/)")
        gui: bool = Field(False, description="open the PyBullet GUI window (default: headless DIRECT)")

    def __init__(self, name: str, params, base_dir: str = "."):
        super().__init__(name, params, base_dir)
        self.path = path = find_world_file(base_dir, params.file, name)
        self.world = w = read_world(path)
        self.robot_path = find_robot_file(path, w.robot.file)
        if not self.robot_path.exists():
            raw = load_file(path)["robot"]
            raise NetworkError(f"robot file not found: {w.robot.file} (looked in {path.parent.parent}, "
                               f"{path.parent} and {ROBOTS_DIR})", raw.where("file"), key="robot.file")
        self.spec = read_robot(self.robot_path)
        self._route = Route(w.route.points, w.route.closed)
        if w.start is not None:
            self.start = np.array(w.start, float)
        else:
            d = self._route.dir[0]
            self.start = np.array([*self._route.points[0], math.degrees(math.atan2(d[1], d[0]))])
        self.camera = Panorama(w.camera.width, w.camera.height, w.camera.views, w.camera.margin)
        self.cid: int | None = None          # the physics client, connected at the first reset
        self._shapes: dict | None = None
        self.robots: list[int] = []          # body ids, one per sample
        self._pose = self.start[None].copy()
        self._laps = LapCounter(self._route, self._pose[:, :2])

    # -- building (once) ------------------------------------------------------------------------------
    def _connect(self) -> None:
        import os
        import sys

        import pybullet as pb
        self.pb = pb
        if self.p.gui and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
            raise NetworkError("gui: true needs a display (DISPLAY is not set); run headless with gui: false",
                               Loc(str(self.path)), key="gui")
        self.cid = pb.connect(pb.GUI if self.p.gui else pb.DIRECT)
        if self.cid < 0:
            raise NetworkError("cannot connect to PyBullet", Loc(str(self.path)))
        if self.p.gui:                                   # a clean window looking down on the world
            sx, sy = self.world.room.size
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=self.cid)
            pb.resetDebugVisualizerCamera(max(sx, sy) * 0.9, 0, -60, [sx / 2, sy / 2, 0], physicsClientId=self.cid)
        ph = self.world.physics
        pb.setGravity(0, 0, -9.81, physicsClientId=self.cid)
        pb.setPhysicsEngineParameter(fixedTimeStep=ph.time_step, numSolverIterations=ph.solver_iterations,
                                     deterministicOverlappingPairs=1, physicsClientId=self.cid)
        self._build_world()
        self.world_bodies = pb.getNumBodies(physicsClientId=self.cid)

    def _static(self, collision: int, visual: int, pos, orn=(0, 0, 0, 1), texture: int | None = None) -> int:
        pb, cid = self.pb, self.cid
        body = pb.createMultiBody(0, collision, visual, pos, orn, physicsClientId=cid)
        pb.setCollisionFilterGroupMask(body, -1, WORLD_GROUP, WORLD_GROUP | ROBOT_GROUP, physicsClientId=cid)
        if texture is not None:
            pb.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=cid)
        return body

    def _ground(self, x0, y0, x1, y1, tile: float, style: str, seed: int) -> None:
        """An infinite collision plane, seen as a quad over [x0, x1] x [y0, y1] with a tiled texture."""
        pb, cid = self.pb, self.cid
        verts = [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]]
        uvs = [[0, 0], [(x1 - x0) / tile, 0], [(x1 - x0) / tile, (y1 - y0) / tile], [0, (y1 - y0) / tile]]
        vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=[0, 1, 2, 0, 2, 3], uvs=uvs,
                                   normals=[[0, 0, 1]] * 4, physicsClientId=cid)
        col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid)
        tex = self.pb.loadTexture(str(texture_file(style, seed, *texture_size(tile, tile))), physicsClientId=cid)
        body = self._static(col, vis, [0, 0, 0], texture=tex)
        pb.changeDynamics(body, -1, lateralFriction=1.0, physicsClientId=cid)

    def _build_world(self) -> None:
        pb, cid, w = self.pb, self.cid, self.world
        sx, sy = w.room.size
        seed = w.room.texture_seed
        if w.outdoor:
            r = 3 * max(sx, sy)
            self._ground(-r, -r, sx + r, sy + r, 4.0, "ground", seed)
        else:
            self._ground(0, 0, sx, sy, 2.0, "floor", seed)
            t, h = w.room.wall_thickness, w.room.wall_height
            walls = [((sx / 2, -t / 2), (sx / 2 + t, t / 2)),            # centre, half extents: south, north,
                     ((sx / 2, sy + t / 2), (sx / 2 + t, t / 2)),       # west, east (outside the room)
                     ((-t / 2, sy / 2), (t / 2, sy / 2 + t)),
                     ((sx + t / 2, sy / 2), (t / 2, sy / 2 + t))]
            for i, ((cx, cy), (hx, hy)) in enumerate(walls):
                col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[hx, hy, h / 2], physicsClientId=cid)
                self._textured_prism(col, box_polygon(2 * hx, 2 * hy), h, [cx, cy, h / 2], "wall", seed * 16 + i)
        for i, o in enumerate(w.objects):
            self._build_object(o, seed * 16 + 4 + i if o.texture_seed is None else o.texture_seed)

    def _textured_prism(self, collision: int, polygon, height: float, pos, style: str, seed: int,
                        orn=(0, 0, 0, 1), smooth: bool = False) -> int:
        """A static body whose visual is a prism with a texture wrapped once around it, unstretched."""
        pb, cid = self.pb, self.cid
        poly = np.asarray(polygon)
        perimeter = float(np.hypot(*(np.roll(poly, -1, 0) - poly).T).sum())
        px = 25.0 if self.world.outdoor else 100.0                  # texels per metre
        size = texture_size(perimeter, height, px, max_side=2048)
        vis = pb.createVisualShape(pb.GEOM_MESH, **prism_mesh(poly, height, smooth=smooth), physicsClientId=cid)
        tex = pb.loadTexture(str(texture_file(style, seed, *size)), physicsClientId=cid)
        return self._static(collision, vis, pos, orn, tex)

    def _build_object(self, o: ObjectSpec, seed: int) -> None:
        pb, cid = self.pb, self.cid
        x, y = o.position
        a, b, h = o.size
        if o.shape == "box":
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[a / 2, b / 2, h / 2], physicsClientId=cid)
            style = "building" if self.world.outdoor else "wall"
            self._textured_prism(col, box_polygon(a, b), h, [x, y, h / 2], style, seed, _quat_yaw(o.yaw))
        elif o.shape == "cylinder":
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=a / 2, height=h, physicsClientId=cid)
            self._textured_prism(col, circle_polygon(a / 2), h, [x, y, h / 2], "wall", seed, smooth=True)
        else:                                                       # tree: a trunk and a spherical crown
            crown = a / 2
            trunk_h = max(h - a, h * 0.3)
            tr = 0.075 * a
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=tr, height=trunk_h, physicsClientId=cid)
            self._textured_prism(col, circle_polygon(tr, 12), trunk_h, [x, y, trunk_h / 2], "bark", seed, smooth=True)
            vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=crown, physicsClientId=cid)
            size = texture_size(math.pi * a, a, 25.0)
            tex = pb.loadTexture(str(texture_file("foliage", seed, *size)), physicsClientId=cid)
            self._static(-1, vis, [x, y, h - crown], texture=tex)

    def _robot_shapes(self) -> dict:
        """Collision and visual shapes of the robot, made once and shared by every robot of the batch."""
        if getattr(self, "_shapes", None) is not None:
            return self._shapes
        pb, cid, s = self.pb, self.cid, self.spec
        r = s.wheel_radius
        chassis_w = s.axle_track - s.wheel_width - 0.01
        body_z = s.clearance + s.body_height / 2 - r                   # chassis centre, relative to the axle
        he = [s.length / 2, chassis_w / 2, s.body_height / 2]
        mast = max(s.camera_height - (s.clearance + s.body_height), 0.01)
        self._inertial_offset = np.array([s.body_x, 0.0, body_z])     # base COM in the robot's frame
        self._shapes = {
            "chassis": pb.createCollisionShape(pb.GEOM_BOX, halfExtents=he,
                                               collisionFramePosition=[s.body_x, 0, body_z], physicsClientId=cid),
            "chassis_v": pb.createVisualShapeArray(                     # the chassis and the camera mast
                [pb.GEOM_BOX, pb.GEOM_CYLINDER], halfExtents=[he, [0, 0, 0]], radii=[0, 0.015], lengths=[0, mast],
                visualFramePositions=[[s.body_x, 0, body_z], [0, 0, s.clearance + s.body_height + mast / 2 - r]],
                physicsClientId=cid),
            "wheel": pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=s.wheel_width, physicsClientId=cid),
            "wheel_v": pb.createVisualShape(pb.GEOM_CYLINDER, radius=r, length=s.wheel_width, physicsClientId=cid),
            "caster": pb.createCollisionShape(pb.GEOM_SPHERE, radius=s.caster_radius, physicsClientId=cid),
            "caster_v": pb.createVisualShape(pb.GEOM_SPHERE, radius=s.caster_radius, physicsClientId=cid),
        }
        return self._shapes

    def _build_robot(self) -> int:
        """One robot: chassis (base) + left wheel (link 0) + right wheel (link 1) + caster (link 2, a
        frictionless sphere fixed under the back of the chassis)."""
        pb, cid, s = self.pb, self.cid, self.spec
        r = s.wheel_radius
        sh = self._robot_shapes()
        axis_y = pb.getQuaternionFromEuler([-math.pi / 2, 0, 0])      # wheel's local z -> world +y
        body = pb.createMultiBody(
            baseMass=s.mass, baseCollisionShapeIndex=sh["chassis"], baseVisualShapeIndex=sh["chassis_v"],
            basePosition=[0, 0, r], baseInertialFramePosition=list(self._inertial_offset),
            linkMasses=[s.wheel_mass, s.wheel_mass, 0.05],
            linkCollisionShapeIndices=[sh["wheel"], sh["wheel"], sh["caster"]],
            linkVisualShapeIndices=[sh["wheel_v"], sh["wheel_v"], sh["caster_v"]],
            linkPositions=[[0, s.axle_track / 2, 0], [0, -s.axle_track / 2, 0], [s.caster_x, 0, s.caster_radius - r]],
            linkOrientations=[axis_y, axis_y, [0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]] * 3, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 0, 0], linkJointTypes=[pb.JOINT_REVOLUTE, pb.JOINT_REVOLUTE, pb.JOINT_FIXED],
            linkJointAxis=[[0, 0, 1], [0, 0, 1], [0, 0, 0]], physicsClientId=cid)
        for link in (-1, 0, 1, 2):
            pb.setCollisionFilterGroupMask(body, link, ROBOT_GROUP, WORLD_GROUP, physicsClientId=cid)
        for j in (0, 1):
            pb.changeDynamics(body, j, lateralFriction=s.wheel_friction, rollingFriction=0.0, spinningFriction=0.0,
                              maxJointVelocity=s.max_wheel_speed * 2, physicsClientId=cid)
        pb.changeDynamics(body, 2, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0, physicsClientId=cid)
        pb.changeDynamics(body, -1, lateralFriction=0.0, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        self._set_visible(body, self.p.gui)           # headless: robots never need to be seen
        return body

    # -- robot state ------------------------------------------------------------------------------
    def _colours(self):
        return ((-1, list(self.spec.color)), (0, [0.05, 0.05, 0.05, 1.0]), (1, [0.05, 0.05, 0.05, 1.0]),
                (2, [0.6, 0.6, 0.6, 1.0]))

    def _set_visible(self, body: int, visible: bool) -> None:
        for link, rgba in self._colours():
            self.pb.changeVisualShape(body, link, rgbaColor=rgba[:3] + [rgba[3] if visible else 0.0],
                                      physicsClientId=self.cid)

    def _place(self, body: int, x: float, y: float, heading: float) -> None:
        """Put a robot at rest with its origin (axle middle, on the ground) at (x, y), facing ``heading``."""
        pb, cid = self.pb, self.cid
        c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
        ox, oy, oz = self._inertial_offset                          # the base position pybullet wants is its COM
        com = [x + c * ox - s * oy, y + s * ox + c * oy, self.spec.wheel_radius + oz]
        pb.resetBasePositionAndOrientation(body, com, _quat_yaw(heading), physicsClientId=cid)
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        for j in (0, 1):
            pb.resetJointState(body, j, 0.0, 0.0, physicsClientId=cid)

    def _read_pose(self) -> np.ndarray:
        pb, cid = self.pb, self.cid
        out = np.empty((len(self.robots), 3))
        ox, oy, _ = self._inertial_offset
        for i, body in enumerate(self.robots):
            (px, py, _), orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
            h = _yaw(orn)
            c, s = math.cos(math.radians(h)), math.sin(math.radians(h))
            out[i] = (px - (c * ox - s * oy), py - (s * ox + c * oy), h % 360.0)
        return out

    # -- the device contract ----------------------------------------------------------------------
    def reset(self, seed: int, batch: int = 1, poses: np.ndarray | None = None) -> None:
        super().reset(seed, batch, poses)
        if self.cid is None:
            self._connect()
        while len(self.robots) < batch:
            self.robots.append(self._build_robot())
        while len(self.robots) > batch:                 # a smaller batch: drop the extra robots
            self.pb.removeBody(self.robots.pop(), physicsClientId=self.cid)
        poses = self.start[None] if poses is None else np.asarray(poses, float).reshape(-1, 3)
        poses = np.broadcast_to(poses, (batch, 3))
        for body, (x, y, h) in zip(self.robots, poses):
            self._place(body, x, y, h)
        self._pose = self._read_pose()
        self._command = ("heading", np.full(batch, np.nan), np.full(batch, self.world.robot.speed))
        self._apply_command()
        self.rng = np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(self.name.encode())]))
        self._laps = LapCounter(self._route, self._pose[:, :2])
        self._tick = 0
        self._pano: np.ndarray | None = None
        self._pano_tick = 0

    def act(self, commands: dict) -> None:
        B = self.batch
        speed = np.broadcast_to(np.asarray(commands.get("speed", self.world.robot.speed), float), (B,)).copy()
        if "wheels" in commands:
            self._command = ("wheels", np.asarray(commands["wheels"], float).reshape(B, 2))
        elif "linear" in commands or "angular" in commands:
            lin = np.broadcast_to(np.asarray(commands.get("linear", speed), float), (B,)).copy()
            ang = np.broadcast_to(np.asarray(commands.get("angular", 0.0), float), (B,)).copy()
            self._command = ("twist", lin, ang)
        elif "heading" in commands:
            self._command = ("heading", np.asarray(commands["heading"], float).reshape(B), speed)
        self._apply_command()

    def twist_to_wheels(self, linear, angular_deg) -> np.ndarray:
        """(B, 2) left/right wheel speeds (rad/s) for linear (m/s) and angular (deg/s) velocities."""
        s = self.spec
        w = np.radians(np.asarray(angular_deg, float))
        v = np.asarray(linear, float)
        return np.stack([(v - w * s.axle_track / 2) / s.wheel_radius, (v + w * s.axle_track / 2) / s.wheel_radius], -1)

    def _apply_command(self) -> None:
        kind = self._command[0]
        if kind == "wheels":
            wheels = self._command[1]
        elif kind == "twist":
            wheels = self.twist_to_wheels(self._command[1], self._command[2])
        else:                                            # heading: P controller saturated at max_turn
            rob = self.world.robot
            err = np.nan_to_num(wrap180(self._command[1] - self._pose[:, 2]))   # NaN -> straight on
            angular = np.clip(rob.turn_gain * err, -rob.max_turn, rob.max_turn)
            # slow down while the heading is far off, and turn on the spot beyond 90 degrees (as a
            # driver would): a robot facing a wall can still turn away from it
            linear = self._command[2] * np.clip(np.cos(np.radians(err)), 0.0, 1.0)
            wheels = self.twist_to_wheels(linear, angular)
        self._wheels = np.clip(wheels, -self.spec.max_wheel_speed, self.spec.max_wheel_speed)
        pb, cid = self.pb, self.cid
        for body, (wl, wr) in zip(self.robots, self._wheels):
            pb.setJointMotorControlArray(body, [0, 1], pb.VELOCITY_CONTROL, targetVelocities=[float(wl), float(wr)],
                                         forces=[self.spec.wheel_torque] * 2, physicsClientId=cid)

    def advance(self, dt: float) -> None:
        n = max(1, int(round(dt / self.world.physics.time_step)))
        for _ in range(n):
            self.pb.stepSimulation(physicsClientId=self.cid)
        self._tick += 1
        self._pose = self._read_pose()
        if self._command[0] == "heading":               # the heading controller sees the new heading
            self._apply_command()
        self._laps.update(self._pose[:, :2])

    def sense(self) -> dict[str, np.ndarray]:
        if self._pano is None or self._tick - self._pano_tick >= self.world.camera.every:
            self._pano = self.render()
            self._pano_tick = self._tick
        h = self._pose[:, 2].copy()
        noise = self.world.robot.compass_noise
        if noise > 0:
            h = (h + self.rng.normal(0.0, noise, h.shape)) % 360.0
        return {"panorama": self._pano.copy(), "heading": h, "azimuth_ego": self.object_azimuths()}

    def object_azimuths(self) -> np.ndarray:
        """(B, N) azimuth of each object's centre relative to the robot's true heading, degrees in
        (-180, 180], counter-clockwise (left) positive."""
        obj = np.array([o.position for o in self.world.objects], float).reshape(-1, 2)
        d = obj[None] - self._pose[:, None, :2]
        az = np.degrees(np.arctan2(d[..., 1], d[..., 0])) - self._pose[:, 2:3]
        return 180.0 - np.mod(180.0 - az, 360.0)

    def render(self) -> np.ndarray:
        """(B, H, W) panoramas from the robots' current poses (robots are invisible to cameras)."""
        pb, cid, cam = self.pb, self.cid, self.camera
        far = self.world.camera.far or 3.0 * max(self.world.room.size)
        proj = pb.computeProjectionMatrixFOV(fov=cam.fov_v, aspect=cam.aspect, nearVal=self.world.camera.near,
                                             farVal=far, physicsClientId=cid)
        for body in self.robots:                        # no camera sees a robot (its own or another)
            self._set_visible(body, False)
        out = np.empty((len(self.robots), cam.height, cam.width), np.float32)
        for i, (x, y, h) in enumerate(self._pose):
            eye = [x, y, self.spec.camera_height]
            views = []
            for centre in cam.centres:
                a = math.radians(h + centre)
                view = pb.computeViewMatrix(eye, [x + math.cos(a), y + math.sin(a), eye[2]], [0, 0, 1],
                                            physicsClientId=cid)
                img = pb.getCameraImage(cam.view_w, cam.view_h, view, proj, renderer=pb.ER_TINY_RENDERER,
                                        flags=pb.ER_NO_SEGMENTATION_MASK, shadow=0,
                                        lightDirection=[0.4, 0.7, 1.0], physicsClientId=cid)
                views.append(np.reshape(np.asarray(img[2], np.uint8), (cam.view_h, cam.view_w, 4)))
            out[i] = cam.stitch(views)
        if self.p.gui:
            for body in self.robots:
                self._set_visible(body, True)
        return out

    def pose(self) -> np.ndarray:
        return self._pose.copy()

    def route(self) -> Route:
        return self._route

    def laps(self) -> np.ndarray:
        """(B,) progress along the route since the reset, in route lengths (1.0 = one lap)."""
        return self._laps.laps()

    def summary(self) -> dict:
        w = self.world
        return {"size": list(w.room.size),
                "objects": [{"shape": o.shape, "position": list(o.position), "size": list(o.size), "yaw": o.yaw}
                            for o in w.objects],
                "route_points": self._route.points.tolist(), "closed": self._route.closed,
                "robot_width": self.spec.width, "outdoor": w.outdoor, "walls": not w.outdoor,
                "camera": {"width": w.camera.width, "height": w.camera.height, "views": w.camera.views,
                           "every": w.camera.every}}

    def close(self) -> None:
        if self.cid is not None:
            try:
                self.pb.disconnect(physicsClientId=self.cid)
            except Exception:                            # already disconnected (e.g. the GUI was closed)
                pass
            self.cid = None
            self.robots = []
            self._shapes = None
