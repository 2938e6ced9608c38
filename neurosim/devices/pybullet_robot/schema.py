"""The files a ``pybullet`` device reads: its world file (:class:`World`) and robot file (:class:`RobotFile`).

Both are checked key by key at any depth (did-you-mean for a misspelt key) and every error names
the file, line and key.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal, Optional, Union, get_args, get_origin

from pydantic import field_validator, model_validator

from neurosim.devices.worldfile import START, Point, Pose, RouteSpec, check_inside, place_of, resolve, route_places, world_data
from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params, validate
from neurosim.yamlio import closest, load_file, loc_of

#: The largest extent of a room or an object, m.
ROOM = 10_000.0
Positive = Annotated[float, Field(gt=0, le=ROOM)]
#: The largest dimension of a robot, m (a robot file describes a mobile robot, not a building).
ROBOT = 10.0
Length = Annotated[float, Field(gt=0, le=ROBOT)]
Offset = Annotated[float, Field(ge=-ROBOT, le=ROBOT)]
Unit = Annotated[float, Field(ge=0, le=1)]
ROBOTS_DIR = Path(__file__).resolve().parents[3] / "robots"
#: Texture seeds are below this: the walls' seed * 16 + 3 stays an int64, and the textures' cache
#: file names (which hold it) short (a seed of 240 digits was an OSError: file name too long).
SEED = 2 ** 59


# -- world file schema -------------------------------------------------------------------------------
class RoomSpec(Params):
    size: tuple[Positive, Positive] = Field(..., description="extent [x, y] in metres; the room (or, outdoors, the "
                                                             "mapped area) spans [0, x] x [0, y]")
    wall_height: float = Field(2.5, gt=0, le=100, description="height of the walls, m")
    wall_thickness: float = Field(0.1, gt=0, le=5, description="thickness of the walls, m (outside the room)")
    texture_seed: int = Field(0, ge=0, lt=SEED, description="seed of the textures: floor (or ground) seed, walls seed * 16 + "
                                                   "0..3 (south, north, west, east), objects without their own "
                                                   "seed * 16 + 4 + index")
    ceiling: bool = Field(False, description="a ceiling over the room at wall_height, mildly tiled like the floor "
                                             "(texture seed * 16 + 15); without it the walls' top edges are seen "
                                             "against the empty background. Indoors only")


class ObjectSpec(Params):
    shape: Literal["box", "cylinder", "tree"] = Field(..., description="box; cylinder; tree (a trunk and a "
                                                                       "spherical crown)")
    position: Point = Field(..., description="x, y of the object's centre on the ground, m")
    size: tuple[Positive, Positive, Positive] = Field(
        ..., description="bounding box, m: box [x, y, height]; cylinder [diameter, diameter, height]; tree "
                         "[crown diameter, crown diameter, total height] (the trunk is 0.15 crown diameters wide)")
    yaw: float = Field(0.0, ge=-360, le=360, description="rotation about the vertical, degrees counter-clockwise "
                                                        "(boxes)")
    texture_seed: Optional[int] = Field(None, ge=0, lt=SEED, description="seed of its texture (default: from the room's "
                                                                "seed and the object's index)")

    @model_validator(mode="after")
    def _round(self):
        if self.shape != "box" and abs(self.size[0] - self.size[1]) > 1e-9:
            raise ValueError(f"a {self.shape} is round: its size is [diameter, diameter, height], "
                             f"got different diameters {self.size[0]} and {self.size[1]}")
        return self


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
    near: float = Field(0.05, gt=0, le=ROOM, description="near clipping distance, m (less than far)")
    far: Optional[float] = Field(None, gt=0, le=10 * ROOM, description="far clipping distance, m (default: 3 x the "
                                                                       "world's largest side)")


    @model_validator(mode="after")
    def _near_before_far(self):
        if self.far is not None and not self.near < self.far:
            raise ValueError(f"near ({self.near:g}) must be less than far ({self.far:g})")
        return self


class PhysicsSpec(Params):
    # ge 1e-4: a 0.1 s tick is at most 1,000 physics steps (at 1e-300 it would be 1e299: it never ends)
    time_step: float = Field(1.0 / 240.0, ge=1e-4, le=0.05, description="physics substep, s")
    solver_iterations: int = Field(50, ge=1, le=1000, description="constraint solver iterations")


class World(Params):
    """The schema of a ``pybullet`` world file."""

    type: Literal["pybullet"] = Field("pybullet", description="world type")
    room: RoomSpec = Field(..., description="the room (outdoors: the area of the route)")
    objects: list[ObjectSpec] = Field(default_factory=list, description="furniture and landmarks")
    outdoor: bool = Field(False, description="no walls, a large ground, distant objects")
    route: RouteSpec = Field(..., description="the reference route")
    start: Pose = START
    robot: RobotSection = Field(default_factory=RobotSection, description="the robot and its motion")
    camera: CameraSpec = Field(default_factory=CameraSpec, description="the panoramic camera")
    physics: PhysicsSpec = Field(default_factory=PhysicsSpec, description="the physics simulation")

    @field_validator("objects", mode="before")
    @classmethod
    def _no_objects(cls, v):
        return [] if v is None else v                # "objects:" with nothing under it

    @model_validator(mode="after")
    def _ceiling_indoors(self):
        if self.outdoor and self.room.ceiling:
            raise ValueError("room.ceiling is for a room: an outdoor world has no walls to hold it")
        return self

    @model_validator(mode="after")
    def _near_before_default_far(self):
        if self.camera.far is None and not self.camera.near < 3 * max(self.room.size):
            raise ValueError(f"camera.near ({self.camera.near:g}) must be less than camera.far (by default "
                             f"{3 * max(self.room.size):g}, 3 x the largest side of the room)")
        return self


class RobotFile(Params):
    """The schema of a robot description (``robots/koala.yaml``): a differential-drive robot whose
    origin is the middle of its axle, on the ground, +x forward."""

    type: Literal["differential_drive"] = Field("differential_drive", description="robot type")
    name: str = Field("robot", description="its name")
    width: Length = Field(..., description="overall width, wheels included, m")
    length: Length = Field(..., description="chassis length, m")
    body_height: Length = Field(..., description="chassis height, m")
    clearance: float = Field(0.03, ge=0, le=ROBOT, description="chassis bottom above the ground, m")
    body_x: Offset = Field(0.0, description="chassis centre ahead of the axle, m (negative: behind)")
    wheel_radius: Length = Field(..., description="m")
    wheel_width: Length = Field(0.03, description="m")
    axle_track: Length = Field(..., description="distance between the wheel centres, m")
    caster_radius: Length = Field(..., description="radius of the spherical caster, m")
    caster_x: Offset = Field(..., description="caster centre ahead of the axle, m (negative: behind)")
    mass: float = Field(..., gt=0, le=1e4, description="chassis mass, kg")
    wheel_mass: float = Field(0.2, gt=0, le=1e3, description="kg, each")
    wheel_torque: float = Field(5.0, gt=0, le=1e4, description="maximum torque of each wheel motor, N m")
    wheel_friction: float = Field(1.0, gt=0, le=100, description="wheel-ground friction coefficient")
    wheel_noise: float = Field(0.0, ge=0, le=1, description="slip: each wheel turns at its commanded speed "
                                                            "times 1 + N(0, wheel_noise), drawn each tick")
    max_wheel_speed: float = Field(25.0, gt=0, le=1e4, description="wheel speed limit, rad/s")
    camera_height: Length = Field(..., description="height of the panoramic camera above the ground, m")
    color: tuple[Unit, Unit, Unit, Unit] = Field((0.25, 0.25, 0.3, 1.0), description="RGBA of the chassis, 0 to 1")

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
    data = world_data(path, "pybullet")
    check_keys(World, data, "world file (pybullet)")
    world = validate(World, data, "world file (pybullet)", data.loc)
    objects = [] if world.outdoor else [(("objects", i, "position"), o.position) for i, o in enumerate(world.objects)]
    check_inside(data, world.room.size, route_places(world) + objects, "room")
    _check_start_clear(data, world)
    return world


def _on_footprint(obj: ObjectSpec, x: float, y: float) -> bool:
    """Whether (x, y) is on the ground an object stands on: a box's rotated rectangle, a cylinder's
    disc, a tree's trunk (0.15 crown diameters wide)."""
    dx, dy = x - obj.position[0], y - obj.position[1]
    if obj.shape == "box":
        c, s = math.cos(math.radians(obj.yaw)), math.sin(math.radians(obj.yaw))
        return abs(c * dx + s * dy) <= obj.size[0] / 2 and abs(-s * dx + c * dy) <= obj.size[1] / 2
    radius = obj.size[0] / 2 * (0.15 if obj.shape == "tree" else 1.0)
    return math.hypot(dx, dy) <= radius


