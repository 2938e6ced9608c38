"""The LMS network of benchmarks/peer_nengo.py with ``neurosim/links/base.py`` as at another commit
against as it is now, in one process, interleaved, each beside the hand-written numpy loop.

Run:  PYTHONPATH=. .venv/bin/python benchmarks/lms_ab.py [COMMIT] [--repeats R]

The other commit's ``Link.apply_delta`` and ``support`` are read with ``git show`` and patched in
(the rest of the code is the current one); each version must learn the hand loop's weights. Timed and
printed as by benchmarks/peer_nengo.py (``timed``, ``report``): steps/s, and the median over the
repeats of each repeat's ratio to the hand loop, with the quartiles.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import subprocess
import sys
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import neurosim.groups.learning as learning  # noqa: E402
import neurosim.links.base as base  # noqa: E402
from peer_nengo import lms_runners, report, timed  # noqa: E402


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
    r = lms_runners(args.ticks)
    engine = r["neurosim"]

    def with_version(name):
        def run(n):
            use(name)
            engine(n)
        return run

    runners = {f"base.py {args.commit}": with_version("then"), "base.py now": with_version("now"),
               "numpy loop": r["numpy loop"]}
    report(f"LMS, {args.repeats} interleaved repeats x {args.ticks} ticks",
           timed(runners, args.ticks, args.repeats))


if __name__ == "__main__":
    main()
