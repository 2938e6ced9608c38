"""lms and hebb: steps by hand, convergence, decay, modulation, and the checks on their links."""
import numpy as np
import pytest

from neurosim.errors import NetworkError
from neurosim.testing import drive

LEARN = {"kind": "one_to_all", "learn": True}  # init zeros by default


def run(type_name, params, inputs, links, **kw):
    engines = []
    out = drive(type_name, params, inputs=inputs, links=links, engine_out=engines, **kw)
    return out, engines[0]


# -- lms ------------------------------------------------------------------------------------------
def test_lms_steps_by_hand():
    x = [[1.0, 2.0]] * 3
    d = [[1.0, -1.0]] * 3
    out, eng = run("lms", {"size": 2, "rate": 0.1}, {"input": x, "desired": d}, {"input": LEARN})
    s = out["out"][:, 0]
    # tick 0: W = 0, s = 0; dW = 0.1 (d - s) x^T = 0.1 [[1, 2], [-1, -2]]
    # tick 1: s = W x = [0.1 + 0.4, -0.1 - 0.4] = [0.5, -0.5]; d - s = [0.5, -0.5]
    #         dW = 0.1 [[0.5, 1], [-0.5, -1]] -> W = [[0.15, 0.3], [-0.15, -0.3]]
    # tick 2: s = [0.15 + 0.6, -0.75] = [0.75, -0.75]  (the error halves: 1 - rate |x|^2 = 0.5)
    np.testing.assert_allclose(s, [[0, 0], [0.5, -0.5], [0.75, -0.75]])
    np.testing.assert_allclose(eng.links[0].W, [[0.175, 0.35], [-0.175, -0.35]])  # after tick 2's learning


def test_lms_converges_on_a_linear_mapping():
    rng = np.random.default_rng(0)
    A = np.array([[1.0, 2.0, -1.0], [0.5, 0.0, 3.0]])
    X = rng.normal(size=(2000, 3))
    out, eng = run("lms", {"size": 2, "rate": 0.05}, {"input": X, "desired": X @ A.T}, {"input": LEARN})
    np.testing.assert_allclose(eng.links[0].W, A, atol=1e-3)
    err = np.abs(out["out"][:, 0] - X @ A.T).max(axis=1)
    assert err[:10].max() > 1.0 and err[-100:].max() < 1e-3


def test_lms_modulation_scales_the_rate():
    x, d = [[1.0, 2.0]], [[1.0, -1.0]]
    _, eng = run("lms", {"size": 2, "rate": 0.1}, {"input": x, "desired": d, "modulation": [[2.0]]},
                 {"input": LEARN})
    np.testing.assert_allclose(eng.links[0].W, [[0.2, 0.4], [-0.2, -0.4]])  # 2 * 0.1 (d - 0) x^T
    _, eng = run("lms", {"size": 2, "rate": 0.1}, {"input": x, "desired": d, "modulation": [[0.0]]},
                 {"input": LEARN})
    assert np.all(eng.links[0].W == 0)


def test_lms_frozen():
    x, d = [[1.0, 2.0]], [[1.0, -1.0]]
    for kw in ({"params": {"size": 2, "learning": False}}, {"params": {"size": 2}, "learning": False}):
        engines = []
        drive("lms", kw["params"], inputs={"input": x, "desired": d}, links={"input": LEARN},
              learning=kw.get("learning", True), engine_out=engines)
        assert np.all(engines[0].links[0].W == 0)


def test_lms_adds_a_fixed_input_and_learns_only_the_learnable_link():
    x, d = [[1.0, 2.0]] * 2, [[1.0, -1.0]] * 2
    out, eng = run("lms", {"size": 2, "rate": 0.1}, {"input": x, "input#2": [[0.5, 0.5]] * 2, "desired": d},
                   {"input": LEARN})
    # tick 0: s = 0 + [0.5, 0.5]; d - s = [0.5, -1.5]; dW = 0.1 [[0.5, 1], [-1.5, -3]]
    np.testing.assert_allclose(out["out"][0, 0], [0.5, 0.5])
    # tick 1: s = W x + 0.5 = [0.05 + 0.2 + 0.5, -0.15 - 0.6 + 0.5] = [0.75, -0.25]
    np.testing.assert_allclose(out["out"][1, 0], [0.75, -0.25])
    assert eng.links[1].W is None  # the one_to_one link


