"""Robot-ticks per second of the basin analysis (``neurosim basin``) against the code before issue 14.

Run:  .venv/bin/python benchmarks/basin.py [--run DIR] [--ticks T] [--repeats R]

The learned 2-D network (``DIR``: a ``neurosim run scripts/perac_2d.yaml`` directory; trained into a
temporary one when not given) is stepped with learning off from the basin's grid of 400 starts, on
the batch axis, twice in this process: as it is, and with the implementations before issue 14's
item 6 patched in (kept below, verbatim: ``arena2d``'s ``sense``, ``one_to_all``'s ``forward``, the
azimuth code and the groups ``landmark_percepts``, ``merge``, ``place_cells`` and ``transition``;
the route's remembered projection gives the same results as computing it, so it is on in both).
The runs are interleaved, timed with ``time.process_time`` (the machine is shared), best of ``R``;
both must end with the same poses and outputs, bit for bit, which is checked before the figures
are printed.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import os
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from neurosim.analysis.basin import bounds, evaluation_settings, free_starts, start_grid  # noqa: E402
from neurosim.engine import Engine  # noqa: E402
from neurosim.errors import ShapeError  # noqa: E402
from neurosim.groups.angles import _MASKED_WRAP, _preferred  # noqa: E402
from neurosim.wrap import wrap180, wrap360  # noqa: E402
from neurosim.loader import load_network  # noqa: E402


# -- the previous implementations (the reference: the code before issue 14's item 6) --------------
# Kept verbatim: the device's sense, the one_to_all link's forward, the azimuth code and the
# groups that changed. ``basin_engine(reference=True)`` patches them in before the reset.
def _encode(theta, n, sigma):
    theta = np.asarray(theta, dtype=float)
    d = np.subtract(theta[..., None], _preferred(n))
    if d.size >= _MASKED_WRAP and -180.0 <= theta.min() and theta.max() < 540.0:
        np.subtract(d, 360.0, out=d, where=d > 180.0)
        np.add(d, 360.0, out=d, where=d < -180.0)
    else:
        d -= 360.0 * np.rint(d * (1.0 / 360.0))
    d *= 1.0 / sigma
    d *= d
    d *= -0.5
    return np.exp(d, out=d)


def _sense(self):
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
            az = az + np.stack([r.normal(0.0, per.azimuth_noise, az.shape[1]) for r in self._start_rngs])
    ego = wrap180(az - h[:, None])                                          # [-180, 180), left > 0
    return {"azimuth": wrap360(az), "azimuth_ego": ego, "visible": visible.astype(float),
            "heading": h.copy()}


def _one_to_all_forward(self, x):
    self.pre = x
    if self._vectors:
        return x @ self._WT
    b = x.shape[0]
    return (x.reshape(b, -1) @ self._WT).reshape(b, *self._shape)


def _percepts_update(self, x):
    obs = self.device.observe()
    vis = np.asarray(obs["visible"], dtype=float)
    if vis.shape[1:] != self._eye.shape[:1]:
        raise ShapeError(f"the device sees {vis.shape[1]} landmarks, this group codes {len(self._eye)}")
    self.out["what"] = vis[:, :, None] * self._eye
    where = _encode(obs["azimuth_ego" if self.p.egocentric else "azimuth"], self.p.azimuths, self.p.sigma)
    if not (vis == 1.0).all():                      # every landmark seen: the product is the code
        where *= vis[:, :, None]
    self.out["where"] = where


def _merge_update(self, x):
    what, where = x["what"], x["where"]
    b, k, n = what.shape
    diag = what.diagonal(axis1=1, axis2=2) if k == n else None
    if diag is not None and np.count_nonzero(what) == np.count_nonzero(diag):
        m = where if (diag == 1.0).all() else diag[:, :, None] * where
    else:
        m = np.matmul(what.transpose(0, 2, 1), where)              # (B, M, A)
    self.out["out"] = m.reshape(b, -1)


def _places_update(self, x):
    m = x["input"].reshape(self.batch, -1)
    n, rows = self._count, np.arange(self.batch)
    act = self.zeros((self.p.capacity,))
    if n:
        dots = m @ self._protos[:n].T
        den = np.sqrt(np.add.reduce(m * m, axis=1))[:, None] * self._norms[:n]   # |m|, as linalg.norm
        np.divide(dots, den, out=act[:, :n], where=den > 0)            # 0 where den = 0
    best = act[:, :max(n, 1)].argmax(axis=1)
    pm = act[rows, best]
    win = self.zeros((self.p.capacity,))
    win[rows, best] = pm > 0
    self.out.update(activity=act, winner=win, max=pm[:, None], count=np.full((self.batch, 1), float(n)))


def _transition_update(self, x):
    p = x["input"].reshape(self.batch, -1)
    idx = p.argmax(axis=1)
    idx[~(p[np.arange(self.batch), idx] > 0.5)] = -1               # the max is the argmax's value
    self.out["out"] = (idx != self._prev).astype(float)[:, None]
    self._prev = idx


REFERENCE = {"landmark_percepts": _percepts_update, "merge": _merge_update, "place_cells": _places_update,
             "transition": _transition_update}


def basin_engine(run: Path, reference: bool, grid: int, headings: int) -> Engine:
    """The learned network, evaluation settings, reset on the basin's starts (as basin_analysis does)."""
    spec = load_network(run / "network.yaml")
    eng = Engine(spec, batch=1, learning=False)
    eng.load(run / "weights.npz")
    for gname, changes in evaluation_settings(spec).items():
        eng.set_params(gname, changes)
    dev = eng.devices[spec.run.device or next(iter(eng.devices))]
    summary = dev.summary()
    lo, hi = bounds(summary, dev.route())
    poses = free_starts(start_grid(lo, hi, grid, headings), summary)
    if reference:
        for g in eng.groups.values():
            if g.type_name in REFERENCE:
                g.update = types.MethodType(REFERENCE[g.type_name], g)
        for link in eng.links:
            if link.type_name == "one_to_all":
                link.forward = types.MethodType(_one_to_all_forward, link)
        for d in eng.devices.values():
            if d.type_name == "arena2d":
                d.sense = types.MethodType(_sense, d)
    eng.reset(batch=len(poses), poses=poses)           # after the patches: the tick's plan holds the methods
    eng.bench_device = dev
    return eng


