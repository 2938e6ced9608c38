"""constant, neurons, signal, wta: values checked by hand."""
import textwrap
import warnings

import numpy as np
import pytest

from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.network import load_network
from neurosim.testing import drive


def run_yaml(tmp_path, text, steps=1):
    path = tmp_path / "net.yaml"
    path.write_text(textwrap.dedent(text))
    eng = Engine(load_network(path))
    eng.run(steps)
    return eng


# -- constant -------------------------------------------------------------------------------------
def test_constant_number_and_list():
    out = drive("constant", {"value": 2.5, "size": 3}, steps=2)["out"]
    np.testing.assert_array_equal(out, np.full((2, 1, 3), 2.5))
    out = drive("constant", {"value": [1.0, -2.0]}, steps=1, batch=2)["out"]
    np.testing.assert_array_equal(out[0], [[1.0, -2.0], [1.0, -2.0]])


def test_constant_of_no_value_is_refused_at_its_key(tmp_path):
    """value: [] was an output of no neuron: a report or a phase's quiet: on it was an IndexError
    traceback at the first tick (and `neurons` refuses size 0 already)."""
    with pytest.raises(NetworkError) as info:
        run_yaml(tmp_path, "groups:\n  a: {type: constant, value: []}\n")
    assert (info.value.key, info.value.loc.line) == ("value", 2) and "at least 1 item" in info.value.message


# -- neurons --------------------------------------------------------------------------------------
@pytest.mark.parametrize("params, x, expected", [
    ({"transfer": "linear", "bias": 0.5}, [1.0, -2.0], [1.5, -1.5]),
    ({"transfer": "threshold", "threshold": 0.5}, [0.2, 0.7], [0.0, 1.0]),      # 1 if u > 0.5
    ({"transfer": "threshold", "threshold": 0.5}, [0.5, 0.51], [0.0, 1.0]),    # strictly above
    # 1 / (1 + exp(-2 (u - 1))): u = 1 -> 0.5; u = 2 -> 1 / (1 + e^-2) = 0.880797
    ({"transfer": "sigmoid", "slope": 2.0, "threshold": 1.0}, [1.0, 2.0], [0.5, 0.880797]),
    # tanh(0.5 u): u = 2 -> tanh(1) = 0.761594; u = -2 -> -0.761594
    ({"transfer": "tanh", "slope": 0.5}, [2.0, -2.0], [0.761594, -0.761594]),
    ({"transfer": "relu", "threshold": 1.0}, [0.5, 3.0], [0.0, 2.0]),          # max(u - 1, 0)
])
def test_neurons_transfer_functions(params, x, expected):
    out = drive("neurons", {"size": 2, **params}, inputs={"input": [x]})["out"]
    np.testing.assert_allclose(out[0, 0], expected, atol=1e-6)


@pytest.mark.parametrize("params, x, expected", [
    # the bias is added before f: relu max(u + 0.5 - 1, 0): u = 1 -> 0.5, u = 0.2 -> 0
    ({"transfer": "relu", "threshold": 1.0, "bias": 0.5}, [1.0, 0.2], [0.5, 0.0]),
    # threshold: 1 if u + bias > 0.5: 0.3 + 0.25 = 0.55 -> 1, 0.2 + 0.25 = 0.45 -> 0
    ({"transfer": "threshold", "threshold": 0.5, "bias": 0.25}, [0.3, 0.2], [1.0, 0.0]),
    # sigmoid 1 / (1 + exp(-(u + 1))): u = -1 -> 0.5, u = 0 -> 1 / (1 + e^-1) = 0.731059
    ({"transfer": "sigmoid", "bias": 1.0}, [-1.0, 0.0], [0.5, 0.731059]),
    # tanh with the default slope 1: tanh(u + 0.5): u = 0.5 -> tanh(1) = 0.761594, u = -0.5 -> 0
    ({"transfer": "tanh", "bias": 0.5}, [0.5, -0.5], [0.761594, 0.0]),
])
def test_neurons_bias_is_added_before_the_transfer(params, x, expected):
    out = drive("neurons", {"size": 2, **params}, inputs={"input": [x]})["out"]
    np.testing.assert_allclose(out[0, 0], expected, atol=1e-6)


def test_neurons_sum_their_input_links():
    out = drive("neurons", {"size": 2}, inputs={"input": [[1.0, 2.0]], "input#2": [[10.0, 20.0]]},
                links={"input#2": {"weight": 0.5}})["out"]
    np.testing.assert_allclose(out[0, 0], [1.0 + 5.0, 2.0 + 10.0])


