"""population_code and decode: values checked by hand, and decode(code(v)) == v."""
import textwrap

import numpy as np
import pytest

from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.network import load_network
from neurosim.testing import drive


def code(params, values):
    return drive("population_code", params, inputs={"input": np.asarray(values, float)[:, None]})["out"][:, 0]


def decode(params, codes):
    return drive("decode", params, inputs={"input": codes})["out"][:, 0, 0]


CIRC4 = {"size": 4, "sigma": 90.0, "circular": True}  # neurons prefer 0, 90, 180, 270 degrees


def test_circular_gaussian_code():
    # v = 45: d = 45, -45, -135, 135; exp(-45^2 / (2 90^2)) = exp(-0.125) = 0.882497,
    # exp(-135^2 / 16200) = exp(-1.125) = 0.324652
    np.testing.assert_allclose(code(CIRC4, [45.0])[0], [0.882497, 0.882497, 0.324652, 0.324652], atol=1e-6)


def test_code_of_the_sum_of_several_links():
    # 30 + 15 on two links: the code of 45 (a reading plus its noise needs no adder group)
    out = drive("population_code", CIRC4, inputs={"input": np.array([[30.0]]), "input#2": np.array([[15.0]])})
    np.testing.assert_allclose(out["out"][0, 0], [0.882497, 0.882497, 0.324652, 0.324652], atol=1e-6)


def test_circular_code_wraps_around():
    # v = 350: d = 350 -> -10, 260 -> -100, 170, 80 (wrapped into (-180, 180]);
    # exp(-100/16200) = 0.993846, exp(-10000/16200) = 0.539408, exp(-28900/16200) = 0.167973,
    # exp(-6400/16200) = 0.673638
    np.testing.assert_allclose(code(CIRC4, [350.0])[0], [0.993846, 0.539408, 0.167973, 0.673638], atol=1e-6)
    # -10 and 710 are the same angle
    np.testing.assert_allclose(code(CIRC4, [-10.0, 710.0]), code(CIRC4, [350.0, 350.0]), atol=1e-12)


LINE = {"size": 6, "sigma": 2.0, "range": [0.0, 10.0], "tuning": "triangular"}  # prefer 0, 2, 4, 6, 8, 10


def test_triangular_code_on_a_range():
    # v = 3: neurons 2 and 4 at distance 1: 1 - 1/2 = 0.5 each
    # v = 4.5: neuron 4 at 0.5 -> 0.75, neuron 6 at 1.5 -> 0.25, neuron 2 at 2.5 -> 0
    np.testing.assert_allclose(code(LINE, [3.0, 4.5]), [[0, 0.5, 0.5, 0, 0, 0], [0, 0, 0.75, 0.25, 0, 0]])


def test_gaussian_code_on_a_range():
    # range [0, 1] on 3 neurons: prefer 0, 0.5, 1; sigma 0.5, v = 0.25:
    # d = 0.25, -0.25, -0.75 -> exp(-0.0625 / 0.5) = 0.882497, 0.882497, exp(-0.5625 / 0.5) = 0.324652
    np.testing.assert_allclose(code({"size": 3, "sigma": 0.5}, [0.25])[0], [0.882497, 0.882497, 0.324652], atol=1e-6)


def test_decode_population_vector_circular():
    # [1, 1, 0, 0]: (cos 0 + cos 90, sin 0 + sin 90) = (1, 1) -> 45
    # [0, 0, 1, 1]: (cos 180 + cos 270, sin 180 + sin 270) = (-1, -1) -> -135 = 225
    # [1, 0, 0, 1]: (1, -1) -> -45 = 315;  all zero: 0
    codes = [[1, 1, 0, 0], [0, 0, 1, 1], [1, 0, 0, 1], [0, 0, 0, 0]]
    np.testing.assert_allclose(decode(CIRC4, codes), [45.0, 225.0, 315.0, 0.0], atol=1e-9)


def test_decode_weighted_mean_on_a_range():
    # (2 * 0.5 + 4 * 0.5) / 1 = 3; (4 * 0.75 + 6 * 0.25) / 1 = 4.5; (0 * 1 + 10 * 3) / 4 = 7.5
    codes = [[0, 0.5, 0.5, 0, 0, 0], [0, 0, 0.75, 0.25, 0, 0], [1, 0, 0, 0, 0, 3]]
    np.testing.assert_allclose(decode(LINE, codes), [3.0, 4.5, 7.5])
    assert decode(LINE, [[0, 0, 0, 0, 0, 0]])[0] == 5.0  # nothing: the middle of the range


def test_decode_argmax():
    codes = [[0.2, 0.9, 0.9, 0.1]]  # neuron 1 wins the tie
    assert decode({**CIRC4, "method": "argmax"}, codes)[0] == 90.0
    # 4 neurons on [0, 10] prefer 0, 10/3, 20/3, 10
    assert decode({"size": 4, "range": [0, 10], "method": "argmax"}, codes)[0] == pytest.approx(10 / 3)


def test_decode_of_a_circular_code_gives_the_angle_back():
    params = {"size": 36, "sigma": 20.0, "circular": True}
    angles = np.linspace(0.0, 359.5, 720)
    back = decode(params, code(params, angles))
    err = (back - angles + 180.0) % 360.0 - 180.0
    assert np.abs(err).max() < 1e-6      # the population vector of an evenly sampled ring is exact
    assert back.min() >= 0.0 and back.max() < 360.0


def test_decode_of_a_code_on_a_range_gives_the_value_back():
    values = np.linspace(2.0, 8.0, 61)
    tri = {"size": 11, "sigma": 2.0, "range": [0.0, 10.0], "tuning": "triangular"}
    np.testing.assert_allclose(decode(tri, code(tri, values)), values, atol=1e-12)  # hat functions: exact
    gauss = {"size": 11, "sigma": 1.0, "range": [0.0, 10.0]}
    # gaussians: away from the ends the truncated tails pull the mean by less than 0.02
    np.testing.assert_allclose(decode(gauss, code(gauss, values)), values, atol=0.02)


def test_code_then_decode_in_one_network(tmp_path):
    path = tmp_path / "net.yaml"
    path.write_text(textwrap.dedent("""\
        groups:
          v: {type: constant, value: 123.0}
          c: {type: population_code, size: 36, sigma: 15, circular: true}
          d: {type: decode, size: 36, sigma: 15, circular: true}
        links:
          - {from: v, to: c}
          - {from: c, to: d}
        """))
    eng = Engine(load_network(path))
    eng.run(1)
    assert eng.output("d")[0, 0] == pytest.approx(123.0)


def test_code_errors(tmp_path):
    path = tmp_path / "net.yaml"
    path.write_text("groups:\n  c: {type: population_code, size: 5, sigma: 1, range: [1, 1]}\n")
    with pytest.raises(NetworkError, match="lo < hi"):
        load_network(path)
    path.write_text(textwrap.dedent("""\
        groups:
          v: {type: constant, size: 2}
          c: {type: population_code, size: 5, sigma: 1}
        links:
          - {from: v, to: c}
        """))
    with pytest.raises(NetworkError, match="equal shapes") as info:
        Engine(load_network(path))  # the input is a scalar, shape (1,)
    assert info.value.loc.line == 5
