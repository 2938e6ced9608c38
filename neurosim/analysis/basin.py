"""Attractors and basins of a learned network (paper Fig. 4, right; ``neurosim basin``).

The learned network is started, learning off and with the evaluation phase's settings (the
teacher silent), from a grid of positions and headings, all at once on the batch axis. After
``steps`` ticks, the last ``window`` ticks of each trajectory are compared:

* a start whose robot spends most of the window outside the arena has **left** it;
* the others are grouped into attractors: two windows belong to the same attractor when their
  mean nearest-point distance is below ``merge_tol``; an attractor is a **fixed point** when its
  extent is small, otherwise a **cycle**;
* the attractor that covers the route (its e_p below ``route_tol``) is the **route's attractor**;
  any other is parasitic.

The basin fraction is the share of starts that settle on the route's attractor.

A start is **unsettled** when the two halves of its window are farther apart than ``merge_tol``:
it is still on its way (e.g. back from a loop outside the arena, or away from the arena) or on a
cycle longer than half the window. With ``extend`` > 0 the starts are run on by ``window`` ticks,
at most ``extend`` times, while some start is unsettled, and each unsettled start's window is
replaced by its latest one: a transient that ends within the extension is then classified where it
ends, not as an attractor of its own.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.distance import cdist

from neurosim.analysis.metrics import e_p, e_t
from neurosim.engine import Engine
from neurosim.errors import Loc, NetworkError, ShapeError
from neurosim.fileio import check_output, json_text, save_figure, signals_deferred, write_text
from neurosim.limits import check_bytes
from neurosim.loader import load_network
from neurosim.rundir import input_overrides, read_metrics, warn_edited
from neurosim.spec import NetworkSpec


def bounds(summary: dict, route) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of the arena (or of the route's surroundings, outdoors)."""
    size = summary.get("size")
    if size is not None and not summary.get("outdoor", False):
        return np.zeros(2), np.asarray(size[:2], float)
    lo, hi = route.points.min(axis=0), route.points.max(axis=0)
    pad = 0.5 * (hi - lo)
    return lo - pad, hi + pad


def start_grid(lo, hi, grid: int, headings: int, margin: float = 0.05) -> np.ndarray:
    """Poses (grid * grid * headings, 3) on a regular grid inside the arena, headings evenly spread."""
    span = hi - lo
    xs = np.linspace(lo[0] + margin * span[0], hi[0] - margin * span[0], grid)
    ys = np.linspace(lo[1] + margin * span[1], hi[1] - margin * span[1], grid)
    hs = np.arange(headings) * 360.0 / headings
    X, Y, H = np.meshgrid(xs, ys, hs, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), H.ravel()], axis=1)


def free_mask(poses: np.ndarray, summary: dict) -> np.ndarray:
    """(N,) whether each start is clear of the world's objects (their bounding circle plus the
    robot's half-width)."""
    keep = np.ones(len(poses), dtype=bool)
    margin = 0.5 * float(summary.get("robot_width") or 0.0)
    for obj in summary.get("objects") or []:
        x, y = obj["position"][:2]
        radius = 0.5 * float(np.hypot(*obj["size"][:2])) + margin
        keep &= np.hypot(poses[:, 0] - x, poses[:, 1] - y) > radius
    return keep


def free_starts(poses: np.ndarray, summary: dict) -> np.ndarray:
    """Drop starts inside an object of the world (see :func:`free_mask`)."""
    return poses[free_mask(poses, summary)]


