"""``neurosim live``, ``run --serve`` and ``replay`` on the command line: results and mistakes."""
from __future__ import annotations

import io
import json
import os
import shutil
import socket
import zipfile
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


# -- replay: what it reads is checked before it runs, and it deletes nothing of the user's ------------------
@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """The run directory of a 30-tick session of the live network with its log (what `replay` reads)."""
    out = tmp_path_factory.mktemp("session") / "live"
    assert main(["run", LIVE, "--steps", "30", "--quiet", "--out", str(out)]) == 0
    log = [{"tick": 0, "input": "start", "load": None, "laps": None, "steps": 30},
           {"tick": 0, "input": "person", "group": "teacher", "active": False, "turn": 0.0}]
    (out / "inputs.jsonl").write_text("".join(json.dumps(e) + "\n" for e in log))
    return out


def _copy(session: Path, to: Path) -> Path:
    shutil.copytree(session, to, ignore=shutil.ignore_patterns("replay"))
    return to


def _insert(line: str):
    """Put ``line`` second in inputs.jsonl."""
    def edit(d: Path):
        lines = (d / "inputs.jsonl").read_text().splitlines(keepends=True)
        (d / "inputs.jsonl").write_text("".join([lines[0], line + "\n", *lines[1:]]))
    return edit


def _start(old: str, new: str):
    def edit(d: Path):
        (d / "inputs.jsonl").write_text((d / "inputs.jsonl").read_text().replace(old, new, 1))
    return edit


def _metrics(text: str):
    return lambda d: (d / "metrics.json").write_text(text)


def _log_is_a_directory(d: Path):
    (d / "inputs.jsonl").unlink()
    (d / "inputs.jsonl").mkdir()


def _fifo(name: str):
    def edit(d: Path):
        (d / name).unlink()
        os.mkfifo(d / name)                                   # reading it would wait for a writer
    return edit


def _zero(name: str):
    def edit(d: Path):
        (d / name).unlink()
        (d / name).symlink_to("/dev/zero")                    # reading it would fill the memory
    return edit


