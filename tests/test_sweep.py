"""`neurosim sweep` on a real Dask cluster: a scheduler and two workers started here as processes
on 127.0.0.1 (free ports, killed at the end), the 2-D network with short phases.

Checked: the cluster's results.json has the numbers of the same sweep on a local cluster; a worker
killed while it runs a task: the sweep completes with every task once; an interrupted sweep rerun
runs only the missing tasks, and a rerun runs a damaged task again; a bad --grid key or a world
the device cannot read exits with status 2 before anything runs; the basin grid in chunks gives
the attractors of the whole grid.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest

from neurosim.cli import main
from neurosim.errors import NetworkError
from neurosim.sweep import expand, shard, sweep

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "scripts" / "perac_2d.yaml"
TEST = "{name: test, steps: %d, learning: false, evaluate: true, set: {teacher: {strategy: none}}}"


def phases(train: int, test: int) -> str:
    return f"run.phases=[{{name: train, steps: {train}}}, {TEST % test}]"


SHORT = [phases(250, 150)]                      # ~0.2 s a run on this machine
#: the files of a whole task besides its task.json, as small as they can be (an .npz: an empty zip)
WHOLE = {"metrics.json": b"{}", "network.yaml": b"", "weights.npz": b"PK\x05\x06" + bytes(18),
         "record.npz": b"PK\x05\x06" + bytes(18)}
GRID = [("groups.vigilance.tP_plus", [0.9, 0.95])]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def start(args: list[str], name: str, tmp: Path) -> subprocess.Popen:
    log = open(tmp / f"{name}.log", "w")
    return subprocess.Popen([sys.executable, "-m", "dask", *args], env=ENV, stdout=log, stderr=subprocess.STDOUT)


def wait_for(predicate, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Cluster:
    """A scheduler and its workers, each a ``dask`` process on 127.0.0.1."""

    def __init__(self, tmp: Path):
        self.tmp, self.procs, self.workers = tmp, [], {}
        file = tmp / "scheduler.json"
        self.procs.append(start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                 "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(file),
                                 "--idle-timeout", "300"], "scheduler", tmp))
        self.address = wait_for(lambda: file.exists() and json.loads(file.read_text() or "{}").get("address"),
                                30, "the scheduler")

    def add_worker(self, name: str) -> subprocess.Popen:
        proc = start(["worker", self.address, "--no-nanny", "--nthreads", "1", "--name", name, "--host", "127.0.0.1",
                      "--no-dashboard", "--death-timeout", "60"], name, self.tmp)
        self.procs.append(proc)
        self.workers[name] = proc
        return proc

    def wait_workers(self, n: int) -> None:
        from dask.distributed import Client

        with Client(self.address, timeout="10s") as c:
            c.wait_for_workers(n, timeout=60)

    def stop(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
        for p in self.procs:
            p.wait(timeout=10)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        c.add_worker("w1")
        c.add_worker("w2")
        c.wait_workers(2)
        yield c
    finally:
        c.stop()


def numbers(out: Path) -> dict:
    """What results.json says about the runs (not how long they took, nor where)."""
    data = json.loads((out / "results.json").read_text())
    return {k: data[k] for k in ("tasks", "points", "grid", "seeds")}


def test_bad_grid_key_exits_2_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "sweep"
    status = main(["sweep", str(NET), "--grid", "groups.vigilance.tP_plus=0.9,0.95",
                   "--grid", "groups.vigilance.tP_plux=1,2", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("--grid groups.vigilance.tP_plus=0.9 groups.vigilance.tP_plux=1: error: 'tP_plux': "
                          "unknown parameter of group 'vigilance'")
    assert "did you mean 'tP_plus'" in err
    assert not out.exists()                     # nothing ran, not even the output directory
    status = main(["sweep", str(NET), "--grid", "groups.vigilance.tP_plus=0.9,high", "--out", str(out)])
    assert status == 2 and "(got 'high')" in capsys.readouterr().err and not out.exists()


def test_a_world_the_device_cannot_read_exits_2_before_anything_runs(tmp_path, capsys):
    out, empty, room = tmp_path / "sweep", tmp_path / "empty.yaml", ROOT / "robots" / "worlds" / "room_small.yaml"
    empty.write_text("")
    for world, start in ((room, f"{room}:3:1: error: 'type': this device reads 'arena2d' worlds"),
                         (empty, f"{empty.resolve()}:1:1: error: a world file must be a mapping")):
        status = main(["sweep", str(NET), "--worlds", f"{ROOT / 'robots' / 'worlds' / 'arena_loop.yaml'},{world}",
                       "--out", str(out), "--quiet"])
        assert status == 2 and capsys.readouterr().err.startswith(start)
        assert not out.exists()                 # nothing ran, not even the output directory


def test_tasks_and_shards_are_deterministic():
    tasks = expand(NET, GRID + [("groups.places.capacity", [100, 200, 300])], seeds=2, sets=SHORT)
    assert len(tasks) == 2 * 3 * 2 and len({t.rel for t in tasks}) == 12
    assert tasks[0].rel == "vigilance.tP_plus=0.9,places.capacity=100/seed_1"
    assert [t.seed for t in tasks[:2]] == [1, 2]
    parts = [shard(tasks, i, 3) for i in (1, 2, 3)]
    assert sorted(t.rel for p in parts for t in p) == sorted(t.rel for t in tasks)
    assert [t.rel for t in parts[1]] == [t.rel for t in shard(expand(NET, GRID + [("groups.places.capacity",
                                                                                    [100, 200, 300])], 2,
                                                                     sets=SHORT), 2, 3)]


def test_worlds_are_a_dimension_of_the_grid():
    worlds = [str(ROOT / "robots" / "worlds" / w) for w in ("arena_loop.yaml", "arena_square.yaml")]
    tasks = expand(NET, GRID, seeds=1, worlds=worlds, sets=SHORT)
    assert [t.rel for t in tasks] == [f"vigilance.tP_plus={v}/{w}/seed_1" for v in (0.9, 0.95)
                                      for w in ("arena_loop", "arena_square")]
    assert tasks[1].sets[-1] == f'devices.world.file="{worlds[1]}"' and tasks[1].world == worlds[1]
    assert tasks[0].digest != tasks[1].digest                    # another world, another network


def test_cluster_gives_the_local_numbers_and_a_rerun_runs_nothing(cluster, tmp_path, capsys):
    local, remote = tmp_path / "local", tmp_path / "remote"
    assert sweep(NET, GRID, local, seeds=2, sets=SHORT, workers=2, quiet=True) == 0
    assert sweep(NET, GRID, remote, seeds=2, sets=SHORT, scheduler=cluster.address, quiet=True) == 0
    assert numbers(local) == numbers(remote)
    data = json.loads((remote / "results.json").read_text())
    assert len(data["timing"]["ran"]) == 4 and all(t["status"] == "ok" for t in data["tasks"])
    assert {json.dumps(p["point"]) for p in data["points"]} == {'{"groups.vigilance.tP_plus": 0.9}',
                                                                '{"groups.vigilance.tP_plus": 0.95}'}
    e_t = data["points"][0]["metrics"]["e_t"]
    assert e_t["min"] <= e_t["mean"] <= e_t["max"] and set(e_t["per_seed"]) == {"1", "2"}
    run = remote / "vigilance.tP_plus=0.9" / "seed_2"   # an ordinary run directory, from the workers' bytes
    assert json.loads((run / "metrics.json").read_text())["seed"] == 2
    assert "tP_plus: 0.9" in (run / "network.yaml").read_text()
    assert (remote / "fig_vigilance.tP_plus.png").stat().st_size > 0
    assert "| 0.9 |" in (remote / "results.md").read_text()
    assert sweep(NET, GRID, remote, seeds=2, sets=SHORT, scheduler=cluster.address, quiet=True) == 0
    assert json.loads((remote / "results.json").read_text())["timing"]["ran"] == []
    assert numbers(remote) == numbers(local)
    shared = tmp_path / "shared"                  # the workers write the run directories themselves
    assert sweep(NET, GRID, shared, seeds=2, sets=SHORT, scheduler=cluster.address, shared=True, quiet=True) == 0
    assert numbers(shared) == numbers(local) and not (shared / ".partial").exists()


def test_basin_in_chunks_gives_the_whole_grids_attractors(cluster, tmp_path):
    from neurosim.analysis.basin import basin_analysis
    from neurosim.network import load_network
    from neurosim.sweep.chunks import chunked

    out = tmp_path / "one"
    assert sweep(NET, [], out, sets=SHORT, scheduler=cluster.address, quiet=True) == 0
    run = out / "run" / "seed_1"
    spec = load_network(run / "network.yaml")
    kw = dict(grid=4, headings=2, steps=200)
    whole = basin_analysis(spec, run / "weights.npz", **kw)
    parts = basin_analysis(spec, run / "weights.npz", **kw, run_starts=chunked(
        str(run / "network.yaml"), [], str(run / "weights.npz"), 5, scheduler=cluster.address, quiet=True))
    assert whole["starts"] == 32                         # 7 chunks, the last of 2 starts
    for k in ("counts", "n_attractors", "n_parasitic", "attractors", "basin_fraction"):
        assert parts[k] == whole[k], k
    # each chunk runs its own unsettled starts on: the same windows as the whole grid's run-on
    whole = basin_analysis(spec, run / "weights.npz", **kw, extend=2)
    parts = basin_analysis(spec, run / "weights.npz", **kw, extend=2, run_starts=chunked(
        str(run / "network.yaml"), [], str(run / "weights.npz"), 5, scheduler=cluster.address, quiet=True))
    for k in ("counts", "n_attractors", "n_parasitic", "attractors", "basin_fraction"):
        assert parts[k] == whole[k], k


def test_a_killed_worker_task_is_run_elsewhere_once(cluster, tmp_path):
    from dask.distributed import Client

    doomed = cluster.add_worker("doomed")
    cluster.wait_workers(3)
    out, grid = tmp_path / "kill", [("groups.vigilance.tP_plus", [0.9, 0.92, 0.95])]
    sets = [phases(1500, 300)]                      # ~1 s a run: the worker dies in the middle of one
    codes = []
    thread = threading.Thread(target=lambda: codes.append(
        sweep(NET, grid, out, seeds=2, sets=sets, scheduler=cluster.address, quiet=True)))
    with Client(cluster.address, timeout="10s") as c:
        addr = next(a for a, w in c.scheduler_info()["workers"].items() if w["name"] == "doomed")
        thread.start()
        key = wait_for(lambda: c.processing([addr]).get(addr), 60, "a task on the doomed worker")[0]
        doomed.kill()
        doomed.wait(timeout=10)
    thread.join(timeout=120)
    assert not thread.is_alive() and codes == [0]
    data = json.loads((out / "results.json").read_text())
    rels = [t["rel"] for t in data["tasks"]]
    assert len(rels) == 6 and sorted(data["timing"]["ran"]) == sorted(rels)        # each once
    assert all(t["status"] == "ok" for t in data["tasks"])
    assert any(key.endswith(r) for r in rels)          # the killed task was among them, and finished
    assert len(list(out.glob("*/seed_*/task.json"))) == 6


def test_an_interrupted_sweep_resumes_with_the_missing_tasks(cluster, tmp_path):
    # 10 tasks of ~1 s on 2 workers: after the first finishes, ~4 s of work are left for the
    # interrupt to land in, even when the suite's other processes slow this one down (with 6
    # tasks a loaded machine once finished them all before the SIGINT was handled)
    out, sets, seeds = tmp_path / "resume", [phases(1000, 200)], 5
    args = [sys.executable, "-m", "neurosim.cli", "sweep", str(NET), "--grid", "groups.vigilance.tP_plus=0.9,0.95",
            "--seeds", str(seeds), "--set", sets[0], "--scheduler", cluster.address, "--quiet", "--out", str(out)]
    proc = subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: list(out.glob("*/seed_*/task.json")), 60, "a first finished task")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "the same command runs the others" in err
    first = {str(p.parent.relative_to(out)): p.stat().st_mtime_ns for p in out.glob("*/seed_*/task.json")}
    assert 1 <= len(first) < 2 * seeds
    assert sweep(NET, GRID, out, seeds=seeds, sets=sets, scheduler=cluster.address, quiet=True) == 0
    data = json.loads((out / "results.json").read_text())
    assert sorted(data["timing"]["ran"]) == sorted(set(t["rel"] for t in data["tasks"]) - set(first))
    assert data["timing"]["skipped"] == len(first)
    assert {r: (out / r / "task.json").stat().st_mtime_ns for r in first} == first   # not rewritten
    assert all(t["status"] == "ok" for t in data["tasks"])


def test_a_damaged_task_is_run_again(tmp_path, capsys):
    out = tmp_path / "damaged"
    assert sweep(NET, GRID, out, seeds=2, sets=SHORT, workers=1, quiet=True) == 0
    cut, lost = out / "vigilance.tP_plus=0.9" / "seed_2", out / "vigilance.tP_plus=0.95" / "seed_1"
    (cut / "metrics.json").write_text((cut / "metrics.json").read_text()[:50])
    (lost / "record.npz").unlink()
    capsys.readouterr()
    assert sweep(NET, GRID, out, seeds=2, sets=SHORT, workers=1, quiet=True) == 0
    err = capsys.readouterr().err
    assert f"note: {cut}: metrics.json is missing or unreadable; the task is run again" in err
    assert f"note: {lost}: record.npz is missing or unreadable; the task is run again" in err
    timing = json.loads((out / "results.json").read_text())["timing"]
    assert sorted(timing["ran"]) == sorted(str(p.relative_to(out)) for p in (cut, lost)) and timing["skipped"] == 2
    assert json.loads((cut / "metrics.json").read_text())["seed"] == 2 and (lost / "record.npz").is_file()


def test_local_workers_keep_glibcs_own_memory_thresholds(monkeypatch):
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers, which pins glibc's mmap
    # threshold at 128 KiB: a basin's large per-tick arrays then cost page faults and system time
    # (docs/performance.md). The local cluster leaves it unset; the one-BLAS-thread setting stays.
    from neurosim.sweep.cluster import client_for

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    with client_for(workers=1) as client:
        env = client.run(lambda: {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS")})
    (worker_env,) = env.values()
    assert worker_env == {"MALLOC_TRIM_THRESHOLD_": None, "OMP_NUM_THREADS": "1"}


def test_a_failed_task_is_replaced_but_files_that_are_not_a_runs_are_kept(tmp_path):
    from neurosim.errors import NetworkError
    from neurosim.sweep.rundir import commit, state
    from neurosim.sweep.tasks import Task

    task = Task(rel="run/seed_1", file=str(NET), sets=(), seed=1, laps=None, point=(), world=None,
                digest="abc", basin=None)
    folder = tmp_path / task.rel
    folder.mkdir(parents=True)
    (folder / "task.json").write_text(json.dumps({"digest": "abc", "ok": False}))
    (folder / "metrics.json").write_text("{}")
    assert state(tmp_path, task) == "failed"
    done = {"task.json": b'{"digest": "abc", "ok": true}', **WHOLE}
    assert commit(tmp_path, task, done)
    assert sorted(p.name for p in folder.iterdir()) == sorted(done) and state(tmp_path, task) == "done"
    # a failed run beside a file of the user's: refused before anything runs, the file kept
    (folder / "task.json").write_text(json.dumps({"digest": "abc", "ok": False}))
    (folder / "notes.txt").write_text("mine")
    with pytest.raises(NetworkError, match="notes.txt"):
        state(tmp_path, task)
    assert (folder / "notes.txt").read_text() == "mine"


def test_a_rank_by_no_task_can_report_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", str(NET), "--seeds", "1", "--rank-by", "banana", "--out", str(out), "--quiet",
                 "--set", SHORT[0]]) == 2
    assert "--rank-by: error: 'banana': no task would report this metric; the network's reports: capacity_reached_tick, places, " \
        "places_refused, teacher_active_fraction" in capsys.readouterr().err and not out.exists()


def test_every_metric_a_run_writes_is_known_to_the_rank_by_check(tmp_path):
    from neurosim.network import load_network
    from neurosim.runspec import METRIC_KEYS

    assert main(["run", str(NET), "--quiet", "--out", str(tmp_path / "r"), "--set", SHORT[0]]) == 0
    written = set(json.loads((tmp_path / "r" / "metrics.json").read_text()))
    reports = set(load_network(NET).run.report)
    assert written - reports <= METRIC_KEYS, written - reports - METRIC_KEYS


@pytest.mark.parametrize("make", ["fifo", "list"])
def test_a_task_json_that_is_not_a_record_is_refused_before_anything_runs(tmp_path, make):
    from neurosim.errors import NetworkError
    from neurosim.sweep.rundir import state
    from neurosim.sweep.tasks import Task

    task = Task(rel="run/seed_1", file=str(NET), sets=(), seed=1, laps=None, point=(), world=None, digest="abc")
    folder = tmp_path / task.rel
    folder.mkdir(parents=True)
    if make == "fifo":
        os.mkfifo(folder / "task.json")                     # reading it would wait for a writer
    else:
        (folder / "task.json").write_text("[]")
    with pytest.raises(NetworkError, match="is not a task's run directory"):
        state(tmp_path, task)


def test_a_task_whose_files_cannot_be_moved_into_place_is_an_error_not_a_silent_loss(tmp_path, monkeypatch):
    import errno

    from neurosim.errors import NetworkError
    from neurosim.sweep import rundir
    from neurosim.sweep.tasks import Task

    def cross_device(src, dst):
        raise OSError(errno.EXDEV, "Invalid cross-device link")

    task = Task(rel="run/seed_1", file=str(NET), sets=(), seed=1, laps=None, point=(), world=None, digest="abc")
    monkeypatch.setattr(rundir.os, "rename", cross_device)
    with pytest.raises(NetworkError, match="cannot move the task's files .* Invalid cross-device link"):
        rundir.commit(tmp_path, task, {"task.json": b"{}"})
    assert not (tmp_path / task.rel).exists() and not any((tmp_path / ".partial").iterdir())


def test_a_long_value_of_a_swept_key_makes_a_figure_without_a_warning(tmp_path):
    import warnings

    from neurosim.sweep.results import key_figure
    v = "x" * 300
    data = {"grid": {"description": [v, "y"]},
            "tasks": [{"world": None, "status": "ok", "point": {"description": x}, "metrics": {"e_t": 1.0}}
                      for x in (v, "y")]}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        key_figure(data, "description", "e_t", tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 0


def test_sweep_silences_the_resource_trackers_leaked_semaphore_warning(tmp_path, monkeypatch):
    """Ctrl-C leaves a worker's semaphore to the resource tracker, which warned about it at exit."""
    import neurosim.sweep
    from neurosim.cli import TRACKER_QUIET
    monkeypatch.setenv("PYTHONWARNINGS", "default")
    monkeypatch.setattr(neurosim.sweep, "sweep", lambda *a, **k: 0)
    assert main(["sweep", str(NET), "--grid", "seed=1", "--out", str(tmp_path)]) == 0
    assert os.environ["PYTHONWARNINGS"] == f"default,{TRACKER_QUIET}"
    leak = "import multiprocessing as mp, os; s = mp.get_context('spawn').Semaphore(); os._exit(0)"
    for env, leaked in ((ENV, True), ({**ENV, "PYTHONWARNINGS": os.environ["PYTHONWARNINGS"]}, False)):
        err = subprocess.run([sys.executable, "-c", leak], env=env, capture_output=True, text=True, timeout=60).stderr
        assert ("leaked semaphore" in err) == leaked, err


