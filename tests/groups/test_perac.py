"""PerAc group types against hand-worked values (docs/perac-dataflow.md)."""
import numpy as np
import pytest

from neurosim.device import Sensor
from neurosim.errors import ShapeError
from neurosim.groups.angles import angle_diff, decode, encode
from neurosim.groups.perac import LandmarkPercepts
from neurosim.testing import drive


def col(*v):
    """A (T, 1) input from scalars."""
    return np.array(v, dtype=float)[:, None]


# -- angles -------------------------------------------------------------------------------------

def test_angle_helpers():
    assert angle_diff(350, 10) == 20 and angle_diff(10, 350) == -20
    assert angle_diff(0, 180) == -180 and angle_diff(0, -180) == -180    # [-180, 180)
    # N=4, sigma=90, theta=45: distances 45, 45, 135, 135 -> exp(-1/8), exp(-1/8), exp(-9/8), exp(-9/8)
    e1, e9 = np.exp(-1 / 8), np.exp(-9 / 8)
    np.testing.assert_allclose(encode(45.0, 4, 90.0), [e1, e1, e9, e9])
    # population vector of that code: x = e1 - e9 (0 and 180 deg), y = e1 - e9 (90 and 270): 45 deg
    angle, length = decode(encode(45.0, 4, 90.0))
    assert angle == pytest.approx(45.0) and length == pytest.approx(np.sqrt(2) * (e1 - e9))
    assert decode(np.zeros(4))[1] == 0.0


# -- landmark_percepts --------------------------------------------------------------------------

class StubArena:
    def __init__(self, azimuth, visible, n_landmarks=2):
        self.obs = {"azimuth": np.array(azimuth, float), "visible": np.array(visible, float),
                    "heading": np.zeros(len(azimuth))}
        self.n = n_landmarks

    def observe(self):
        return self.obs

    name = "stub"

    def sensors(self):
        return {"azimuth": Sensor((self.n,)), "visible": Sensor((self.n,)), "heading": Sensor(())}


def make(cls, device=None, **params):
    g = cls("g", cls.Params(**params), np.random.default_rng(0), device=device)
    g.shapes = g.output_shapes({p: [] for p in cls.ports})
    return g


def test_landmark_percepts_codes():
    # 2 robots, 2 landmarks at azimuths 45 and 350; robot 0 does not see landmark 1.
    dev = StubArena([[45, 350], [45, 350]], [[1, 0], [1, 1]])
    g = make(LandmarkPercepts, dev, azimuths=4, sigma=90.0)          # L from the device summary
    assert g.shapes == {"what": (2, 2), "where": (2, 4)}
    g.reset(2)
    g.update({})
    np.testing.assert_array_equal(g.out["what"], [[[1, 0], [0, 0]], [[1, 0], [0, 1]]])
    # azimuth 45 vs preferred 0, 90, 180, 270: d = 45, -45, -135, 135
    e1, e9 = np.exp(-0.5 * 0.25), np.exp(-0.5 * 2.25)
    # azimuth 350: d = -10, -100, 170, 80 -> exp(-0.5 (d/90)^2)
    l1 = np.exp(-0.5 * (np.array([10, 100, 170, 80]) / 90) ** 2)
    np.testing.assert_allclose(g.out["where"][0], [[e1, e1, e9, e9], [0, 0, 0, 0]])
    np.testing.assert_allclose(g.out["where"][1], [[e1, e1, e9, e9], l1])


def test_landmark_percepts_what_follows_the_visibility():
    # what = diag(visible) is kept while the visibility is unchanged and made again when it changes
    dev = StubArena([[45, 350], [45, 350]], [[1, 1], [1, 1]])
    g = make(LandmarkPercepts, dev, azimuths=4, sigma=90.0)
    g.reset(2)
    g.update({})
    first = g.out["what"]
    np.testing.assert_array_equal(first, [np.eye(2), np.eye(2)])
    g.update({})                                       # same visibility: the same array
    assert g.out["what"] is first
    dev.obs["visible"] = np.array([[1.0, 0.0], [0.0, 1.0]])        # robot 0 loses landmark 1, robot 1 landmark 0
    g.update({})
    np.testing.assert_array_equal(g.out["what"], [[[1, 0], [0, 0]], [[0, 0], [0, 1]]])
    np.testing.assert_array_equal(first, [np.eye(2), np.eye(2)])    # the previous output is left as it was


