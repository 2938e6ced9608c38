"""``arena2d``: the paper's simulated environment (Section IV, Fig. 4), in its units (pixels).

A rectangular arena with point landmarks (a landmark's identity is its index), a reference route,
and a batch of unicycle robots moving at constant speed with a maximum turn per tick. The percept
of a robot is, for each landmark, its absolute azimuth (optionally noisy), the same relative to the
robot's heading (``azimuth_ego``) and whether it is visible (within range and field of view).
Everything is numpy over the batch and the landmarks.
"""
from __future__ import annotations

from typing import Literal, Optional

import numpy as np

from neurosim.device import Device, Sensor, generators
from neurosim.errors import NetworkError
from neurosim.params import Field, Params
from neurosim.params import Params as ParamsBase
from neurosim.registry import device_type
from neurosim.route import LapCounter, Route
from neurosim.devices.worldfile import (LARGEST, START, Extent, Point, Pose, RouteSpec, check_inside, load_world,
                                       resolve, route_and_start, route_places)
from neurosim.yamlio import loc_of
from neurosim.wrap import wrap180, wrap360


class RobotSpec(Params):
    speed: float = Field(2.0, gt=0, le=LARGEST, description="forward speed, world units per tick (less than the "
                                                           "arena's smaller side)")
    max_turn: float = Field(15.0, gt=0, le=180, description="maximum turn, degrees per tick")
    axle: float = Field(20.0, gt=0, le=LARGEST, description="distance between the wheels, world units (wheel "
                                                           "commands)")


class PerceptionSpec(Params):
    azimuth_noise: float = Field(0.0, ge=0, le=180, description="standard deviation of the azimuth noise, degrees")
    max_range: Optional[float] = Field(None, gt=0, description="landmarks farther than this are not visible "
                                                               "(null: unlimited)")
    fov: float = Field(360.0, gt=0, le=360, description="field of view centred on the heading, degrees")


class World(Params):
    """The schema of an ``arena2d`` world file."""

    type: Literal["arena2d"] = Field("arena2d", description="world type")
    size: tuple[Extent, Extent] = Field(..., description="width, height of the arena (world units)")
    landmarks: list[Point] = Field(..., min_length=1, description="point landmarks [x, y] (on the walls, inside or "
                                                                  "beyond them); identity = index")
    route: RouteSpec = Field(..., description="the reference route")
    start: Pose = START
    robot: RobotSpec = Field(default_factory=RobotSpec, description="the robot's motion")
    perception: PerceptionSpec = Field(default_factory=PerceptionSpec, description="the landmark percepts")


def read_world(path) -> World:
    """Load and check an ``arena2d`` world file (errors name the file, line and key): the route and the
    start inside the arena (landmarks may stand beyond it), the robot slower than a tick across it."""
    world, data = load_world(path, World, "arena2d")
    check_inside(data, world.size, route_places(world), "arena")
    if world.robot.speed >= min(world.size):
        raise NetworkError(f"robot.speed {world.robot.speed:g} would cross the arena ({min(world.size):g} wide) in "
                           "a tick", loc_of(data.get("robot"), "speed", data.where("robot")), key="robot.speed")
    return world


