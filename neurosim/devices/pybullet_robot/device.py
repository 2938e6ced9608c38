"""The ``pybullet`` device: the contract of :class:`neurosim.device.Device` on a PyBullet world.

See the package's docstring for the world, the robot and the camera.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from neurosim.device import Device, Sensor, generators
from neurosim.devices.pybullet_robot.body import RobotBody
from neurosim.devices.pybullet_robot.panorama import Panorama
from neurosim.devices.pybullet_robot.render_pool import RenderPool, render_views
from neurosim.devices.pybullet_robot.scene import Scene
from neurosim.devices.pybullet_robot.schema import (ROBOTS_DIR, World, check_start_room, find_robot_file, find_world_file,
                                                    read_robot, read_world)
from neurosim.devices.worldfile import resolve, route_and_start
from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params
from neurosim.registry import device_type
from neurosim.route import LapCounter, Route
from neurosim.wrap import wrap180, wrap360
from neurosim.yamlio import load_file


def _display_opens() -> bool:
    """Whether the X display of ``DISPLAY`` can be opened (true when there is no libX11 to ask)."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("X11")
    if name is None:
        return True
    x11 = ctypes.CDLL(name)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    display = x11.XOpenDisplay(None)
    if not display:
        return False
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay(display)
    return True


@device_type("pybullet")
class PyBulletRobot(Device):
    """A differential-drive robot with a panoramic camera and a compass in a PyBullet world.

    ``sense()`` -> ``{"panorama": (B, H, W) float32 grey levels in [0, 1], "heading": (B,) compass deg,
    "azimuth_ego": (B, N) each object's azimuth from the heading, deg in [-180, 180)}``.
    ``act(commands)`` takes, in order of precedence, ``{"wheels": (B, 2)}`` left/right wheel speeds in
    rad/s; ``{"linear": (B,) m/s, "angular": (B,) deg/s}``; or ``{"heading": (B,) desired absolute
    heading, deg}`` (turn rate ``clip(turn_gain * error, +-max_turn)`` deg/s, forward at ``speed`` times
    ``max(cos(error), 0)``, so it turns on the spot beyond 90 degrees, or
    at ``{"speed": (B,)}`` if given). A command is held until the next; after a reset the robot goes
    straight on at ``speed``.
    """

    WorldSchema = World          # the world file's schema, listed by ``neurosim groups pybullet``
    execution_params = ("render_workers",)          # the same pixels with any number of workers

    class Params(Params):
        file: str = Field(..., description="the world file (relative to the network file's directory, "
                                           "else to robots/worlds/)")
        robot_file: Optional[str] = Field(None, description="the robot file, instead of the world's robot.file "
                                                "(absolute, or relative to the network file's directory): how "
                                                "basin, field and replay read a run directory's copy")
        gui: bool = Field(False, description="open the PyBullet GUI window (default: headless DIRECT)")
        render_workers: int = Field(0, ge=0, le=16, description="extra processes rendering the panorama's "
                                    "views in parallel with this one (the pixels are the same; faster in "
                                    "wall time when cores are free, not in CPU time)")

    def __init__(self, name: str, params, base_dir: str = "."):
        super().__init__(name, params, base_dir)
        self.path = path = find_world_file(base_dir, params.file, name)
        self.world = w = read_world(path)
        given = params.robot_file                  # instead of the world's: a run directory's copy (rundir.py)
        self.robot_path = resolve(base_dir, given) if given is not None else find_robot_file(path, w.robot.file)
        if given is not None and not self.robot_path.exists():
            raise NetworkError("robot file not found", Loc(str(self.robot_path)), key="robot_file")
        if not self.robot_path.exists():
            raw = load_file(path)["robot"]
            raise NetworkError(f"robot file not found: {w.robot.file} (looked in {path.parent.parent}, "
                               f"{path.parent} and {ROBOTS_DIR})", raw.where("file"), key="robot.file")
        self.spec = read_robot(self.robot_path)
        check_start_room(path, w, self.spec, self.robot_path)
        self._route, self.start = route_and_start(w, path)
        self.camera = Panorama(w.camera.width, w.camera.height, w.camera.views, w.camera.margin)
        self.cid: int | None = None          # the physics client, connected at the first reset
        self._pool: RenderPool | None = None  # the render workers, started at the first render
        self.body: RobotBody | None = None   # the robots' builder, made at the first reset
        self.robots: list[int] = []          # body ids, one per sample
        self._pose = self.start[None].copy()
        self._laps = LapCounter(self._route, self._pose[:, :2])

    # -- building (once) ------------------------------------------------------------------------------
    def _connect(self) -> None:
        import os
        import sys

        import pybullet as pb
        self.pb = pb
        if self.p.gui and sys.platform.startswith("linux"):
            if not os.environ.get("DISPLAY"):
                raise NetworkError("gui: true needs a display (DISPLAY is not set); run headless with gui: false",
                                   Loc(str(self.path)), key="gui")
            if not _display_opens():                     # else PyBullet prints its own lines and exits
                raise NetworkError(f"gui: true needs a display, and DISPLAY={os.environ['DISPLAY']} cannot be "
                                   "opened; run headless with gui: false", Loc(str(self.path)), key="gui")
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
        Scene(pb, self.cid, self.world).build()
        self.body = RobotBody(pb, self.cid, self.spec, self.p.gui)
        self.world_bodies = pb.getNumBodies(physicsClientId=self.cid)

    def reset(self, seed: int, batch: int = 1, poses: np.ndarray | None = None) -> None:
        super().reset(seed, batch, poses)
        if self.cid is None:
            self._connect()
        while len(self.robots) < batch:
            self.robots.append(self.body.build())
        while len(self.robots) > batch:                 # a smaller batch: drop the extra robots
            self.pb.removeBody(self.robots.pop(), physicsClientId=self.cid)
        given = poses
        poses = self.start[None] if poses is None else np.asarray(poses, float).reshape(-1, 3)
        poses = np.broadcast_to(poses, (batch, 3))
        for body, (x, y, h) in zip(self.robots, poses):
            self.body.place(body, x, y, h)
        self._pose = self.body.read_pose(self.robots)
        self._command = ("heading", np.full(batch, np.nan), np.full(batch, self.world.robot.speed))
        self._slip = np.ones((batch, 2))                 # this tick's wheel slip factors (wheel_noise)
        self._apply_command()
        # given starts (the basin grid) draw their noise each from a generator of its own
        self.rng, self._start_rngs = generators(seed, self.name, None if given is None else poses)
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
        return self.body.twist_to_wheels(linear, angular_deg)

    def _apply_command(self) -> None:
        kind = self._command[0]
        if kind == "wheels":
            wheels = self._command[1]
        elif kind == "twist":
            wheels = self.body.twist_to_wheels(self._command[1], self._command[2])
        else:                                            # heading: P controller saturated at max_turn
            rob = self.world.robot
            err = np.nan_to_num(wrap180(self._command[1] - self._pose[:, 2]))   # NaN -> straight on
            angular = np.clip(rob.turn_gain * err, -rob.max_turn, rob.max_turn)
            # slow down while the heading is far off, and turn on the spot beyond 90 degrees (as a
            # driver would): a robot facing a wall can still turn away from it
            linear = self._command[2] * np.clip(np.cos(np.radians(err)), 0.0, 1.0)
            wheels = self.body.twist_to_wheels(linear, angular)
        self._wheels = np.clip(wheels, -self.spec.max_wheel_speed, self.spec.max_wheel_speed)
        pb, cid = self.pb, self.cid
        for body, (wl, wr) in zip(self.robots, self._wheels * self._slip):
            pb.setJointMotorControlArray(body, [0, 1], pb.VELOCITY_CONTROL, targetVelocities=[float(wl), float(wr)],
                                         forces=[self.spec.wheel_torque] * 2, physicsClientId=cid)

    #: The most physics steps a tick may take (12 s of wall time at 1e-4 s steps): ``dt: 1e300`` was a
    #: tick of 1e302 steps, a run that never ended (a SIGTERM waits for the tick's end).
    MAX_STEPS_PER_TICK = 10 ** 6

    def check_dt(self, dt: float) -> None:
        steps = dt / self.world.physics.time_step
        if steps > self.MAX_STEPS_PER_TICK:
            raise NetworkError(f"dt {dt:g} s is {steps:.3g} physics steps of {self.world.physics.time_step:g} s "
                               f"(its world's physics.time_step) a tick: at most {self.MAX_STEPS_PER_TICK:.0e}",
                               Loc(str(self.path)), key="dt")

    def advance(self, dt: float) -> None:
        if self.spec.wheel_noise > 0:                    # the wheels slip, differently each tick
            self._slip = 1.0 + self._normal(self.spec.wheel_noise, (2,))
            self._apply_command()
        n = max(1, int(round(dt / self.world.physics.time_step)))
        for _ in range(n):
            self.pb.stepSimulation(physicsClientId=self.cid)
        self._tick += 1
        self._pose = self.body.read_pose(self.robots)
        if self._command[0] == "heading":               # the heading controller sees the new heading
            self._apply_command()
        self._laps.update(self._pose[:, :2])

    def _normal(self, sd: float, shape: tuple) -> np.ndarray:
        """(B, *shape) normal noise of standard deviation ``sd``: each given start's from its own generator."""
        if self._start_rngs is None:
            return self.rng.normal(0.0, sd, (self.batch, *shape))
        return np.stack([r.normal(0.0, sd, shape) for r in self._start_rngs])

    def sensors(self) -> dict[str, Sensor]:
        cam = self.world.camera
        return {"panorama": Sensor((cam.height, cam.width), every=cam.every), "heading": Sensor(()),
                "azimuth_ego": Sensor((len(self.world.objects),))}

    def sense(self) -> dict[str, np.ndarray]:
        if self._pano is None or self._tick - self._pano_tick >= self.world.camera.every:
            self._pano = self.render()
            self._pano_tick = self._tick
        h = self._pose[:, 2].copy()
        noise = self.world.robot.compass_noise
        if noise > 0:
            h = wrap360(h + self._normal(noise, ()))
        return {"panorama": self._pano.copy(), "heading": h, "azimuth_ego": self.object_azimuths()}

    def object_azimuths(self) -> np.ndarray:
        """(B, N) azimuth of each object's centre relative to the robot's true heading, degrees in
        [-180, 180), counter-clockwise (left) positive."""
        obj = np.array([o.position for o in self.world.objects], float).reshape(-1, 2)
        d = obj[None] - self._pose[:, None, :2]
        az = np.degrees(np.arctan2(d[..., 1], d[..., 0])) - self._pose[:, 2:3]
        return wrap180(az)

    def render(self) -> np.ndarray:
        """(B, H, W) panoramas from the robots' current poses (robots are invisible to cameras).

        With ``render_workers`` > 0 the B x views pinhole views are shared between this process
        and the workers (:mod:`.render_pool`), rendered in parallel; the pixels are the same."""
        pb, cid, cam = self.pb, self.cid, self.camera
        far = self.world.camera.far or 3.0 * max(self.world.room.size)
        proj = pb.computeProjectionMatrixFOV(fov=cam.fov_v, aspect=cam.aspect, nearVal=self.world.camera.near,
                                             farVal=far, physicsClientId=cid)
        for body in self.robots:                        # no camera sees a robot (its own or another)
            self.body.set_visible(body, False)
        z = self.spec.camera_height
        views = []                                      # robot by robot, view by view
        for x, y, h in self._pose:
            for centre in cam.centres:
                a = math.radians(h + centre)
                views.append(pb.computeViewMatrix([x, y, z], [x + math.cos(a), y + math.sin(a), z], [0, 0, 1],
                                                  physicsClientId=cid))
        if self.p.render_workers and self._pool is None:
            self._pool = RenderPool(self.world, self.p.render_workers)
        if self._pool is not None:
            images = self._pool.render(pb, cid, cam.view_w, cam.view_h, proj, views)
        else:
            images = render_views(pb, cid, cam.view_w, cam.view_h, proj, views)
        out = np.empty((len(self.robots), cam.height, cam.width), np.float32)
        nv = len(cam.centres)
        for i in range(len(self.robots)):
            cam.stitch(images[i * nv:(i + 1) * nv], out=out[i])
        if self.p.gui:
            for body in self.robots:
                self.body.set_visible(body, True)
        return out

    def pose(self) -> np.ndarray:
        return self._pose.copy()

    def route(self) -> Route:
        return self._route

    def laps(self) -> np.ndarray:
        """(B,) progress along the route since the reset, in route lengths (1.0 = one lap)."""
        return self._laps.laps()

    def files(self) -> dict:
        return {"world": self.path, "robot": self.robot_path}

    def summary(self) -> dict:
        w = self.world
        return {"size": list(w.room.size),
                "objects": [{"shape": o.shape, "position": list(o.position), "size": list(o.size), "yaw": o.yaw}
                            for o in w.objects],
                "route_points": self._route.points.tolist(), "closed": self._route.closed,
                "robot_width": self.spec.width, "outdoor": w.outdoor, "walls": not w.outdoor}

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None
        if self.cid is not None:
            try:
                self.pb.disconnect(physicsClientId=self.cid)
            except Exception:                            # already disconnected (e.g. the GUI was closed)
                pass
            self.cid = None
            self.robots = []
            self.body = None
