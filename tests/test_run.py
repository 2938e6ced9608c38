"""Runs (neurosim.run): the run directory, phases, --load/--set/--seed, and what an interrupted run
keeps. Driven through ``neurosim.cli.main`` in-process, as a user runs them.
"""
from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import yaml

from tests.conftest import NET, WKEY, load_npz


# -- run ------------------------------------------------------------------------------------------
def test_run_writes_the_run_directory(cli, write, tmp_path):
    net = write(NET)
    out = tmp_path / "run"
    status, stdout, err = cli("run", net, "--out", out, "--quiet")
    assert status == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "network.yaml", "record.npz", "weights.npz"]
    assert "small: 7 ticks" in stdout and "ticks/s" in stdout and str(out) in stdout

    # network.yaml: a hash line, then the resolved file, whose sha256 the line gives
    first, rest = (out / "network.yaml").read_text().split("\n", 1)
    digest = hashlib.sha256(rest.encode()).hexdigest()[:16]
    assert first == f"# resolved network file; sha256[:16] = {digest}"
    assert yaml.safe_load(rest)["groups"]["b"] == {"type": "neurons", "size": 2}

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "finished" and metrics["ticks"] == 7
    assert metrics["wall_s"] >= 0 and metrics["ticks_per_s"] > 0
    assert metrics["hash"] == digest and metrics["seed"] == 3

    rec = load_npz(out / "record.npz")
    assert set(rec) == {"b.out", "noise.out", "t"}
    assert rec["b.out"].shape == (7, 1, 2) and rec["noise.out"].shape == (7, 1, 2)
    assert rec["t"].tolist() == [0.5 * k for k in range(1, 8)]          # tick times, dt = 0.5
    # b = a + noise @ W.T each tick, with the W that was saved (the link is not learnable: it stays)
    w = load_npz(out / "weights.npz")
    W = w["link:noise.out->b.input"]
    assert np.allclose(rec["b.out"][:, 0], [1.0, 2.0] + rec["noise.out"][:, 0] @ W.T)
    # the learner learned on each of the 7 ticks: +1 per tick
    assert np.array_equal(w[WKEY], np.full((3, 2), 7.0)) and w["group:l:count"].tolist() == [7]
    assert str(w["meta:network"]) == "small"


def test_run_with_steps_and_default_directory(cli, write, tmp_path, monkeypatch):
    net = write(NET)
    monkeypatch.chdir(tmp_path)
    status, _, err = cli("run", net, "--steps", 3, "--quiet")
    assert status == 0, err
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert run_dir.name.startswith("small-")
    assert json.loads((run_dir / "metrics.json").read_text())["ticks"] == 3
    assert load_npz(run_dir / "record.npz")["b.out"].shape == (3, 1, 2)


def test_out_that_is_a_file(cli, write, tmp_path):
    (tmp_path / "taken").write_text("")
    status, _, err = cli("run", write(NET), "--out", tmp_path / "taken", "--quiet")
    assert status == 2 and err.startswith(f"--out: error: cannot create the run directory {tmp_path / 'taken'}")


def test_run_in_phases(cli, write, tmp_path):
    net = write(NET.replace("run: {steps: 7}\n", """run:
  phases:
    - {name: train, steps: 3}
    - {name: test, steps: 2, learning: false, set: {b: {bias: 5}}}
"""))
    status, _, err = cli("run", net, "--out", tmp_path / "run", "--quiet")
    assert status == 0, err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["ticks"] == 5
    assert [(p["name"], p["ticks"], p["learning"]) for p in metrics["phases"]] == [("train", 3, True),
                                                                                  ("test", 2, False)]
    assert load_npz(tmp_path / "run" / "weights.npz")["group:l:count"].tolist() == [3]   # learnt in train only
    rec = load_npz(tmp_path / "run" / "record.npz")
    b_minus_noise = rec["b.out"][:, 0] - rec["noise.out"][:, 0] @ load_npz(
        tmp_path / "run" / "weights.npz")["link:noise.out->b.input"].T
    assert np.allclose(b_minus_noise, [[1, 2]] * 3 + [[6, 7]] * 2)                      # bias 5 in test
    # --steps caps the total over the phases
    assert cli("run", net, "--out", tmp_path / "capped", "--quiet", "--steps", 4)[0] == 0
    assert json.loads((tmp_path / "capped" / "metrics.json").read_text())["ticks"] == 4