def test_a_task_json_with_a_key_given_twice_is_not_read(tmp_path):
    from neurosim.sweep.rundir import read_record

    (tmp_path / "task.json").write_text('{"ok": true, "digest": "x", "ok": false}')
    assert read_record(tmp_path) is None              # unreadable, as a cut or non-JSON file: run again
    (tmp_path / "task.json").write_text('{"ok": true, "digest": "x"}')
    assert read_record(tmp_path) == {"ok": True, "digest": "x"}


def test_a_run_made_with_other_laps_or_basin_settings_is_not_complete(tmp_path):
    """A task's laps and basin settings are part of what it is: a successful run made with other
    ones is refused (it would be reported with settings it was not made with), a failed one rerun."""
    from neurosim.errors import NetworkError
    from neurosim.sweep.rundir import state
    from neurosim.sweep.tasks import Task

    made = Task(rel="run/seed_1", file=str(NET), sets=(), seed=1, laps=0.2, point=(), world=None,
                digest="abc", basin=(2, 1, 50, 0))
    folder = tmp_path / made.rel
    folder.mkdir(parents=True)
    for name, data in {**WHOLE, "basin.json": b"{}"}.items():
        (folder / name).write_bytes(data)
    (folder / "task.json").write_text(json.dumps({**made.describe(), "ok": True}))
    assert state(tmp_path, made) == "done"
    for other, what in ((replace(made, laps=4.0), "laps 0.2, not 4.0"),
                        (replace(made, laps=None), "laps 0.2, not the network file's"),
                        (replace(made, basin=(5, 1, 100, 0)), "basin 2×1×50×0, not 5×1×100×0")):
        with pytest.raises(NetworkError, match="holds a run made with other settings") as info:
            state(tmp_path, other)
        assert what in str(info.value) and "or choose another --out" in str(info.value)
        assert other.key != made.key                     # another task on the cluster, too
    (folder / "task.json").write_text(json.dumps({**made.describe(), "ok": False}))
    assert state(tmp_path, replace(made, laps=4.0)) == "failed"       # nothing to lose: run again