def window_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric mean nearest-point distance between two point sets (N, 2) and (M, 2)."""
    d = cdist(a, b)                  # sqrt(dx^2 + dy^2), as the broadcast formula, ~15 x faster
    return 0.5 * (d.min(axis=1).mean() + d.min(axis=0).mean())


def classify(windows: np.ndarray, left: np.ndarray, route, merge_tol: float, route_tol: float,
             fixed_extent: float, dt: float = 1.0):
    """Label each start (index of its attractor, or -1 for 'left') and describe the attractors."""
    labels = np.full(len(windows), -1)
    reps: list[np.ndarray] = []
    for i in np.flatnonzero(~left):
        w = windows[i]
        for j, rep in enumerate(reps):
            if window_distance(w, rep) < merge_tol:
                labels[i] = j
                break
        else:
            reps.append(w)
            labels[i] = len(reps) - 1
    attractors = []
    for j, rep in enumerate(reps):
        members = np.flatnonzero(labels == j)
        mean_et, _ = e_t(rep, route, dt)
        ep = e_p(rep, route, step=max(route.length / 400.0, 1e-6))
        centre = rep.mean(axis=0)
        extent = float(np.sqrt(((rep - centre) ** 2).sum(-1)).max())
        kind = "fixed_point" if extent < fixed_extent else "cycle"
        attractors.append({"kind": kind, "route": bool(ep < route_tol and kind == "cycle"),
                           "starts": int(len(members)), "e_t": round(mean_et, 3), "e_p": round(ep, 3),
                           "centre": [round(float(c), 3) for c in centre], "extent": round(extent, 3),
                           "window": rep})
    # the route's attractor is the best-covering one among those that qualify
    route_ids = [j for j, a in enumerate(attractors) if a["route"]]
    if len(route_ids) > 1:
        best = min(route_ids, key=lambda j: attractors[j]["e_p"])
        for j in route_ids:
            attractors[j]["route"] = j == best
    return labels, attractors


def evaluation_settings(spec: NetworkSpec) -> dict:
    """Group parameters of the last evaluation phase (else the last phase): how the robot acts alone."""
    phases = [ph for ph in spec.run.phases if ph.evaluate] or spec.run.phases
    return phases[-1].set if phases else {}


def _learned_engine(spec: NetworkSpec, weights, device: str | None = None, what: str = "basin"):
    """The learned network, learning off, with the evaluation phase's settings; and its device, whose
    route the ``what`` analysis measures against (its world file's schema keeps it finite)."""
    eng = Engine(spec, batch=1, learning=False)
    eng.load(weights)
    for gname, changes in evaluation_settings(spec).items():
        eng.set_params(gname, changes)
    dev_name = device or spec.run_device()
    if dev_name is None:
        eng.close()
        raise NetworkError(f"the {what} analysis needs a network with a device", Loc(str(spec.path)))
    dev = eng.devices[dev_name]
    if dev.route() is None:
        eng.close()
        raise NetworkError(f"device {dev_name!r} has no route to measure against", Loc(str(spec.path)))
    return eng, dev


def unsettled(windows: np.ndarray, tol: float) -> np.ndarray:
    """Starts whose window's two halves are farther apart than ``tol`` (:func:`window_distance`): (B,) bool.

    A window of a single point has no halves to compare: no start is unsettled."""
    half = windows.shape[1] // 2
    if half == 0:
        return np.zeros(len(windows), dtype=bool)
    return np.array([window_distance(w[:half], w[half:]) > tol for w in windows], dtype=bool)


def _window(eng: Engine, dev, poses: np.ndarray, ticks: int, window: int) -> np.ndarray:
    """Run the starts ``poses`` from a reset for ``ticks`` ticks; their last ``window`` positions,
    every 5th: (B, W/5, 2)."""
    eng.reset(batch=len(poses), poses=poses)
    for _ in range(ticks - window):
        eng.step()
    return _go_on(eng, dev, window)


def _go_on(eng: Engine, dev, window: int) -> np.ndarray:
    """Run the engine's starts ``window`` ticks on; their positions, every 5th: (B, W/5, 2)."""
    keep = np.empty((window, dev.pose().shape[0], 2))
    for t in range(window):
        eng.step()
        keep[t] = dev.pose()[:, :2]
    return keep.transpose(1, 0, 2)[:, ::5].copy()


#: A tick's fixed cost, in starts: stepping k starts costs about ``k + TICK_OVERHEAD`` times
#: stepping one start's share (December 24, the 2-D network: 0.125 ms a tick for 1 start, 1.55 ms
#: for 400, i.e. 0.12 ms of Python and 3.6 us a start). Only :func:`settle`'s choice of path uses
#: it; both paths give the same windows.
TICK_OVERHEAD = 32


def _cost(starts: int, ticks: int) -> int:
    return ticks * (starts + TICK_OVERHEAD)


def settle(eng: Engine, dev, poses: np.ndarray, steps: int, window: int, extend: int = 0,
           tol: float = np.inf) -> np.ndarray:
    """Run the starts ``poses`` for ``steps`` ticks; their last ``window`` positions, every 5th: (B, W/5, 2).

    With ``extend`` > 0, while some start is :func:`unsettled` (halves farther apart than ``tol``)
    the unsettled starts are run ``window`` ticks more, at most ``extend`` times, and their windows
    are replaced by the new ones. A start's trajectory does not depend on the other starts of the
    batch, so a grid can be run in chunks (see :func:`chunk_windows`), and a run-on is either the
    starts the engine holds going on (all of them, or those of the last rerun) or the unsettled
    starts alone run again from their starts, whichever costs less (:data:`TICK_OVERHEAD`): the
    same windows."""
    windows = _window(eng, dev, poses, steps, window)
    ticks, held = steps, np.arange(len(poses))      # the engine holds the starts `held`, at tick `ticks`
    for _ in range(extend):
        todo = np.flatnonzero(unsettled(windows, tol))    # within `held`: the others were settled before
        if not len(todo):
            break
        ticks += window
        if _cost(len(held), window) <= _cost(len(todo), ticks):
            windows[todo] = _go_on(eng, dev, window)[np.searchsorted(held, todo)]
        else:
            windows[todo] = _window(eng, dev, poses[todo], ticks, window)
            held = todo
    return windows


def chunk_windows(net: str, sets: list[str], weights: str, poses: np.ndarray, steps: int, window: int,
                  extend: int = 0, tol: float = np.inf) -> np.ndarray:
    """:func:`settle` for some of the starts, from the files (what a Dask worker runs for a chunk)."""
    spec = load_network(net, sets)
    eng, dev = _learned_engine(spec, weights)
    try:
        return settle(eng, dev, poses, steps, window, extend, tol)
    finally:
        eng.close()


def basin_analysis(spec: NetworkSpec, weights, grid: int = 10, headings: int = 4, steps: int = 2000,
                   window: int | None = None, merge_tol: float | None = None,
                   route_tol: float | None = None, device: str | None = None, run_starts=None,
                   extend: int = 0) -> dict:
    """Run the learned network from a grid of starts and classify where each settles.

    ``run_starts(poses, steps, window, extend, tol)`` gives the windows of the starts (default:
    :func:`settle` here, all starts at once; :func:`basin_command` passes one that runs them in
    chunks on Dask); ``extend``: see :func:`settle` (``tol`` is ``merge_tol``).
    Returns a dict ready for ``basin.json`` (plus arrays under ``"_arrays"`` for figures).
    """
    eng, dev = _learned_engine(spec, weights, device)
    route = dev.route()
    summary = dev.summary()
    lo, hi = bounds(summary, route)
    poses = free_starts(start_grid(lo, hi, grid, headings), summary)
    if not len(poses):
        eng.close()
        raise NetworkError(f"every start of the {grid} x {grid} grid lies inside an object of the world: "
                           "give a larger --grid", Loc("command line"), key="--grid")
    diag = float(np.hypot(*(hi - lo)))
    merge_tol = merge_tol if merge_tol is not None else 0.05 * diag
    route_tol = route_tol if route_tol is not None else 0.125 * diag
    window = window or max(steps // 2, 1)       # a run of 1 tick: its one position
    t0 = time.perf_counter()
    try:
        windows = (run_starts or (lambda p, s, w, x, tol: settle(eng, dev, p, s, w, x, tol)))(
            poses, steps, window, extend, merge_tol)
    finally:
        eng.close()
    wall = time.perf_counter() - t0
    outside = np.any((windows < lo) | (windows > hi), axis=2).mean(axis=1)
    left = outside > 0.5
    labels, attractors = classify(windows, left, route, merge_tol, route_tol, fixed_extent=0.03 * diag,
                                  dt=spec.dt)
    route_ids = [j for j, a in enumerate(attractors) if a["route"]]
    on_route = np.isin(labels, route_ids)
    return {
        "starts": int(len(poses)), "grid": grid, "headings": headings, "steps": steps, "window": window,
        "extend": extend,
        "counts": {"route": int(on_route.sum()), "other": int(((labels >= 0) & ~on_route).sum()),
                   "left": int(left.sum())},
        "unsettled": int(unsettled(windows, merge_tol).sum()),    # left or not
        "basin_fraction": round(float(on_route.mean()), 4),
        "n_attractors": len(attractors),
        "n_parasitic": sum(1 for a in attractors if not a["route"]),
        "attractors": [{k: v for k, v in a.items() if k != "window"} for a in attractors],
        "route_attractor": next(({k: v for k, v in a.items() if k != "window"}
                                 for a in attractors if a["route"]), None),
        "tolerances": {"merge": merge_tol, "route": route_tol},
        "wall_s": round(wall, 3),
        "_world": (summary, route),
        "_arrays": {"poses": poses, "labels": labels, "on_route": on_route, "left": left,
                    "windows": [a["window"] for a in attractors], "route_flags": [a["route"] for a in attractors]},
    }


def basin_figure(result: dict, summary: dict, route, path: Path, ax=None) -> None:
    """Starts coloured by where they settle, attractors drawn over them (like Fig. 4, right)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurosim.analysis.plots import draw_world

    arr = result["_arrays"]
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.5, 6.5))
    poses = arr["poses"]
    n_h = result["headings"]
    xy = poses[::n_h, :2]
    frac = arr["on_route"].reshape(-1, n_h).mean(axis=1)
    gone = arr["left"].reshape(-1, n_h).mean(axis=1)
    colours = np.stack([0.85 - 0.6 * frac, 0.85 - 0.25 * frac + 0.0 * gone, 0.85 - 0.6 * frac], axis=1)
    colours[gone > 0.5] = (0.55, 0.55, 0.55)
    ax.scatter(xy[:, 0], xy[:, 1], c=np.clip(colours, 0, 1), s=60, marker="s", edgecolors="none")
    draw_world(ax, summary, route)
    for w, is_route in zip(arr["windows"], arr["route_flags"]):
        ax.plot(w[:, 0], w[:, 1], color="#0a6" if is_route else "#d0201a", lw=2.0)
    ax.set_aspect("equal")
    ax.set_title(f"basin: {100 * result['basin_fraction']:.0f}% of starts reach the route attractor; "
                 f"{result['n_parasitic']} parasitic", fontsize=8)
    if own:
        fig.tight_layout()
        save_figure(fig, path, dpi=120)
        plt.close(fig)


def write_basin(result: dict, out: Path, summary: dict, route) -> None:
    check_output(out, "--out", directory=True)
    data = {k: v for k, v in result.items() if not k.startswith("_")}
    with signals_deferred():                     # a Ctrl-C between them would leave an earlier basin.png
        write_text(out / "basin.json", json_text(data))
        basin_figure(result, summary, route, out / "basin.png")


def warn_incomplete(run_dir: Path) -> None:
    """A warning (stderr) when a run directory has no metrics.json, or one that cannot be read: the run
    may not have saved its last weights (docs/reliability.md); they are analysed as they are."""
    try:
        if read_metrics(run_dir) is not None:
            return
        why = f"{run_dir} has no metrics.json: an incomplete run (killed before its save ended?)"
    except NetworkError as exc:
        why = f"{exc.loc}: {exc.message}: the run may be incomplete"
    print(f"warning: {why}; analysing its weights.npz as they are", file=sys.stderr)


def learned_target(target, load=None, out=None, world=None, sets=()) -> tuple[Path, Path, Path, list[str]]:
    """The network file, weights, output directory and ``--set`` list of an analysis of ``target``:
    a run directory (its network.yaml, its weights.npz or ``load``, its own copies of its world
    and robot files unless ``world`` replaces them; output there by default), or a network file
    with ``load`` (output beside the weights by default). ``world`` is a ``--set`` of the run's
    device's file."""
    target = Path(target)
    if target.is_dir():
        net, weights = target / "network.yaml", Path(load) if load else target / "weights.npz"
        for f in (net, weights):
            if not f.exists():
                raise NetworkError(f"not a run directory: {f.name} is missing", Loc(str(target)))
        warn_incomplete(target)
        warn_edited(target)
        out = Path(out) if out else target
        # the run's own copies of its files (a warning if the originals changed since); of its
        # signals' and links' files only when another world is given
        copies = input_overrides(target, devices=not world)
    elif not target.exists():
        raise NetworkError(f"no such run directory or network file: {target}", Loc("command line"))
    else:
        if not load:
            raise NetworkError("with a network file, give the weights with --load", Loc("command line"), key="--load")
        net, weights = target, Path(load)
        out = Path(out) if out else weights.parent
        copies = []
    check_output(out, "--out", directory=True)
    sets = copies + list(sets)
    if world:
        dev = load_network(net, sets).run_device()
        if dev is None:
            raise NetworkError("--world needs a network with a device", Loc(str(net)))
        sets.append(f"devices.{dev}.file={json.dumps(str(Path(world).resolve()))}")
    return net, weights, out, sets


def basin_bytes(starts: int, window: int, chunk: int | None = None) -> float:
    """What the client of ``neurosim basin`` holds, in bytes, at most.

    Parameters
    ----------
    starts : int
        Starts of the grid (before those inside objects are dropped).
    window : int
        Ticks of each start's window (half its steps).
    chunk : int, optional
        Starts per Dask task (None: all in one batch here).

    Returns
    -------
    float
        The grid's poses (with their intermediates, 8 numbers a start), the windows kept (every 5th
        position of each start) and the positions of one batch over the window (2 numbers a tick).
    """
    batch = starts if chunk is None else min(chunk, starts)
    return 8.0 * (starts * (8 + 2 * -(-window // 5)) + batch * 2 * window)


def fits(nbytes: float, what: str, key: str) -> None:
    """A NetworkError at the command-line option ``key`` when ``nbytes`` is more than the memory
    limit (``--max-memory``): checked before the analysis allocates anything that size."""
    try:
        check_bytes(nbytes, what)
    except ShapeError as exc:
        raise NetworkError(str(exc), Loc("command line"), key=key) from None


def basin_command(*, target, load=None, out=None, world=None, sets=(), grid=None, headings=None, steps=None,
                  extend=None, chunk=None, scheduler=None, jobs=None, quiet=False) -> int:
    """``neurosim basin``: the basin analysis of a run directory (or a network file with ``load``)."""
    net, weights, out, sets = learned_target(target, load, out, world, sets)
    spec = load_network(net, sets)
    b = spec.run.basin.given(grid, headings, steps, extend)
    fits(basin_bytes(b.grid ** 2 * b.headings, b.steps // 2, chunk),
         f"the basin's {b.grid}^2 x {b.headings} starts of {b.steps} ticks", "--grid")
    run_starts = None
    if chunk:
        from neurosim.sweep.chunks import chunked

        run_starts = chunked(str(net), sets, str(weights), chunk, scheduler, jobs, quiet)
    result = basin_analysis(spec, weights, grid=b.grid, headings=b.headings, steps=b.steps, run_starts=run_starts,
                            extend=b.extend)
    write_basin(result, out, *result["_world"])
    c = result["counts"]
    print(f"{result['starts']} starts x {b.steps} ticks in {result['wall_s']:.1f} s: {c['route']} reach the route's "
          f"attractor, {c['other']} another ({result['n_parasitic']} parasitic attractors), {c['left']} leave, "
          f"{result['unsettled']} unsettled; basin fraction {result['basin_fraction']:.2f}")
    print(f"wrote {out / 'basin.json'} and {out / 'basin.png'}")
    return 0

