"""Changing a built network's parameters between ticks (neurosim.liveparams, Engine.set_param,
a phase's ``set:``), with values worked out by hand; the test over the whole registry is
tests/test_params_live.py."""
from __future__ import annotations

import re

import numpy as np
import pytest

from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.loader import load_network


def _engine(groups, links=(), **extra):
    return Engine(load_network({"name": "hand", "seed": 1, "groups": groups, "links": list(links), **extra}))


def test_set_param_returns_old_and_new_and_checks_as_a_file():
    eng = _engine({"n": {"type": "neurons", "size": 2, "bias": 0.5}})
    assert eng.set_param("n", "bias", 1) == (0.5, 1.0)               # validated: an int becomes a float
    assert eng.set_params("n", {"transfer": "relu", "threshold": 2}) == {"transfer": ("linear", "relu"),
                                                                         "threshold": (0.0, 2.0)}
    eng.step()
    np.testing.assert_array_equal(eng.output("n"), [[0.0, 0.0]])     # relu(1 - 2) = 0
    p = eng.groups["n"].p
    for key, value, message in [
            ("bias", "abc", "valid number"),
            ("transfer", "cubic", "'linear', 'threshold'"),
            ("every", 0, "greater than or equal to 1"),
            ("phase", 1, "phase must be smaller than every"),             # the type's own rule
            ("bais", 1.0, "unknown parameter of group 'n' (neurons); did you mean 'bias'?"),
            ("size", 3, "'size' of group 'n' sets its shape; it cannot change while the network runs"),
            ("device", "robot", "'device' of group 'n' is the device the group was built with")]:
        with pytest.raises(NetworkError, match=re.escape(message)) as info:
            eng.set_param("n", key, value)
        assert info.value.key == key
        assert eng.groups["n"].p is p                                 # nothing changed
    with pytest.raises(NetworkError, match="no group named 'nn'; did you mean 'n'"):
        eng.set_param("nn", "bias", 1.0)
    with pytest.raises(Exception, match="frozen"):
        eng.groups["n"].p.bias = 3.0                                  # only through the engine


def test_a_value_that_would_change_a_shape_is_refused():
    eng = _engine({"c": {"type": "constant", "value": [1.0, 2.0]}, "w": {"type": "wta"}}, [{"from": "c", "to": "w"}])
    assert eng.set_param("c", "value", [3.0, 4.0]) == ([1.0, 2.0], [3.0, 4.0])
    with pytest.raises(NetworkError, match=r"make output 'out' \(3,\) instead of \(2,\)"):
        eng.set_param("c", "value", [1.0, 2.0, 3.0])
    with pytest.raises(NetworkError, match="k = 3 winners among 2 neurons"):
        eng.set_param("w", "k", 3)
    eng.step()
    np.testing.assert_array_equal(eng.output("c"), [[3.0, 4.0]])
    np.testing.assert_array_equal(eng.output("w"), [[0.0, 1.0]])


def test_neural_field_kernel_changes_and_the_state_is_kept():
    # size 4, dt / tau = 0.5, f = sigmoid(beta u); w_exc 9 with sigma_exc 1 on ring distances
    # 0, 1, 2, 1: w = 9 * exp(-d^2 / 2) = [9, 5.4588, 1.2180, 5.4588]
    eng = _engine({"s": {"type": "constant", "value": [1.0, 0.0, 0.0, 0.0]},
                   "f": {"type": "neural_field", "size": 4, "tau": 2.0, "dt": 1.0, "h": -2.0, "beta": 1.0,
                         "w_exc": 1.0, "sigma_exc": 1.0}}, [{"from": "s", "to": "f"}])
    eng.run(3)
    u = eng.groups["f"].u.copy()
    eng.set_param("f", "w_exc", 9.0)
    np.testing.assert_array_equal(eng.groups["f"].u, u)               # the activity is kept
    eng.step()
    w = 9.0 * np.exp(-np.array([0.0, 1.0, 4.0, 1.0]) / 2.0)
    fu = 1.0 / (1.0 + np.exp(-u[0]))
    lateral = np.array([sum(w[(i - j) % 4] * fu[j] for j in range(4)) for i in range(4)])
    expected = u[0] + 0.5 * (-u[0] - 2.0 + np.array([1.0, 0, 0, 0]) + lateral)
    np.testing.assert_allclose(eng.groups["f"].u[0], expected, rtol=1e-12)


