"""Signals and concurrent runs (neurosim/run.py, neurosim/rundir.py, docs/reliability.md).

A run stopped by SIGINT or SIGTERM at any moment — while Python starts, while the network is
built, while it ticks, while it saves — leaves a complete, loadable run directory or none; a
second signal during the save does not cut it; two runs into one directory: one is refused.
"""
from __future__ import annotations

import json
import os
import random
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim.errors import NetworkError
from neurosim.fileio import sha256
from neurosim.loader import load_network
from neurosim.run import Run

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "scripts" / "perac_2d.yaml"
REQUIRED = {"network.yaml", "metrics.json", "weights.npz", "record.npz", "inputs.json", "inputs"}


def assert_complete_or_absent(out: Path) -> str:
    """'absent', or the status of a complete run directory (every file there and readable)."""
    if not out.exists():
        return "absent"
    names = {p.name for p in out.iterdir()}
    assert REQUIRED <= names, f"incomplete run directory {out}: {sorted(names)}"
    assert not [n for n in names if ".tmp" in n], sorted(names)           # no temporary file left
    metrics = json.loads((out / "metrics.json").read_text())
    for name in ("weights.npz", "record.npz"):
        with np.load(out / name, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
        assert arrays
    assert len(arrays["t"]) == metrics["ticks"] or metrics["status"] != "finished"
    if metrics["ticks"] > 0:                                               # a route and poses: its figure
        assert "trajectory.png" in names
    for f in json.loads((out / "inputs.json").read_text())["world"]:
        assert sha256(out / f["copy"]) == f["sha256"]
    for p in out.rglob("*"):
        if p.is_file():
            assert stat.S_IMODE(p.stat().st_mode) == 0o644, p
    return metrics["status"]


def _default_signals():
    signal.signal(signal.SIGINT, signal.SIG_DFL)   # a background shell may have left SIGINT ignored


def _start(out: Path, steps: int = 300, preexec=_default_signals) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "neurosim.cli", "run", str(NET), "--steps", str(steps),
                             "--quiet", "--out", str(out)], cwd=out.parent, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=preexec)


MOMENTS = ("start", "ticking", "saving")


def signal_at(proc: subprocess.Popen, out: Path, moment: str, sig: int, twice: bool, rng: random.Random) -> None:
    """Send ``sig`` (twice: again 20 ms later) at a random point of ``moment``: while Python starts and
    the network is built (a delay after the start), while it ticks (a delay after network.yaml
    appears), or while it saves (as soon as weights.npz, the first file of the save, appears)."""
    deadline = time.monotonic() + 240
    if moment == "start":
        time.sleep(rng.uniform(0.0, 3.0))
    else:
        marker, delay = ("network.yaml", rng.uniform(0.0, 1.0)) if moment == "ticking" else ("weights.npz", 0.0)
        while not (out / marker).exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.002)
        time.sleep(delay)
    for _ in range(2 if twice else 1):
        if proc.poll() is None:
            proc.send_signal(sig)
        time.sleep(0.02)


