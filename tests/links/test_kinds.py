"""The built-in link kinds, checked against hand-computed values."""
import re
import textwrap

import numpy as np
import pytest

from neurosim import registry
from neurosim.engine import Engine
from neurosim.errors import NetworkError, ShapeError
from neurosim.network import load_network
from neurosim.params import validate
from neurosim.testing import drive

registry.load_builtins()


def make(kind, src_shape, port_shape, seed=0, **opts):
    """A built link of ``kind`` with its own RNG, outside any network."""
    cls = registry.LINK_KINDS[kind]
    p = validate(cls.Params, {"from": "a", "to": "b", "kind": kind, **opts}, f"link ({kind})")
    link = cls(p, p, np.random.default_rng(seed))
    link.out_shape = link.build(tuple(src_shape), None if port_shape is None else tuple(port_shape))
    return link


# -- one_to_one -----------------------------------------------------------------------------------
def test_one_to_one_scalar_weight_through_the_engine():
    # out = 2.5 * x: [1, -2, 4] -> [2.5, -5, 10]
    out = drive("neurons", {"size": 3}, inputs={"input": [[1.0, -2.0, 4.0]]}, links={"input": {"weight": 2.5}})
    np.testing.assert_allclose(out["out"][0, 0], [2.5, -5.0, 10.0])


def test_one_to_one_default_passes_the_source_through():
    link = make("one_to_one", (3,), (3,))
    x = np.array([[1.0, 2.0, 3.0]])
    assert link.W is None
    assert link.forward(x) is x and link.pre is x


def test_one_to_one_learnable_has_one_weight_per_neuron():
    link = make("one_to_one", (3,), (3,), learn=True, weight=0.5)
    np.testing.assert_array_equal(link.W, [0.5, 0.5, 0.5])
    link.W[1] = 2.0
    # out = W * x = [0.5 * 2, 2 * 2, 0.5 * 2]
    np.testing.assert_allclose(link.forward(np.array([[2.0, 2.0, 2.0]])), [[1.0, 4.0, 1.0]])
    # an explicit init wins over weight
    assert np.all(make("one_to_one", (3,), (3,), learn=True, init="zeros").W == 0)


def test_one_to_one_shape_mismatch():
    with pytest.raises(ShapeError):
        make("one_to_one", (3,), (2,))
    assert make("one_to_one", (2, 2), None).out_shape == (2, 2)  # a port that takes any shape


# -- one_to_all -----------------------------------------------------------------------------------
def test_one_to_all_sums_weighted_sources():
    link = make("one_to_all", (3,), (2,), init={"dist": "constant", "value": 0.5})
    assert link.W.shape == (2, 3)
    # each target: 0.5 * (1 + 2 + 3) = 3
    np.testing.assert_allclose(link.forward(np.array([[1.0, 2.0, 3.0]])), [[3.0, 3.0]])
    link.W = np.array([[1.0, 0.0, -1.0], [0.0, 2.0, 0.0]])
    # [1 - 3, 2 * 2] = [-2, 4]; second sample [0 - 1, 2 * 1] = [-1, 2]
    np.testing.assert_allclose(link.forward(np.array([[1.0, 2.0, 3.0], [0.0, 1.0, 1.0]])), [[-2.0, 4.0], [-1.0, 2.0]])


def test_one_to_all_reshapes_to_the_port():
    link = make("one_to_all", (2,), (2, 3))
    assert link.W.shape == (6, 2)
    # constant 1: every target gets 1 + 2 = 3
    np.testing.assert_allclose(link.forward(np.array([[1.0, 2.0]])), np.full((1, 2, 3), 3.0))


def test_one_to_all_default_init():
    assert np.all(make("one_to_all", (3,), (2,)).W == 1.0)                # fixed: constant 1
    assert np.all(make("one_to_all", (3,), (2,), learn=True).W == 0.0)    # learnable: zeros


def test_one_to_all_needs_a_port_shape():
    with pytest.raises(ShapeError, match="declared size"):
        make("one_to_all", (3,), None)


# -- init distributions ---------------------------------------------------------------------------
SHAPE = (50, 40)  # 2000 weights


