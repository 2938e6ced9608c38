"""What running tasks on Dask costs and gains: the teachers experiment on 1 and 2 local workers,
and the scheduling overhead per task against a plain loop over the same runs.

Run:  .venv/bin/python benchmarks/sweep.py [--seeds 10] [--basin-grid G --basin-headings H]
                                          [--overhead-runs N] [--skip-teachers]

1. The teachers experiment on scripts/perac_2d.yaml (strategies x seeds, each run then its basin
   analysis, the file's run.basin unless --basin-* is given) through :func:`neurosim.sweep.run_tasks`
   on a LocalCluster of 1, then 2 worker processes: wall times side by side and the speed-up.
   Both give the same numbers (checked).
2. ``--overhead-runs`` short runs (a few hundred ticks each) executed in a plain loop in this
   process, then as tasks on one local worker (the same function, `neurosim.sweep.rundir.execute`):
   on one warmed-up local worker: (tasks - loop) / runs is what a task costs beyond its run
   (submitting, sending its files back, the atomic write of its directory). Best of 3,
   interleaved; the loop runs with no cluster in the process (a LocalCluster's scheduler thread
   would slow it); the cluster's start is given apart. The metrics of both are checked equal.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from neurosim.network import load_network  # noqa: E402
from neurosim.sweep import expand, run_tasks  # noqa: E402
from neurosim.sweep.cluster import client_for  # noqa: E402
from neurosim.sweep.results import numeric  # noqa: E402
from neurosim.sweep.rundir import execute, read_record  # noqa: E402

NET = ROOT / "scripts" / "perac_2d.yaml"
SHORT = ("run.phases=[{name: train, steps: 300}, {name: test, steps: 100, learning: false, evaluate: true, "
         "set: {teacher: {strategy: none}}}]")


def metrics_of(out: Path, tasks) -> dict:
    return {t.rel: numeric(read_record(out / t.rel)["metrics"]) for t in tasks}


def teachers(seeds: int, grid, headings, steps, tmp: Path) -> None:
    spec = load_network(NET)
    b = spec.run.basin.given(grid, headings, steps)
    tasks = expand(NET, [("groups.teacher.strategy", ["prescriptive", "proscriptive", "human_model"])], seeds,
                   basin=(b.grid, b.headings, b.steps, b.extend))
    print(f"teachers experiment: {len(tasks)} runs (3 strategies x {seeds} seeds), basin {b.grid} x {b.grid} x "
          f"{b.headings} starts x {b.steps} ticks")
    walls, found = {}, {}
    for n in (1, 2):
        out = tmp / f"teachers_{n}"
        t0 = time.perf_counter()
        report = run_tasks(tasks, out, workers=n, quiet=True, desc=f"{n} workers")
        walls[n] = time.perf_counter() - t0
        assert not report["failed"], report["failed"]
        found[n] = metrics_of(out, tasks)
        print(f"  {n} worker{'s' if n > 1 else ' '}: {walls[n]:7.1f} s  ({walls[n] / len(tasks):.2f} s a run)")
    assert found[1] == found[2], "1 and 2 workers gave different numbers"
    print(f"  speed-up with 2 workers: {walls[1] / walls[2]:.2f}x (same numbers on both: checked); "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")


def _nothing(i):
    return i


def overhead(runs: int, tmp: Path, repeats: int = 3) -> None:
    tasks = expand(NET, [], runs, sets=[SHORT])
    with tempfile.TemporaryDirectory() as d:
        execute(tasks[0], Path(d))                          # warm up: this process's imports
    best_loop = best_sweep = run_loop = run_task = best_start = float("inf")
    for rep in range(repeats):                              # interleaved: a shared machine
        t0 = time.perf_counter()                            # the loop runs with no cluster in this process
        loop, walls = {}, 0.0
        for t in tasks:
            with tempfile.TemporaryDirectory() as d:
                m = execute(t, Path(d))["metrics"]
            loop[t.rel], walls = numeric(m), walls + m["wall_s"]
        best_loop, run_loop = min(best_loop, time.perf_counter() - t0), min(run_loop, walls)
        t0 = time.perf_counter()
        with client_for(workers=1) as client:
            best_start = min(best_start, time.perf_counter() - t0)
            run_tasks(tasks[:1], tmp / f"warm_{rep}", client=client, quiet=True)     # the worker's imports
            out = tmp / f"overhead_{rep}"
            t0 = time.perf_counter()
            run_tasks(tasks, out, client=client, quiet=True)
            best_sweep = min(best_sweep, time.perf_counter() - t0)
            t0 = time.perf_counter()
            for fut in client.map(_nothing, range(200), pure=False):   # Dask's own cost per task
                fut.result()
            empty = (time.perf_counter() - t0) / 200
        assert metrics_of(out, tasks) == loop, "the sweep's runs differ from the loop's"
        run_task = min(run_task, sum(read_record(out / t.rel)["metrics"]["wall_s"] for t in tasks))
    per = (best_sweep - best_loop) / runs
    print(f"overhead: {runs} runs of 400 ticks, best of {repeats}: plain loop {best_loop:.2f} s "
          f"({1e3 * best_loop / runs:.0f} ms a run), as tasks on 1 local worker {best_sweep:.2f} s: "
          f"{1e3 * per:+.0f} ms a task ({100 * per / (best_loop / runs):+.0f} % of a run); the ticks alone "
          f"(Run's wall_s, summed): {run_loop:.2f} s in the loop, {run_task:.2f} s on the worker; 200 empty "
          f"tasks: {1e3 * empty:.1f} ms each; starting the cluster: {best_start:.1f} s once; same metrics: "
          f"checked; load average {os.getloadavg()[0]:.1f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--basin-grid", type=int, help="basin starts per side (default: the file's run.basin)")
    ap.add_argument("--basin-headings", type=int)
    ap.add_argument("--basin-steps", type=int)
    ap.add_argument("--overhead-runs", type=int, default=40)
    ap.add_argument("--skip-teachers", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        overhead(args.overhead_runs, Path(d))
        if not args.skip_teachers:
            teachers(args.seeds, args.basin_grid, args.basin_headings, args.basin_steps, Path(d))
    return 0


if __name__ == "__main__":
    sys.exit(main())
