"""How stable the visual places of perac_nav are, measured on a recorded run (docs/results.md).

Run:  .venv/bin/python benchmarks/place_stability.py RUN_DIR [--set key=value ...]
      [--box x0 y0 x1 y1] [--file scripts/perac_nav.yaml]

RUN_DIR is a run of ``neurosim run scripts/perac_nav.yaml --record-sensors`` (its
``sensors.npz``). Its panoramas are played back (the ``replay`` device) through the vision
front-end of the network file (camera -> points of interest -> local views -> landmarks, azimuth
code -> merge -> trace, learning on as in training), with ``--set`` changes if given (e.g.
``--set groups.poi.margin_top=24``: the same panoramas, other points). For every panorama the
traced constellation (what the place cells compare) is kept, with the recorded pose and laps.
Printed, as cosine similarities of traced constellations:

* frame to frame: each panorama with the previous one (median, 5 % quantile);
* revisit: each panorama of training laps 2-3 with the lap-1 panorama nearest in position (how a
  place's centre is recognised on a later lap), and how far that lap-1 panorama was;
* at 1 m: the same panoramas with the lap-1 panoramas 1 m before and after along lap 1;
* beside: the revisit similarity by the distance to that nearest lap-1 panorama (0-0.3, 0.3-1,
  1-2, 2-4 m: how well a place recognises a robot beside the point where it was recruited, which
  is what brings a displaced robot back);
* open-loop places: places a pass over the three training laps would recruit on P_M < tP- (the
  file's own vigilance threshold, 0.80 in scripts/perac_nav.yaml) alone: the vigilance's Ea term
  needs the closed loop and is left out, so this is a lower bound of the run's count, comparable
  between variants on the same panoramas;
* the share of points of interest in the top rows (< 20: elevation above ~14 degrees).

With ``--box`` the figures are also split inside / outside that rectangle of the room (metres),
and the single-panorama (untraced) frame-to-frame similarity is given too.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import yaml

from neurosim.engine import Engine
from neurosim.loader import load_network

ROOT = Path(__file__).resolve().parents[1]
VISION = ["camera", "poi", "views", "what", "where", "merge", "trace"]


def play(run: Path, file: Path, sets: list[str]):
    """Traced and single constellations (sparse, one row per panorama), poses, laps, poi rows,
    and the file's vigilance threshold tP-."""
    text = file.read_text()
    tp_minus = float(load_network(yaml.safe_load(text), sets, base_dir=file.parent).groups["vigilance"].params.tP_minus)
    net = yaml.safe_load(text)
    net["devices"] = {"robot": {"type": "replay", "run": str(run.resolve())}}
    net["groups"] = {k: v for k, v in net["groups"].items() if k in VISION}
    net["links"] = [ln for ln in net["links"] if ln["from"].split(".")[0] in VISION and ln["to"] in VISION]
    net["record"], net["run"] = [], {"device": "robot"}
    eng = Engine(load_network(net, sets, base_dir=file.parent))
    eng.learning = True
    eng.reset()
    dev, every = eng.devices["robot"], eng.groups["camera"].p.every
    traced, single, poses, laps, rows = [], [], [], [], []
    for t in range(dev.ticks - 1):
        eng.step()
        if t % every == eng.groups["camera"].p.phase:
            traced.append(sp.csr_matrix(eng.output("trace")[0]))
            single.append(sp.csr_matrix(eng.output("merge")[0]))
            poses.append(np.array(dev.pose())[0, :2])
            laps.append(float(dev.laps()[0]))
            rows.append(eng.output("poi.points")[0][:, 0].copy())
    return (sp.vstack(traced).tocsr(), sp.vstack(single).tocsr(), np.array(poses), np.array(laps), np.array(rows),
            tp_minus)


def unit(X):
    n = np.sqrt(np.asarray(X.multiply(X).sum(axis=1)).ravel())
    n[n == 0] = 1.0
    return sp.diags(1.0 / n) @ X