@device_type("arena2d")
class Arena2D(Device):
    """A 2-D arena with point landmarks and a batch of unicycle robots (docs/architecture.md §5)."""

    WorldSchema = World          # the world file's schema, listed by ``neurosim groups arena2d``

    class Params(ParamsBase):
        file: str = Field(..., description="the world file (relative to the network file's directory)")

    def __init__(self, name: str, params, base_dir: str = "."):
        super().__init__(name, params, base_dir)
        self.path = resolve(base_dir, params.file)
        self.world = w = read_world(self.path)
        self.size = np.array(w.size, float)
        self.landmarks = np.array(w.landmarks, float)                     # (L, 2)
        self._route, self.start = route_and_start(w, self.path)
        self.reset(0, 1)

    # -- the device contract ----------------------------------------------------------------------
    def files(self) -> dict:
        return {"world": self.path}

    def reset(self, seed: int, batch: int = 1, poses: np.ndarray | None = None) -> None:
        super().reset(seed, batch, poses)
        given = poses is not None
        poses = np.asarray(poses, float).reshape(-1, 3) if given else self.start[None]
        self._pose = np.array(np.broadcast_to(poses, (batch, 3)), float)
        self._pose[:, 2] = wrap360(self._pose[:, 2])
        self._command = ("heading", np.full(batch, np.nan))
        # given starts (the basin grid) have a noise stream each, keyed by the start itself
        self.rng, self._start_rngs = generators(seed, self.name, self._pose if given else None)
        self._noise, self._noise_next = None, 0      # the starts' noise, drawn a block of ticks at a time
        self._laps = LapCounter(self._route, self._pose[:, :2])

    def sensors(self) -> dict[str, Sensor]:
        L = len(self.landmarks)
        return {"azimuth": Sensor((L,)), "azimuth_ego": Sensor((L,)), "visible": Sensor((L,)),
                "heading": Sensor(())}

    def sense(self) -> dict[str, np.ndarray]:
        per = self.world.perception
        x, y, h = self._pose.T
        dx = self.landmarks[None, :, 0] - x[:, None]                          # (B, L)
        dy = self.landmarks[None, :, 1] - y[:, None]
        az = np.degrees(np.arctan2(dy, dx))
        visible = np.ones_like(az, dtype=bool)
        if per.fov < 360.0:
            visible &= np.abs(wrap180(az - h[:, None])) <= per.fov / 2
        if per.max_range is not None:
            visible &= np.hypot(dx, dy) <= per.max_range
        if per.azimuth_noise > 0:
            if self._start_rngs is None:
                az = az + self.rng.normal(0.0, per.azimuth_noise, az.shape)
            else:
                az = az + self._start_noise(per.azimuth_noise, az.shape[1])
        ego = wrap180(az - h[:, None])                                          # [-180, 180), left > 0
        return {"azimuth": wrap360(az), "azimuth_ego": ego, "visible": visible.astype(float),
                "heading": h.copy()}

    #: Bytes of per-start noise drawn ahead (the block of ticks is at least one tick).
    NOISE_BLOCK_BYTES = 1 << 21

    def _start_noise(self, sd: float, n: int) -> np.ndarray:
        """(B, n) this tick's noise of each given start, from the start's own generator.

        Drawn a block of K ticks at a time (one call per start per block rather than per tick):
        ``normal(0, sd, (K, n))`` fills row after row from the generator's stream, so row k is
        the draw ``normal(0, sd, n)`` of the k-th tick after the block starts, bit for bit."""
        if self._noise is None or self._noise_next == self._noise.shape[1]:
            k = max(1, self.NOISE_BLOCK_BYTES // (8 * n * max(len(self._start_rngs), 1)))
            self._noise = np.stack([r.normal(0.0, sd, (k, n)) for r in self._start_rngs])   # (B, K, n)
            self._noise_next = 0
        self._noise_next += 1
        return self._noise[:, self._noise_next - 1]

    def act(self, commands: dict) -> None:
        """One command, held until the next: ``{"heading": (B,)}`` desired absolute heading, deg
        (NaN, or no command since the reset: keep the current heading); ``{"angular": (B,),
        "linear": (B,)}`` turn rate (deg per unit of dt, counter-clockwise > 0; default 0) and
        forward speed (default ``robot.speed``); ``{"wheels": (B, 2)}`` left and right wheel
        speeds, so ``linear = (l + r) / 2`` and ``angular = (r - l) / robot.axle`` radians. Every
        turn is bounded by ``robot.max_turn``."""
        B = self.batch
        if "wheels" in commands:
            self._command = ("wheels", np.asarray(commands["wheels"], float).reshape(B, 2))
        elif "angular" in commands or "linear" in commands:
            lin = np.broadcast_to(np.asarray(commands.get("linear", self.world.robot.speed), float), (B,))
            ang = np.broadcast_to(np.asarray(commands.get("angular", 0.0), float), (B,))
            self._command = ("twist", lin.copy(), ang.copy())
        elif "heading" in commands:
            self._command = ("heading", np.asarray(commands["heading"], float).reshape(B))

    def _turn_and_speed(self, dt: float):
        """The turn (deg, before the max_turn bound) and forward speed the held command asks for."""
        rob, cmd = self.world.robot, self._command
        if cmd[0] == "heading":
            return np.nan_to_num(wrap180(cmd[1] - self._pose[:, 2])), rob.speed   # NaN -> go straight
        if cmd[0] == "twist":
            return cmd[2] * dt, cmd[1]
        left, right = cmd[1][:, 0], cmd[1][:, 1]
        return np.degrees((right - left) / rob.axle) * dt, (left + right) / 2.0

    def advance(self, dt: float) -> None:
        rob = self.world.robot
        turn, speed = self._turn_and_speed(dt)
        h = wrap360(self._pose[:, 2] + np.clip(turn, -rob.max_turn * dt, rob.max_turn * dt))
        rad = np.radians(h)
        self._pose[:, 0] += speed * dt * np.cos(rad)
        self._pose[:, 1] += speed * dt * np.sin(rad)
        self._pose[:, 2] = h
        self._laps.update(self._pose[:, :2])

    def pose(self) -> np.ndarray:
        return self._pose.copy()

    def inside(self) -> np.ndarray:
        """(B,) whether each robot is inside the arena."""
        xy = self._pose[:, :2]
        return np.all((xy >= 0) & (xy <= self.size), axis=1)

    def route(self) -> Route:
        return self._route

    def laps(self) -> np.ndarray:
        """(B,) progress along the route since the reset, in route lengths (1.0 = one lap)."""
        return self._laps.laps()

    def summary(self) -> dict:
        return {"size": self.size.tolist(), "landmarks": self.landmarks.tolist(),
                "route_points": self._route.points.tolist(), "closed": self._route.closed}
