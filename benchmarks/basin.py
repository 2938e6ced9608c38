"""Robot-ticks per second of the basin analysis (``neurosim basin``) against the previous groups.

Run:  .venv/bin/python benchmarks/basin.py [--run DIR] [--ticks T] [--repeats R]

The learned 2-D network (``DIR``: a ``neurosim run scripts/perac_2d.yaml`` directory; trained into a
temporary one when not given) is stepped with learning off from the basin's grid of 400 starts, on
the batch axis, twice in this process: with the groups as they are and with the previous
implementations of ``landmark_percepts``, ``merge`` and ``transition`` (kept below, verbatim)
patched in. The runs are interleaved, timed with ``time.process_time`` (the machine is shared),
best of ``R``; both must end with the same poses and outputs, bit for bit.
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
from neurosim.groups.angles import encode  # noqa: E402
from neurosim.loader import load_network  # noqa: E402


# -- the previous implementations (the reference) ---------------------------------------------------
def _percepts_update(self, x):
    obs = self.device.observe()
    vis = np.asarray(obs["visible"], dtype=float)
    self.out["what"] = vis[:, :, None] * self._eye
    where = encode(obs["azimuth_ego" if self.p.egocentric else "azimuth"], self.p.azimuths, self.p.sigma)
    where *= vis[:, :, None]
    self.out["where"] = where


def _merge_update(self, x):
    m = np.matmul(x["what"].transpose(0, 2, 1), x["where"])      # (B, M, A)
    self.out["out"] = m.reshape(len(m), -1)


def _transition_update(self, x):
    p = x["input"].reshape(self.batch, -1)
    idx = np.where(p.max(axis=1) > 0.5, p.argmax(axis=1), -1)
    self.out["out"] = (idx != self._prev).astype(float)[:, None]
    self._prev = idx


REFERENCE = {"landmark_percepts": _percepts_update, "merge": _merge_update, "transition": _transition_update}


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
    eng.reset(batch=len(poses), poses=poses)
    if reference:
        for g in eng.groups.values():
            if g.type_name in REFERENCE:
                g.update = types.MethodType(REFERENCE[g.type_name], g)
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