def test_a_phase_with_quiet_goes_on_until_the_output_has_been_off(cli, write, tmp_path):
    # `tr` is 1 on ticks 2, 3, 4 only (a pulse). The train phase's 3 steps end after tick 2, when tr
    # has just come on: with quiet_ticks 2 it goes on through ticks 3, 4 (on) and 5, 6 (off, off)
    # and ends after tick 6: 7 ticks. Without `quiet` it would stop after 3.
    net = write(NET.replace("run: {steps: 7}\n", """run:
  phases:
    - {name: train, steps: 3, max_steps: 20, quiet: tr, quiet_ticks: 2}
    - {name: test, steps: 2, learning: false}
""").replace("groups:\n", "groups:\n  tr: {type: signal, waveform: pulse, start: 2, duration: 3, size: 1}\n")
            .replace("record: [b, noise.out]", "record: [b, tr]"))
    status, _, err = cli("run", net, "--out", tmp_path / "run", "--quiet")
    assert status == 0, err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert [(p["name"], p["ticks"]) for p in metrics["phases"]] == [("train", 7), ("test", 2)]
    rec = load_npz(tmp_path / "run" / "record.npz")
    assert rec["tr.out"][:, 0, 0].tolist() == [0, 0, 1, 1, 1, 0, 0, 0, 0]
    # already quiet long enough when the steps are done: the phase ends on time
    plain = write(NET.replace("run: {steps: 7}\n", """run:
  phases:
    - {name: train, steps: 2, max_steps: 20, quiet: tr, quiet_ticks: 2}
""").replace("groups:\n", "groups:\n  tr: {type: signal, waveform: pulse, start: 2, duration: 3, size: 1}\n"))
    assert cli("run", plain, "--out", tmp_path / "plain", "--quiet")[0] == 0
    assert json.loads((tmp_path / "plain" / "metrics.json").read_text())["ticks"] == 2
    # max_steps caps it, and a quiet output that does not exist is refused before any tick
    capped = write(NET.replace("run: {steps: 7}\n", """run:
  phases:
    - {name: train, steps: 3, max_steps: 4, quiet: tr, quiet_ticks: 2}
""").replace("groups:\n", "groups:\n  tr: {type: signal, waveform: pulse, start: 2, duration: 3, size: 1}\n"))
    assert cli("run", capped, "--out", tmp_path / "capped", "--quiet")[0] == 0
    assert json.loads((tmp_path / "capped" / "metrics.json").read_text())["ticks"] == 4
    wrong = write(NET.replace("run: {steps: 7}\n", """run:
  phases:
    - {name: train, steps: 3, quiet: nosuch.active}
"""))
    status, _, err = cli("run", wrong, "--out", tmp_path / "wrong", "--quiet")
    assert status != 0 and "nosuch" in err and not (tmp_path / "wrong" / "metrics.json").exists()


def test_progress_bar_shows_ticks_per_second(cli, write, tmp_path):
    status, _, err = cli("run", write(NET), "--out", tmp_path / "r", "--steps", 5)
    assert status == 0
    assert "tick/s" in err and "5/5" in err
    status, _, err = cli("run", write(NET), "--out", tmp_path / "q", "--steps", 5, "--quiet")
    assert status == 0 and err == ""