def test_landmark_percepts_egocentric_codes_the_azimuth_relative_to_the_heading():
    # the device gives absolute azimuths 45 and 350 and, relative to the heading, 90 and -10;
    # egocentric: true codes the latter. A = 4 neurons (0, 90, 180, 270), sigma = 90:
    # 90 -> d = 90, 0, -90, -180 -> exp(-0.5), 1, exp(-0.5), exp(-2)
    # -10 -> d = -10, -100, 170, 80 (as 350): exp(-0.5 (d/90)^2)
    dev = StubArena([[45, 350]], [[1, 1]])
    dev.obs["azimuth_ego"] = np.array([[90.0, -10.0]])
    g = make(LandmarkPercepts, dev, azimuths=4, sigma=90.0, egocentric=True)
    g.reset(1)
    g.update({})
    h, q = np.exp(-0.5), np.exp(-2.0)
    l1 = np.exp(-0.5 * (np.array([10, 100, 170, 80]) / 90) ** 2)
    np.testing.assert_allclose(g.out["where"][0], [[h, 1, h, q], l1])
    # egocentric: false (the default) reads azimuth: 45 -> exp(-1/8), exp(-1/8), exp(-9/8), exp(-9/8)
    g = make(LandmarkPercepts, dev, azimuths=4, sigma=90.0)
    g.reset(1)
    g.update({})
    e1, e9 = np.exp(-1 / 8), np.exp(-9 / 8)
    np.testing.assert_allclose(g.out["where"][0, 0], [e1, e1, e9, e9])


def test_landmark_percepts_count_mismatch():
    dev = StubArena([[45, 350]], [[1, 1]])
    g = make(LandmarkPercepts, dev, azimuths=4, landmarks=3)
    g.reset(1)
    with pytest.raises(ShapeError):
        g.update({})
    with pytest.raises(ShapeError):
        make(LandmarkPercepts, None, azimuths=4)


# -- merge ----------------------------------------------------------------------------------------

def test_merge_what_times_where():
    what = np.array([[[1, 0], [0, 1]], [[1, 0], [1, 0]]], float)       # T=2, K=2, M=2
    where = np.array([[[.1, .2, .3], [.4, .5, .6]]] * 2)                # K=2, A=3
    out = drive("merge", inputs={"what": what, "where": where})["out"][:, 0]
    # tick 0: identity rows -> m = [where_0, where_1]; tick 1: both points are landmark 0 ->
    # m_0 = where_0 + where_1 = [.5, .7, .9], m_1 = 0
    np.testing.assert_allclose(out, [[.1, .2, .3, .4, .5, .6], [.5, .7, .9, 0, 0, 0]])



def test_merge_diagonal_what_is_one_term_per_entry():
    # diagonal what (point k = identity k) with weights 0.5 and 0: m_i = what_ii where_i
    what = np.array([[[0.5, 0], [0, 0]], [[0, 0], [0, 2.0]]])           # T=2, K=M=2
    where = np.array([[[.1, .2, .3], [.4, .5, .6]]] * 2)
    out = drive("merge", inputs={"what": what, "where": where})["out"][:, 0]
    np.testing.assert_allclose(out, [[.05, .1, .15, 0, 0, 0], [0, 0, 0, .8, 1.0, 1.2]])
    # the same numbers, bit for bit, as the product on a batch of random diagonal identities
    rng = np.random.default_rng(3)
    vis = (rng.random((5, 4, 6)) > 0.3) * rng.random((5, 4, 6))       # T=5, B=4, K=6
    what = vis[..., None] * np.eye(6)
    where = rng.random((5, 4, 6, 7))
    out = drive("merge", inputs={"what": what, "where": where}, batch=4)["out"]
    ref = np.matmul(what.transpose(0, 1, 3, 2), where).reshape(5, 4, -1)
    assert np.array_equal(out, ref)

# -- place_cells ---------------------------------------------------------------------------------