def train(out: Path) -> None:
    subprocess.run([sys.executable, "-m", "neurosim.cli", "run", str(ROOT / "scripts" / "perac_2d.yaml"),
                    "--out", str(out)], check=True, stdout=subprocess.DEVNULL, cwd=ROOT,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", help="a run directory of scripts/perac_2d.yaml (default: train one)")
    ap.add_argument("--ticks", type=int, default=200, help="ticks per timed chunk")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--grid", type=int, default=10)
    ap.add_argument("--headings", type=int, default=4)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(args.run) if args.run else Path(tmp) / "run"
        if not args.run:
            train(run)
        engines = {"groups": basin_engine(run, False, args.grid, args.headings),
                   "reference": basin_engine(run, True, args.grid, args.headings)}
    batch = engines["groups"].batch
    best = {k: float("inf") for k in engines}
    for _ in range(args.repeats):
        for name, eng in engines.items():               # interleaved, same ticks for both
            t0 = time.process_time()
            for _ in range(args.ticks):
                eng.step()
            best[name] = min(best[name], time.process_time() - t0)
    new, ref = engines["groups"], engines["reference"]
    same = np.array_equal(new.bench_device.pose(), ref.bench_device.pose()) and all(
        np.array_equal(g.out[k], ref.groups[n].out[k]) for n, g in new.groups.items() for k in g.out)
    assert same, "the groups and the reference disagree"
    rate = {k: batch * args.ticks / v for k, v in best.items()}
    print(f"numpy {np.__version__}; basin batch {batch} starts, {args.ticks} ticks x {args.repeats} "
          f"(after {args.ticks * args.repeats} ticks both agree bit for bit)")
    for k in engines:
        print(f"  {k:9s}: {1e3 * best[k] / args.ticks:6.2f} ms CPU/tick, {rate[k]:10,.0f} robot-ticks/s")
    print(f"  speed-up {rate['groups'] / rate['reference']:.2f}x; a 2,000-tick basin: "
          f"{2000 * best['groups'] / args.ticks:.1f} s CPU (reference {2000 * best['reference'] / args.ticks:.1f} s)")


if __name__ == "__main__":
    main()