def test_the_resolved_file_runs_on_its_own(cli, write, tmp_path):
    write("""
    groups:
      x: {type: constant, value: [4, 5]}
    links:
      - {from: x, to: b}
    """, "frag.yaml")
    net = write(NET + "include: [{file: frag.yaml, prefix: f}]\n")
    assert cli("run", net, "--out", tmp_path / "one", "--quiet", "--set", "groups.b.transfer=relu")[0] == 0
    resolved = tmp_path / "one" / "network.yaml"
    text = resolved.read_text()
    assert "include" not in text and "f/x" in text and "relu" in text
    assert cli("run", resolved, "--out", tmp_path / "two", "--quiet")[0] == 0
    one, two = load_npz(tmp_path / "one" / "record.npz"), load_npz(tmp_path / "two" / "record.npz")
    assert np.array_equal(one["b.out"], two["b.out"])
    assert (tmp_path / "two" / "network.yaml").read_text() == text     # same file, same hash


def test_load_continues_from_saved_weights(cli, write, tmp_path):
    net = write(NET)
    assert cli("run", net, "--out", tmp_path / "first", "--quiet")[0] == 0
    status, _, err = cli("run", net, "--out", tmp_path / "second", "--quiet", "--steps", 3,
                         "--load", tmp_path / "first" / "weights.npz")
    assert status == 0, err
    w = load_npz(tmp_path / "second" / "weights.npz")
    assert np.array_equal(w[WKEY], np.full((3, 2), 10.0))       # 7 from the first run + 3
    assert w["group:l:count"].tolist() == [10]
    first = load_npz(tmp_path / "first" / "weights.npz")
    assert np.array_equal(w["link:noise.out->b.input"], first["link:noise.out->b.input"])
    # the run says what it started from: the weights' path and SHA-256
    start = tmp_path / "first" / "weights.npz"
    assert json.loads((tmp_path / "second" / "metrics.json").read_text())["loaded"] == {
        "path": str(start.resolve()), "sha256": hashlib.sha256(start.read_bytes()).hexdigest()}
    assert "loaded" not in json.loads((tmp_path / "first" / "metrics.json").read_text())


def test_load_of_weights_that_do_not_fit(cli, write, tmp_path):
    assert cli("run", write(NET), "--out", tmp_path / "first", "--quiet")[0] == 0
    other = write(NET.replace("size: 3", "size: 4"), "other.yaml")
    weights = tmp_path / "first" / "weights.npz"
    status, out, err = cli("run", other, "--out", tmp_path / "second", "--quiet", "--load", weights)
    assert status == 2
    assert err.startswith(f"{weights}: error: '{WKEY}': weights do not fit this network")
    assert "expected (4, 2)" in err


def test_set_changes_the_run(cli, write, tmp_path):
    net = write(NET)
    assert cli("run", net, "--out", tmp_path / "plain", "--quiet")[0] == 0
    assert cli("run", net, "--out", tmp_path / "set", "--quiet", "--set", "groups.b.bias=10",
               "--set", "record=[b]", "--set", "run.steps=4")[0] == 0
    plain, changed = load_npz(tmp_path / "plain" / "record.npz"), load_npz(tmp_path / "set" / "record.npz")
    assert set(changed) == {"b.out", "t"} and changed["b.out"].shape == (4, 1, 2)
    assert np.allclose(changed["b.out"], plain["b.out"][:4] + 10.0)
    assert "bias: 10" in (tmp_path / "set" / "network.yaml").read_text()


def test_seed_changes_results_and_same_seed_repeats(cli, write, tmp_path):
    net = write(NET)
    for name, seed in (("s1", 11), ("s1b", 11), ("s2", 12)):
        assert cli("run", net, "--out", tmp_path / name, "--quiet", "--seed", seed)[0] == 0
    r1, r1b, r2 = (load_npz(tmp_path / n / "record.npz") for n in ("s1", "s1b", "s2"))
    for key in ("b.out", "noise.out", "t"):
        assert np.array_equal(r1[key], r1b[key])               # bit-identical
    assert not np.allclose(r1["noise.out"], r2["noise.out"])
    assert json.loads((tmp_path / "s2" / "metrics.json").read_text())["seed"] == 12
    assert (tmp_path / "s1" / "record.npz").read_bytes() == (tmp_path / "s1b" / "record.npz").read_bytes()