@pytest.mark.parametrize("transfer, expected", [("linear", 0.3), ("threshold", 1.0), ("relu", 0.3)])
def test_neurons_without_input_see_the_bias(tmp_path, transfer, expected):
    # u = bias = 0.3: linear 0.3, threshold (0.3 > 0) 1, relu max(0.3 - 0, 0) 0.3
    eng = run_yaml(tmp_path, f"""\
        groups:
          n: {{type: neurons, size: 2, bias: 0.3, transfer: {transfer}}}
        """)
    np.testing.assert_allclose(eng.output("n"), [[expected, expected]])


# -- leaky_integrator -----------------------------------------------------------------------------
def test_leaky_integrator_step_response():
    # decay 0.5, a step of 2 from tick 0: out = 2 (1 - 0.5^n) after n runs: 1, 1.5, 1.75, 1.875;
    # then the input falls to 0: out halves, 0.9375, 0.46875
    x = [[2.0, -4.0]] * 4 + [[0.0, 0.0]] * 2
    out = drive("leaky_integrator", {"decay": 0.5}, inputs={"input": x})["out"][:, 0]
    np.testing.assert_allclose(out[:, 0], [1.0, 1.5, 1.75, 1.875, 0.9375, 0.46875])
    np.testing.assert_allclose(out[:, 1], -2.0 * out[:, 0])


def test_leaky_integrator_runs_on_its_own_clock():
    # every 2 ticks (phase 0): it integrates the inputs of ticks 0, 2, 4 and holds its output
    # in between; decay 0.75 with inputs 4, 4, 8: 1, 1.75, 0.75 * 1.75 + 0.25 * 8 = 3.3125
    x = [[4.0], [100.0], [4.0], [100.0], [8.0], [100.0]]
    out = drive("leaky_integrator", {"decay": 0.75, "every": 2}, inputs={"input": x})["out"][:, 0, 0]
    np.testing.assert_allclose(out, [1.0, 1.0, 1.75, 1.75, 3.3125, 3.3125])


def test_leaky_integrator_decay_zero_copies_and_batches_are_independent():
    x = np.array([[[1.0, 2.0], [3.0, 4.0]], [[5.0, 6.0], [7.0, 8.0]]])     # (T=2, B=2, 2)
    out = drive("leaky_integrator", {"decay": 0.0}, inputs={"input": x}, batch=2)["out"]
    np.testing.assert_array_equal(out, x)


def test_leaky_integrator_decay_must_be_below_one(tmp_path):
    with pytest.raises(NetworkError, match="decay"):
        run_yaml(tmp_path, """\
            groups:
              c: {type: constant, value: 1.0}
              g: {type: leaky_integrator, decay: 1.0}
            links:
              - {from: c, to: g}
            """)


# -- signal ---------------------------------------------------------------------------------------
WAVES = {  # period 8, amplitude 2, offset 1: out = 1 + 2 w(t) for t = 0 .. 8
    # sin(2 pi t / 8): 0, .707107, 1, .707107, 0, -.707107, -1, -.707107, 0
    "sine": [1.0, 2.414214, 3.0, 2.414214, 1.0, -0.414214, -1.0, -0.414214, 1.0],
    # +1 for the first half period, -1 for the second
    "square": [3.0, 3.0, 3.0, 3.0, -1.0, -1.0, -1.0, -1.0, 3.0],
    # w: 0, .5, 1, .5, 0, -.5, -1, -.5, 0 (in phase with the sine)
    "triangle": [1.0, 2.0, 3.0, 2.0, 1.0, 0.0, -1.0, 0.0, 1.0],
    # w = (t mod 8) / 8: 0, .125, ..., .875, 0
    "sawtooth": [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 1.0],
    # w = t / 8, never wraps
    "ramp": [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0],
}


@pytest.mark.parametrize("waveform", sorted(WAVES))
def test_signal_waveforms(waveform):
    out = drive("signal", {"waveform": waveform, "period": 8, "amplitude": 2.0, "offset": 1.0, "size": 2},
                steps=9)["out"]
    assert out.shape == (9, 1, 2)
    np.testing.assert_allclose(out[:, 0, 0], WAVES[waveform], atol=1e-6)
    np.testing.assert_array_equal(out[:, 0, 0], out[:, 0, 1])


def test_signal_ramp_keeps_rising():
    out = drive("signal", {"waveform": "ramp", "period": 10, "amplitude": 360.0}, steps=26)["out"]
    assert out[25, 0, 0] == pytest.approx(900.0)  # 360 * 25 / 10


def test_signal_follows_the_engine_tick_when_it_runs_every_other_tick():
    # every 2, phase 1: runs at ticks 1, 3, 5, 7, 9; sawtooth period 8 amplitude 8: value = t mod 8
    out = drive("signal", {"waveform": "sawtooth", "period": 8, "amplitude": 8.0, "every": 2, "phase": 1},
                steps=10)["out"][:, 0, 0]
    # tick 0: not run yet (0); odd ticks: t mod 8; even ticks hold the previous value
    np.testing.assert_allclose(out, [0, 1, 1, 3, 3, 5, 5, 7, 7, 1])