def test_lms_keeps_a_random_links_mask():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(50, 10))
    _, eng = run("lms", {"size": 4, "rate": 0.05}, {"input": X, "desired": rng.normal(size=(50, 4))},
                 {"input": {"kind": "random", "p": 0.5, "learn": True, "init": "zeros"}})
    link = eng.links[0]
    assert np.any(link.W != 0) and np.all(link.W[~link.mask] == 0)


@pytest.mark.parametrize("sparse_size", [0, 4096])
@pytest.mark.parametrize("kind", [{"kind": "one_to_all"}, {"kind": "random", "p": 0.6}])
def test_lms_with_one_hot_inputs_gives_the_weights_of_the_whole_outer_product(kind, sparse_size, monkeypatch):
    # one-hot inputs (a winner's, as in PerAc) change one column a tick; the group computes only
    # that column (forced on this small matrix by SPARSE_SIZE 0, and not with the default): the
    # weights must be those of W += rate (d - s) x^T over the whole matrix, bit for bit (and the
    # mask of a random link kept)
    monkeypatch.setattr("neurosim.links.base.SPARSE_SIZE", sparse_size)
    rng = np.random.default_rng(3)
    X = np.eye(12)[rng.integers(0, 12, 40)] * rng.uniform(0.5, 1.5, (40, 1))
    X[:20:2] = X[:20:2] != 0                                            # winners of exactly 1 (copied, not multiplied)
    X[7] = 0.0                                                          # no winner: nothing changes
    X[9] = rng.normal(size=12)                                          # a dense input on one tick
    D = rng.normal(size=(40, 5))
    _, eng = run("lms", {"size": 5, "rate": 0.3}, {"input": X, "desired": D},
                 {"input": {**kind, "learn": True, "init": {"dist": "normal", "std": 0.1}}})
    link = eng.links[0]
    mask = getattr(link, "mask", np.ones((5, 12), bool))
    W = run("lms", {"size": 5, "rate": 0.0}, {"input": X[:1], "desired": D[:1]},    # the same initial draw
            {"input": {**kind, "learn": True, "init": {"dist": "normal", "std": 0.1}}})[1].links[0].W
    for x, d in zip(X, D):                                              # the whole product, by hand
        s = W @ x
        W = W + (0.3 * np.outer(d - s, x)) * mask
    assert np.array_equal(link.W, W)


@pytest.mark.filterwarnings("ignore:invalid value encountered in multiply")
@pytest.mark.parametrize("sparse_size", [0, 4096])
@pytest.mark.parametrize("d", [np.inf, -np.inf, np.nan])
def test_lms_with_a_non_finite_error_falls_back_to_the_whole_product(d, sparse_size, monkeypatch):
    # d = inf: (d - s) x^T has inf x 0 = NaN in every column, as the whole product gives (also
    # when the columns path is forced on this small matrix, SPARSE_SIZE 0: support sees the error)
    monkeypatch.setattr("neurosim.links.base.SPARSE_SIZE", sparse_size)
    x = [[0.0, 1.0, 0.0, 0.0, 0.0]]
    _, eng = run("lms", {"size": 2, "rate": 0.5}, {"input": x, "desired": [[d, 1.0]]}, {"input": LEARN})
    W = eng.links[0].W
    assert (np.isnan(W[0, 1]) if np.isnan(d) else W[0, 1] == d) and W[1, 1] == 0.5
    assert np.isnan(W[0, [0, 2, 3, 4]]).all() and (W[1, [0, 2, 3, 4]] == 0).all()


@pytest.mark.parametrize("link, match", [
    ({"kind": "one_to_all"}, "none is learnable"),
    ({"kind": "one_to_one", "learn": True}, "cannot learn the one_to_one link"),
])
def test_lms_needs_a_learnable_matrix_link(link, match):
    with pytest.raises(NetworkError, match=match):
        drive("lms", {"size": 2}, inputs={"input": [[1.0, 2.0]], "desired": [[0.0, 0.0]]}, links={"input": link})


# -- hebb -----------------------------------------------------------------------------------------
HALF = {"kind": "one_to_all", "learn": True, "init": {"dist": "constant", "value": 0.5}}


