"""Recording a device's sensor streams (``--record-sensors``) and the ``replay`` device, on the 2-D
arena (any device records; the bridge's recording is in tests/devices/test_ros2.py)."""
from __future__ import annotations

import json
import os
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


def test_replay_device_errors(tmp_path, capsys):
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