def _check_start_clear(data, world: World) -> None:
    """Refuse a start (``start:``, else the route's first point) inside an object: physics would throw
    the robot out of it on the first tick."""
    path = ("start",) if world.start is not None else ("route", "points", 0)
    x, y = (world.start if world.start is not None else world.route.points[0])[:2]
    for i, obj in enumerate(world.objects):
        if _on_footprint(obj, x, y):
            name, loc = place_of(data, path)
            raise NetworkError(f"{name} [{x:g}, {y:g}] is inside objects.{i} (a {obj.shape} at "
                               f"[{obj.position[0]:g}, {obj.position[1]:g}]): the robot would start in it",
                               loc, key=name)


def _footprint_gap(obj: ObjectSpec, x: float, y: float) -> float:
    """How far (x, y) is from the ground an object stands on (:func:`_on_footprint`), m (<= 0 on it)."""
    dx, dy = x - obj.position[0], y - obj.position[1]
    if obj.shape == "box":
        c, s = math.cos(math.radians(obj.yaw)), math.sin(math.radians(obj.yaw))
        u, v = abs(c * dx + s * dy) - obj.size[0] / 2, abs(-s * dx + c * dy) - obj.size[1] / 2
        return math.hypot(max(u, 0.0), max(v, 0.0)) if u > 0 or v > 0 else max(u, v)
    return math.hypot(dx, dy) - obj.size[0] / 2 * (0.15 if obj.shape == "tree" else 1.0)