def test_signal_step_and_pulse():
    # step from tick 3, amplitude 2, offset 0.5: 0.5 before, 2.5 from tick 3 on
    out = drive("signal", {"waveform": "step", "start": 3, "amplitude": 2.0, "offset": 0.5}, steps=6)["out"]
    np.testing.assert_array_equal(out[:, 0, 0], [0.5, 0.5, 0.5, 2.5, 2.5, 2.5])
    # a pulse lasts one tick unless told otherwise; duration 3 from tick 2: ticks 2, 3, 4
    out = drive("signal", {"waveform": "pulse", "start": 1}, steps=4)["out"]
    np.testing.assert_array_equal(out[:, 0, 0], [0, 1, 0, 0])
    out = drive("signal", {"waveform": "pulse", "start": 2, "duration": 3, "amplitude": -1.0}, steps=7)["out"]
    np.testing.assert_array_equal(out[:, 0, 0], [0, 0, -1, -1, -1, 0, 0])


def test_signal_window_on_a_periodic_waveform():
    # a sawtooth of period 4 and amplitude 4 (value = t mod 4) from tick 2 for 5 ticks: it counts
    # from its start, 0 1 2 3 0, and is offset (0) outside; default start 0 and no duration keep
    # the old behaviour
    out = drive("signal", {"waveform": "sawtooth", "period": 4, "amplitude": 4.0, "start": 2, "duration": 5},
                steps=9)["out"][:, 0, 0]
    np.testing.assert_allclose(out, [0, 0, 0, 1, 2, 3, 0, 0, 0])
    out = drive("signal", {"waveform": "sawtooth", "period": 4, "amplitude": 4.0}, steps=5)["out"][:, 0, 0]
    np.testing.assert_allclose(out, [0, 1, 2, 3, 0])


def test_signal_pulse_on_its_own_clock():
    # every 2, phase 1: runs on ticks 1, 3, 5; a pulse at tick 3 is seen on tick 3 and held on 4
    out = drive("signal", {"waveform": "pulse", "start": 3, "every": 2, "phase": 1}, steps=7)["out"][:, 0, 0]
    np.testing.assert_array_equal(out, [0, 0, 0, 1, 1, 0, 0])


def test_signal_window_is_for_waveforms(tmp_path):
    (tmp_path / "s.csv").write_text("1\n")
    with pytest.raises(NetworkError, match="start and duration apply to a waveform"):
        drive("signal", {"file": str(tmp_path / "s.csv"), "start": 2})
    with pytest.raises(NetworkError, match="duration"):
        drive("signal", {"waveform": "pulse", "duration": 0})


def test_signal_csv_file_with_header_hold_and_loop(tmp_path):
    (tmp_path / "sig.csv").write_text("# two channels\nx,y\n1,2\n3,4\n5,6\n")
    for loop, expected in ((False, [[1, 2], [3, 4], [5, 6], [5, 6], [5, 6]]),   # holds the last row
                           (True, [[1, 2], [3, 4], [5, 6], [1, 2], [3, 4]])):   # starts again
        out = drive("signal", {"file": str(tmp_path / "sig.csv"), "loop": loop}, steps=5)["out"]
        np.testing.assert_array_equal(out[:, 0], expected)


def test_signal_relative_file_is_relative_to_the_network_file(tmp_path, monkeypatch):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "sig.csv").write_text("7\n8\n")
    (tmp_path / "nets").mkdir()
    (tmp_path / "nets" / "net.yaml").write_text("groups:\n  s: {type: signal, file: ../data/sig.csv}\n")
    monkeypatch.chdir(tmp_path / "data")  # not the current directory
    eng = Engine(load_network(tmp_path / "nets" / "net.yaml"))
    assert eng.groups["s"].shapes["out"] == (1,)
    eng.run(2)
    np.testing.assert_array_equal(eng.output("s"), [[8.0]])


def test_signal_npy_file(tmp_path):
    np.save(tmp_path / "s.npy", np.array([0.5, 1.5]))
    out = drive("signal", {"file": str(tmp_path / "s.npy"), "loop": True}, steps=3, batch=2)["out"]
    assert out.shape == (3, 2, 1)  # a 1-D series is one neuron; every sample gets the same value
    np.testing.assert_array_equal(out[:, :, 0], [[0.5, 0.5], [1.5, 1.5], [0.5, 0.5]])
    np.save(tmp_path / "m.npy", np.arange(12.0).reshape(3, 2, 2))
    out = drive("signal", {"file": str(tmp_path / "m.npy")}, steps=1)["out"]
    np.testing.assert_array_equal(out[0, 0], [[0, 1], [2, 3]])