def test_place_cells_recruit_match_capacity_and_state():
    p0, p1, q = [3, 4, 0], [0, 0, 2], [0, 4, 3]
    m = np.array([p0, p1, q, q, [0, 0, 0]], float)
    v = col(1, 1, 1, 0, 1)
    eng = []
    out = drive("place_cells", {"capacity": 2}, inputs={"input": m, "vigilance": v}, engine_out=eng)
    act, win, pm, count = (out[k][:, 0] for k in ("activity", "winner", "max", "count"))
    # t0: no place yet -> all zero; V=1 stores p0 (learning phase)
    np.testing.assert_array_equal(act[0], [0, 0]); np.testing.assert_array_equal(win[0], [0, 0])
    assert pm[0, 0] == 0 and count[0, 0] == 0
    # t1: m = p1 is orthogonal to p0: activity 0, no winner; V=1 stores p1
    np.testing.assert_array_equal(act[1], [0, 0]); np.testing.assert_array_equal(win[1], [0, 0])
    assert count[1, 0] == 1
    # t2: q = (0,4,3): cos(q, p0) = 16 / (5*5) = 0.64, cos(q, p1) = 6 / (5*2) = 0.6 -> winner 0
    np.testing.assert_allclose(act[2], [0.64, 0.6]); np.testing.assert_array_equal(win[2], [1, 0])
    assert pm[2, 0] == pytest.approx(0.64) and count[2, 0] == 2
    # V=1 at t2 but capacity 2 is reached: nothing stored; t4: m = 0 -> activity 0 and nothing stored
    np.testing.assert_allclose(act[3], [0.64, 0.6])
    np.testing.assert_array_equal(act[4], [0, 0]); np.testing.assert_array_equal(win[4], [0, 0])
    g = eng[0].groups["g"]
    state = g.state_dict()
    np.testing.assert_array_equal(state["prototypes"], [p0, p1]); assert int(state["count"]) == 2
    # round trip: a fresh group that loads the state matches q the same way, without learning
    eng2 = []
    drive("place_cells", {"capacity": 2}, inputs={"input": m[:1], "vigilance": col(0)}, engine_out=eng2,
          learning=False)
    g2 = eng2[0].groups["g"]
    g2.load_state_dict(state)
    g2.update({"input": np.array([q], float)})
    np.testing.assert_allclose(g2.out["activity"], [[0.64, 0.6]])
    with pytest.raises(ValueError):
        g2.load_state_dict({"prototypes": np.zeros((3, 3)), "count": np.array(1)})


def test_place_cells_count_the_recruitments_refused_at_capacity_and_warn_once(capsys):
    p0, p1, q = [3, 4, 0], [0, 0, 2], [0, 4, 3]
    m = np.array([p0, p1, q, q, [0, 0, 0], q], float)
    v = col(1, 1, 1, 0, 1, 1)
    out = drive("place_cells", {"capacity": 2}, inputs={"input": m, "vigilance": v})
    refused, first = out["refused"][:, 0, 0], out["refused_at"][:, 0, 0]
    # t0, t1 store p0, p1 (capacity 2 reached); t2: V=1, refused (the first, at tick 2); t3: V=0;
    # t4: m = 0 would store nothing anyway, not a refusal; t5: V=1, refused again
    np.testing.assert_array_equal(refused, [0, 0, 1, 1, 1, 2])
    np.testing.assert_array_equal(first, [-1, -1, 2, 2, 2, 2])
    np.testing.assert_array_equal(out["count"][:, 0, 0], [0, 1, 2, 2, 2, 2])
    err = capsys.readouterr().err
    assert err.count("warning: place_cells 'g'") == 1          # one warning, at the first refusal
    assert "all 2 places are used at tick 2" in err and "capacity" in err


def test_place_cells_name_the_engine_tick_of_the_refusal_when_run_every_other_tick(capsys):
    # every 2, phase 1: the group updates (and learns) on ticks 1, 3, 5, 7; capacity 1: p0 stored
    # on tick 1, refused on 3 (the first), 5 and 7 -> 3 refusals, the first on tick 3
    m = np.tile([[3.0, 4.0]], (8, 1))
    out = drive("place_cells", {"capacity": 1, "every": 2, "phase": 1}, inputs={"input": m, "vigilance": col(*[1] * 8)})
    np.testing.assert_array_equal(out["refused"][:, 0, 0], [0, 0, 0, 1, 1, 2, 2, 3])
    np.testing.assert_array_equal(out["refused_at"][:, 0, 0], [-1, -1, -1, 3, 3, 3, 3, 3])
    assert "at tick 3" in capsys.readouterr().err


# -- transition ----------------------------------------------------------------------------------

def test_transition_spikes_on_winner_change():
    w = np.array([[0, 0], [1, 0], [1, 0], [0, 1], [0, 1], [1, 0], [0, 0]], float)
    eps = drive("transition", inputs={"input": w})["out"][:, 0, 0]
    # winners: none, 0, 0, 1, 1, 0, none -> changes at t1 (first place appears), t3, t5, t6
    np.testing.assert_array_equal(eps, [0, 1, 0, 1, 0, 1, 1])