def test_init_zeros_and_constant():
    assert make("one_to_all", (40,), (50,), init="zeros").W.shape == SHAPE
    assert np.all(make("one_to_all", (40,), (50,), init="zeros").W == 0.0)
    w = make("one_to_all", (40,), (50,), init={"dist": "constant", "value": -0.3}).W
    assert w.shape == SHAPE and np.all(w == -0.3)


def test_init_uniform_range_and_mean():
    w = make("one_to_all", (40,), (50,), init={"dist": "uniform", "low": -1.0, "high": 2.0}).W
    assert w.shape == SHAPE
    assert w.min() >= -1.0 and w.max() < 2.0
    # mean (low + high) / 2 = 0.5; sd of the mean = 3 / sqrt(12) / sqrt(2000) = 0.019
    assert abs(w.mean() - 0.5) < 0.08
    # both halves of the range are used
    assert w.min() < -0.9 and w.max() > 1.9
    w = make("one_to_all", (40,), (50,), init="uniform").W   # defaults low 0, high 1
    assert 0.0 <= w.min() and w.max() < 1.0


def test_init_normal_moments():
    w = make("one_to_all", (40,), (50,), init={"dist": "normal", "mean": 1.0, "std": 0.5}).W
    assert w.shape == SHAPE
    # sd of the sample mean = 0.5 / sqrt(2000) = 0.011; of the sample std about 0.5 / sqrt(4000) = 0.008
    assert abs(w.mean() - 1.0) < 0.05
    assert abs(w.std() - 0.5) < 0.04


@pytest.mark.parametrize("init", ["uniform", "normal"])
def test_init_is_reproducible_from_the_seed(init):
    a = make("one_to_all", (40,), (50,), seed=3, init=init).W
    b = make("one_to_all", (40,), (50,), seed=3, init=init).W
    c = make("one_to_all", (40,), (50,), seed=4, init=init).W
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_init_seeded_by_the_network(tmp_path):
    path = tmp_path / "net.yaml"
    path.write_text(textwrap.dedent("""\
        groups:
          a: {type: constant, size: 4}
          b: {type: neurons, size: 3}
        links:
          - {from: a, to: b, kind: one_to_all, init: {dist: normal, std: 1.0}}
        """))
    spec = load_network(path)
    w1, w2 = Engine(spec).links[0].W, Engine(spec).links[0].W
    w3 = Engine(spec, seed=1).links[0].W
    np.testing.assert_array_equal(w1, w2)
    assert not np.array_equal(w1, w3)


