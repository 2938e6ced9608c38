"""Where a perac_nav run's maximum deviation is, and what was learned there (docs/results.md).

Run:  .venv/bin/python benchmarks/route_deviation.py RUN_DIR [--window S0 S1] [--before M]

RUN_DIR is a run of ``neurosim run scripts/perac_nav.yaml`` (any world); its ``record.npz``
must hold ``pose``, ``places.count``, ``places.max``, ``teacher.active`` and ``motor.heading``
(the file's ``record:``); with ``places.winner`` too (``--set 'record=[places.count,
places.max, what.count, teacher.active, vigilance, motor.heading, places.winner]'``, which does
not change the run) the places that won are traced. The route is read from the world file the
run copied (``inputs.json``). Printed:

* the tick, pose and arc length of the autonomous phases' maximum deviation, and which side of
  the route it is on (inside = left of the route's direction);
* the autonomous ticks before it, every 5 ticks: pose, distance, P_M and the winning place;
* for each place that won in the 80 ticks up to the maximum: where and when it was recruited
  (with the trainer on or not, and P_M just before), the action it stores (the population
  vector of its weights in ``weights.npz``, Eq. 1) and its last three visits in training (a
  place's action is the mean movement of its last visit with Eq. 5 at rate 1);
* for each lap, training and autonomous, in an arc-length window (``--window``, default the
  ``--before`` metres, 1.5, up to 0.3 m past the maximum): the largest distance there, its side,
  and the trainer's share of those ticks.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

from neurosim.groups.angles import decode
from neurosim.route import LapCounter, Route


def load(run: Path):
    """Metrics, record, weights and the route of a run directory."""
    metrics = json.loads((run / "metrics.json").read_text())
    rec = dict(np.load(run / "record.npz"))
    weights = dict(np.load(run / "weights.npz"))
    world = next(f["copy"] for f in json.loads((run / "inputs.json").read_text())["robot"] if f["role"] == "world")
    w = yaml.safe_load((run / world).read_text())["route"]
    return metrics, rec, weights, Route(w["points"], w.get("closed", True))


def side_of(route: Route, xy, s) -> np.ndarray:
    """+1 left of the route's direction at ``s`` (inside a counter-clockwise loop), -1 right."""
    tan, rel = route.tangent_at(s), xy - route.point_at(s)
    return np.sign(tan[:, 0] * rel[:, 1] - tan[:, 1] * rel[:, 0])


def lap_index(route: Route, s) -> np.ndarray:
    """Laps completed at each tick (0 on the first lap), counted from the projections like the device."""
    lc, out = LapCounter(route, s=s[:1]), np.empty(len(s), dtype=int)
    for i, x in enumerate(s):
        lc.advance(np.array([x]))
        out[i] = int(np.floor(lc.laps()[0] + 1e-9))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--window", nargs=2, type=float, metavar=("S0", "S1"), help="arc-length window (m)")
    ap.add_argument("--before", type=float, default=1.5, help="default window: metres before the maximum")
    a = ap.parse_args(argv)
    m, rec, weights, route = load(a.run)
    pose = rec["pose"][:, 0]
    n_train, ticks = m["phases"][0]["ticks"], len(pose)
    act, count = rec["teacher.active"][:, 0, 0], rec["places.count"][:, 0, 0]
    pm, head = rec["places.max"][:, 0, 0], rec["motor.heading"][:, 0, 0]
    winner = None
    if "places.winner" in rec:
        wn = rec["places.winner"][:, 0]
        winner = np.where(wn.max(axis=1) > 0.5, wn.argmax(axis=1), -1)
    dist, s = route.project(pose[:, :2])
    side = side_of(route, pose[:, :2], s)
    k = n_train + int(np.argmax(dist[n_train:]))
    print(f"max deviation {dist[k]:.3f} m at tick {k} (autonomous tick {k - n_train}), pose ({pose[k, 0]:.2f}, "
          f"{pose[k, 1]:.2f}, {pose[k, 2]:.0f} deg), s {s[k]:.2f} of {route.length:.2f} m, "
          f"{'inside' if side[k] > 0 else 'outside'}; route vertices at s = {np.round(route.s0, 2).tolist()}")
    print("autonomous ticks before it: tick, x, y, heading, distance (signed, + inside), s, P_M, winner")
    for j in range(max(n_train, k - 80), min(ticks, k + 15), 5):
        print(f"  {j} {pose[j, 0]:.2f} {pose[j, 1]:.2f} {head[j]:.0f} {side[j] * dist[j]:+.2f} {s[j]:.2f} "
              f"{pm[j]:.3f} {winner[j] if winner is not None else '-'}")
    w = weights["link:places.winner->pa.input"].T                   # (places, actions)
    if winner is not None:
        first = max(n_train, k - 80)
        for i in dict.fromkeys(int(x) for x in winner[first:k + 1] if x >= 0):
            t = int(np.flatnonzero(count > i)[0]) - 1                # the tick whose learn() recruited it
            won = np.flatnonzero(winner[first:k + 1] == i) + first
            print(f"place {i}: recruited at tick {t}, ({pose[t, 0]:.2f}, {pose[t, 1]:.2f}), "
                  f"{side[t] * dist[t]:+.2f} m, trainer {'on' if act[t] > 0.5 else 'off'}, P_M before "
                  f"{pm[t]:.3f}; stores {decode(w[i])[0]:.0f} deg; won autonomous ticks {won[0]}-{won[-1]}")
            tr = np.flatnonzero(winner[:n_train] == i)
            for r in np.split(tr, np.flatnonzero(np.diff(tr) > 1) + 1)[-3:] if len(tr) else []:
                print(f"    visit in training, ticks {r[0]}-{r[-1]}: ({pose[r[0], 0]:.2f}, {pose[r[0], 1]:.2f}) -> "
                      f"({pose[r[-1], 0]:.2f}, {pose[r[-1], 1]:.2f}), heading {head[r[0]]:.0f} -> "
                      f"{head[r[-1]]:.0f}, trainer on {act[r].mean():.2f}")
    s0, s1 = a.window if a.window else (s[k] - a.before, s[k] + 0.3)
    near = np.mod(s - s0, route.length) <= np.mod(s1 - s0, route.length)
    laps = lap_index(route, s)
    print(f"each lap in s = {s0:.2f} .. {s1:.2f} m: largest distance, side, trainer's share")
    for lap in np.unique(laps):
        for name, phase in (("training", np.arange(ticks) < n_train), ("autonomous", np.arange(ticks) >= n_train)):
            idx = np.flatnonzero(near & (laps == lap) & phase)
            if len(idx) < 3:
                continue
            j = idx[np.argmax(dist[idx])]
            print(f"  lap {lap + 1} ({name}), ticks {idx[0]}-{idx[-1]}: {dist[j]:.2f} m "
                  f"{'inside' if side[j] > 0 else 'outside'} at ({pose[j, 0]:.2f}, {pose[j, 1]:.2f}), "
                  f"trainer on {act[idx].mean():.2f}")


if __name__ == "__main__":
    main()
