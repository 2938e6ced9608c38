"""product, concat, select, noise: values checked by hand."""
import numpy as np
import pytest

from neurosim.engine import Engine, group_seed
from neurosim.errors import NetworkError
from neurosim.network import load_network
from neurosim.testing import drive


# -- product --------------------------------------------------------------------------------------
def test_product_of_two_and_three_operands():
    # [1, 2, 3] * [4, 0.5, -1] = [4, 1, -3]; times c = [2, 2, 0.5]: [8, 2, -1.5]
    a, b, c = [[1.0, 2.0, 3.0]], [[4.0, 0.5, -1.0]], [[2.0, 2.0, 0.5]]
    out = drive("product", inputs={"a": a, "b": b})["out"]
    np.testing.assert_array_equal(out[0, 0], [4.0, 1.0, -3.0])
    out = drive("product", inputs={"a": a, "b": b, "c": c})["out"]
    np.testing.assert_array_equal(out[0, 0], [8.0, 2.0, -1.5])


def test_product_scalar_gate_in_either_port_and_over_time():
    # a gate (1,) multiplies every neuron: gate 0 then 1 then 0.5 on [2, -4]
    x = [[2.0, -4.0]] * 3
    gate = [[0.0], [1.0], [0.5]]
    for inputs in ({"a": x, "b": gate}, {"a": gate, "b": x}):
        out = drive("product", inputs=inputs)["out"][:, 0]
        np.testing.assert_array_equal(out, [[0.0, 0.0], [2.0, -4.0], [1.0, -2.0]])


def test_product_link_weights_apply_before_the_product():
    # a one_to_one link of weight 3 into b: 2 * (3 * 5) = 30
    out = drive("product", inputs={"a": [[2.0]], "b": [[5.0]]}, links={"b": {"weight": 3.0}})["out"]
    assert out[0, 0, 0] == 30.0


def test_product_refuses_different_shapes():
    with pytest.raises(NetworkError, match=r"same shape.*a \(2,\), b \(3,\)"):
        drive("product", inputs={"a": [[1.0, 2.0]], "b": [[1.0, 2.0, 3.0]]})


def test_product_needs_two_operands():
    with pytest.raises(NetworkError, match=r"required port g\.b"):
        drive("product", inputs={"a": [[1.0]]})


# -- concat ---------------------------------------------------------------------------------------
def test_concat_in_port_order_flattening_row_by_row():
    # a (2, 2) [[1, 2], [3, 4]] and b (3,) [5, 6, 7]: [1, 2, 3, 4, 5, 6, 7]; the links are given
    # b first (dict order of the inputs), the order is still a then b
    out = drive("concat", inputs={"b": [[5.0, 6.0, 7.0]], "a": [[[1.0, 2.0], [3.0, 4.0]]]})["out"]
    np.testing.assert_array_equal(out[0, 0], [1, 2, 3, 4, 5, 6, 7])


def test_concat_skips_unconnected_ports_and_batches():
    # a and c only (b unconnected): [a, c]; batch 2, each sample its own
    a = np.array([[[1.0], [2.0]]])                  # (T=1, B=2, 1)
    c = np.array([[[10.0, 20.0], [30.0, 40.0]]])    # (T=1, B=2, 2)
    out = drive("concat", inputs={"a": a, "c": c}, batch=2)["out"]
    np.testing.assert_array_equal(out[0], [[1, 10, 20], [2, 30, 40]])


def test_concat_along_an_axis_keeps_the_rows():
    # axis 1: a (2, 3) and b (2, 1) point by point, [[1, 2, 3, 7], [4, 5, 6, 8]]; axis 0: rows
    # of a then rows of c (1, 3)
    a, b, c = [[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]], [[[7.0], [8.0]]], [[[9.0, 9.5, 10.0]]]
    out = drive("concat", {"axis": 1}, inputs={"a": a, "b": b})["out"]
    np.testing.assert_array_equal(out[0, 0], [[1, 2, 3, 7], [4, 5, 6, 8]])
    out = drive("concat", {"axis": 0}, inputs={"a": a, "c": c})["out"]
    np.testing.assert_array_equal(out[0, 0], [[1, 2, 3], [4, 5, 6], [9, 9.5, 10]])
    a2 = [[[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], [[2.0, 4.0, 6.0], [8.0, 10.0, 12.0]]]]   # (T=1, B=2, 2, 3)
    two = drive("concat", {"axis": 1}, inputs={"a": a2, "b": [[[[7.0], [8.0]], [[70.0], [80.0]]]]}, batch=2)["out"]
    np.testing.assert_array_equal(two[0, 0], [[1, 2, 3, 7], [4, 5, 6, 8]])
    np.testing.assert_array_equal(two[0, 1], [[2, 4, 6, 70], [8, 10, 12, 80]])


def test_concat_along_an_axis_refuses_operands_that_do_not_fit():
    with pytest.raises(NetworkError, match=r"axis 1.*a \(2, 3\), b \(3, 1\)"):
        drive("concat", {"axis": 1}, inputs={"a": [[[1.0] * 3] * 2], "b": [[[1.0]] * 3]})
    with pytest.raises(NetworkError, match=r"axis 1.*same rank"):
        drive("concat", {"axis": 1}, inputs={"a": [[[1.0] * 3] * 2], "b": [[1.0, 2.0]]})


