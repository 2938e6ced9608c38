"""Recording a device's sensor streams (``--record-sensors``) and the ``replay`` device, on the 2-D
arena (any device records; the bridge's recording is in tests/devices/test_ros2.py)."""
from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from neurosim.cli import main
from neurosim.devices.replay import Replay

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "scripts" / "perac_2d.yaml"
PHASES = [{"name": "train", "laps": 0.2, "max_steps": 3000},
          {"name": "test", "laps": 0.1, "max_steps": 2000, "learning": False, "evaluate": True,
           "set": {"teacher": {"strategy": "none"}}}]


def run(out, *extra):
    assert main(["run", str(NET), "--quiet", "--out", str(out), "--set", f"run.phases={json.dumps(PHASES)}",
                 *extra]) == 0
    return json.loads((out / "metrics.json").read_text())


def test_a_replayed_arena_run_gives_the_same_outputs_and_phases(tmp_path):
    live = run(tmp_path / "live", "--record-sensors")
    with np.load(tmp_path / "live" / "sensors.npz", allow_pickle=False) as f:
        ticks = live["ticks"]
        assert f["world/post"].shape == (ticks, 1, 3) and len(f["world/obs_ticks"]) == ticks
        assert f["world/obs/azimuth/index"].shape == (ticks,)
    dev = json.dumps({"type": "replay", "run": str(tmp_path / "live")})
    rep = run(tmp_path / "rep", "--set", f"devices.world={dev}")
    assert [p["ticks"] for p in rep["phases"]] == [p["ticks"] for p in live["phases"]]   # laps from the record
    assert rep["recorded_device"] == "arena2d" and rep["e_t"] == live["e_t"]
    with np.load(tmp_path / "live" / "record.npz") as a, np.load(tmp_path / "rep" / "record.npz") as b:
        for k in a.files:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_replay_device_errors(tmp_path, capsys, monkeypatch):
    dev = json.dumps({"type": "replay", "run": str(tmp_path / "nothing")})
    assert main(["run", str(NET), "--quiet", "--steps", "3", "--out", str(tmp_path / "x"),
                 "--set", f"devices.world={dev}"]) == 2
    assert "no recording at" in capsys.readouterr().err
    # a FIFO in place of sensors.npz is refused without being opened (np.load would wait for a writer)
    (tmp_path / "fifo").mkdir()
    os.mkfifo(tmp_path / "fifo" / "sensors.npz")
    dev = json.dumps({"type": "replay", "run": str(tmp_path / "fifo")})
    assert main(["run", str(NET), "--quiet", "--steps", "3", "--out", str(tmp_path / "y"),
                 "--set", f"devices.world={dev}"]) == 2
    assert "not a regular file" in capsys.readouterr().err
    # an array header that claims 8 TB (numpy allocates the shape before reading), a recording over the
    # memory limit (a zip bomb): refused, naming the file
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (2 ** 40,)})
    (tmp_path / "forged").mkdir()
    with zipfile.ZipFile(tmp_path / "forged" / "sensors.npz", "w") as z:
        z.writestr("meta.npy", header.getvalue() + bytes(64))
    dev = json.dumps({"type": "replay", "run": str(tmp_path / "forged")})
    assert main(["run", str(NET), "--quiet", "--steps", "3", "--out", str(tmp_path / "z"),
                 "--set", f"devices.world={dev}"]) == 2
    assert "cannot read the recording" in capsys.readouterr().err
    (tmp_path / "bomb").mkdir()
    np.savez_compressed(tmp_path / "bomb" / "sensors.npz", meta=np.zeros(2 * 1024 ** 2))   # 16 MB in 16 KB
    dev = json.dumps({"type": "replay", "run": str(tmp_path / "bomb")})
    monkeypatch.setenv("NEUROSIM_MAX_MEMORY", "1M")
    assert main(["run", str(NET), "--quiet", "--steps", "3", "--out", str(tmp_path / "w"),
                 "--set", f"devices.world={dev}"]) == 2
    monkeypatch.delenv("NEUROSIM_MAX_MEMORY")
    assert "reading this recording would take 16.0 MB, more than the limit of 1.0 MB" in capsys.readouterr().err
    assert not (tmp_path / "z").exists() and not (tmp_path / "w").exists()
    # a recording shorter than the phases: the run stops at its end, saving what it has (status 3)
    run(tmp_path / "short", "--record-sensors", "--steps", "20")
    dev = json.dumps({"type": "replay", "run": str(tmp_path / "short")})
    assert main(["run", str(NET), "--quiet", "--out", str(tmp_path / "longer"), "--set", f"devices.world={dev}"]) == 3
    assert "ends after 20 ticks" in capsys.readouterr().err
    m = json.loads((tmp_path / "longer" / "metrics.json").read_text())
    assert m["status"] == "stopped" and m["ticks"] == 20
    r = Replay("world", Replay.Params(run=str(tmp_path / "short")), ".")
    r.reset(0, 1)
    r.invalidate()
    from neurosim.devices.arena2d import Arena2D
    live = Arena2D("world", Arena2D.Params(file=str(ROOT / "robots/worlds/arena_loop.yaml")), ".")
    live.reset(1, 1)
    first = live.sense()                              # the arena's first observation, recorded at tick 0
    got = r.sense()
    assert r.t == 0 and set(got) == set(first)
    for k in first:
        np.testing.assert_array_equal(got[k], first[k])


