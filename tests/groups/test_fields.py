"""neural_field: Euler steps by hand, the kernel, a bump at the stimulus that tracks it."""
import math

import numpy as np
import pytest

from neurosim.groups.fields import NeuralField, ring_kernel
from neurosim.testing import drive

N = 36  # a ring of 36 neurons, 10 degrees apart


def stimulus(angles, amplitude=3.0, sigma=20.0):
    """A circular gaussian population code of each angle (T, N), neuron k preferring 10 k degrees."""
    d = (np.asarray(angles, float)[:, None] - np.arange(N) * 10.0 + 180.0) % 360.0 - 180.0
    return amplitude * np.exp(-d ** 2 / (2 * sigma ** 2))


def bump_angle(f):
    """Population vector of field activities (T, N), degrees in [0, 360)."""
    phi = np.radians(np.arange(N) * 10.0)
    return np.degrees(np.arctan2(f @ np.sin(phi), f @ np.cos(phi))) % 360.0


def wrapped(d):
    return (np.asarray(d) + 180.0) % 360.0 - 180.0


# input-driven regime: excitation too weak to hold a bump alone, global inhibition keeps one bump
TRACKING = {"size": N, "tau": 5.0, "h": -2.0, "beta": 4.0, "w_exc": 1.0, "sigma_exc": 2.0, "w_global": 0.3}


def test_default_output_is_f():
    assert NeuralField.outputs[0] == "f" and set(NeuralField.outputs) == {"f", "u"}


def test_one_euler_step_on_a_tiny_ring():
    params = {"size": 3, "tau": 2.0, "dt": 1.0, "h": -1.0, "beta": 1.0,
              "w_exc": 1.0, "sigma_exc": 1.0, "w_inh": 0.0, "w_global": 0.5}
    out = drive("neural_field", params, inputs={"input": [[2.0, 0.0, 0.0], [2.0, 0.0, 0.0]]})
    # ring distances 0, 1, 1: w(0) = 1 - 0.5 = 0.5, w(1) = exp(-1/2) - 0.5 = 0.106531
    # u0 = h = -1 everywhere, f0 = 1 / (1 + e) = 0.268941
    # lateral = f0 (w(0) + 2 w(1)) = 0.268941 * 0.713061 = 0.191772 for every neuron
    # u1 = u0 + (1/2) (-u0 + h + s + lateral) = -1 + (s + 0.191772) / 2
    #    = [0.095886, -0.904114, -0.904114]
    np.testing.assert_allclose(out["u"][0, 0], [0.095886, -0.904114, -0.904114], atol=1e-6)
    # f1 = 1 / (1 + exp(-u1)) = [0.523953, 0.288206, 0.288206]
    np.testing.assert_allclose(out["f"][0, 0], [0.523953, 0.288206, 0.288206], atol=1e-6)
    # step 2: lateral_0 = 0.5 * 0.523953 + 0.106531 * (2 * 0.288206) = 0.323382
    #         lateral_1 = 0.5 * 0.288206 + 0.106531 * (0.523953 + 0.288206) = 0.230623
    # u2_0 = 0.095886 + (-0.095886 - 1 + 2 + 0.323382) / 2 = 0.709634
    # u2_1 = -0.904114 + (0.904114 - 1 + 0 + 0.230623) / 2 = -0.836746
    np.testing.assert_allclose(out["u"][1, 0], [0.709634, -0.836746, -0.836746], atol=1e-6)


def test_difference_of_gaussians_kernel():
    p = NeuralField.Params(size=6, w_exc=2.0, sigma_exc=1.0, w_inh=1.0, sigma_inh=2.0, w_global=0.1)
    # ring distances 0, 1, 2, 3, 2, 1:
    # w(0) = 2 - 1 - 0.1 = 0.9
    # w(1) = 2 exp(-1/2) - exp(-1/8) - 0.1 = 1.213061 - 0.882497 - 0.1 = 0.230564
    # w(2) = 2 exp(-2) - exp(-1/2) - 0.1 = 0.270671 - 0.606531 - 0.1 = -0.435860
    # w(3) = 2 exp(-9/2) - exp(-9/8) - 0.1 = 0.022218 - 0.324652 - 0.1 = -0.402434
    np.testing.assert_allclose(ring_kernel(p), [0.9, 0.230564, -0.435860, -0.402434, -0.435860, 0.230564],
                               atol=1e-6)


def test_fft_convolution_matches_the_sum_over_neurons():
    params = {"size": 7, "tau": 4.0, "h": -0.5, "beta": 2.0, "w_exc": 1.5, "sigma_exc": 1.0,
              "w_inh": 0.7, "sigma_inh": 2.5, "w_global": 0.05}
    s = np.random.default_rng(1).uniform(0, 2, size=(15, 7))
    out = drive("neural_field", params, inputs={"input": s})["u"][:, 0]
    # reference: tau du/dt = -u + h + s + sum_j w(|i - j| on the ring) f(u_j), one neuron at a time
    p = NeuralField.Params(**params)
    u = np.full(7, -0.5)
    for t in range(15):
        f = 1 / (1 + np.exp(-2.0 * u))
        lateral = [sum(ring_kernel(p)[min(abs(i - j), 7 - abs(i - j))] * f[j] for j in range(7)) for i in range(7)]
        u = u + (1.0 / 4.0) * (-u - 0.5 + s[t] + np.array(lateral))
        np.testing.assert_allclose(out[t], u, atol=1e-12)