# -- select ---------------------------------------------------------------------------------------
MAP = np.arange(12.0).reshape(3, 4)                 # row l = [4l, 4l+1, 4l+2, 4l+3]


@pytest.mark.parametrize("params, expected", [
    ({"index": 1}, [4, 5, 6, 7]),                                   # one row: (4,)
    ({"index": -1}, [8, 9, 10, 11]),                                # the last row
    ({"index": [2, 0]}, [[8, 9, 10, 11], [0, 1, 2, 3]]),            # rows in the given order
    ({"range": [1, 3]}, [[4, 5, 6, 7], [8, 9, 10, 11]]),            # rows 1, 2
    ({"index": 3, "axis": 1}, [3, 7, 11]),                          # one column
    ({"range": [0, 4, 2], "axis": 1}, [[0, 2], [4, 6], [8, 10]]),   # columns 0, 2
    ({"index": [5, 11, 0], "flatten": True}, [5, 11, 0]),           # flat indices
    ({"range": [9, 12], "flatten": True}, [9, 10, 11]),
])
def test_select(params, expected):
    out = drive("select", params, inputs={"input": [MAP]})["out"]
    np.testing.assert_array_equal(out[0, 0], expected)


@pytest.mark.parametrize("params, expected", [
    ({"index": 2}, [12.0]), ({"index": -1}, [13.0]), ({"index": [2]}, [12.0]),
])
def test_select_one_neuron_of_a_vector_is_a_one_neuron_vector(params, expected):
    # index: 2 of (10, 11, 12, 13) is (1,), like any one-neuron output (a 0-d scalar fitted no port)
    res = drive("select", params, inputs={"input": [np.array([10.0, 11.0, 12.0, 13.0])]})
    assert res["out"].shape[2:] == (1,)
    np.testing.assert_array_equal(res["out"][0, 0], expected)


@pytest.mark.parametrize("params, message", [
    ({"index": 3}, "index 3 is outside axis 0 of size 3"),
    ({"index": [0, -4]}, "index -4 is outside"),
    ({"index": 0, "axis": 2}, "axis 2 of an input of shape"),
    ({"range": [3, 5]}, "selects nothing"),
    ({"index": []}, "at least 1 item"),                     # was an empty (0, 4) output
])
def test_select_bad_selection_names_the_group(params, message):
    with pytest.raises(NetworkError, match=message):
        drive("select", params, inputs={"input": [MAP]})


@pytest.mark.parametrize("params", [{}, {"index": 0, "range": [0, 1]}, {"range": [0, 2, 0]}])
def test_select_needs_one_selection(params):
    with pytest.raises(NetworkError):
        drive("select", params, inputs={"input": [MAP]})


# -- noise ----------------------------------------------------------------------------------------
def _noise_net(tmp_path, params, seed=3):
    p = tmp_path / "net.yaml"
    p.write_text(f"seed: {seed}\ngroups:\n  n: {{type: noise, {params}}}\n")
    return Engine(load_network(p))


def test_noise_draws_from_the_groups_own_rng(tmp_path):
    # the group's RNG is seeded from (network seed, group name): its draws, one (B, size) per tick
    eng = _noise_net(tmp_path, "dist: gaussian, size: 3, mean: 1.0, std: 0.5")
    rng = np.random.default_rng(group_seed(3, "n"))
    for _ in range(3):
        eng.step()
        np.testing.assert_array_equal(eng.output("n"), rng.normal(1.0, 0.5, (1, 3)))
    eng = _noise_net(tmp_path, "dist: uniform, size: 2, low: -2.0, high: -1.0")
    rng = np.random.default_rng(group_seed(3, "n"))
    eng.step()
    np.testing.assert_array_equal(eng.output("n"), rng.uniform(-2.0, -1.0, (1, 2)))


def test_noise_statistics_and_seeds(tmp_path):
    out = drive("noise", {"size": 4000, "mean": 2.0, "std": 3.0}, steps=1)["out"][0, 0]
    assert abs(out.mean() - 2.0) < 0.2 and abs(out.std() - 3.0) < 0.15     # 4000 draws: se 0.05, 0.03
    out = drive("noise", {"dist": "uniform", "size": 4000, "low": 1.0, "high": 3.0}, steps=1)["out"][0, 0]
    assert out.min() >= 1.0 and out.max() < 3.0 and abs(out.mean() - 2.0) < 0.05
    a = drive("noise", {"size": 5}, steps=4, seed=1)["out"]
    b = drive("noise", {"size": 5}, steps=4, seed=1)["out"]
    c = drive("noise", {"size": 5}, steps=4, seed=2)["out"]
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert not np.array_equal(a[0], a[1])                      # a new draw every tick


def test_noise_repeats_after_a_reset(tmp_path):
    eng = _noise_net(tmp_path, "size: 2")
    eng.run(2)
    first = eng.output("n").copy()
    eng.reset()
    eng.run(2)
    np.testing.assert_array_equal(eng.output("n"), first)


def test_noise_bounds_checked(tmp_path):
    with pytest.raises(NetworkError, match="high"):
        _noise_net(tmp_path, "dist: uniform, low: 2.0, high: 1.0")