def test_init_explicit_matrix():
    # one_to_all W is (n_target, n_source): [[1, 2, 3], [4, 5, 6]] maps [1, 0, -1] to [1 - 3, 4 - 6]
    link = make("one_to_all", (3,), (2,), init={"matrix": [[1, 2, 3], [4, 5, 6]]})
    np.testing.assert_array_equal(link.W, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(link.forward(np.array([[1.0, 0.0, -1.0]])), [[-2.0, -2.0]])
    # a learnable one_to_one: one weight per neuron, a 1-D matrix
    np.testing.assert_array_equal(make("one_to_one", (3,), (3,), learn=True, init={"matrix": [1, 2, 3]}).W, [1, 2, 3])
    # random: the given weights outside the mask are zeroed (p = 1: all kept)
    np.testing.assert_array_equal(make("random", (2,), (2,), p=1.0, init={"matrix": [[1, 2], [3, 4]]}).W,
                                  [[1, 2], [3, 4]])


def test_init_explicit_matrix_wrong_shape():
    expected = r"init matrix has shape \(3, 2\); the weights of this link have shape \(2, 3\)"
    with pytest.raises(ShapeError, match=expected):
        make("one_to_all", (3,), (2,), init={"matrix": [[1, 2], [3, 4], [5, 6]]})


@pytest.mark.parametrize("init, match", [
    ({"matrix": [[1.0]], "file": "w.npy"}, "a matrix or a file, not both"),
    ({"dist": "normal", "matrix": [[1.0]]}, "a dist or explicit weights"),
])
def test_init_explicit_conflicts(init, match):
    with pytest.raises(NetworkError, match=match):
        make("one_to_all", (1,), (1,), init=init)


NPY_NET = """\
    name: npy
    groups:
      a: {{type: constant, value: [1.0, 2.0]}}
      b: {{type: neurons, size: 3}}
    links:
      - {{from: a, to: b, kind: one_to_all, init: {{file: {file}}}}}
    """


def test_init_from_an_npy_file_relative_to_the_network_file(tmp_path, monkeypatch):
    (tmp_path / "w").mkdir()
    w = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    np.save(tmp_path / "w" / "b.npy", w)
    (tmp_path / "net.yaml").write_text(textwrap.dedent(NPY_NET.format(file="w/b.npy")))
    monkeypatch.chdir(tmp_path / "w")                  # not the current directory
    eng = Engine(load_network(tmp_path / "net.yaml"))
    np.testing.assert_array_equal(eng.links[0].W, w)
    eng.step()
    np.testing.assert_array_equal(eng.output("b"), [[1.0, 2.0, 1.5]])   # W @ [1, 2]


@pytest.mark.parametrize("content, match", [
    (np.zeros((2, 3)), r"init file '.*b\.npy' has shape \(2, 3\); the weights of this link have shape \(3, 2\)"),
    (None, r"cannot read init file '.*b\.npy'"),
])
def test_init_file_errors_name_the_link_line(tmp_path, content, match):
    if content is not None:
        np.save(tmp_path / "b.npy", content)
    path = tmp_path / "net.yaml"
    path.write_text(textwrap.dedent(NPY_NET.format(file="b.npy")))
    with pytest.raises(NetworkError, match=match) as info:
        Engine(load_network(path))
    assert info.value.loc.file == str(path) and info.value.loc.line == 6     # the link's line
    assert "link from a.out to b.input" in info.value.message and "does not fit" not in info.value.message
    assert info.value.key == "init"


@pytest.mark.parametrize("init, key, match", [
    ("{matrix: [[1, 2], [3]]}", "init", "rows of an init matrix must have the same length"),   # was numpy's
    ("{dist: uniform, low: 1, high: 0}", "init", r"low \(1\) must not be above high \(0\)"),  # "inhomogeneous"
    ("{dist: normal, std: 1.0e+300}", "init.std", "less than or equal to 1000000"),
    ("{dist: constant, value: -1.0e+300}", "init.value", "greater than or equal to -1000000"),
    ("{matrix: [[1, 2], [3, 4]], file: w.npy}", "init", "a matrix or a file, not both"),     # not 'init.function-after[...]'
])
def test_init_that_cannot_give_weights_is_refused_at_its_key(error, init, key, match):
    e = error(f"""
    groups:
      s: {{type: constant, value: [1.0, 2.0]}}
      a: {{type: neurons, size: 2}}
    links:
      - {{from: s, to: a, kind: one_to_all, init: {init}}}
    """)
    assert e.key == key and e.loc.line == 5 and re.search(match, e.message), str(e)
    assert "or input should be" not in e.message                 # not the reasons of the dist names too


@pytest.mark.parametrize("content, match", [
    (np.array([[1.0, np.nan], [0.0, 1.0], [1.0, 1.0]]), "holds NaN or infinite values"),   # as a matrix would
    (np.array([[1 + 2j, 0], [0, 1], [1, 1]]), "holds complex128 values, not real numbers"),  # was dropped
    (np.full((3, 2), 1e7), r"holds weights beyond ±1e\+06"),
    ("a: 1\n", "not an NPY file: save the array with numpy.save"),                          # was "pickled"
])
def test_init_file_that_is_not_real_finite_weights_is_refused(tmp_path, content, match):
    if isinstance(content, str):
        (tmp_path / "b.npy").write_text(content)
    else:
        np.save(tmp_path / "b.npy", content)
    path = tmp_path / "net.yaml"
    path.write_text(textwrap.dedent(NPY_NET.format(file="b.npy")))
    with pytest.raises(NetworkError, match=match) as info:
        Engine(load_network(path))
    assert info.value.key == "init" and info.value.loc.line == 6


# -- one_to_neighborhood --------------------------------------------------------------------------
def test_neighborhood_explicit_kernel_without_wrap():
    link = make("one_to_neighborhood", (5,), (5,), kernel=[1.0, 2.0, 3.0])
    x = np.array([[1.0, 0.0, 0.0, 0.0, 2.0]])
    # out[i] = 1 x[i-1] + 2 x[i] + 3 x[i+1], zero outside:
    # i=0: 2*1 = 2; i=1: 1*1 = 1; i=2: 0; i=3: 3*2 = 6; i=4: 2*2 = 4
    np.testing.assert_allclose(link.forward(x), [[2.0, 1.0, 0.0, 6.0, 4.0]])


def test_neighborhood_explicit_kernel_with_wrap():
    link = make("one_to_neighborhood", (5,), (5,), kernel=[1.0, 2.0, 3.0], wrap=True)
    x = np.array([[1.0, 0.0, 0.0, 0.0, 2.0]])
    # as above, plus x[-1] = x[4] = 2 reaching i=0 (1*2) and x[5] = x[0] = 1 reaching i=4 (3*1):
    # i=0: 2 + 2 = 4; i=4: 4 + 3 = 7
    np.testing.assert_allclose(link.forward(x), [[4.0, 1.0, 0.0, 6.0, 7.0]])


def test_neighborhood_box_wrap_vs_not():
    x = np.array([[1.0, 2.0, 3.0, 4.0]])
    # radius 1, weight 0.5: out[i] = 0.5 (x[i-1] + x[i] + x[i+1])
    plain = make("one_to_neighborhood", (4,), (4,), kernel="box", weight=0.5)
    # [0.5 (0+1+2), 0.5 (1+2+3), 0.5 (2+3+4), 0.5 (3+4+0)]
    np.testing.assert_allclose(plain.forward(x), [[1.5, 3.0, 4.5, 3.5]])
    ring = make("one_to_neighborhood", (4,), (4,), kernel="box", weight=0.5, wrap=True)
    # the ends see each other: [0.5 (4+1+2), ..., 0.5 (3+4+1)]
    np.testing.assert_allclose(ring.forward(x), [[3.5, 3.0, 4.5, 4.0]])


def test_neighborhood_gaussian_impulse_response():
    link = make("one_to_neighborhood", (11,), (11,), kernel="gaussian", sigma=1.0)
    assert link.kernel.shape == (7,)  # radius ceil(3 sigma) = 3
    x = np.zeros((1, 11))
    x[0, 5] = 1.0
    # exp(-d^2 / 2) for d = 0, 1, 2, 3: 1, 0.606531, 0.135335, 0.011109; 0 beyond the radius
    g = [0.0, 0.0, 0.011109, 0.135335, 0.606531, 1.0, 0.606531, 0.135335, 0.011109, 0.0, 0.0]
    np.testing.assert_allclose(link.forward(x)[0], g, atol=1e-6)
    # with a radius of 1 only d = -1, 0, 1 remain
    link = make("one_to_neighborhood", (11,), (11,), kernel="gaussian", sigma=1.0, radius=1)
    np.testing.assert_allclose(link.forward(x)[0, 3:8], [0.0, 0.606531, 1.0, 0.606531, 0.0], atol=1e-6)


def test_neighborhood_weight_scales_explicit_and_gaussian_kernels():
    x = np.zeros((1, 7))
    x[0, 3] = 1.0
    # explicit [1, 2, 3] times weight 2: the impulse at 3 gives out[2] = 2*3, out[3] = 2*2, out[4] = 2*1
    out = drive("neurons", {"size": 7}, inputs={"input": x},
                links={"input": {"kind": "one_to_neighborhood", "kernel": [1.0, 2.0, 3.0], "weight": 2.0}})
    np.testing.assert_allclose(out["out"][0], [[0, 0, 6, 4, 2, 0, 0]])
    # gaussian sigma 2, radius 2, weight 0.5: 0.5 exp(-d^2 / 8) for d = 0, 1, 2:
    # 0.5, 0.5 * 0.882497 = 0.441248, 0.5 * 0.606531 = 0.303265
    link = make("one_to_neighborhood", (7,), (7,), kernel="gaussian", sigma=2.0, radius=2, weight=0.5)
    np.testing.assert_allclose(link.forward(x)[0], [0, 0.303265, 0.441248, 0.5, 0.441248, 0.303265, 0], atol=1e-6)


def test_neighborhood_kernel_wider_than_a_wrapped_map():
    link = make("one_to_neighborhood", (3,), (3,), kernel="box", radius=2, wrap=True)
    # 5 taps on a ring of 3: neuron i sees i-2, i-1, i, i+1, i+2 = every neuron once, i-2 and i+1
    # being the same one: x = [1, 10, 100] -> i=0: x1 + x2 + x0 + x1 + x2 = 221
    np.testing.assert_allclose(link.forward(np.array([[1.0, 10.0, 100.0]])), [[221.0, 212.0, 122.0]])


def test_neighborhood_2d_orientation_and_wrap():
    kernel = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    x = np.arange(9.0).reshape(1, 3, 3)  # [[0 1 2] [3 4 5] [6 7 8]]
    # out[i, j] = x[i-1, j] + x[i, j-1] (the kernel's taps above and to the left)
    plain = make("one_to_neighborhood", (3, 3), (3, 3), kernel=kernel).forward(x)
    np.testing.assert_allclose(plain[0], [[0, 0, 1], [0, 4, 6], [3, 10, 12]])
    # wrapped: (0,0) = x[2,0] + x[0,2] = 6 + 2; (0,1) = x[2,1] + x[0,0] = 7; (0,2) = 8 + 1;
    # (1,0) = x[0,0] + x[1,2] = 5; (2,0) = x[1,0] + x[2,2] = 11
    ring = make("one_to_neighborhood", (3, 3), (3, 3), kernel=kernel, wrap=True).forward(x)
    np.testing.assert_allclose(ring[0], [[8, 7, 9], [5, 4, 6], [11, 10, 12]])


def test_neighborhood_2d_box_counts_neighbours():
    ones = np.ones((1, 3, 3))
    plain = make("one_to_neighborhood", (3, 3), (3, 3), kernel="box").forward(ones)
    # 3x3 box: corners see 4 cells, edges 6, the centre 9
    np.testing.assert_allclose(plain[0], [[4, 6, 4], [6, 9, 6], [4, 6, 4]])
    ring = make("one_to_neighborhood", (3, 3), (3, 3), kernel="box", wrap=True).forward(ones)
    np.testing.assert_allclose(ring[0], np.full((3, 3), 9.0))


def test_neighborhood_keeps_samples_apart():
    link = make("one_to_neighborhood", (3,), (3,), kernel=[1.0, 1.0, 1.0], wrap=True)
    x = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 5.0]])
    # every neuron of a 3-ring sees all three: each row's sum, not mixed with the other row
    np.testing.assert_allclose(link.forward(x), [[1.0, 1.0, 1.0], [5.0, 5.0, 5.0]])