def test_dt_parameter_scales_the_step():
    one = drive("neural_field", {"size": 4, "tau": 10.0, "dt": 1.0, "h": 0.0}, inputs={"input": [[1.0] * 4]})
    two = drive("neural_field", {"size": 4, "tau": 10.0, "dt": 2.0, "h": 0.0}, inputs={"input": [[1.0] * 4]})
    # u0 = 0, f0 = 1/2, lateral = 1/2 * sum_d exp(-d^2 / 8) on a 4-ring (d = 0, 1, 2, 1)
    lateral = 0.5 * (1 + 2 * math.exp(-1 / 8) + math.exp(-1 / 2))
    assert one["u"][0, 0, 0] == pytest.approx(0.1 * (1 + lateral))
    assert two["u"][0, 0, 0] == pytest.approx(0.2 * (1 + lateral))


def test_rest_without_input():
    out = drive("neural_field", TRACKING, steps=200)
    u = out["u"][-1, 0]
    assert np.ptp(u) < 1e-12          # homogeneous
    assert u.max() < -1.5             # stays near the resting level h = -2: no spontaneous bump
    assert out["f"][-1, 0].max() < 0.01


def test_a_bump_forms_at_the_stimulus():
    out = drive("neural_field", TRACKING, inputs={"input": stimulus(np.full(150, 100.0))})
    f = out["f"][-1, 0]
    assert f.argmax() == 10                          # 100 degrees
    assert f.max() > 0.9                             # a full bump ...
    assert f[[27, 28, 29]].max() < 0.01              # ... and nothing opposite (270-290 degrees)
    assert 3 <= (f > 0.5).sum() <= 7                 # a few neurons wide
    assert abs(wrapped(bump_angle(f[None])[0] - 100.0)) < 0.5


def test_the_bump_tracks_a_moving_stimulus():
    angles = (np.arange(1000) * 0.5) % 360.0            # 0.5 degree per tick, once round and more
    f = drive("neural_field", TRACKING, inputs={"input": stimulus(angles)})["f"][:, 0]
    err = wrapped(bump_angle(f) - angles)[100:]
    assert np.all(err < 0) and np.all(err > -10.0)      # behind the stimulus, by less than 10 degrees
    assert np.ptp(err) < 1.0                           # by a steady lag
    assert np.all(f[100:].max(axis=1) > 0.9)


def test_a_strong_field_holds_the_bump_after_the_stimulus_goes():
    memory = {**TRACKING, "w_exc": 2.0, "w_global": 0.5}   # self-sustained: working memory
    s = stimulus(np.full(300, 100.0))
    s[150:] = 0.0
    f = drive("neural_field", memory, inputs={"input": s})["f"][-1, 0]
    assert f.max() > 0.9 and f.argmax() == 10
    # the tracking field forgets it
    f = drive("neural_field", TRACKING, inputs={"input": s})["f"][-1, 0]
    assert f.max() < 0.01


def test_the_field_runs_a_batch():
    s = np.stack([stimulus(np.full(150, 100.0)), stimulus(np.full(150, 250.0))], axis=1)  # (T, B, N)
    f = drive("neural_field", TRACKING, inputs={"input": s}, batch=2, learning=False)["f"][-1]
    assert list(f.argmax(axis=1)) == [10, 25]


# -- noise ------------------------------------------------------------------------------------------
def test_noise_term_by_hand():
    # dt = tau (k = 1), no lateral interaction, no input: u = h + noise * sqrt(1) * xi each update,
    # xi the group's own standard normal draws (seeded from the network seed and the group's name)
    from neurosim.engine import group_seed

    params = {"size": 5, "tau": 2.0, "dt": 2.0, "h": -1.0, "w_exc": 0.0, "noise": 0.3}
    u = drive("neural_field", params, steps=3, seed=4)["u"][:, 0]
    rng = np.random.default_rng(group_seed(4, "g"))
    np.testing.assert_array_equal(u, -1.0 + 0.3 * rng.standard_normal((3, 5)))


def test_noise_term_spread_does_not_depend_on_dt():
    # u <- u + k (h - u) + q sqrt(k) xi: stationary variance q^2 k / (1 - (1 - k)^2) = q^2 / (2 - k),
    # so std 0.5 / sqrt(1.9) = 0.363 (k = 0.1) and 0.5 / sqrt(1.5) = 0.408 (k = 0.5); 2000 neurons
    # after 100 updates (settled: (1 - k)^200 is negligible): se of the std about 0.009
    for dt, expected in ((1.0, 0.5 / math.sqrt(1.9)), (5.0, 0.5 / math.sqrt(1.5))):
        params = {"size": 2000, "tau": 10.0, "dt": dt, "h": 0.0, "w_exc": 0.0, "noise": 0.5}
        u = drive("neural_field", params, steps=100)["u"][-1, 0]
        assert abs(u.std() - expected) < 0.03 and abs(u.mean()) < 0.03


def test_no_noise_by_default_and_noise_changes_the_field():
    a = drive("neural_field", TRACKING, inputs={"input": stimulus([90.0] * 5)})["u"]
    b = drive("neural_field", {**TRACKING, "noise": 0.0}, inputs={"input": stimulus([90.0] * 5)})["u"]
    c = drive("neural_field", {**TRACKING, "noise": 0.1}, inputs={"input": stimulus([90.0] * 5)})["u"]
    assert np.array_equal(a, b) and not np.array_equal(a, c)
