"""The session between two ticks, the frame format, parameter edits and the person trainer."""
from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.groups.angles import encode, wrap180
from neurosim.groups.teachers import Teacher
from neurosim.live.frames import pack, unpack
from neurosim.live.info import param_rows
from neurosim.live.params import parse_value, set_param
from neurosim.live.session import Session, parse_speed
from neurosim.network import load_network
from neurosim.route import Route
from neurosim.run import Run

ROOT = Path(__file__).resolve().parents[2]
LIVE = ROOT / "scripts/perac_live.yaml"
# where the vigilance group is in the file: a refused edit points there, as a file's mistake would
VIGILANCE_LINE = next(i for i, line in enumerate(LIVE.read_text().splitlines(), 1) if line.startswith("  vigilance:"))


def test_pack_unpack_round_trip_with_alignment():
    pose = np.array([[1.5, 2.0, 90.0]])
    img = np.arange(6, dtype=np.uint8).reshape(2, 3)        # 6 bytes: padded to 8
    after = np.array([[-1.0, 0.25]])
    frame = pack({"view": "x", "tick": 7}, [("pose", pose), ("img", img), ("after", after)])
    (n,) = np.frombuffer(frame[:4], "<u4")
    assert (4 + n) % 4 == 0                                  # data starts 4-byte aligned (Float32Array)
    head, parts = unpack(frame)
    assert head["view"] == "x" and head["tick"] == 7
    assert head["parts"] == [["pose", "f32", [1, 3]], ["img", "u8", [2, 3]], ["after", "f32", [1, 2]]]
    np.testing.assert_array_equal(parts["pose"], pose.astype(np.float32))
    np.testing.assert_array_equal(parts["img"], img)
    np.testing.assert_array_equal(parts["after"], after.astype(np.float32))
    assert len(frame) == 4 + n + 12 + 8 + 8


def test_set_param_checks_like_a_file_and_changes_nothing_on_error():
    eng = Engine(load_network(LIVE))
    try:
        assert set_param(eng, "vigilance", "tEa_plus", 20) == (30.0, 20.0)
        assert eng.groups["vigilance"].p.tEa_plus == 20.0
        with pytest.raises(NetworkError) as e:
            set_param(eng, "vigilance", "tEa_plus", -1)
        # the message a file's value gets, pointing at the group in the file
        assert str(e.value).endswith(f"perac_live.yaml:{VIGILANCE_LINE}:3: error: 'tEa_plus': group 'vigilance' (vigilance): "
                                     "input should be greater than or equal to 0 (got -1)")
        with pytest.raises(NetworkError, match="did you mean 'tEa_plus'"):
            set_param(eng, "vigilance", "tEa_plu", 1)
        with pytest.raises(NetworkError, match="'size' of group 'pa' sets its shape"):
            set_param(eng, "pa", "size", 12)
        with pytest.raises(NetworkError, match="no group named 'vigilence'; did you mean 'vigilance'"):
            set_param(eng, "vigilence", "tEa_plus", 1)
        assert eng.groups["vigilance"].p.tEa_plus == 20.0 and eng.groups["pa"].p.size == 36
        assert parse_value("0.5") == 0.5 and parse_value("[1, 2]") == [1, 2] and parse_value("none") == "none"
        # read as --set reads a value: an alias bomb, deep nesting and YAML 1.1's octal refused or kept a string
        bomb = "a: &a [1,1,1,1,1,1,1,1,1,1]\n" + "".join(
            f"{b}: &{b} [{', '.join(['*' + a] * 10)}]\n" for a, b in zip("abcdefgh", "bcdefghi"))
        with pytest.raises(NetworkError, match="alias bomb"):
            parse_value(bomb)
        with pytest.raises(NetworkError, match="not a YAML value"):
            parse_value("[" * 2000 + "]" * 2000)
        assert parse_value("017") == "017" and parse_value("1e-3") == 0.001
    finally:
        eng.close()


def test_speed_values():
    assert parse_speed("max") is None and parse_speed("0.5") == 0.5 and parse_speed(20) == 20.0
    for bad in ("0", "-1", "fast", "nan"):
        with pytest.raises(NetworkError, match="speed must be 'max' or a positive real-time factor"):
            parse_speed(bad)