# -- `neurosim replay RUN_DIR` of a live session: what it runs when files are missing or edits conflict -----------
LIVE = ROOT / "scripts" / "perac_live.yaml"


def _session(out: Path, log: list[dict]) -> Path:
    """A 30-tick served run of the live network, with ``log`` as its inputs.jsonl."""
    assert main(["run", str(LIVE), "--serve", "--port", "0", "--steps", "30", "--quiet", "--out", str(out)]) == 0
    (out / "inputs.jsonl").write_text("".join(json.dumps(e) + "\n" for e in log))
    return out


def _bounded(seconds: int):
    """Make a replay that runs on (the live network's open-ended phase) fail after ``seconds``."""
    import signal

    def expire(signum, frame):
        raise TimeoutError(f"the replay ran for more than {seconds} s")
    signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)


def test_a_replay_without_metrics_stops_where_the_session_s_files_end(tmp_path, capsys):
    """A session killed (no metrics.json) with steps null: not the network's 10^8-tick phase."""
    start = {"tick": 0, "input": "start", "load": None, "laps": None, "steps": None}
    d = _session(tmp_path / "live", [start, {"tick": 12, "input": "speed", "value": "max"}])   # no change
    (d / "metrics.json").unlink()
    _bounded(120)
    try:
        assert main(["replay", str(d), "--quiet"]) == 0              # record.npz: its 30 ticks, the same
        err = capsys.readouterr().err
        assert "metrics.json is missing" in err and "replaying 30 ticks, up to the end of record.npz" in err
        (d / "record.npz").unlink()                                   # nothing but the log: its last tick
        assert main(["replay", str(d), "--quiet"]) == 1               # no live record to compare with
    finally:
        import signal
        signal.alarm(0)
    assert "replaying 12 ticks, up to the last tick logged in inputs.jsonl" in capsys.readouterr().err
    assert json.loads((d / "replay" / "metrics.json").read_text())["ticks"] == 12


def test_edits_that_conflict_only_together_are_refused_before_the_replay_runs(tmp_path, capsys):
    """Each edit is checked with the edits before it, and the error names its line of inputs.jsonl."""
    net = tmp_path / "noise.yaml"
    net.write_text("name: noise\ngroups:\n  nz: {type: noise, dist: uniform, size: 4}\nrecord: [nz]\n")
    d = tmp_path / "live"
    assert main(["run", str(net), "--serve", "--port", "0", "--steps", "40", "--quiet", "--out", str(d)]) == 0
    log = [{"tick": 0, "input": "start", "load": None, "laps": None, "steps": 40},
           {"tick": 20, "input": "param", "group": "nz", "key": "low", "old": 0.0, "new": 0.5},
           {"tick": 30, "input": "param", "group": "nz", "key": "high", "old": 1.0, "new": 0.7}]
    (d / "inputs.jsonl").write_text("".join(json.dumps(e) + "\n" for e in log))
    assert main(["replay", str(d), "--quiet"]) == 1                 # valid together: run (and differs)
    log[2]["new"] = 0.3                                             # valid alone, not after low = 0.5
    (d / "inputs.jsonl").write_text("".join(json.dumps(e) + "\n" for e in log))
    import shutil
    shutil.rmtree(d / "replay")
    capsys.readouterr()
    assert main(["replay", str(d), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{d / 'inputs.jsonl'}:3:1: error: 'high': ") and "below low (0.5)" in err
    assert "\n" not in err.rstrip("\n") and not (d / "replay").exists()      # nothing was run


def test_a_duplicate_key_a_second_start_and_an_edit_after_the_end_are_not_silent(tmp_path, capsys):
    import shutil
    net = tmp_path / "noise.yaml"
    net.write_text("name: noise\ngroups:\n  nz: {type: noise, dist: uniform, size: 4}\nrecord: [nz]\n")
    d = tmp_path / "live"
    assert main(["run", str(net), "--serve", "--port", "0", "--steps", "10", "--quiet", "--out", str(d)]) == 0
    start = '{"tick": 0, "input": "start", "load": null, "laps": null, "steps": 10}\n'
    edit = '{"tick": 50, "input": "param", "group": "nz", "key": "low", "old": 0.0, "new": 0.5}\n'
    for log, status, message in [
            (start.replace('"steps": 10', '"steps": 10, "steps": 5'), 2, ":1:81: error: 'steps': duplicate key"),
            (start + start, 2, ":2:1: error: 'input': a second 'start' line (the first is line 1)"),
            (start + edit, 0, ":2:1: tick 50 is after the session's last (10): this 'param' line is not replayed")]:
        (d / "inputs.jsonl").write_text(log)
        shutil.rmtree(d / "replay", ignore_errors=True)
        capsys.readouterr()
        assert main(["replay", str(d), "--quiet"]) == status
        assert f"{d / 'inputs.jsonl'}{message}" in capsys.readouterr().err
