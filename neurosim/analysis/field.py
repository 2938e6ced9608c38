"""Where a learned network steers a robot put beside its route (``neurosim field``).

PerAc's attraction (paper Sec. III, Fig. 4) comes from the places recruited beside the route when
the trainer corrected the robot: their actions point back to the route, and a robot displaced
there is brought back as long as those places win. The field shows how far from the route that
holds, without running whole basins.

Starts are laid along the route every ``spacing`` of arc length, on it and displaced to either
side by each of ``offsets`` (the signed offset y is positive to the left of the direction of
travel), each heading along the route's tangent; starts outside the arena or inside an object are
dropped. The learned network, learning off and with the evaluation phase's settings (as in the
basin analysis), runs ``ticks`` ticks from all of them at once on the batch axis, and each robot's
heading is then compared with the tangent at its start:

* ``turn`` = heading - tangent, in (-180, 180] degrees (positive: to the left);
* ``approach`` = -sign(y) sin(turn): the distance to the route won per metre driven (1: straight
  back to the route, 0: parallel to it, negative: away from it; 0 on the route itself).

``field.json`` has each start's s, y, pose, turn and approach, and per offset the mean approach
over the route and how many starts head back (approach above sin 5 deg) and away (below -sin 5
deg); ``field.png`` an arrow per start. The approach is local: a network can still bring a robot
back at the next bend (where it turns at the same places from either side of the route) with
little approach along the sides.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from neurosim.analysis.basin import _learned_engine, bounds, fits, free_mask, learned_target
from neurosim.errors import Loc, NetworkError
from neurosim.fileio import json_text, save_figure, signals_deferred, write_text
from neurosim.loader import load_network
from neurosim.spec import NetworkSpec
from neurosim.wrap import wrap180

SPACING = 1 / 40                     # default spacing: this fraction of the route's length
OFFSETS = (1 / 200, 1 / 100, 1 / 50)   # default offsets: these fractions of the route's length, each side
PARALLEL = float(np.sin(np.radians(5.0)))   # an approach within +-sin 5 deg counts as parallel to the route


def field_starts(route, spacing: float, offsets) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses (N, 3) along ``route`` every ``spacing`` of arc length, at signed offsets 0 and
    +-``offsets`` (left of travel positive), heading along the tangent; and their s and y (N,)."""
    ys = np.unique(np.concatenate([[0.0], np.abs(offsets), -np.abs(offsets)]))
    s_grid = np.arange(0.0, route.length - 1e-9 * route.length, spacing)
    s, y = (a.ravel() for a in np.meshgrid(s_grid, ys, indexing="ij"))
    tan = route.tangent_at(s)
    left = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    xy = route.point_at(s) + y[:, None] * left
    heading = np.degrees(np.arctan2(tan[:, 1], tan[:, 0]))
    return np.column_stack([xy, heading]), s, y


def approach(turn: np.ndarray, y: np.ndarray) -> np.ndarray:
    """-sign(y) sin(turn): the distance to the route won per metre driven (0 where y = 0), to 12
    decimals (sin(pi) is 1.2e-16, not 0: a half turn is parallel, neither back nor away)."""
    return np.round(-np.sign(y) * np.sin(np.radians(turn)), 12) + 0.0


def _check_starts(route, spacing: float | None, offsets, diagonal: float) -> None:
    """Refuse a ``--spacing`` whose starts would not fit in memory, before numpy lays them out, and an
    offset farther than the arena's ``diagonal`` (every start there would be outside, and dropped)."""
    if spacing:
        starts = route.length / spacing * (1 + 2 * len(offsets if offsets is not None else OFFSETS))
        fits(12 * 8 * starts, f"{starts:.3g} starts every {spacing:g} along the route of length "
             f"{route.length:.4g}", "--spacing")
    for offset in offsets if offsets is not None else ():
        if offset > diagonal:
            raise NetworkError(f"{offset:g} is more than the arena's diagonal ({diagonal:.4g}): every start that "
                               "far from the route is outside", Loc("command line"), key="--offsets")