def signal_runs(tmp_path: Path, n: int, seed: int, steps: int = 300) -> list[tuple]:
    """``n`` runs started together, each signalled at a random moment; (moment, signal, twice, exit, stderr, out)."""
    rng = random.Random(seed)
    plans = [(tmp_path / f"run{i}", MOMENTS[i % 3], rng.choice((signal.SIGINT, signal.SIGTERM)), rng.random() < 0.4)
             for i in range(n)]
    procs = [_start(out, steps) for out, *_ in plans]
    threads = [threading.Thread(target=signal_at, args=(proc, out, moment, sig, twice, random.Random(rng.random())))
               for proc, (out, moment, sig, twice) in zip(procs, plans)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    results = []
    for proc, (out, moment, sig, twice) in zip(procs, plans):
        _, err = proc.communicate(timeout=300)
        results.append((moment, sig, twice, proc.returncode, err, out))
    return results


def test_signals_at_random_moments_leave_a_complete_run_directory_or_none(tmp_path):
    """10 runs, SIGINT or SIGTERM (sometimes twice) while starting, ticking or saving."""
    statuses = []
    for moment, sig, twice, code, err, out in signal_runs(tmp_path, 10, seed=10):
        # before neurosim's code runs (Python's own start) a signal may kill it or print Python's traceback
        started = "Traceback" not in err or "neurosim" in err
        assert code in (0, 128 + signal.SIGINT, 128 + signal.SIGTERM, -signal.SIGINT, -signal.SIGTERM) or \
            not started, (moment, code, err)
        assert "Traceback" not in err or not started, err
        statuses.append((moment, assert_complete_or_absent(out)))
    saving = [st for m, st in statuses if m == "saving"]
    assert saving and all(st in ("finished", "interrupted") for st in saving)   # the save was never cut


def test_sigterm_is_handled_as_ctrl_c(tmp_path):
    out = tmp_path / "run"
    proc = _start(out, steps=100000)
    deadline = time.monotonic() + 120
    while not (out / "network.yaml").exists() and time.monotonic() < deadline:  # the run is ticking
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "interrupted at tick" in err and "Traceback" not in err
    assert assert_complete_or_absent(out) == "interrupted"


def _ignore_sighup():
    _default_signals()
    signal.signal(signal.SIGHUP, signal.SIG_IGN)           # as nohup leaves it


@pytest.mark.parametrize("nohup", [False, True])
def test_sighup_is_handled_as_ctrl_c_unless_ignored(tmp_path, nohup):
    """The terminal closed (SIGHUP): the run saves what it has and exits with 129; under nohup it goes on."""
    out = tmp_path / "run"
    proc = _start(out, steps=100000, preexec=_ignore_sighup if nohup else _default_signals)
    deadline = time.monotonic() + 120
    while not (out / "network.yaml").exists() and time.monotonic() < deadline:  # the run is ticking
        time.sleep(0.05)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == (0 if nohup else 128 + signal.SIGHUP), err
    assert "Traceback" not in err and ("interrupted at tick" in err) != nohup
    assert assert_complete_or_absent(out) == ("finished" if nohup else "interrupted")


def test_sigterm_ends_the_other_commands_with_143(tmp_path):
    """Commands other than `run` (here `basin`) stop on SIGTERM and SIGHUP as on Ctrl-C, with 128 + the signal."""
    Run(load_network(NET), out=tmp_path / "run", steps=5, quiet=True).execute()
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        proc = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "basin", str(tmp_path / "run"), "--steps",
                                 "1000000", "--out", str(tmp_path / "basin"), "--quiet"],
                                cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                preexec_fn=_default_signals)
        try:
            time.sleep(3.0)                      # into the ticks (a signal during the imports waits for them)
            proc.send_signal(sig)
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert proc.returncode == 128 + sig, err
        assert "interrupted" in err and "Traceback" not in err
        assert not (tmp_path / "basin" / "basin.json").exists()


def test_two_runs_into_one_directory_one_is_refused(tmp_path):
    out = tmp_path / "run"
    first = _start(out, steps=100000)
    deadline = time.monotonic() + 120
    while not (out / "network.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    second = _start(out, steps=10)
    _, err = second.communicate(timeout=120)
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=120)
    assert second.returncode == 2
    assert f"--out: error: the run directory {out} is in use by another run" in err
    assert assert_complete_or_absent(out) == "interrupted"
    assert json.loads((out / "metrics.json").read_text())["ticks"] > 10     # the first run's, not the second's


def test_an_analysis_of_a_run_under_way_is_refused_and_holds_off_a_run_into_it(tmp_path, capsys):
    """basin, field and replay of a directory a run is writing: refused (before: "not a run directory:
    weights.npz is missing", or the run analysed as one killed); run --force into a directory being
    analysed: refused (before: cleared under the analysis, which then wrote its results into the new run)."""
    import fcntl

    from neurosim.cli import main
    from neurosim.rundir import reading

    out = tmp_path / "run"
    Run(load_network(NET), out=out, steps=5, quiet=True).execute()
    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)              # as a run under way holds it
        for command in (["basin", str(out), "--grid", "2", "--headings", "1", "--steps", "2", "--quiet"],
                        ["field", str(out), "--ticks", "1"], ["replay", str(out), "--quiet"]):
            assert main(command) == 2
            assert f"{out}: error: a run is under way in this directory" in capsys.readouterr().err
    finally:
        os.close(fd)
    with reading(out):                                              # as basin holds it while it analyses
        assert main(["run", str(NET), "--steps", "3", "--quiet", "--force", "--out", str(out)]) == 2
    assert f"the run directory {out} is in use by another run or an analysis of it" in capsys.readouterr().err
    assert json.loads((out / "metrics.json").read_text())["ticks"] == 5          # the first run, untouched
    assert main(["run", str(NET), "--steps", "3", "--quiet", "--force", "--out", str(out)]) == 0   # once it ends