def test_inputs_apply_at_the_tick_boundary_and_are_logged(tmp_path):
    run = Run(load_network(LIVE), out=tmp_path, quiet=True, steps=5)
    session = Session(run)
    replies = []
    run.out.mkdir(parents=True, exist_ok=True)
    for _ in range(3):
        run.engine.step()
    session.inputs.put(({"type": "set", "group": "teacher", "key": "person_turn", "value": "30"}, replies.append))
    session.inputs.put(({"type": "set", "group": "teacher", "key": "person_turn", "value": "-1"}, replies.append))
    session.inputs.put(({"type": "learning", "on": False}, replies.append))
    assert run.engine.groups["teacher"].p.person_turn == 8.0      # queued, not applied yet
    run._stop = False
    session.before_tick(run)                                     # the boundary before tick 3
    assert run.engine.groups["teacher"].p.person_turn == 30.0 and run.engine.learning is False
    assert replies[0] == {"type": "set", "ok": True, "tick": 3, "group": "teacher", "key": "person_turn",
                          "old": 8.0, "new": 30.0}
    assert replies[1]["type"] == "error" and "greater than 0 (got -1)" in replies[1]["message"]
    session.drive = (True, -0.5, float("inf"))                   # a command from the future: fresh
    session.before_tick(run)
    assert run.engine.groups["teacher"]._person[0][0] and run.engine.groups["teacher"]._person[1][0] == -0.5
    session.drive = (True, -0.5, 0.0)                            # long ago: the dead-man rule
    session.before_tick(run)
    assert not run.engine.groups["teacher"]._person[0][0]
    session.close()
    log = [json.loads(x) for x in (tmp_path / "inputs.jsonl").read_text().splitlines()]
    assert log[0] == {"tick": 0, "input": "start", "load": None, "laps": None, "steps": None}
    assert {"tick": 3, "input": "param", "group": "teacher", "key": "person_turn", "old": 8.0, "new": 30.0} in log
    assert {"tick": 3, "input": "learning", "on": False} in log
    person = [e for e in log if e["input"] == "person"]
    assert person[-2:] == [{"tick": 3, "input": "person", "group": "teacher", "active": True, "turn": -0.5},
                           {"tick": 3, "input": "person", "group": "teacher", "active": False, "turn": 0.0}]
    run.engine.close()


class StubWorld:
    """Ground truth only: one robot at (50, 10) heading 0, and a route."""

    def pose(self):
        return np.array([[50.0, 10.0, 0.0]])

    def route(self):
        return Route([[0.0, 0.0], [100.0, 0.0]], False)


def test_teacher_person_by_hand():
    g = Teacher("teacher", Teacher.Params(strategy="person", person_turn=20.0, size=36, sigma=15.0),
                np.random.default_rng(0), device=StubWorld())
    g.shapes = g.output_shapes({})
    g.reset(1)
    g.update({})
    assert g.out["active"][0, 0] == 0.0 and g.out["heading"][0, 0] == 0.0    # not driving: straight on
    g.command(True, 0.5)                                     # half left: heading 0 + 0.5 * 20 = 10
    g.update({})
    assert g.out["active"][0, 0] == 1.0 and g.out["heading"][0, 0] == pytest.approx(10.0)
    np.testing.assert_allclose(g.out["action"][0], encode(10.0, 36, 15.0))
    g.command(True, -3.0)                                    # clipped to full right: 0 - 20 = 340
    g.update({})
    assert g.out["heading"][0, 0] == pytest.approx(340.0)
    g.p = g.p.model_copy(update={"person_turn": 5.0})      # a live edit: read at the next update
    g.update({})
    assert g.out["heading"][0, 0] == pytest.approx(355.0)
    g.command(False)
    g.update({})
    assert g.out["active"][0, 0] == 0.0


def test_lms_vigilance_learns_from_a_person_as_from_a_simulated_trainer():
    """A person steering exactly as the prescriptive trainer would: the same weights, the same share."""
    spec = load_network(LIVE, ["groups.teacher.strategy=prescriptive", "groups.teacher.lookahead=14"])
    a = Engine(spec)
    poses, headings, active_a = [], [], []
    for _ in range(300):
        poses.append(a.devices["world"].pose()[0].copy())
        a.step()
        headings.append(a.output("teacher.heading")[0, 0])
        active_a.append(a.output("teacher.active")[0, 0])
    b = Engine(load_network(LIVE, ["groups.teacher.person_turn=180"]))
    active_b = []
    for pose, h in zip(poses, headings):
        b.groups["teacher"].command(True, float(wrap180(h - pose[2])) / 180.0)
        b.step()
        active_b.append(b.output("teacher.active")[0, 0])
    assert active_a == active_b == [1.0] * 300
    wa, wb = a.state_dict(), b.state_dict()
    assert np.abs(wa["link:places.winner->pa.input"]).sum() > 1.0        # it did learn
    for k in wa:
        np.testing.assert_allclose(wb[k], wa[k], atol=1e-6, err_msg=k)
    a.close()
    b.close()