def test_transition_a_winner_needs_more_than_half():
    # the winner is the argmax if its value is > 0.5, else "no winner": 0.4 -> none (as before the
    # start: no spike), 0.6 -> place 0 (spike), 0.5 -> none (spike), 0.9 on place 1 (spike)
    w = np.array([[0.4, 0], [0.6, 0], [0.5, 0], [0, 0.9]], float)
    eps = drive("transition", inputs={"input": w})["out"][:, 0, 0]
    np.testing.assert_array_equal(eps, [0, 1, 1, 1])


# -- mean_movement -------------------------------------------------------------------------------

def test_mean_movement_resets_on_epsilon():
    x = np.array([[1, 0], [0, 1], [4, 4], [2, 0], [0, 2]], float)
    out = drive("mean_movement", inputs={"input": x, "epsilon": col(0, 0, 1, 0, 0)})["out"][:, 0]
    # x0; (x0+x1)/2; eps -> restart at x2; (x2+x3)/2 = (3, 2); (x2+x3+x4)/3 = (2, 2)
    np.testing.assert_allclose(out, [[1, 0], [.5, .5], [4, 4], [3, 2], [2, 2]])


# -- lms_vigilance -------------------------------------------------------------------------------

def lms_run(rate, min_visit=0):
    # N_Ac = 3 actions, N_P = 2 places. S^d per tick: a at t1 (one-shot), then b, c while in
    # place 0, then d when a new place 1 is recruited at t4, then back to place 0 at t5.
    a, b, c, d = [.5, 1, 0], [.1, .8, .6], [.3, .9, .3], [0, 1, 1]
    P = np.array([[0, 0], [1, 0], [1, 0], [1, 0], [0, 1], [1, 0]], float)
    Sd = np.array([a, a, b, c, d, c], float)
    V, eps = col(0, 1, 0, 0, 1, 0), col(0, 1, 0, 0, 1, 1)
    eng = []
    drive("lms_vigilance", {"size": 3, "rate": rate, "min_visit": min_visit}, steps=1, engine_out=eng,
          inputs={"input": P, "desired": Sd, "vigilance": V, "epsilon": eps},
          links={"input": {"kind": "one_to_all", "learn": True, "init": "zeros"}})
    e = eng[0]
    g, link = e.groups["g"], next(lk for lk in e.links if lk.learnable)
    rows = [(g.out["out"][0].copy(), g.out["prediction"][0].copy(), link.W.copy())]
    for _ in range(5):
        e.step()
        rows.append((g.out["out"][0].copy(), g.out["prediction"][0].copy(), link.W.copy()))
    return rows, (a, b, c, d)


def test_lms_vigilance_one_shot_then_delayed_adaptation():
    rows, (a, b, c, d) = lms_run(1.0)
    W = [r[2] for r in rows]                           # W (N_Ac, N_P) after each tick's learning
    # t0: no place (P = 0): nothing learned
    np.testing.assert_array_equal(W[0], np.zeros((3, 2)))
    # t1: V = eps = 1, new winner 0, s = 0: out = V S^d = a (Eq. 2); Eq. 3 G^i = (a - 0) P V;
    # Eq. 5 dw = 1 * (G^i + G^d(t0) = 0) * 1 -> w_0 = a exactly
    np.testing.assert_allclose(rows[1][0], a)
    np.testing.assert_allclose(W[1][:, 0], a); np.testing.assert_array_equal(W[1][:, 1], 0)
    # t2, t3: staying in place 0 (eps = 0): s = a, s_max = 1 -> out = prediction = a; no change
    # (G^d(t2) = b - a and G^d(t3) = c - a are only kept)
    np.testing.assert_allclose(rows[2][0], a); np.testing.assert_allclose(rows[2][1], a)
    np.testing.assert_allclose(W[3], W[1])
    # t4: leaving to a new place 1 (V = eps = 1): out = d; w_1 = d (one shot) and
    # w_0 += G^d(t3) = c - a -> w_0 = c = (.3, .9, .3)
    np.testing.assert_allclose(rows[4][0], d)
    np.testing.assert_allclose(W[4][:, 0], c); np.testing.assert_allclose(W[4][:, 1], d)
    # t5: back in place 0 (eps = 1, V = 0): s = c, s_max = .9 -> prediction (1/3, 1, 1/3);
    # G^d(t4) = 0 since eps(t4) = 1, G^i = 0 since V = 0 -> nothing changes
    np.testing.assert_allclose(rows[5][1], [1 / 3, 1, 1 / 3]); np.testing.assert_allclose(rows[5][0], rows[5][1])
    np.testing.assert_allclose(W[5], W[4])