def test_seed_is_written_in_the_resolved_file(cli, write, tmp_path):
    # the run directory's network.yaml reruns the seeded run, not the file's own seed (3)
    assert cli("run", write(NET), "--out", tmp_path / "one", "--quiet", "--seed", 12)[0] == 0
    resolved = tmp_path / "one" / "network.yaml"
    assert yaml.safe_load(resolved.read_text())["seed"] == 12
    assert cli("run", resolved, "--out", tmp_path / "two", "--quiet")[0] == 0
    assert json.loads((tmp_path / "two" / "metrics.json").read_text())["seed"] == 12
    one, two = load_npz(tmp_path / "one" / "record.npz"), load_npz(tmp_path / "two" / "record.npz")
    assert np.array_equal(one["noise.out"], two["noise.out"])


def test_interrupted_run_saves_what_it_has(cli, write, tmp_path):
    # a group that raises KeyboardInterrupt in its 5th update, as Ctrl-C would
    net = write(NET.replace("groups:\n", "groups:\n  stop: {type: tst_interrupt, at: 5}\n"))
    out = tmp_path / "run"
    status, _, err = cli("run", net, "--out", out, "--quiet")
    assert status == 130
    assert f"saved weights, record and metrics in {out}" in err and "interrupted at tick 4" in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and metrics["ticks"] == 4
    rec = load_npz(out / "record.npz")
    assert rec["b.out"].shape == (4, 1, 2) and rec["t"].tolist() == [0.5, 1.0, 1.5, 2.0]
    assert load_npz(out / "weights.npz")["group:l:count"].tolist() == [4]


