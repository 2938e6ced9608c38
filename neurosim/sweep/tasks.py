"""The tasks of a sweep: the cartesian product of grid values, worlds and seeds, each one run.

A :class:`Task` is plain data (it is pickled to the workers): the network file, the ``--set``
assignments that make its grid point and world, its seed and where its run directory goes under
the sweep's output directory. :func:`expand` builds them in a fixed order (grid point, world,
seed) and loads every task's network (and has its device read each world) first, so that a bad
key, value or world is reported with its place before anything runs; :func:`shard` takes a
deterministic share of that list.
"""
from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path, PurePosixPath
from typing import Any, Callable

from neurosim.errors import Loc, NetworkError

SAFE = re.compile(r"^[A-Za-z0-9._+-]{1,32}$")


@dataclass(frozen=True)
class Task:
    """One run of a sweep.

    Attributes
    ----------
    rel : str
        Its run directory, relative to the sweep's output directory.
    file : str
        The network file (absolute: workers must see it at the same path).
    sets : tuple of str
        ``--set`` assignments: the user's, then the grid point's, then the world's.
    seed : int
    laps : float or None
        Training laps (the first phase's), as ``neurosim run --laps``.
    point : tuple of (key, value)
        The grid point (empty without ``--grid``).
    world : str or None
        The world file given with ``--worlds`` (None: the network's own).
    digest : str
        Hash of the resolved network with this seed (the first line of the run's network.yaml).
    basin : tuple of int or None
        ``(grid, headings, steps, extend)``: analyse the basins of the learned network after the run
        (see :func:`neurosim.analysis.basin.basin_analysis`).
    """

    rel: str
    file: str
    sets: tuple[str, ...]
    seed: int
    laps: float | None
    point: tuple[tuple[str, Any], ...]
    world: str | None
    digest: str
    basin: tuple[int, int, int, int] | None = field(default=None)

    @property
    def key(self) -> str:
        """The task's name on the Dask cluster: the same task always has the same key."""
        ident = hashlib.sha1(json.dumps([self.laps, self.basin], sort_keys=True).encode()).hexdigest()[:8]
        return f"neurosim-{self.digest}-{ident}-{self.rel}"

    def describe(self) -> dict:
        """What task.json records about the task (plain JSON values)."""
        return {"rel": self.rel, "file": self.file, "sets": list(self.sets), "seed": self.seed, "laps": self.laps,
                "point": {k: v for k, v in self.point}, "world": self.world, "digest": self.digest,
                "basin": list(self.basin) if self.basin else None}


def slug(value: Any) -> str:
    """A short, file-name-safe spelling of a value (a hash when it has no such spelling)."""
    text = value if isinstance(value, str) else json.dumps(value)
    if SAFE.match(text):
        return text
    return "h" + hashlib.sha1(json.dumps(value, sort_keys=True).encode()).hexdigest()[:8]


def default_name(point, world, seed) -> str:
    """``vigilance.tP_plus=0.9/arena_open/seed_3``: the grid point, the world's stem, the seed."""
    parts = [",".join(f"{k.removeprefix('groups.')}={slug(v)}" for k, v in point) or "run"]
    if world is not None:
        parts.append(Path(world).stem)
    parts.append(f"seed_{seed}")
    return "/".join(parts)


def device_of(spec) -> str:
    """The device whose world file ``--worlds`` replaces: ``run.device``, else the first device."""
    dev = spec.run_device()
    if dev is None:
        raise NetworkError("--worlds needs a network with a device", Loc(str(spec.path)))
    return dev


def expand(file, grid: list[tuple[str, list]] = (), seeds: int = 1, worlds: list[str] = (), sets=(),
           laps: float | None = None, basin: tuple[int, int, int, int] | None = None,
           name: Callable = default_name) -> list[Task]:
    """Every task of a sweep, each task's network loaded and each world read by the device that
    will read it (a mistake raises before anything runs).

    Parameters
    ----------
    file : path-like
        The network file.
    grid : list of (key, values)
        ``--grid`` keys (any key ``--set`` accepts) and their values (plain YAML values).
    seeds : int
        Seeds per grid point and world: the file's seed, then the next ones.
    worlds : list of path-like
        World files for the run's device (empty: the network's own world).
    sets : list of str
        The user's ``--set`` assignments, applied to every task.
    name : callable
        ``name(point, world, seed) -> str``: a task's run directory under the output directory.
    """
    from neurosim.engine import Engine
    from neurosim.loader import load_network

    file = str(Path(file).resolve())
    sets = tuple(sets)
    base = load_network(file, sets)                        # the user's own mistakes keep their place
    if seeds < 1:
        raise NetworkError(f"expected at least one seed, got {seeds}", Loc("--seeds"))
    keys = [k for k, _ in grid]
    for k in {k for k in keys if keys.count(k) > 1}:
        raise NetworkError("swept twice; give all its values in one --grid", Loc("--grid"), key=k)
    for k, values in grid:
        if not values:
            raise NetworkError("no values", Loc("--grid"), key=k)
    world_sets = [(None, ())]
    if worlds:
        dev = device_of(base)
        world_sets = []
        for w in worlds:
            if not Path(w).is_file():
                raise NetworkError("no such world file", Loc("--worlds"), key=str(w))
            wsets = (f"devices.{dev}.file={json.dumps(str(Path(w).resolve()))}",)
            Engine.check_devices(load_network(file, sets + wsets))     # a world the device cannot read
            world_sets.append((str(w), wsets))
    tasks, rels = [], set()
    for values in product(*(v for _, v in grid)):
        point = tuple(zip(keys, values))
        point_sets = tuple(f"{k}={json.dumps(v)}" for k, v in point)
        for world, wsets in world_sets:
            spec = _load_point(file, sets, point_sets, wsets)
            for k in range(seeds):
                seed = base.seed + k
                rel = name(point, world, seed)
                if PurePosixPath(rel).is_absolute() or ".." in PurePosixPath(rel).parts:
                    raise NetworkError(f"the run directory {rel!r} would lie outside --out", Loc("--grid"))
                if rel in rels:
                    raise NetworkError(f"two tasks would share the run directory {rel}", Loc("--grid"))
                rels.add(rel)
                tasks.append(Task(rel, file, sets + point_sets + wsets, seed, laps, point, world,
                                  spec.with_seed(seed).digest(), basin))
    return tasks


def _load_point(file, sets, point_sets, world_sets):
    """Load one grid point's network; a mistake in a --grid value is reported as the --grid's."""
    from neurosim.loader import load_network

    try:
        return load_network(file, (*sets, *point_sets, *world_sets))
    except NetworkError as exc:
        if exc.loc.file != "--set":                  # in a file (a world file): its own place
            raise
        raise NetworkError(exc.message, Loc("--grid " + " ".join(point_sets)), key=exc.key) from None


def shard(tasks: list[Task], i: int, n: int) -> list[Task]:
    """The ``i``-th of ``n`` deterministic shares (1-based): every n-th task, starting at the i-th."""
    if not (n >= 1 and 1 <= i <= n):
        raise NetworkError(f"expected i/n with 1 <= i <= n, got {i}/{n}", Loc("--shard"))
    return tasks[i - 1::n]