def test_a_parameter_that_names_a_file_is_not_changed_from_the_page(tmp_path):
    """Else the page could have the server read any file, and the error quote its lines."""
    (tmp_path / "rows.csv").write_text("1\n2\n")
    (tmp_path / "secret.txt").write_text("top secret line\nsecond secret line\n")
    (tmp_path / "n.yaml").write_text("name: sig\ngroups:\n  s: {type: signal, file: rows.csv}\n"
                                     "  n: {type: neurons, size: 1}\nlinks:\n  - {from: s, to: n, kind: one_to_all}\n")
    run = Run(load_network(tmp_path / "n.yaml"), out=tmp_path / "run", quiet=True, steps=5)
    run.out.mkdir()
    session = Session(run)
    replies = []
    for value in (str(tmp_path / "secret.txt"), "/etc/passwd"):
        session.inputs.put(({"type": "set", "group": "s", "key": "file", "value": value}, replies.append))
    session.before_tick(run)
    assert [r["type"] for r in replies] == ["error", "error"]
    assert replies[0]["message"] == ("page: error: 'file': a parameter that names a file cannot be changed from "
                                     "the page (set it in the network file or with --set)")
    assert all("secret" not in r["message"] and "root" not in r["message"] for r in replies)
    assert run.engine.groups["s"].p.file == "rows.csv"
    rows = {r["name"]: r for r in param_rows(run.engine.groups["s"])}
    assert rows["file"]["fixed"] == "names a file" and rows["loop"]["fixed"] is None   # the page greys it out
    session.close()
    run.engine.close()


def test_a_value_the_group_cannot_take_is_refused_and_the_run_goes_on(tmp_path, capsys, monkeypatch):
    """A value that passes the checks and then makes the group raise (here a field whose kernel is made
    to overflow beyond sigma_exc 1e5): an error reply, not the end of the run."""
    run = Run(load_network(ROOT / "scripts/examples/field_memory.yaml"), out=tmp_path, quiet=True, steps=5)
    session = Session(run)
    memory = run.engine.groups["memory"]
    changed = type(memory).params_changed

    def overflowing(self, keys, tick):
        if self.p.sigma_exc > 1e5:
            raise OverflowError(34, "Numerical result out of range")
        return changed(self, keys, tick)
    monkeypatch.setattr(type(memory), "params_changed", overflowing)
    before, kernel = memory.p, memory._w_hat.copy()
    run.engine.step()
    replies = []
    for value in ("5e5", "5e5", "5"):
        session.inputs.put(({"type": "set", "group": "memory", "key": "sigma_exc", "value": value}, replies.append))
    session.before_tick(run)
    assert replies[0]["type"] == "error" and replies[0]["for"] == "set"
    assert replies[0]["message"].startswith("page: error: memory.sigma_exc = '5e5' cannot be applied (OverflowError")
    assert replies[0]["message"].endswith("nothing changed") and replies[1] == replies[0]
    assert capsys.readouterr().err.count("OverflowError") == 1          # told once on stderr
    assert replies[2]["type"] == "set" and replies[2]["old"] == before.sigma_exc and replies[2]["new"] == 5.0
    session.inputs.put(({"type": "set", "group": "memory", "key": "sigma_exc", "value": "5e5"}, replies.append))
    session.before_tick(run)
    assert memory.p.sigma_exc == 5.0 and replies[3]["type"] == "error"  # the last good value holds
    session.inputs.put(({"type": "set", "group": "memory", "key": "sigma_exc", "value": before.sigma_exc},
                        replies.append))
    session.before_tick(run)
    np.testing.assert_array_equal(memory._w_hat, kernel)               # its state follows its parameters
    run.engine.step()                                                  # and it goes on
    session.close()
    run.engine.close()


def test_a_slow_speed_is_honoured_and_inputs_apply_while_waiting(tmp_path):
    """0.5x real time with dt = 1 s: 2 s a tick, not at most 1 s; a message sent meanwhile applies at once."""
    run = Run(load_network(LIVE), out=tmp_path, quiet=True, steps=2)
    session = Session(run, speed=0.5)
    thread = threading.Thread(target=run.execute, daemon=True)
    t0 = time.monotonic()
    thread.start()
    end = t0 + 10
    while run.engine.t < 1 and time.monotonic() < end:
        time.sleep(0.01)
    session.inputs.put(({"type": "learning", "on": False}, print))
    while run.engine.learning and thread.is_alive():
        time.sleep(0.01)
    applied = time.monotonic() - t0
    thread.join(10)
    elapsed = time.monotonic() - t0
    assert not thread.is_alive() and run.engine.t == 2
    assert applied < 1.0 and 1.9 < elapsed < 4.0
    session.close()
    run.engine.close()