def test_hebb_step_by_hand():
    out, eng = run("hebb", {"size": 2, "rate": 0.1, "decay": 0.2}, {"input": [[1.0, 2.0]] * 2}, {"input": HALF})
    # tick 0: y = W x = 0.5 (1 + 2) = [1.5, 1.5]
    #         dW = 0.1 y x^T - 0.2 W = 0.1 [[1.5, 3], [1.5, 3]] - 0.1 = [[0.05, 0.2], [0.05, 0.2]]
    #         W = [[0.55, 0.7], [0.55, 0.7]]
    # tick 1: y = 0.55 + 1.4 = 1.95
    np.testing.assert_allclose(out["out"][:, 0], [[1.5, 1.5], [1.95, 1.95]])
    # tick 1's learning: W = W + 0.1 * 1.95 [1, 2] - 0.2 W = 0.8 [0.55, 0.7] + [0.195, 0.39]
    np.testing.assert_allclose(eng.links[0].W, [[0.635, 0.95], [0.635, 0.95]])


def test_hebb_decay_alone():
    _, eng = run("hebb", {"size": 2, "rate": 0.1, "decay": 0.2}, {"input": [[0.0, 0.0]] * 3}, {"input": HALF})
    # no activity: W <- (1 - 0.2) W three times: 0.5 * 0.8^3 = 0.256
    np.testing.assert_allclose(eng.links[0].W, np.full((2, 2), 0.256))


def test_hebb_grows_without_decay():
    _, eng = run("hebb", {"size": 1, "rate": 0.1}, {"input": [[1.0, 0.0]] * 2}, {"input": HALF})
    # y = 0.5; W_00 += 0.1 * 0.5 * 1 -> 0.55; y = 0.55 -> 0.605; W_01 untouched (x_1 = 0)
    np.testing.assert_allclose(eng.links[0].W, [[0.605, 0.5]])


def test_hebb_modulation_gates_the_rate_not_the_decay():
    _, eng = run("hebb", {"size": 1, "rate": 0.1, "decay": 0.2},
                 {"input": [[1.0, 2.0]], "modulation": [[0.0]]}, {"input": HALF})
    np.testing.assert_allclose(eng.links[0].W, [[0.4, 0.4]])  # 0.5 - 0.2 * 0.5


def test_oja_step_by_hand():
    _, eng = run("hebb", {"size": 1, "rate": 0.1, "rule": "oja"}, {"input": [[1.0, 2.0]]}, {"input": HALF})
    # y = 0.5 + 1 = 1.5; dW = 0.1 y (x - y W) = 0.15 ([1, 2] - 0.75) = [0.0375, 0.1875]
    np.testing.assert_allclose(eng.links[0].W, [[0.5375, 0.6875]])


def test_oja_with_decay_and_modulation_by_hand():
    _, eng = run("hebb", {"size": 1, "rate": 0.1, "decay": 0.2, "rule": "oja"},
                 {"input": [[1.0, 2.0]], "modulation": [[2.0]]}, {"input": HALF})
    # y = 0.5 + 1 = 1.5; rate x m = 0.2; dW = 0.2 * 1.5 ([1, 2] - 1.5 * 0.5) - 0.2 * 0.5
    #    = 0.3 [0.25, 1.25] - 0.1 = [-0.025, 0.275] -> W = [0.475, 0.775]
    np.testing.assert_allclose(eng.links[0].W, [[0.475, 0.775]])


def test_oja_finds_the_first_principal_component():
    rng = np.random.default_rng(2)
    # covariance [[3, 1], [1, 3]]: eigenvalues 4 along (1, 1) / sqrt 2, 2 along (1, -1) / sqrt 2
    X = rng.multivariate_normal([0, 0], [[3.0, 1.0], [1.0, 3.0]], size=5000)
    _, eng = run("hebb", {"size": 1, "rate": 0.005, "rule": "oja"}, {"input": X},
                 {"input": {**LEARN, "init": {"dist": "constant", "value": 0.1}}})
    w = eng.links[0].W[0]
    assert np.linalg.norm(w) == pytest.approx(1.0, abs=0.05)
    assert abs(w @ np.array([1.0, 1.0]) / np.sqrt(2) / np.linalg.norm(w)) > 0.99


def test_hebb_needs_a_learnable_link():
    with pytest.raises(NetworkError, match="none is learnable"):
        drive("hebb", {"size": 2}, inputs={"input": [[1.0, 2.0]]}, links={"input": {"kind": "one_to_all"}})
