"""The interface of a device: a world or a robot the I/O groups talk to.

Devices know nothing about neurons. The engine calls, each tick, ``sense()`` lazily through
:meth:`Device.observe` (once per tick, cached until the engine's next tick), lets actuator groups call ``act(commands)``,
then ``advance(dt)``. Everything is batched: ``B`` robots move in lockstep, and every array a
device returns has a leading batch axis.

A subclass declares ``Params`` (the keys of its entry in ``devices:``; a world ``file`` is
usually one of them) and implements:

* ``reset(seed, batch, poses=None)`` — put the robots at the world's start (or at ``poses``,
  an array ``(B, 3)`` of x, y, heading in degrees);
* ``sensors()`` — what ``sense()`` gives, declared: ``{name: Sensor(shape, every)}``, the
  per-sample shape of each array and its period in ticks (a camera delivering a new frame every
  ``every`` ticks). Groups size themselves from it when they are built; the first
  :meth:`Device.observe` after a reset checks ``sense()`` against it;
* ``sense()`` — a dict of named arrays, batch first, as ``sensors()`` declares;
* ``act(commands)`` — a dict of named arrays, batch first;
* ``advance(dt)`` — move the world on;
* ``pose()`` — ground truth ``(B, 3)``, for metrics and simulated teachers only;
* ``route()`` — the reference route as ``(points (P, 2), closed)``, or ``None``;
* ``close()``;
* ``summary()`` — facts for plots and metrics only (world size, landmarks, objects); a group
  never reads it.

and may override ``files()`` (the files it read, ``{role: path}`` with the world file as
``"world"``: a run directory keeps a copy of each and a weights file their hashes,
docs/reliability.md), ``pause()`` (stop acting until the next ``act``: a real robot is sent a zero
command; the run calls it on every way out), ``done()`` (a reason to stop the run, e.g. a lost
connection, else None), ``metrics()`` (figures for metrics.json), and set ``realtime = True`` (a
device on the wall clock: ``neurosim run`` paces ticks to ``dt`` with it).
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from neurosim.errors import ShapeError
from neurosim.params import Params


@dataclass(frozen=True)
class Sensor:
    """One array of ``sense()``: its per-sample ``shape`` and its period ``every`` in ticks."""

    shape: tuple
    every: int = 1


class Device:
    type_name: ClassVar[str] = ""
    Params: ClassVar[type[Params]] = Params
    #: The schema of the device's world file, if it reads one (shown by ``neurosim groups TYPE``).
    WorldSchema: ClassVar[type[Params] | None] = None
    #: The device lives on the wall clock (a real robot): runs with it are paced in real time.
    realtime: ClassVar[bool] = False
    #: Parameters that say how the device runs, not what it computes (a window, helper
    #: processes): left out of the network's hash, so weights carry over when they change.
    execution_params: ClassVar[tuple[str, ...]] = ()
    #: The parameter that names the file of each role of :meth:`files` (a run directory points it at
    #: its copy of that file; left out of the network's hash, whose weights hash the contents).
    file_params: ClassVar[dict[str, str]] = {"world": "file", "robot": "robot_file"}

    def __init__(self, name: str, params: Params, base_dir: str = "."):
        self.name = name
        self.p = params
        self.base_dir = base_dir
        self.batch = 1
        self._obs: dict[str, np.ndarray] | None = None
        self._checked = False

    def observe(self) -> dict[str, np.ndarray]:
        """``sense()`` once per tick, cached for every group that reads this device."""
        if self._obs is None:
            self._obs = self.sense()
            if not self._checked:
                self.check_sense(self._obs)
                self._checked = True
        return self._obs

    def check_sense(self, obs: dict[str, np.ndarray]) -> None:
        """Raise ShapeError when ``obs`` (a ``sense()``) is not what :meth:`sensors` declares."""
        declared = self.sensors()
        if set(obs) != set(declared):
            raise ShapeError(f"device {self.name!r} ({self.type_name}) senses {sorted(obs)}, "
                             f"but declares {sorted(declared)}")
        for key, sensor in declared.items():
            shape = np.shape(obs[key])[1:]
            if tuple(shape) != tuple(sensor.shape):
                raise ShapeError(f"device {self.name!r} ({self.type_name}): sensor {key!r} gives {shape} "
                                 f"per sample, but declares {tuple(sensor.shape)}")

    def invalidate(self) -> None:
        """Called by the engine at the start of each tick (and after a reset)."""
        self._obs = None

    # -- to implement -------------------------------------------------------------------------
    def reset(self, seed: int, batch: int = 1, poses: np.ndarray | None = None) -> None:
        self.batch = batch
        self.invalidate()
        self._checked = False

    def sensors(self) -> dict[str, Sensor]:
        """The declared sensors (see the module docstring); every device type declares them."""
        raise NotImplementedError(f"device type {self.type_name!r} does not declare its sensors()")

    def sense(self) -> dict[str, np.ndarray]:
        return {}

    def act(self, commands: dict[str, Any]) -> None:
        pass

    def check_dt(self, dt: float) -> None:
        """Refuse (NetworkError) a network tick of ``dt`` this device cannot step (the engine calls it once
        built); by default every ``dt`` is fine."""

    def advance(self, dt: float) -> None:
        pass

    def pose(self) -> np.ndarray:
        raise NotImplementedError

    def route(self):
        return None

    def close(self) -> None:
        pass

    def files(self) -> dict:
        """``{role: path}`` of the files the device read (its world, its robot): a run copies them."""
        return {}

    def pause(self) -> None:
        pass

    def done(self) -> str | None:
        return None

    def metrics(self) -> dict:
        return {}

    def summary(self) -> dict:
        """Facts for metrics and plots (world size, landmarks ...)."""
        return {}


def generators(seed: int, name: str, poses: np.ndarray | None = None):
    """A device's random generators after a reset.

    Returns the device's generator, keyed by ``seed`` and its ``name``, and, when starts are given
    (``poses``, (B, 3): the basin grid), one generator per start keyed also by the start itself
    (else None): a start's noise then does not depend on which other starts share its batch, so
    a grid split into chunks gives the same trajectories as the whole grid at once.
    """
    key = [int(seed), zlib.crc32(name.encode())]
    rng = np.random.default_rng(np.random.SeedSequence(key))
    if poses is None:
        return rng, None
    return rng, [np.random.default_rng(np.random.SeedSequence([*key, zlib.crc32(np.ascontiguousarray(p).tobytes())]))
                 for p in np.asarray(poses, float)]