def successive(X):
    return np.asarray(X[1:].multiply(X[:-1]).sum(axis=1)).ravel()


def q(a):
    return f"{np.median(a):.3f} ({np.quantile(a, 0.05):.3f})" if len(a) else "-"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--file", type=Path, default=ROOT / "scripts" / "perac_nav.yaml")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--box", type=float, nargs=4, metavar=("X0", "Y0", "X1", "Y1"))
    a = ap.parse_args()
    t0 = time.process_time()
    traced, single, poses, laps, rows, tp_minus = play(a.run, a.file, a.set)
    X, R = unit(traced.astype(float)), unit(single.astype(float))
    ff, ffr = successive(X), successive(R)
    first = np.flatnonzero(laps < 1.0)
    first = first[first >= 3]                                 # the trace fills over ~3 panoramas
    later = np.flatnonzero((laps >= 1.0) & (laps < 3.0))
    p0 = poses[first]
    s0 = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p0, axis=0).T))])
    S = (X[later] @ X[first].T).toarray()
    rev, off, away, away_of = [], [], [], []
    for k, i in enumerate(later):
        d = np.hypot(*(p0 - poses[i]).T)
        j = int(np.argmin(d))
        rev.append(S[k, j])
        off.append(d[j])
        for ds in (-1.0, 1.0):
            near = np.flatnonzero(np.abs(s0 - (s0[j] + ds)) < 0.05)
            if len(near):
                away.append(S[k, near].mean())
                away_of.append(k)
    rev, off, away, away_of = map(np.asarray, (rev, off, away, away_of))
    protos, per_lap = None, [0, 0, 0]
    for i in np.flatnonzero(laps < 3.0):
        x = X[i]
        if x.nnz == 0:
            continue
        pm = 0.0 if protos is None else float((protos @ x.T).toarray().max())
        if pm < tp_minus:
            protos = x if protos is None else sp.vstack([protos, x]).tocsr()
            per_lap[int(laps[i])] += 1
    top = rows[rows >= 0]
    print(f"{a.run} {' '.join(a.set)}: {len(laps)} panoramas, {time.process_time() - t0:.0f} s CPU")
    print(f"  frame to frame, median (5 % quantile): {q(ff)}")
    print(f"  revisit (laps 2-3 against the nearest lap-1 panorama, {np.median(off):.2f} m away): {q(rev)}")
    print(f"  at 1 m along lap 1: median {np.median(away):.3f}; revisit - 1 m: {np.median(rev) - np.median(away):.3f}")
    bands = [(0.0, 0.3), (0.3, 1.0), (1.0, 2.0), (2.0, 4.0)]
    print("  beside (revisit by distance to the nearest lap-1 panorama): " + "; ".join(
        f"{lo:g}-{hi:g} m {q(rev[(off >= lo) & (off < hi)])} n={int(((off >= lo) & (off < hi)).sum())}"
        for lo, hi in bands))
    print(f"  open-loop places (P_M < {tp_minus:.2f}) per training lap: {per_lap}, lap 1 {s0[-1]:.1f} m "
          f"({per_lap[0] / s0[-1]:.2f} per metre)")
    print(f"  points of interest in rows < 20: {np.mean(top < 20):.3f}")
    if a.box:
        x0, y0, x1, y1 = a.box
        inside = (poses[:, 0] >= x0) & (poses[:, 0] <= x1) & (poses[:, 1] >= y0) & (poses[:, 1] <= y1)
        b, bl = inside[1:], inside[later]
        print(f"  box [{x0:g}, {y0:g}] - [{x1:g}, {y1:g}]: {inside.mean():.3f} of the panoramas; inside | outside")
        for name, v, m in (("frame to frame", ff, b), ("frame to frame, single panorama", ffr, b),
                           ("revisit", rev, bl), ("revisit, distance (m)", off, bl)):
            print(f"    {name}: {q(v[m])} | {q(v[~m])}")


if __name__ == "__main__":
    main()
