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
   The difference between N tasks and 1 task, per further task, minus a loop run, is what a task
   costs beyond its run (submitting, pickling its files back, the atomic write of its directory);
   the 1-task sweep gives the one-time cost (cluster start and stop, the worker's imports). The
   metrics of both are checked to be equal.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import json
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
                   basin=(b.grid, b.headings, b.steps))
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


def overhead(runs: int, tmp: Path) -> None:
    tasks = expand(NET, [], runs, sets=[SHORT])
    with tempfile.TemporaryDirectory() as d:
        execute(tasks[0], Path(d))                     # warm up: the loop's first run imports matplotlib
    t0 = time.perf_counter()
    loop = {}
    for t in tasks:
        with tempfile.TemporaryDirectory() as d:
            loop[t.rel] = numeric(execute(t, Path(d))["metrics"])
    t_loop = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_tasks(tasks[:1], tmp / "first", workers=1, quiet=True)     # start, the worker's imports, one run
    t_one = time.perf_counter() - t0
    out = tmp / "overhead"
    t0 = time.perf_counter()
    run_tasks(tasks, out, workers=1, quiet=True)
    t_sweep = time.perf_counter() - t0
    assert metrics_of(out, tasks) == loop, "the sweep's runs differ from the loop's"
    per = (t_sweep - t_one) / (runs - 1) - t_loop / runs
    print(f"overhead: {runs} runs of 400 ticks; plain loop {t_loop:.2f} s ({1e3 * t_loop / runs:.0f} ms a run); "
          f"as tasks on 1 local worker {t_sweep:.2f} s; the same with 1 run: {t_one:.2f} s (cluster start and "
          f"stop, worker imports); so each further task costs {1e3 * per:+.0f} ms beyond its run "
          f"({100 * per / (t_loop / runs):+.0f} %); same metrics: checked; load average {os.getloadavg()[0]:.1f}")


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