def field_analysis(spec: NetworkSpec, weights, spacing: float | None = None, offsets=None, ticks: int = 10,
                   device: str | None = None) -> dict:
    """Run the learned network ``ticks`` ticks from the starts of :func:`field_starts`.

    Returns a dict ready for ``field.json`` (plus arrays under ``"_arrays"`` for the figure)."""
    eng, dev = _learned_engine(spec, weights, device, what="field")
    route, summary = dev.route(), dev.summary()
    lo, hi = bounds(summary, route)
    try:
        _check_starts(route, spacing, offsets, float(np.hypot(*(hi - lo))))
    except NetworkError:
        eng.close()
        raise
    spacing = spacing or SPACING * route.length
    offsets = np.asarray(offsets if offsets is not None else [f * route.length for f in OFFSETS], float)
    poses, s, y = field_starts(route, spacing, offsets)
    keep = free_mask(poses, summary) & np.all((poses[:, :2] >= lo) & (poses[:, :2] <= hi), axis=1)
    poses, s, y = poses[keep], s[keep], y[keep]
    t0 = time.perf_counter()
    try:
        eng.reset(batch=len(poses), poses=poses)
        for _ in range(ticks):
            eng.step()
        end = dev.pose()
    finally:
        eng.close()
    turn = wrap180(end[:, 2] - poses[:, 2])
    appr = approach(turn, y)
    per_offset = [{"offset": round(float(o), 6), "starts": int((y == o).sum()),
                   "approach": round(float(appr[y == o].mean()), 4),
                   "back": int((appr[y == o] > PARALLEL).sum()) if o != 0 else None,
                   "away": int((appr[y == o] < -PARALLEL).sum()) if o != 0 else None}
                  for o in np.unique(y)]
    return {
        "starts": int(len(poses)), "ticks": ticks, "spacing": round(float(spacing), 6),
        "offsets": [round(float(o), 6) for o in np.unique(np.abs(offsets))],
        "by_offset": per_offset,
        "points": {"s": _rounded(s), "y": _rounded(y), "x0": _rounded(poses[:, 0]), "y0": _rounded(poses[:, 1]),
                   "heading0": _rounded(poses[:, 2]), "turn": _rounded(turn), "approach": _rounded(appr)},
        "wall_s": round(time.perf_counter() - t0, 3),
        "_world": (summary, route),
        "_arrays": {"poses": poses, "s": s, "y": y, "turn": turn, "approach": appr},
    }


def _rounded(a) -> list[float]:
    return [round(float(v), 6) for v in a]


def field_figure(result: dict, summary: dict, route, path: Path) -> None:
    """An arrow at each start in the direction the robot heads after the ticks: green when it
    heads back to the route, red when away, grey when parallel to it (within 5 degrees) or on it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurosim.analysis.plots import draw_world

    arr = result["_arrays"]
    fig, ax = plt.subplots(figsize=(7, 7))
    draw_world(ax, summary, route)
    h = np.radians(arr["poses"][:, 2] + arr["turn"])
    a = np.where(arr["y"] == 0, 0.0, arr["approach"])
    colours = np.where(a > PARALLEL, "#0a6", np.where(a < -PARALLEL, "#d0201a", "#777777"))
    length = 0.8 * result["spacing"]
    ax.quiver(arr["poses"][:, 0], arr["poses"][:, 1], length * np.cos(h), length * np.sin(h), color=colours,
              angles="xy", scale_units="xy", scale=1.0, width=0.003)
    ax.set_aspect("equal")
    rows = ", ".join(f"{r['offset']:+.3g}: {r['approach']:+.2f}" for r in result["by_offset"] if r["offset"] != 0)
    ax.set_title(f"field after {result['ticks']} ticks; mean approach by offset\n{rows}", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def field_command(*, target, load=None, out=None, world=None, sets=(), spacing=None, offsets=None, ticks=10) -> int:
    """``neurosim field``: the field of a run directory (or of a network file with ``load``)."""
    net, weights, out, sets = learned_target(target, load, out, world, sets)
    spec = load_network(net, sets)
    result = field_analysis(spec, weights, spacing=spacing, offsets=offsets, ticks=ticks)
    data = {k: v for k, v in result.items() if not k.startswith("_")}
    with signals_deferred():                     # a Ctrl-C between them would leave an earlier field.png
        write_text(out / "field.json", json_text(data))
        field_figure(result, *result["_world"], out / "field.png")
    rows = "; ".join(f"{r['offset']:+.3g}: {r['approach']:+.2f} ({r['back']} of {r['starts']} head back, "
                     f"{r['away']} away)"
                     for r in result["by_offset"] if r["offset"] != 0)
    print(f"{result['starts']} starts x {ticks} ticks in {result['wall_s']:.1f} s; mean approach by offset "
          f"(left of travel +): {rows}")
    print(f"wrote {out / 'field.json'} and {out / 'field.png'}")
    return 0