def test_lms_vigilance_rate():
    rows, (a, b, c, d) = lms_run(0.5)
    W = [r[2] for r in rows]
    # t1: w_0 = 0.5 a = (.25, .5, 0); t3 keeps G^d = c - s = c - 0.5 a = (.05, .4, .3)
    np.testing.assert_allclose(W[1][:, 0], [.25, .5, 0])
    # t4: w_0 = 0.5 a + 0.5 (c - 0.5 a) = (.275, .7, .15); w_1 = 0.5 d
    np.testing.assert_allclose(W[4][:, 0], [.275, .7, .15]); np.testing.assert_allclose(W[4][:, 1], [0, .5, .5])


def test_lms_vigilance_min_visit_leaves_out_the_delayed_term_of_short_visits():
    # place 0 is visited from t1 (its eps spike) to t3: 3 ticks. min_visit 3: as printed (w_0 = c
    # at t4); min_visit 4: the visit is too short, w_0 keeps its one-shot a; the one-shot w_1 = d
    # (Eq. 3, the instantaneous term) is learned either way
    for min_visit, w0 in ((3, [.3, .9, .3]), (4, [.5, 1, 0])):
        rows, (a, b, c, d) = lms_run(1.0, min_visit)
        W = [r[2] for r in rows]
        np.testing.assert_allclose(W[4][:, 0], w0); np.testing.assert_allclose(W[4][:, 1], d)
        np.testing.assert_allclose(W[5], W[4])
    rows0, _ = lms_run(1.0, 0)
    assert all(np.array_equal(r[2], q[2]) for r, q in zip(rows0, lms_run(1.0, 3)[0]))


@pytest.mark.parametrize("sparse_size", [0, 4096])
def test_lms_vigilance_changes_the_weights_of_eq_5_over_the_whole_matrix(sparse_size, monkeypatch):
    # Eq. 3-5 with one-hot places (a winner each tick, sometimes none, once two active places):
    # the group computes only the columns of this and the previous winner (forced on this small
    # matrix by SPARSE_SIZE 0; the default computes them all); the weights must be those of the
    # whole matrices G^i, G^d, bit for bit
    monkeypatch.setattr("neurosim.links.base.SPARSE_SIZE", sparse_size)
    rng = np.random.default_rng(5)
    T, nac, npl = 60, 4, 9
    P = np.eye(npl)[rng.integers(0, npl, T)]
    P[[3, 30]] = 0.0
    P[17] = rng.uniform(size=npl) * (rng.uniform(size=npl) < 0.5)
    Sd, V, eps = rng.uniform(size=(T, nac)), col(*rng.integers(0, 2, T)), col(*rng.integers(0, 2, T))
    eng = []
    drive("lms_vigilance", {"size": nac, "rate": 0.7}, steps=T, engine_out=eng,
          inputs={"input": P, "desired": Sd, "vigilance": V, "epsilon": eps},
          links={"input": {"kind": "one_to_all", "learn": True, "init": "zeros"}})
    W, Gd = np.zeros((nac, npl)), 0.0
    for t in range(T):                                    # the equations as printed, whole matrices
        err = Sd[t] - W @ P[t]                            # S^d - s (Eq. 1)
        Gi = np.outer(err * V[t, 0], P[t])             # Eq. 3
        W = W + 0.7 * ((Gi + Gd) * eps[t, 0])          # Eq. 5, with G^d(t - dt)
        Gd = np.outer(err * (eps[t, 0] <= 0), P[t])    # Eq. 4
    assert np.array_equal(next(lk for lk in eng[0].links if lk.learnable).W, W)