def test_neighborhood_learnable_kernel_is_W():
    fixed = make("one_to_neighborhood", (5,), (5,), kernel="box")
    assert fixed.W is None
    link = make("one_to_neighborhood", (5,), (5,), kernel="box", learn=True)
    np.testing.assert_array_equal(link.W, [1.0, 1.0, 1.0])
    link.W[:] = [0.0, 0.0, 2.0]  # a learning rule changes W: out[i] = 2 x[i+1]
    np.testing.assert_allclose(link.forward(np.array([[1.0, 2.0, 3.0, 4.0, 5.0]])), [[4.0, 6.0, 8.0, 10.0, 0.0]])


def test_neighborhood_through_the_engine():
    out = drive("neurons", {"size": 5}, inputs={"input": [[1.0, 0.0, 0.0, 0.0, 2.0]]},
                links={"input": {"kind": "one_to_neighborhood", "kernel": [1.0, 2.0, 3.0], "wrap": True}})
    np.testing.assert_allclose(out["out"][0, 0], [4.0, 1.0, 0.0, 6.0, 7.0])  # as in the wrap test


@pytest.mark.parametrize("src, port, opts, msg", [
    ((5,), (4,), {}, "equal map shapes"),
    ((5,), (5,), {"kernel": [1.0, 1.0]}, "odd size"),
    ((5,), (5,), {"kernel": [[1.0]]}, "2-D kernel on a 1-D map"),
    ((2, 2, 2), None, {}, "1-D or 2-D"),
])
def test_neighborhood_errors(src, port, opts, msg):
    with pytest.raises(ShapeError, match=msg):
        make("one_to_neighborhood", src, port, **opts)