def robot_reach(robot: "RobotFile") -> float:
    """The farthest the robot's body reaches from its origin (the axle's middle) on the ground, m."""
    return max(math.hypot(abs(robot.body_x) + robot.length / 2, robot.width / 2),
               math.hypot(robot.wheel_radius, robot.width / 2), abs(robot.caster_x) + robot.caster_radius)


def check_start_room(path, world: World, robot: "RobotFile", robot_path) -> None:
    """Refuse a start (``start:``, else the route's first point) closer to an object or a wall than
    the robot reaches: its body would start inside it, and physics would throw it out on the first
    tick (a start 1 mm outside a box's edge was turned by 90 to 180 degrees)."""
    at = ("start",) if world.start is not None else ("route", "points", 0)
    x, y = (world.start if world.start is not None else world.route.points[0])[:2]
    reach = robot_reach(robot)
    sx, sy = world.room.size
    gaps = [(_footprint_gap(o, x, y), f"objects.{i} (a {o.shape} at [{o.position[0]:g}, {o.position[1]:g}])")
            for i, o in enumerate(world.objects)]
    if not world.outdoor:
        gaps.append((min(x, y, sx - x, sy - y), "a wall of the room"))
    for gap, what in gaps:
        if gap < reach:
            name, loc = place_of(world_data(path, "pybullet"), at)
            raise NetworkError(f"{name} [{x:g}, {y:g}] is {max(gap, 0.0):.3g} m from {what}, and the robot "
                               f"({robot_path}) reaches {reach:.3g} m from its axle's middle: it would start "
                               "inside it", loc, key=name)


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
    if not p.is_absolute():
        bases = (world_path.parent.parent, world_path.parent, ROBOTS_DIR)
        p = next((base / p for base in bases if (base / p).exists()), world_path.parent.parent / p)
    if p.exists() and not p.is_file():          # a directory or a device: refused at the world's robot.file
        raw = load_file(world_path)
        raise NetworkError(f"the robot file is not a regular file (a directory or a device): {p}",
                           loc_of(raw.get("robot"), "file", raw.where("robot")), key="robot.file")
    return p


def read_robot(path) -> RobotFile:
    data = load_file(path)
    check_keys(RobotFile, data, "robot file")
    return validate(RobotFile, data, "robot file", loc_of(data, default=Loc(str(path), 1, 1)))