def test_a_sweep_rerun_with_other_laps_exits_2_and_keeps_the_summary(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["sweep", str(NET), "--seeds", "1", "--set", SHORT[0], "--quiet", "--workers", "1", "--out", str(out)]
    assert main(args + ["--laps", "0.2"]) == 0
    before = (out / "results.json").read_text()
    capsys.readouterr()
    assert main(args + ["--laps", "3"]) == 2
    assert f"--out: error: {out / 'run' / 'seed_1'} holds a run made with other settings (laps 0.2, not 3.0)" \
        in capsys.readouterr().err
    assert (out / "results.json").read_text() == before


@pytest.mark.parametrize("other", ["experiment teachers", "old teachers", "not a summary"])
def test_a_sweep_refuses_an_out_holding_another_commands_results(tmp_path, capsys, other):
    out = tmp_path / "s"
    out.mkdir()
    data = {"experiment teachers": {"command": "experiment teachers", "strategies": {}, "runs": []},
            "old teachers": {"file": "x", "strategies": {}, "runs": []}, "not a summary": [1]}[other]
    (out / "results.json").write_text(json.dumps(data))
    assert main(["sweep", str(NET), "--seeds", "1", "--set", SHORT[0], "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--out: error: {out / 'results.json'} holds " in err and "choose another --out" in err
    assert json.loads((out / "results.json").read_text()) == data and sorted(os.listdir(out)) == ["results.json"]


@pytest.mark.parametrize("rel", ["/tmp/x/seed_1", "a/../../x"])
def test_a_run_directory_outside_out_is_refused(rel):
    with pytest.raises(NetworkError, match="would lie outside --out"):
        expand(NET, seeds=1, name=lambda point, world, seed: rel)


def test_a_resumed_sweep_with_another_grid_leaves_no_figure_of_the_old_one(tmp_path):
    from neurosim.sweep.results import write
    task = {"world": None, "status": "ok", "metrics": {"e_t": 1.0}}

    def data(key):
        point = {"world": None, "seeds": [1], "failed": [], "missing": [], "metrics": {"e_t": {"mean": 1.0, "std": 0}}}
        return {"file": "net.yaml", "grid": {key: [1, 2]}, "points": [{**point, "point": {key: v}} for v in (1, 2)],
                "tasks": [{**task, "point": {key: v}} for v in (1, 2)]}
    write(tmp_path, data("groups.pa.rate"), "e_t", False)
    (tmp_path / "fig_mine.png").write_bytes(b"the user's")
    assert (tmp_path / "fig_pa.rate.png").exists()
    write(tmp_path, data("groups.vigilance.tP_plus"), "e_t", False)
    assert (tmp_path / "fig_vigilance.tP_plus.png").exists() and not (tmp_path / "fig_pa.rate.png").exists()
    write(tmp_path, data("groups.inc/pa.rate"), "e_t", False)             # an included group's key
    assert (tmp_path / "fig_inc_pa.rate.png").exists() and not (tmp_path / "fig_vigilance.tP_plus.png").exists()
    write(tmp_path, data("groups.vigilance.tP_plus"), "places", False)      # a metric no run reports
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig_mine.png", "results.json", "results.md"]