def test_a_run_that_fails_mid_way_says_where_it_saved(capsys, write, tmp_path):
    # a group whose 5th update raises (a bug): one line saying what was saved, then the error
    from neurosim.cli import main

    net = write(NET.replace("groups:\n", "groups:\n  stop: {type: tst_interrupt, at: 5, bug: true}\n"))
    out = tmp_path / "run"
    with pytest.raises(ZeroDivisionError, match="a bug in update"):
        main(["run", str(net), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert f"failed at tick 4: saved weights, record and metrics in {out} (status: failed)" in err, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["ticks"] == 4
    assert load_npz(out / "record.npz")["b.out"].shape == (4, 1, 2)


def test_interrupt_between_two_recorded_outputs_keeps_the_record_consistent(load, tmp_path):
    from neurosim.run import Run

    run = Run(load(NET), out=tmp_path / "run", quiet=True)
    output, calls = run.engine.output, []

    def output_then_interrupt(ref):        # Ctrl-C after tick 3, between 'b.out' and 'noise.out'
        calls.append(ref)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return output(ref)

    run.engine.output = output_then_interrupt
    with pytest.raises(KeyboardInterrupt):
        run.execute()
    rec = load_npz(tmp_path / "run" / "record.npz")
    assert rec["b.out"].shape == rec["noise.out"].shape == (2, 1, 2)   # the two complete ticks
    assert rec["t"].tolist() == [0.5, 1.0]
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "interrupted"


def test_laps_are_never_minus_zero():
    from neurosim.run import _round_laps

    assert str(_round_laps(-1e-9)) == "0.0" and _round_laps(2.0004) == 2.0 and _round_laps(-0.25) == -0.25



@pytest.mark.parametrize("snapshot, key", [
    ({"image": "places.count"}, "run.snapshot.image"),
    ({"image": "percepts.where", "points": "vigilance"}, "run.snapshot.points"),
])
def test_a_snapshot_that_is_not_an_image_is_refused_before_the_first_tick(tmp_path, capsys, snapshot, key):
    from pathlib import Path

    from neurosim.cli import main

    net = Path(__file__).resolve().parents[1] / "scripts" / "perac_2d.yaml"
    for cmd in (["check", str(net)], ["run", str(net), "--steps", "3", "--out", str(tmp_path / "r"), "--quiet"]):
        assert main([*cmd, "--set", f"run.snapshot={json.dumps(snapshot)}"]) == 2
        assert f"error: '{key}'" in capsys.readouterr().err
    assert not (tmp_path / "r" / "metrics.json").exists()


# -- what a run refuses or reports about its own arrays ----------------------------------------------
BIG_RECORD = """
name: bigrec
groups:
  big: {type: noise, size: 100}
record: [big]
run: {steps: 2000}
"""


def test_a_record_over_the_memory_limit_is_refused_before_anything_runs(cli, write, tmp_path, monkeypatch):
    # 2,000 ticks x 100 floats = 1.6 MB of record, over a limit of 1 MB
    monkeypatch.setenv("NEUROSIM_MAX_MEMORY", "1M")
    status, _, err = cli("run", write(BIG_RECORD), "--out", tmp_path / "run", "--quiet")
    assert status == 2 and "net.yaml:4:10: error: 'record': recording 1 outputs for 2,000 ticks (800 B a tick) " \
                           "would take 1.5 MB, more than the limit of 1.0 MB" in err, err
    assert not (tmp_path / "run").exists()
    assert cli("run", write(BIG_RECORD), "--steps", "1000", "--out", tmp_path / "run", "--quiet")[0] == 0  # 0.8 MB


def test_a_record_that_cannot_be_stacked_still_leaves_weights_and_metrics(load, tmp_path, monkeypatch, capsys):
    from neurosim import run as run_module
    from neurosim.run import Run

    run = Run(load(NET), out=tmp_path / "run", quiet=True)

    def no_memory(arrays):
        raise MemoryError
    monkeypatch.setattr(run_module.np, "stack", no_memory)
    metrics = run.execute()
    assert metrics["record_error"].startswith("record.npz not written: its ") and metrics["status"] == "finished"
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["record_error"] == metrics["record_error"]
    assert (tmp_path / "run" / "weights.npz").exists() and not (tmp_path / "run" / "record.npz").exists()
    assert "warning: record.npz not written" in capsys.readouterr().err


def test_a_file_the_disk_has_no_room_for_leaves_the_others_and_says_so(cli, write, tmp_path, monkeypatch):
    """A full disk when weights.npz is written: record.npz and metrics.json (``unsaved``) are still
    written, and the command says so with status 1 (before, the run's record and metrics were lost)."""
    import errno

    from neurosim import engine as engine_module

    def full(self, path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))
    monkeypatch.setattr(engine_module.Engine, "save", full)
    out = tmp_path / "run"
    status, _, err = cli("run", write(NET), "--out", out, "--quiet")
    assert status == 1 and "warning: weights.npz not written (No space left on device); the rest of the run is " \
                            f"saved in {out}" in err and f"error: [Errno 28] No space left on device: '{out}" in err, err
    assert "Traceback" not in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["unsaved"] == {"weights.npz": "No space left on device"} and metrics["ticks"] == 7
    assert (out / "record.npz").exists() and not (out / "weights.npz").exists()


def test_a_stderr_that_breaks_does_not_keep_the_run_from_being_saved(load, tmp_path, monkeypatch):
    """`neurosim run ... 2>&1 | head -1`: the progress bar's last write fails (before: the save was
    skipped, leaving network.yaml alone)."""
    import io
    import sys

    from neurosim.run import Run

    class Broken(io.StringIO):                    # the first write (the bar's first line) goes through
        def write(self, text):
            if self.tell():
                raise BrokenPipeError(32, "Broken pipe")
            return super().write(text)
    monkeypatch.setattr(sys, "stderr", Broken())
    metrics = Run(load(NET), out=tmp_path / "run", quiet=False).execute()
    assert metrics["status"] == "finished" and metrics["ticks"] == 7
    assert json.loads((tmp_path / "run" / "metrics.json").read_text()) == metrics


DIVERGING = """
name: diverge
groups:
  a: {type: constant, value: [1.0, 2.0]}
  t: {type: constant, value: [5.0, 5.0, 5.0]}
  assoc: {type: lms, size: 3, rate: 1.0e6}
links:
  - {from: a, to: assoc, kind: one_to_all, learn: true, init: zeros}
  - {from: t, to: assoc, port: desired}
record: [assoc]
run: {steps: 50}
"""


def test_a_diverging_run_says_which_arrays_went_non_finite(cli, write, tmp_path):
    # LMS at rate 1e6: W grows by a factor ~5e6 a tick and overflows to inf, then NaN
    with np.errstate(all="ignore"):
        status, _, err = cli("run", write(DIVERGING), "--out", tmp_path / "run", "--quiet")
    assert status == 0 and "warning: the run diverged: link:a.out->assoc.input hold NaN or infinite values" in err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["non_finite"] == ["link:a.out->assoc.input"]
    # the first recorded tick with a NaN or an infinity: the record says the same
    tick = metrics["non_finite_from"]["assoc.out"]
    rec = load_npz(tmp_path / "run" / "record.npz")["assoc.out"]
    assert np.isfinite(rec[:tick]).all() and not np.isfinite(rec[tick]).all() and 0 < tick < 50
    assert f"(recorded: assoc.out from tick {tick})" in err
    # a run that stays finite says nothing
    assert cli("run", write(DIVERGING.replace("1.0e6", "0.1")), "--out", tmp_path / "ok", "--quiet")[0] == 0
    assert "non_finite" not in json.loads((tmp_path / "ok" / "metrics.json").read_text())


def test_a_diverging_run_stops_at_the_next_check_and_saves_what_it_gathered(cli, write, tmp_path):
    from neurosim.run import FINITE_EVERY
    with np.errstate(all="ignore"):
        status, _, err = cli("run", write(DIVERGING.replace("steps: 50", "steps: 100000")), "--out",
                             tmp_path / "run", "--quiet")
    assert status == 3 and "the run diverged by tick 100: link:a.out->assoc.input, assoc.out hold NaN" in err
    assert f"stopped there; saved weights, record and metrics in {tmp_path / 'run'}" in err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and metrics["ticks"] == FINITE_EVERY == 100
    assert metrics["stop_reason"] == "diverged: link:a.out->assoc.input, assoc.out"
    assert load_npz(tmp_path / "run" / "record.npz")["assoc.out"].shape == (100, 1, 3)


def test_a_group_that_writes_another_shape_than_it_declared_stops_the_run(cli, write, tmp_path, monkeypatch):
    # the engine's own types write what they declare; a (plugin's) type that does not is named after tick 1
    from neurosim.groups.core import Constant

    def update(self, x):
        self.out["out"] = np.zeros((self.batch, 7))             # declared (2,)
    monkeypatch.setattr(Constant, "update", update)
    net = write("name: shapes\ngroups:\n  a: {type: constant, value: [1, 2]}\nrecord: [a]\nrun: {steps: 5}\n")
    status, _, err = cli("run", net, "--out", tmp_path / "run", "--quiet")
    assert status == 2 and "error: 'a': group 'a' (constant) wrote its output 'out' with shape (1, 7), not the (1, 2)" \
                           in err, err
    assert "failed at tick 1: saved weights, record and metrics" in err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["stop_reason"].startswith("NetworkError: ") \
        and "wrote its output 'out' with shape (1, 7)" in metrics["stop_reason"]


def test_a_realtime_run_with_a_long_dt_sleeps_in_slices_and_stops_within_one(load, tmp_path, monkeypatch):
    import neurosim.run as run_module
    from neurosim.run import Run

    run = Run(load(NET, ["dt=1000"]), out=tmp_path / "run", quiet=True, realtime=True)
    slices = []

    def sleep(s):                          # a Ctrl-C comes during the first tick's sleep
        slices.append(s)
        run._stop = True
        assert len(slices) < 50, "the tick's sleep goes on after a stop"

    monkeypatch.setattr(run_module.time, "sleep", sleep)
    with pytest.raises(KeyboardInterrupt):
        run.execute()
    assert len(slices) == 1 and slices[0] <= 0.1