def _forged_record(d: Path):
    """A record.npz whose array header claims 8 TB its member does not hold (numpy allocates the shape first)."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (2 ** 40,)})
    with zipfile.ZipFile(d / "record.npz", "w") as z:
        z.writestr("t.npy", header.getvalue() + bytes(64))


def _non_utf8(d: Path):
    with open(d / "inputs.jsonl", "ab") as f:
        f.write(b'{"tick": 1, "input": "pause"}\xff\n{"tick": 2, "input": "resume"}\n')


TAMPERED = [
    (_insert('{"tick": 5}'), "inputs.jsonl:2:1: error: 'input': no 'input': what the line is, one of start,"),
    (_insert("[1,2,3]"), "inputs.jsonl:2:1: error: expected a JSON object with 'tick' and 'input', got list"),
    (_insert('{"tick": 5, "input": "person", "group": "nothere", "active": true, "turn": 0.5}'),
     "inputs.jsonl:2:1: error: 'group': no teacher group named 'nothere' in the network"),
    (_insert('{"tick": "abc", "input": "learning", "on": false}'),
     "inputs.jsonl:2:1: error: 'tick': a 'learning' input: input should be a valid integer (got 'abc')"),
    (_insert('{"tick": 5, "input": "learning", "on": "maybe"}'), "inputs.jsonl:2:1: error: 'on': a 'learning' "
                                                                 "input: input should be a valid boolean"),
    (_insert('{"tick": 5, "input": "person", "group": "teacher", "active": true, "turn": NaN}'),
     "inputs.jsonl:2:1: error: NaN is not a number JSON allows"),
    (_insert('{"tick": -4, "input": "learning", "on": true}'),
     "inputs.jsonl:2:1: error: 'tick': a 'learning' input: input should be greater than or equal to 0"),
    (_insert('{"tick": 5, "input": "param", "group": "teacher", "key": "person_turn", "old": 8.0, "new": "big"}'),
     "inputs.jsonl:2:1: error: 'person_turn': group 'teacher' (teacher): input should be a valid number"),
    (_insert('{"tick": 5, "input": "persn"}'), "'input': expected one of start, session, person, param, learning, "
                                               "pause, resume, step, speed, got 'persn'; did you mean 'person'?"),
    (_non_utf8, "inputs.jsonl:3:30: error: not UTF-8: byte 0xff"),
    (_log_is_a_directory, "inputs.jsonl: error: cannot read it: not a regular file"),
    (_start('"laps": null', '"laps": "x"'), "inputs.jsonl:1:1: error: 'laps': a 'start' input: input should be a "
                                            "valid number or null (got 'x')"),
    (_start('"steps": 30', '"steps": -5'), "inputs.jsonl:1:1: error: 'steps': a 'start' input: input should be "
                                           "greater than or equal to 0"),
    (_start('"load": null', '"load": "../../../etc/passwd"'), "inputs.jsonl:1:1: error: 'load': the weights must "
                                                              "be a file in the run directory"),
    (_metrics("garbage"), "metrics.json:1:1: error: not JSON: Expecting value"),
    (_metrics('{"ticks": "many"}'), "metrics.json: error: 'ticks': expected the run's metrics, with ticks an "
                                    "integer >= 0 (got 'many')"),
    (_metrics('{"ticks": -3}'), "metrics.json: error: 'ticks': expected the run's metrics"),
    (lambda d: (d / "record.npz").write_text("garbage"), "record.npz: error: cannot read the record (truncated or "
                                                          "corrupt?): This file contains pickled (object) data"),
    (_fifo("record.npz"), "record.npz: error: cannot read the record (truncated or corrupt?): not a regular file"),
    (_forged_record, "record.npz: error: cannot read the record (truncated or corrupt?): Unable to allocate"),
    (_fifo("inputs.jsonl"), "inputs.jsonl: error: cannot read it: not a regular file"),
    (_zero("inputs.jsonl"), "inputs.jsonl: error: cannot read it: not a regular file"),
    (_fifo("metrics.json"), "metrics.json: error: cannot read it: not a regular file"),
    (_insert('{"tick": 5, "input": []}'), "inputs.jsonl:2:1: error: 'input': expected one of start, session,"),
    (_insert("[" * 5000 + "]" * 5000), "inputs.jsonl:2:1: error: not an input of a live session: nested too deep"),
]


IDS = ["no input", "a list", "unknown group", "tick abc", "on maybe", "turn NaN", "negative tick", "param value",
       "unknown kind", "not UTF-8", "log a directory", "laps x", "negative steps", "load outside", "metrics garbage",
       "ticks many", "negative ticks", "record garbage", "record a FIFO", "record forged", "log a FIFO",
       "log /dev/zero", "metrics a FIFO",
       "input a list", "nested too deep"]


@pytest.mark.parametrize("edit, message", TAMPERED, ids=IDS)
def test_replay_of_a_tampered_session_is_refused_before_it_runs(session, tmp_path, capsys, edit, message):
    d = _copy(session, tmp_path / "s")
    edit(d)
    assert main(["replay", str(d), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and "\n" not in err.rstrip("\n")
    assert not (d / "replay").exists()                       # nothing was run


def test_replay_replaces_only_an_earlier_replay(session, tmp_path, capsys):
    d = _copy(session, tmp_path / "s")
    with open(d / "inputs.jsonl", "a") as f:
        f.write('{"tick": 3, "inp')                          # a last line cut by a crash: dropped
    for _ in range(2):                                       # the second replaces the first
        assert main(["replay", str(d), "--quiet"]) == 0
        assert "identical to the live session's" in capsys.readouterr().out
    shutil.rmtree(d / "replay")
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "thesis.tex").write_text("mine")
    (d / "replay").symlink_to(victim)
    assert main(["replay", str(d), "--quiet"]) == 2
    assert f"{d / 'replay'} is not an earlier replay but a symbolic link" in capsys.readouterr().err
    assert (victim / "thesis.tex").read_text() == "mine"
    (d / "replay").unlink()
    (d / "replay").mkdir()
    (d / "replay" / "notes.txt").write_text("mine")
    assert main(["replay", str(d), "--quiet"]) == 2
    assert "a directory that holds files that are not a run" in capsys.readouterr().err
    assert (d / "replay" / "notes.txt").read_text() == "mine"