def test_neighborhood_kernel_reaches_at_most_the_whole_map():
    """radius: 300000000 on 3 neurons passed `check` and took 14 GB; sigma: 1e300 overflowed np.arange."""
    with pytest.raises(ShapeError, match=r"radius 300000000 is wider than the map \(3,\): a radius of 2"):
        make("one_to_neighborhood", (3,), (3,), kernel="box", radius=300_000_000)
    wide = make("one_to_neighborhood", (3,), (3,), sigma=1e6)            # default radius 3e6 -> 2 (1e300: refused)
    np.testing.assert_allclose(wide.kernel, np.ones(5))                  # flat: every neuron, once
    np.testing.assert_allclose(wide.forward(np.array([[1.0, 10.0, 100.0]])), [[111.0] * 3])
    # without wrap, taps beyond n - 1 see only the zero padding: the same numbers as before
    x = np.array([[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]])
    k = np.exp(-np.arange(-3, 4) ** 2 / 2.0)                            # sigma 1: radius 3
    from scipy.ndimage import correlate
    expected = correlate(x, np.outer(k, k)[None], mode="constant")
    np.testing.assert_allclose(make("one_to_neighborhood", (2, 3), (2, 3)).forward(x), expected)
    assert make("one_to_neighborhood", (2, 3), (2, 3)).kernel.shape == (3, 5)   # radii 1 and 2