def test_signal_keeps_the_engine_tick_when_its_period_changes():
    # ramp with period 1: out = the engine tick of the update
    eng = _engine({"s": {"type": "signal", "waveform": "ramp", "period": 1.0}})
    seen = []
    for t in range(10):
        if t == 4:
            eng.set_param("s", "every", 2)                              # runs at 4, 6
        if t == 7:
            eng.set_params("s", {"every": 3, "phase": 2})                # runs at 8
        eng.step()
        seen.append(eng.output("s")[0, 0])
    assert seen == [0, 1, 2, 3, 4, 4, 6, 6, 8, 8]


def test_a_phase_set_takes_effect_when_it_starts(tmp_path):
    from neurosim.run import Run
    net = {"name": "phases", "seed": 1,
           "groups": {"c": {"type": "constant", "value": 1.0},
                      "n": {"type": "neurons", "size": 1, "transfer": "threshold", "threshold": 0.5}},
           "links": [{"from": "c", "to": "n"}], "record": ["c", "n"],
           "run": {"phases": [{"name": "a", "steps": 2},
                              {"name": "b", "steps": 2, "set": {"c": {"value": 5}, "n": {"threshold": 9}}},
                              {"name": "c", "steps": 1, "set": {"n": {"transfer": "linear"}}}]}}
    Run(load_network(net), out=tmp_path / "run", quiet=True).execute()
    with np.load(tmp_path / "run" / "record.npz") as rec:
        assert rec["c.out"][:, 0, 0].tolist() == [1, 1, 5, 5, 5]
        assert rec["n.out"][:, 0, 0].tolist() == [1, 1, 0, 0, 5]         # 1 > 0.5; 5 < 9; linear


PHASE_NET = """name: shapes
groups:
  c: {type: constant, value: [1, 2]}
  f: {type: neural_field, size: 4}
links:
  - {from: c, to: f, kind: one_to_all}
run:
  phases:
    - {name: a, steps: 2}
    - name: b
      steps: 2
      set:
        f: {w_exc: 2.0, SETTING}
"""


@pytest.mark.parametrize("setting,where,message", [
    ("size: 8", (13, 25), "'size' of group 'f' sets its shape; a phase cannot change it"),
    ("device: robot", (13, 25), "'device' of group 'f' is the device the group was built with; a phase cannot"),
    ("tau: -1", (13, 25), "phase 'b' sets group 'f': input should be greater than 0 (got -1)"),
    ("tua: 3", (13, 25), "phase 'b': unknown parameter 'tua' of group 'f'; did you mean 'tau'?"),
])
def test_check_refuses_a_phase_changing_a_shape(tmp_path, capsys, setting, where, message):
    from neurosim.cli import main
    path = tmp_path / "net.yaml"
    path.write_text(PHASE_NET.replace("SETTING", setting))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{path}:{where[0]}:{where[1]}: error: '{setting.split(':')[0]}': ")
    assert message in err


def test_check_refuses_a_phase_value_of_another_shape(tmp_path, capsys):
    from neurosim.cli import main
    path = tmp_path / "net.yaml"
    path.write_text(PHASE_NET.replace("f: {w_exc: 2.0, SETTING}", "c: {value: [1, 2, 3]}"))
    assert main(["check", str(path)]) == 2                       # found only once the network is built
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{path}:13:13: error: 'value': ") and "(3,) instead of (2,)" in err
    path.write_text(PHASE_NET.replace("SETTING", "tau: 3"))
    assert main(["check", str(path)]) == 0
