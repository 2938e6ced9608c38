"""Per-tick cost of the engine against a hand-written numpy loop doing the same arithmetic.

Run:  .venv/bin/python benchmarks/engine_overhead.py [--size N] [--ticks T]

1. A chain of 10 `neurons` groups (tanh) joined by dense `one_to_all` links, B = 1: the engine
   against `for W in Ws: x = np.tanh(x @ W.T)`.
2. The demo network (scripts/demo_field.yaml) against the same arithmetic written by hand
   (benchmarks/_demo_reference.py), when both exist.
Both measurements run in this process, interleaved, best of several repeats.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _chain import chain_runners  # noqa: E402

from neurosim.engine import Engine  # noqa: E402
from neurosim.loader import load_network  # noqa: E402


def best_of(fn, ticks: int, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(ticks)
        best = min(best, (time.perf_counter() - t0) / ticks)
    return best


def bench_chain(size: int, ticks: int, repeats: int) -> tuple[float, float]:
    _, engine_loop, numpy_loop = chain_runners(size)
    t_eng, t_ref = [], []
    for _ in range(3):
        t_eng.append(best_of(engine_loop, ticks, repeats))
        t_ref.append(best_of(numpy_loop, ticks, repeats))
    return min(t_eng), min(t_ref)


def bench_demo(ticks: int, repeats: int):
    demo = ROOT / "scripts" / "demo_field.yaml"
    ref_mod = ROOT / "benchmarks" / "_demo_reference.py"
    if not demo.exists() or not ref_mod.exists():
        return None
    sys.path.insert(0, str(ref_mod.parent))
    import _demo_reference as ref  # noqa: E402

    spec = load_network(demo)
    eng = Engine(spec)
    hand = ref.HandWritten(eng)
    eng.run(300)
    hand.run(300)
    assert np.allclose(eng.output("field_angle")[0], hand.field_angle), "engine and reference disagree"
    assert np.allclose(eng.output("assoc_angle")[0], hand.assoc_angle), "engine and reference disagree"

    def engine_loop(n):
        step = eng.step
        for _ in range(n):
            step()

    return best_of(engine_loop, ticks, repeats), best_of(hand.run, ticks, repeats), hand


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=100, help="neurons per group in the chain")
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}")
    for size in sorted({32, args.size}):
        t_eng, t_ref = bench_chain(size, args.ticks, args.repeats)
        print(f"chain of 10 groups x {size} neurons, B=1: engine {t_eng * 1e6:7.1f} us/tick, "
              f"numpy loop {t_ref * 1e6:7.1f} us/tick, ratio {t_eng / t_ref:.2f} "
              f"(engine adds {100 * (t_eng / t_ref - 1):.0f}%)")
    demo = bench_demo(args.ticks, args.repeats)
    if demo is not None:
        t_eng, t_ref, _ = demo
        print(f"demo network (scripts/demo_field.yaml): engine {t_eng * 1e6:7.1f} us/tick, "
              f"hand-written {t_ref * 1e6:7.1f} us/tick, ratio {t_eng / t_ref:.2f}")


if __name__ == "__main__":
    main()