def test_neighborhood_ragged_kernel_is_refused_at_its_key(error):
    e = error("""
    groups:
      s: {type: constant, value: [1.0, 2.0, 3.0]}
      a: {type: neurons, size: 3}
    links:
      - {from: s, to: a, kind: one_to_neighborhood, kernel: [[1, 2, 3], [1]]}
    """)
    assert e.key == "kernel" and e.loc.line == 5 and "rows of a kernel must have the same length" in e.message


# -- random ---------------------------------------------------------------------------------------
def test_random_p_statistics():
    link = make("random", (300,), (200,), p=0.1)
    assert link.W.shape == (200, 300) and link.mask.shape == (200, 300)
    # 60000 draws: sd of the fraction = sqrt(0.1 * 0.9 / 60000) = 0.0012
    assert abs(link.mask.mean() - 0.1) < 0.006
    # fixed weights default to constant 1, on the mask only
    np.testing.assert_array_equal(link.W, link.mask.astype(float))
    assert not np.any(make("random", (30,), (20,), p=0.0).mask)
    assert np.all(make("random", (30,), (20,), p=1.0).mask)


def test_random_n_sources_per_target():
    link = make("random", (30,), (20,), n=4)
    # every target neuron has exactly 4 distinct sources (a row of the mask)
    np.testing.assert_array_equal(link.mask.sum(axis=1), np.full(20, 4))
    np.testing.assert_array_equal((link.W != 0).sum(axis=1), np.full(20, 4))
    # they differ between target neurons, and every source can be chosen
    assert len({tuple(np.flatnonzero(r)) for r in link.mask}) > 1
    many = make("random", (30,), (400,), n=4)
    assert np.all(many.mask.sum(axis=0) > 0)  # 1600 picks over 30 sources: each expected 53 times


def test_random_weights_from_init():
    link = make("random", (50,), (40,), p=0.5, init={"dist": "uniform", "low": 0.5, "high": 1.0})
    on = link.W[link.mask]
    assert on.min() >= 0.5 and on.max() < 1.0
    assert np.all(link.W[~link.mask] == 0.0)


