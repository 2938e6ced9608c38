"""One task on a worker, and its run directory on the machine that owns the sweep.

A worker runs its task into a private temporary directory (an ordinary run directory, see
:mod:`neurosim.run`, plus ``basin.json``/``basin.png`` when asked, and ``task.json`` written last)
and returns its files as bytes with the metrics: workers need to see the network and world files,
not the output directory. The client alone writes ``OUT/<rel>/``, atomically: the files go to a
staging directory under ``OUT/.partial/`` that is then renamed. So a run directory either does not
exist or is whole, and a task is **complete** when its ``task.json`` says it succeeded and names
the same network (the same hash), and its files are still there and readable (:func:`damage`: a
damaged one is run again). With ``shared=True`` (a disk every worker and the client share) the
worker does that rename itself and returns no files.

A task run twice (its worker died after finishing, and another ran it again) gives the same files
and the second rename finds the directory there: it is dropped, nothing is counted twice.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import traceback
import zipfile
from pathlib import Path

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import json_text, read_input
from neurosim.rundir import loads, run_entries
from neurosim.sweep.tasks import Task

#: metrics that say how fast a run went on its machine, not what it did (kept out of the comparisons)
TIMING = ("wall_s", "ticks_per_s", "realtime_factor", "perception_hz_wall", "overruns")
#: what a task with a basin analysis adds to its run's metrics
BASIN_METRICS = ("basin_fraction", "n_attractors", "n_parasitic", "unsettled")


def execute(task: Task, out: Path) -> dict:
    """Run ``task`` into the directory ``out``; never raises (a failure is reported in the result)."""
    from neurosim.loader import load_network
    from neurosim.run import Run

    try:
        spec = load_network(task.file, task.sets).with_seed(task.seed)
        if spec.digest() != task.digest:
            raise NetworkError(f"the network changed since the sweep started (hash {spec.digest()}, "
                               f"expected {task.digest}): do the workers see the same files?", Loc(task.file))
        metrics = dict(Run(spec, out=out, laps=task.laps, quiet=True).execute())
        if task.basin is not None:
            from neurosim.analysis.basin import basin_analysis, write_basin

            grid, headings, steps, extend = task.basin
            basin = basin_analysis(spec, out / "weights.npz", grid=grid, headings=headings, steps=steps,
                                   extend=extend)
            write_basin(basin, out, *basin["_world"])
            metrics.update({k: basin[k] for k in BASIN_METRICS})
            metrics["basin_counts"] = basin["counts"]
        return {"ok": True, "metrics": metrics, "error": None}
    except Exception as exc:  # noqa: BLE001 - a failing task is reported, the others are kept
        return {"ok": False, "metrics": None, "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc()}


def run_task(task: Task, shared_out: str | None = None) -> dict:
    """The function a worker runs: the task's result, with its files unless ``shared_out`` is given."""
    tmp = Path(tempfile.mkdtemp(prefix="neurosim-task-"))
    try:
        result = execute(task, tmp)
        record = {**task.describe(), **result}
        (tmp / "task.json").write_text(json_text(record))   # last: says it is whole
        result["rel"] = task.rel
        if shared_out is not None:
            result["committed"] = commit(Path(shared_out), task, _pack(tmp))
            result["files"] = None
        else:
            result["files"] = _pack(tmp)
        return result
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _pack(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def read_record(folder: Path) -> dict | None:
    """The task.json of a run directory (None when there is none, or it cannot be read: not a regular
    file, too big, not JSON, not an object)."""
    try:
        record = loads(read_input(folder / "task.json"))        # a key given twice: unreadable
    except (OSError, ValueError, RecursionError):
        return None
    return record if isinstance(record, dict) else None


def damage(folder: Path, task: Task) -> str | None:
    """What is wrong with the files of a task that succeeded (None: nothing), checked cheaply:
    its JSON files are objects, its arrays' zip directories are there; no array is loaded."""
    for name in ("metrics.json", "basin.json") if task.basin else ("metrics.json",):
        try:
            if not isinstance(loads(read_input(folder / name)), dict):
                return f"{name} is not a JSON object"
        except (OSError, ValueError, RecursionError):
            return f"{name} is missing or unreadable"
    for name in ("network.yaml", "weights.npz", "record.npz"):
        if not (folder / name).is_file() or (name.endswith(".npz") and not zipfile.is_zipfile(folder / name)):
            return f"{name} is missing or unreadable"
    return None


def state(out: Path, task: Task) -> str:
    """``"done"``, ``"failed"`` or ``"damaged"`` (to be run again: see :func:`damage`) or ``"missing"``;
    raises if the directory holds another network."""
    folder = out / task.rel
    if not folder.exists():
        return "missing"
    rec = read_record(folder)
    if rec is None:
        raise NetworkError(f"{folder} exists but is not a task's run directory (no task.json); "
                           "remove it or choose another --out", Loc("--out"))
    if rec.get("digest") != task.digest:
        raise NetworkError(f"{folder} holds a run of another network (hash {rec.get('digest')}, this sweep's "
                           f"is {task.digest}): remove it or choose another --out", Loc("--out"))
    if rec.get("ok"):
        _check_settings(folder, rec, task)
        if damage(folder, task) is None:
            return "done"
    _, others = run_entries(folder)
    if others:
        raise NetworkError(f"{folder} holds a failed or damaged run of this task and files that are not a "
                           f"run's ({', '.join(str(p.relative_to(folder)) for p in others[:4])}): move them so "
                           "that the task can be run again, or choose another --out", Loc("--out"))
    return "damaged" if rec.get("ok") else "failed"


#: what, beside the network's hash (which covers the --set, grid and world assignments), makes a
#: task's result: a run made with other values of these is another task's
SETTINGS = ("laps", "basin", "seed")


def _show(value) -> str:
    if isinstance(value, (list, tuple)):
        return "×".join(map(str, value)) if value else "none"
    if isinstance(value, dict):
        return ", ".join(f"{k}={v}" for k, v in value.items()) or "none"
    return "the network file's" if value is None else str(value)


def _check_settings(folder: Path, rec: dict, task: Task) -> None:
    """Refuse a successful run made with other settings than ``task``'s (other --laps, --basin-*,
    ...): counting it complete would label its results with settings it was not made with, and
    running it again in place would destroy results another command made (an older task.json that
    does not record a setting is taken as made with it)."""
    want = task.describe()
    diff = [(k, rec[k], want[k]) for k in SETTINGS if k in rec and rec[k] != want[k]]
    if diff:
        what = "; ".join(f"{k} {_show(old)}, not {_show(new)}" for k, old, new in diff)
        raise NetworkError(f"{folder} holds a run made with other settings ({what}): remove it or choose "
                           "another --out", Loc("--out"))


def commit(out: Path, task: Task, files: dict[str, bytes]) -> bool:
    """Write a task's files to ``out/<rel>/`` atomically; False if a whole copy was already there."""
    final = out / task.rel
    if final.exists():
        if state(out, task) == "done":
            return False
        for p in run_entries(final)[0]:                # a failed run, being replaced by this one: its
            p.rmdir() if p.is_dir() else p.unlink()    # own files only (state() refused any other)
        final.rmdir()
    staging = out / ".partial"
    staging.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix="task-", dir=staging))
    try:
        for name, data in files.items():
            path = stage / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        final.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.rename(stage, final)
        except OSError as exc:
            if final.is_dir():                         # another copy of the task got there first
                return False
            raise NetworkError(f"cannot move the task's files from {stage} to {final}: {exc.strerror}",
                               Loc("--out")) from None
        return True
    finally:
        shutil.rmtree(stage, ignore_errors=True)