def test_lms_vigilance_eq_2_mixes_desired_and_normalised_prediction():
    # a fixed one_to_all link (no learning): s = W P with W = [[2, -1], [4, -3], [-2, -1]]
    # t0: P = (1, 0): s = (2, 4, -2), s_max = 4 -> prediction (0.5, 1, -0.5);
    #     V = 0.25, S^d = (1, 0, 0): A = 0.25 (1, 0, 0) + 0.75 (0.5, 1, -0.5) = (0.625, 0.75, -0.375)
    # t1: P = (0, 1): s = (-1, -3, -1), s_max = -1 <= 0 -> prediction 0; V = 0.5: A = 0.5 S^d = (0.5, 0, 0)
    W = [[2.0, -1.0], [4.0, -3.0], [-2.0, -1.0]]
    out = drive("lms_vigilance", {"size": 3}, learning=False,
                inputs={"input": [[1.0, 0.0], [0.0, 1.0]], "desired": [[1.0, 0.0, 0.0]] * 2,
                        "vigilance": col(0.25, 0.5), "epsilon": col(0, 0)},
                links={"input": {"kind": "one_to_all", "init": {"matrix": W}}})
    np.testing.assert_allclose(out["prediction"][:, 0], [[0.5, 1, -0.5], [0, 0, 0]])
    np.testing.assert_allclose(out["out"][:, 0], [[0.625, 0.75, -0.375], [0.5, 0, 0]])


# -- sensorimotor_error -------------------------------------------------------------------------

def test_sensorimotor_error_signed_wraparound():
    pred = np.stack([0.5 * encode(350.0, 36, 15.0), encode(10.0, 36, 15.0), np.zeros(36)])
    perf = np.stack([encode(10.0, 36, 15.0), encode(350.0, 36, 15.0), encode(90.0, 36, 15.0)])
    out = drive("sensorimotor_error", inputs={"input": pred, "desired": perf})
    # 350 -> 10 is +20 degrees; 10 -> 350 is -20; nothing predicted -> -180 (a half turn)
    np.testing.assert_allclose(out["out"][:, 0, 0], [20, -20, -180], atol=1e-9)
    np.testing.assert_allclose(out["abs"][:, 0, 0], [20, 20, 180], atol=1e-9)


# -- vigilance -----------------------------------------------------------------------------------

def test_vigilance_truth_table():
    # tP+ = 0.9, tP- = 0.7, tEa+ = 30: V = H0((0.9 - PM) ([Ea - 30]^+ + [0.7 - PM]^+))
    pm = col(0.95, 0.95, 0.8, 0.8, 0.5, 0.5, 0.8)
    ea = col(90, 10, 90, 10, 10, 90, -90)
    # 0.95: -0.05 * (60 or 0) <= 0 -> 0, 0 | 0.8, Ea 90: 0.1 * 60 > 0 -> 1 | 0.8, Ea 10: 0.1 * 0 -> 0
    # 0.5, Ea 10: 0.4 * 0.2 > 0 -> 1 | 0.5, Ea 90: 0.4 * 60.2 -> 1 | Ea = -90 counts as |Ea| = 90 -> 1
    params = {"tP_plus": 0.9, "tP_minus": 0.7, "tEa_plus": 30.0}
    v = drive("vigilance", params, inputs={"PM": pm, "Ea": ea})["out"][:, 0, 0]
    np.testing.assert_array_equal(v, [0, 0, 1, 0, 1, 1, 1])
    # force > 0.5 sets V = 1 whatever PM and Ea (rows 0, 1); elsewhere V as above
    force = col(1, 1, 0, 0, 0, 0, 0)
    v = drive("vigilance", params, inputs={"PM": pm, "Ea": ea, "force": force})["out"][:, 0, 0]
    np.testing.assert_array_equal(v, [1, 1, 1, 0, 1, 1, 1])


def test_vigilance_thresholds_are_strict():
    # H0(y) = 1 only for y > 0: defaults tP+ 0.95, tP- 0.8, tEa+ 30
    # PM = 0.95 (= tP+): (0.95 - 0.95) * anything = 0 -> 0, even with Ea = 90
    # PM = 0.9, Ea = 30 (= tEa+): 0.05 * ([0]^+ + [0.8 - 0.9]^+ = 0) = 0 -> 0
    # PM = 0.9, Ea = 30.5: 0.05 * 0.5 > 0 -> 1 | PM = 0.8 (= tP-), Ea = 0: 0.15 * (0 + 0) -> 0
    # PM = 0.79, Ea = 0: 0.16 * 0.01 > 0 -> 1
    v = drive("vigilance", inputs={"PM": col(0.95, 0.9, 0.9, 0.8, 0.79),
                                   "Ea": col(90, 30, 30.5, 0, 0)})["out"][:, 0, 0]
    np.testing.assert_array_equal(v, [0, 0, 1, 0, 1])