def test_random_is_reproducible_from_the_seed():
    a = make("random", (50,), (40,), seed=7, p=0.2, init="normal")
    b = make("random", (50,), (40,), seed=7, p=0.2, init="normal")
    c = make("random", (50,), (40,), seed=8, p=0.2, init="normal")
    np.testing.assert_array_equal(a.mask, b.mask)
    np.testing.assert_array_equal(a.W, b.W)
    assert not np.array_equal(a.mask, c.mask)
    d = make("random", (50,), (40,), seed=7, n=3)
    e = make("random", (50,), (40,), seed=7, n=3)
    np.testing.assert_array_equal(d.mask, e.mask)


def test_random_forward():
    link = make("random", (3,), (2,), p=0.5)
    link.W = np.array([[0.0, 2.0, 0.0], [1.0, 0.0, 0.0]])
    # [2 * 2, 1 * 1] = [4, 1]
    np.testing.assert_allclose(link.forward(np.array([[1.0, 2.0, 3.0]])), [[4.0, 1.0]])


def test_random_errors():
    with pytest.raises(ShapeError, match="only 3"):
        make("random", (3,), (2,), n=4)
    with pytest.raises(ShapeError, match="declared size"):
        make("random", (3,), None, p=0.5)
    for opts in ({}, {"p": 0.5, "n": 2}):
        with pytest.raises(NetworkError, match="exactly one of 'p' and 'n'"):
            make("random", (3,), (2,), **opts)
    with pytest.raises(NetworkError, match="greater than or equal to 1"):        # no source at all
        make("random", (3,), (2,), n=0)


# -- modulation -----------------------------------------------------------------------------------
@pytest.mark.parametrize("reduce, index, expected", [
    ("max", 0, [0.9, 3.0]),      # max(0.2, 0.9, 0.4); max(1, 2, 3)
    ("mean", 0, [0.5, 2.0]),     # 1.5 / 3; 6 / 3
    ("sum", 0, [1.5, 6.0]),
    ("value", 2, [0.4, 3.0]),    # neuron 2
    ("value", 0, [0.2, 1.0]),
])
def test_modulation_reductions(reduce, index, expected):
    link = make("modulation", (3,), (1,), reduce=reduce, index=index)
    assert link.W is None and link.out_shape == (1,)
    y = link.forward(np.array([[0.2, 0.9, 0.4], [1.0, 2.0, 3.0]]))
    assert y.shape == (2, 1)
    np.testing.assert_allclose(y[:, 0], expected)


def test_modulation_of_a_map_uses_flat_indices():
    link = make("modulation", (2, 2), None, reduce="value", index=3)
    # [[1, 2], [3, 4]] flat: index 3 -> 4
    np.testing.assert_allclose(link.forward(np.array([[[1.0, 2.0], [3.0, 4.0]]])), [[4.0]])


def test_modulation_through_the_engine():
    out = drive("neurons", {"size": 1}, inputs={"input": [[0.2, 0.9, 0.4], [0.1, 0.0, 0.3]]},
                links={"input": {"kind": "modulation", "reduce": "max"}})
    np.testing.assert_allclose(out["out"][:, 0, 0], [0.9, 0.3])


def test_modulation_gain():
    # gain 0.5 * max(0.2, 0.9, 0.4) = 0.45; gain -2 * mean(1, 2, 3) = -4
    link = make("modulation", (3,), (1,), reduce="max", gain=0.5)
    np.testing.assert_allclose(link.forward(np.array([[0.2, 0.9, 0.4]])), [[0.45]])
    link = make("modulation", (3,), (1,), reduce="mean", gain=-2.0)
    np.testing.assert_allclose(link.forward(np.array([[1.0, 2.0, 3.0]])), [[-4.0]])
    out = drive("neurons", {"size": 1}, inputs={"input": [[0.2, 0.9, 0.4]]},
                links={"input": {"kind": "modulation", "reduce": "sum", "gain": 10.0}})
    np.testing.assert_allclose(out["out"][:, 0, 0], [15.0])


