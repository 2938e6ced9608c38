"""The LMS network of benchmarks/peer_nengo.py with ``neurosim/links/base.py`` as at another commit
against as it is now, in one process, interleaved, each beside the hand-written numpy loop.

Run:  PYTHONPATH=. .venv/bin/python benchmarks/lms_ab.py [COMMIT] [--repeats R]

The other commit's ``Link.apply_delta`` and ``support`` are read with ``git show`` and patched in
(the rest of the code is the current one); each version must learn the hand loop's weights. Printed: the
median CPU time per tick of each and the median over the repeats of its ratio to the hand loop of
the same repeat, with the quartiles.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import neurosim.groups.learning as learning  # noqa: E402
import neurosim.links.base as base  # noqa: E402
from peer_nengo import lms_runners  # noqa: E402


def old_base(commit: str) -> types.ModuleType:
    src = subprocess.run(["git", "show", f"{commit}:neurosim/links/base.py"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout
    mod = types.ModuleType(f"base_{commit}")
    exec(compile(src, f"{commit}:neurosim/links/base.py", "exec"), mod.__dict__)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("commit", nargs="?", default="b2e5786")
    ap.add_argument("--repeats", type=int, default=40)
    ap.add_argument("--ticks", type=int, default=500)
    args = ap.parse_args()
    old = old_base(args.commit)
    versions = {"then": (old.Link.apply_delta, old.support), "now": (base.Link.apply_delta, base.support)}

    def use(name):
        base.Link.apply_delta, learning.support = versions[name]

    for name in versions:            # each version learns the hand loop's weights (lms_runners checks)
        use(name)
        lms_runners(args.ticks)
    use("now")
    r = lms_runners(args.ticks)
    engine, hand = r["neurosim"], r["numpy loop"]
    times = {"then": [], "now": [], "hand": []}
    for i in range(args.repeats):
        order = ["then", "now", "hand"] if i % 2 == 0 else ["hand", "now", "then"]
        for name in order:
            if name != "hand":
                use(name)
            run = hand if name == "hand" else engine
            t0 = time.process_time()
            run(args.ticks)
            times[name].append((time.process_time() - t0) / args.ticks)
    h = np.array(times["hand"])
    print(f"LMS, {args.repeats} interleaved repeats x {args.ticks} ticks, links/base.py at {args.commit} vs now")
    for name in ("then", "now"):
        ratio = np.array(times[name]) / h
        q1, med, q3 = np.percentile(ratio, [25, 50, 75])
        print(f"  {name:4s} {np.median(times[name]) * 1e6:6.1f} us/tick, {med:.2f}x the hand loop (quartiles {q1:.2f}-{q3:.2f})")
    print(f"  hand {np.median(h) * 1e6:6.1f} us/tick")


if __name__ == "__main__":
    main()
