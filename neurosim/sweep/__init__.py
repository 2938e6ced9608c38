"""Sweeps: many runs of one network over a grid of values, seeds and worlds, on a Dask cluster.

``neurosim sweep`` (:func:`sweep`), the teachers experiment and the chunked basin analysis share
:func:`run_tasks`: the tasks whose run directory is complete are skipped, the others are sent to
the workers (see :mod:`neurosim.sweep.cluster`), and each result is written, once and
atomically, into its run directory (:mod:`neurosim.sweep.rundir`). The layout and the summary
files are described in ``docs/sweep.md``.
"""
from __future__ import annotations

import json
import sys
import time
from contextlib import nullcontext
from pathlib import Path

from tqdm import tqdm

from neurosim.errors import Loc, NetworkError
from neurosim.sweep.rundir import BASIN_METRICS, commit, damage, read_record, run_task, state
from neurosim.sweep.tasks import Task, expand, shard

__all__ = ["Task", "expand", "shard", "run_tasks", "sweep"]


def run_tasks(tasks: list[Task], out: Path, scheduler: str | None = None, workers: int | None = None,
              shared: bool = False, quiet: bool = False, desc: str = "sweep", client=None) -> dict:
    """Run the tasks not yet complete in ``out``; what happened: ``{"ran", "skipped", "where", "wall_s"}``.

    The tasks go to ``client`` (a ``dask.distributed.Client``) if given, else to the scheduler at
    ``scheduler``, else to a local cluster of ``workers`` processes started for them. A directory
    that holds another network's run stops everything before a task starts.
    """
    out.mkdir(parents=True, exist_ok=True)
    states = {t.rel: state(out, t) for t in tasks}
    for t in tasks:
        if states[t.rel] == "damaged":
            print(f"note: {out / t.rel}: {damage(out / t.rel, t)}; the task is run again", file=sys.stderr)
    todo = [t for t in tasks if states[t.rel] != "done"]
    report = {"ran": [], "failed": [], "skipped": len(tasks) - len(todo), "where": None, "wall_s": 0.0}
    if not todo:
        return report
    from neurosim.sweep.cluster import client_for, describe, run_all

    def on_result(task, result):
        files = result.get("files")
        if result.get("lost"):                     # its workers kept dying: a record of the failure
            files = {"task.json": json.dumps({**task.describe(), "ok": False, "metrics": None,
                                              "error": result["error"]}, indent=2).encode()}
        if files is not None:
            commit(out, task, files)
        report["ran"].append(task.rel)
        if not result.get("ok"):
            report["failed"].append(task.rel)
            tqdm.write(f"{task.rel} failed: {result.get('error')}")

    t0 = time.perf_counter()
    with (nullcontext(client) if client is not None else client_for(scheduler, workers)) as client:
        report["where"] = describe(client)
        if not quiet:
            print(f"{len(todo)} of {len(tasks)} tasks to run ({report['skipped']} complete) on {report['where']}")
        run_all(client, run_task, todo, on_result, desc=desc, quiet=quiet,
                shared_out=str(out.resolve()) if shared else None)
    report["wall_s"] = round(time.perf_counter() - t0, 3)
    try:
        (out / ".partial").rmdir()                # the staging area, when nothing was left in it
    except OSError:
        pass
    return report


def sweep(file, grid: list[tuple[str, list]], out, seeds: int = 1, worlds: list[str] = (), laps=None, sets=(),
          rank_by: str | None = None, descending: bool = False, shard_of: tuple[int, int] | None = None,
          scheduler: str | None = None, workers: int | None = None, shared: bool = False,
          quiet: bool = False) -> int:
    """``neurosim sweep``: run the grid (or this shard of it), then summarise every complete task.

    Returns the exit status: 0, or 1 when a task failed (the others are kept).
    """
    from neurosim.sweep import results

    out = Path(out)
    tasks = expand(file, grid, seeds, worlds, sets, laps)          # every mistake is raised here
    if rank_by:
        _check_metric(rank_by, tasks)
    results.check_owner(out, "sweep")                                # before anything is written
    mine = shard(tasks, *shard_of) if shard_of else tasks
    report = run_tasks(mine, out, scheduler, workers, shared, quiet)
    records = {t.rel: read_record(out / t.rel) for t in tasks if (out / t.rel).is_dir()}
    records = {k: v for k, v in records.items() if v is not None}
    data = {"command": "sweep", "file": str(Path(file).resolve()), "grid": dict(grid), "seeds": sorted({t.seed for t in tasks}),
            "worlds": list(worlds), "laps": laps, "sets": list(sets), **results.summarise(tasks, records),
            "timing": {**report, "shard": list(shard_of) if shard_of else None,
                       "task_wall_s": {r: rec["metrics"].get("wall_s") for r, rec in records.items()
                                       if rec.get("metrics")}}}
    names = sorted({k for p in data["points"] for k in p["metrics"]})
    metric, status = rank_by or _default_metric(names), 1 if report["failed"] else 0
    if rank_by and names and rank_by not in names:
        print(NetworkError(f"no task reported this metric (ranked by {_default_metric(names)} instead); they "
                           f"report: {', '.join(names)}", Loc("--rank-by"), key=rank_by), file=sys.stderr)
        metric, status = _default_metric(names), 2
    written = results.write(out, data, metric, descending)
    if not quiet:
        print((out / "results.md").read_text())
        print("wrote " + ", ".join(str(p) for p in written))
    missing = sum(1 for r in data["tasks"] if r["status"] == "missing")
    if missing:
        print(f"{missing} of {len(tasks)} tasks are not done yet (other shards, or rerun the same command)")
    return status


def _check_metric(name: str, tasks: list[Task]) -> None:
    """Refuse, before anything runs, a ``--rank-by`` that no task can report: neither a metric every
    run writes (:data:`neurosim.runspec.METRIC_KEYS`) nor one of the network's ``run.report``."""
    from neurosim.loader import load_network
    from neurosim.runspec import METRIC_KEYS

    reports = {r for t in tasks[:1] for r in load_network(t.file, t.sets).run.report}
    known = METRIC_KEYS | reports | (set(BASIN_METRICS) if any(t.basin for t in tasks) else set())
    if name not in known:
        raise NetworkError(f"no task would report this metric; the network's reports: "
                           f"{', '.join(sorted(reports)) or 'none'} (and e_t, e_p, max_deviation, ... of "
                           "every run with a route)", Loc("--rank-by"), key=name)


def _default_metric(names: list[str]) -> str:
    return next((k for k in ("e_t", "e_p", "places") if k in names), names[0] if names else "e_t")