# -- in-process: the save itself -----------------------------------------------------------------
def test_a_signal_during_the_save_does_not_cut_it(tmp_path, monkeypatch):
    """SIGINT then SIGTERM arrive while weights.npz is written: the save goes on to metrics.json."""
    from neurosim import engine as engine_module

    real = engine_module.Engine.save

    def save_and_signal(self, path):
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        return real(self, path)

    monkeypatch.setattr(engine_module.Engine, "save", save_and_signal)
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    run = Run(load_network(NET), out=tmp_path / "run", steps=20, quiet=True)
    run.execute()
    assert run.status == "finished" and run.signum == signal.SIGINT
    assert assert_complete_or_absent(tmp_path / "run") == "finished"
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before   # restored after


def test_a_finished_directory_is_refused_unless_force(tmp_path):
    out = tmp_path / "run"
    Run(load_network(NET), out=out, steps=5, quiet=True).execute()
    with pytest.raises(NetworkError, match="already holds a run; .*--force"):
        Run(load_network(NET), out=out, steps=5, quiet=True).execute()
    # what an earlier run of another network, a replay, an analysis and a write cut by SIGKILL leave
    (out / "panorama.png").write_bytes(b"png")
    (out / ".metrics.json.k2x_9q1a.tmp.json").write_text("{")
    (out / "basin.json").write_text("{}")
    Run(load_network(NET), out=out / "replay", steps=3, quiet=True).execute()
    Run(load_network(NET), out=out, steps=7, quiet=True, force=True).execute()
    assert sorted(p.name for p in out.iterdir()) == sorted(REQUIRED | {"trajectory.png"})
    assert json.loads((out / "metrics.json").read_text())["ticks"] == 7


def test_force_never_deletes_what_is_not_a_run(tmp_path):
    """A folder of the user's, a run with the user's files beside it, links: refused, nothing deleted."""
    notes = tmp_path / "notes"
    (notes / ".git").mkdir(parents=True)
    (notes / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    (notes / "notes.txt").write_text("mine")
    (notes / "network.yaml").write_text("name: mine\n")                  # a network file, not a run's
    for force in (False, True):
        with pytest.raises(NetworkError, match=r"holds files that are not a neurosim run \(\.git, network\.yaml, "
                                               r"notes\.txt\)"):
            Run(load_network(NET), out=notes, steps=3, quiet=True, force=force).execute()
    assert (notes / "notes.txt").read_text() == "mine" and (notes / ".git" / "HEAD").exists()

    out, victim = tmp_path / "run", tmp_path / "victim"
    Run(load_network(NET), out=out, steps=3, quiet=True).execute()
    victim.mkdir()
    (victim / "thesis.tex").write_text("\\documentclass{article}")
    (out / "thesis.tex").write_text("mine")
    (out / "inputs" / "world" / "notes.txt").write_text("mine")          # beside the run's own copies
    (out / "replay").symlink_to(victim)
    for force in (False, True):
        with pytest.raises(NetworkError, match=r"holds an earlier run and files that are not its own "
                                               r"\(inputs/world/notes\.txt, replay, thesis\.tex\)"):
            Run(load_network(NET), out=out, steps=3, quiet=True, force=force).execute()
    assert (victim / "thesis.tex").exists() and (out / "thesis.tex").exists()
    assert (out / "inputs" / "world" / "notes.txt").exists() and (out / "metrics.json").exists()
    link = tmp_path / "link"
    (out / "replay").unlink()
    (out / "thesis.tex").unlink()
    (out / "inputs" / "world" / "notes.txt").unlink()
    link.symlink_to(out)
    with pytest.raises(NetworkError, match="is a symbolic link; --force does not clear through one"):
        Run(load_network(NET), out=link, steps=3, quiet=True, force=True).execute()
    assert (out / "metrics.json").exists()


def test_runs_one_after_another_close_their_devices(tmp_path, monkeypatch):
    from neurosim.devices.arena2d import Arena2D

    closed = []
    monkeypatch.setattr(Arena2D, "close", lambda self: closed.append(self.name))
    for i in range(3):
        Run(load_network(NET), out=tmp_path / f"run{i}", steps=3, quiet=True).execute()
    assert closed == ["world"] * 3
