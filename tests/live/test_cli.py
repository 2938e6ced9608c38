"""``neurosim live``, ``run --serve`` and ``replay`` on the command line: results and mistakes."""
from __future__ import annotations

import json
import socket
from pathlib import Path

import numpy as np
import pytest

from neurosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
LIVE = str(ROOT / "scripts/perac_live.yaml")


def test_run_serve_without_a_page_is_a_plain_run(tmp_path, capsys):
    assert main(["run", LIVE, "--serve", "--port", "0", "--steps", "40", "--quiet", "--out", str(tmp_path / "a")]) == 0
    assert "live page: http://127.0.0.1:" in capsys.readouterr().err
    assert main(["run", LIVE, "--steps", "40", "--quiet", "--out", str(tmp_path / "b")]) == 0
    with np.load(tmp_path / "a/record.npz") as a, np.load(tmp_path / "b/record.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        assert all(np.array_equal(a[k], b[k]) for k in a.files)
    # a served run is replayable too (no inputs: the same run)
    assert main(["replay", str(tmp_path / "a"), "--quiet"]) == 0
    assert "identical to the live session's" in capsys.readouterr().out


def test_mistakes_exit_2_with_a_message(tmp_path, capsys):
    for speed in ("fast", "nan", "0", "-1"):          # argparse names the option
        with pytest.raises(SystemExit) as info:
            main(["live", LIVE, "--speed", speed, "--port", "0"])
        err = capsys.readouterr().err
        assert info.value.code == 2 and f"argument --speed: expected 'max' or a real-time factor > 0, got '{speed}'" in err
    assert main(["live", LIVE, "--set", "groups.teacher.strategy=persn", "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--set: error: 'strategy': group 'teacher' (teacher): input should be") and "'person'" in err
    with socket.socket() as s:                              # a port already taken
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["live", LIVE, "--port", str(port), "--out", str(tmp_path / "c")]) == 2
        assert f"cannot listen on 127.0.0.1:{port}" in capsys.readouterr().err
    assert main(["replay", str(tmp_path)]) == 2
    assert "not a run directory" in capsys.readouterr().err


def test_replay_applies_logged_inputs_at_their_ticks(tmp_path, capsys):
    """A hand-written log: the replay drives and edits at the logged ticks (and stops at the last)."""
    out = tmp_path / "live"
    assert main(["run", LIVE, "--serve", "--port", "0", "--steps", "30", "--quiet", "--out", str(out)]) == 0
    log = [{"tick": 0, "input": "start", "load": None, "laps": None, "steps": 30},
           {"tick": 5, "input": "person", "group": "teacher", "active": True, "turn": 1.0},
           {"tick": 9, "input": "person", "group": "teacher", "active": False, "turn": 0.0},
           {"tick": 12, "input": "param", "group": "teacher", "key": "person_turn", "old": 8.0, "new": 5.0}]
    (out / "inputs.jsonl").write_text("".join(json.dumps(e) + "\n" for e in log))
    assert main(["replay", str(out), "--out", str(tmp_path / "r"), "--quiet"]) == 1     # differs from the live one
    assert "DIFFERS" in capsys.readouterr().out
    with np.load(tmp_path / "r/record.npz") as r:
        active = r["teacher.active"][:, 0, 0]
    np.testing.assert_array_equal(np.nonzero(active)[0], [5, 6, 7, 8])   # ticks 5..8 driven by the log