def test_signal_file_rows_are_read_only_views_at_batch_1(tmp_path):
    np.save(tmp_path / "s.npy", np.array([[1.0, 2.0], [3.0, 4.0]]))
    eng = []
    drive("signal", {"file": str(tmp_path / "s.npy")}, steps=1, engine_out=eng)
    out = eng[0].output("g")
    np.testing.assert_array_equal(out, [[1.0, 2.0]])
    with pytest.raises(ValueError):             # written in place: an error, the file's rows intact
        out += 1.0
    eng[0].step()
    np.testing.assert_array_equal(eng[0].output("g"), [[3.0, 4.0]])

def test_signal_errors(tmp_path):
    with pytest.raises(NetworkError) as info:
        run_yaml(tmp_path, """\
            groups:
              s: {type: signal, file: missing.csv}
            """)
    assert "cannot read signal file" in info.value.message and info.value.loc.line == 2
    for params in ("{type: signal}", "{type: signal, waveform: sine, file: a.csv}"):
        with pytest.raises(NetworkError, match="exactly one of 'file' and 'waveform'"):
            run_yaml(tmp_path, f"groups:\n  s: {params}\n")


@pytest.mark.parametrize("name, content, match", [
    ("scalar.npy", np.array(3.0), r"holds a single number \(a 0-d array\), not rows"),      # was a TypeError
    ("text.npy", "a: 1\n", "not an NPY file"),
    ("semi.csv", "1;2\n", r"no rows of numbers \(its one line, '1;2', is read as a header; values are "
                          r"separated by commas\)"),
    ("bad.csv", "a,b\n1,2\n3;4\n", r"line 3 is not comma-separated numbers: '3;4'"),
    ("empty.csv", "", "no rows of numbers"),                                                 # numpy warned
    ("comments.csv", "# nothing\n\n", "no rows of numbers"),
    ("nocols.npy", np.zeros((5, 0)), r"has rows of no values \(shape \(5, 0\)\)"),              # an IndexError
])
def test_signal_file_errors_say_what_is_wrong_without_a_warning(tmp_path, name, content, match):
    if isinstance(content, str):
        (tmp_path / name).write_text(content)
    else:
        np.save(tmp_path / name, content)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(NetworkError, match=match) as info:
            run_yaml(tmp_path, f"groups:\n  s: {{type: signal, file: {name}}}\n")
    assert info.value.loc.line == 2 and info.value.key == "s"


# -- wta ------------------------------------------------------------------------------------------
X = [[0.1, 0.7, 0.3, 0.7]]


@pytest.mark.parametrize("params, expected", [
    ({}, [0, 1, 0, 0]),                                   # argmax; the tie 1 vs 3 goes to 1
    ({"k": 2}, [0, 1, 0, 1]),                             # the two 0.7s
    ({"k": 3}, [0, 1, 1, 1]),
    ({"k": 2, "keep_values": True}, [0, 0.7, 0, 0.7]),
    ({"k": 3, "keep_values": True}, [0, 0.7, 0.3, 0.7]),
])
def test_wta(params, expected):
    out = drive("wta", params, inputs={"input": X})["out"]
    np.testing.assert_allclose(out[0, 0], expected)


def test_wta_ties_and_zero_input():
    out = drive("wta", {"k": 2}, inputs={"input": [[0.5, 0.5, 0.5, 0.5]]})["out"]
    np.testing.assert_array_equal(out[0, 0], [1, 1, 0, 0])   # lowest indices first
    out = drive("wta", {}, inputs={"input": [[0.0, 0.0, 0.0]]})["out"]
    np.testing.assert_array_equal(out[0, 0], [1, 0, 0])      # always a winner


def test_wta_maps_and_batches():
    x = np.array([[[[0.0, 2.0], [3.0, 1.0]], [[5.0, 0.0], [0.0, 5.0]]]])  # (T=1, B=2, 2, 2)
    out = drive("wta", {}, inputs={"input": x}, batch=2)["out"]
    np.testing.assert_array_equal(out[0, 0], [[0, 0], [1, 0]])   # 3 at (1, 0)
    np.testing.assert_array_equal(out[0, 1], [[1, 0], [0, 0]])   # the tie 5 vs 5: flat index 0


def test_wta_k_larger_than_the_input(tmp_path):
    with pytest.raises(NetworkError, match="k = 5 winners among 3"):
        run_yaml(tmp_path, """\
            groups:
              a: {type: constant, size: 3}
              w: {type: wta, k: 5}
            links:
              - {from: a, to: w}
            """)