def test_modulation_errors():
    with pytest.raises(ShapeError, match="delivers"):
        make("modulation", (3,), (3,))
    with pytest.raises(ShapeError, match="no weights"):
        make("modulation", (3,), (1,), learn=True)
    with pytest.raises(ShapeError, match="outside"):
        make("modulation", (3,), (1,), reduce="value", index=3)


# -- shape errors become NetworkErrors at the link's line -----------------------------------------
@pytest.mark.parametrize("link, match", [
    ("{from: a, to: b}", "one_to_one needs equal shapes"),
    ("{from: a, to: b, kind: one_to_neighborhood, kernel: box}", "equal map shapes"),
    ("{from: a, to: b, kind: modulation}", "delivers \\(1,\\)"),
    ("{from: a, to: b, kind: random, n: 4}", "only 3"),
    ("{from: a, to: w, kind: one_to_all}", "declared size"),
])
def test_shape_errors_name_the_link_line(tmp_path, link, match):
    path = tmp_path / "net.yaml"
    path.write_text(textwrap.dedent(f"""\
        name: bad
        groups:
          a: {{type: constant, size: 3}}
          b: {{type: neurons, size: 2}}
          w: {{type: wta}}
        links:
          - {{from: a, to: w}}
          - {link}
        """))
    spec = load_network(path)
    with pytest.raises(NetworkError, match=match) as info:
        Engine(spec)
    assert info.value.loc.line == 8  # the second item of links:
    assert info.value.loc.file == str(path)



def test_one_to_all_one_hot_input_gathers_the_same_numbers(monkeypatch):
    # a one-hot (at most one non-zero per sample) input: row b is v_b W[:, i_b], the product's
    # numbers bit for bit, whichever path is taken
    from neurosim.links.kinds import OneToAll
    rng = np.random.default_rng(3)
    link = make("one_to_all", (5,), (3,))
    monkeypatch.setattr(OneToAll, "SPARSE_WORK", 1)           # small: look for the sparse input
    link.W = rng.normal(size=(3, 5))
    link.W[1, 2] = -0.0                         # the product gives +0 there: 0 + (-0) = +0
    x = np.zeros((4, 5))
    x[0, 2], x[1, 4], x[3, 2] = 1.0, 0.25, 1.0      # sample 2 all zero
    dense = x @ link.W.T
    fast = link.forward(x)
    np.testing.assert_array_equal(fast, dense)
    assert not np.signbit(fast[0, 1])                # +0 as the product, not W[1, 2] = -0
    # by hand: sample 1 is 0.25 W[:, 4], sample 2 zeros
    np.testing.assert_array_equal(fast[1], 0.25 * link.W[:, 4])
    np.testing.assert_array_equal(fast[2], [0.0, 0.0, 0.0])
    # inputs the gather must not take: two non-zeros in a sample, a negative one (argmax misses it),
    # and an infinite weight (0 x inf is NaN in the product)
    assert link._one_hot(np.array([[1.0, 0, 1.0, 0, 0]])) is None
    assert link._one_hot(np.array([[0, -2.0, 0, 0, 0]])) is None
    two = np.array([[1.0, 0, 0.5, 0, 0]])
    np.testing.assert_array_equal(link.forward(two), two @ link.W.T)
    link.W[0, 3] = np.inf
    assert link._one_hot(x) is None
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(link.forward(x), x @ link.W.T)    # NaN where the product has NaN


def test_one_to_all_small_batches_multiply(monkeypatch):
    # below SPARSE_WORK multiply-adds (a batch-1 run) the product is taken without looking at the input
    from neurosim.links.kinds import OneToAll
    link = make("one_to_all", (400,), (36,))
    assert link._sparse_batch == 19                  # ceil(2**18 / (36 * 400)) = ceil(18.2)
    monkeypatch.setattr(OneToAll, "_one_hot", lambda self, flat: pytest.fail("looked for a one-hot input"))
    x = np.zeros((18, 400))
    x[:, 7] = 1.0
    np.testing.assert_array_equal(link.forward(x), np.ones((18, 36)))   # W = 1: each row sums one 1
