"""The visual front-end (neurosim/groups/vision.py) on synthetic panoramas."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from neurosim.device import Sensor
from neurosim.engine import Engine
from neurosim.errors import NetworkError, ShapeError
from neurosim.network import load_network
from neurosim.registry import GROUP_TYPES, load_builtins
from neurosim.testing import drive

load_builtins()
H, W = 96, 720


def make(type_name, inputs, device=None, **params):
    """A group built by hand (no engine): shapes from ``inputs`` (port -> per-sample shape), batch 1."""
    cls = GROUP_TYPES[type_name]
    g = cls("g", cls.Params(**params), np.random.default_rng(0), device=device)
    g.shapes = g.output_shapes({port: [shape] for port, shape in inputs.items()})
    g.reset(1)
    return g


def rectangles(rects, h=H, w=W, fg=0.8, bg=0.2):
    """A panorama with filled rectangles (r0, c0, r1, c1), exclusive ends, columns taken mod w."""
    img = np.full((h, w), bg)
    for r0, c0, r1, c1 in rects:
        img[r0:r1, np.arange(c0, c1) % w] = fg
    return img


def corners(rects, w=W):
    """The corner pixels of the rectangles (row, column)."""
    return [(r, c % w) for r0, c0, r1, c1 in rects for r in (r0, r1 - 1) for c in (c0, c1 - 1)]


def cyl_dist(p, q, w=W):
    dc = abs(p[1] - q[1]) % w
    return math.hypot(p[0] - q[0], min(dc, w - dc))


# rectangles of different sizes; the last one straddles the seam between column 719 and column 0
RECTS = [(20, 40, 50, 70), (30, 300, 70, 360), (15, 700, 60, 740)]


# -- panorama_camera ----------------------------------------------------------------------------
class StubCamera:
    """The part of a pybullet device a camera group reads."""

    name = "stub"

    def __init__(self, pano, heading, size=None, every=1):
        self.pano, self.heading, self.size, self.every = pano, heading, size, every

    def observe(self):
        return {"panorama": self.pano, "heading": self.heading}

    def sensors(self):
        out = {"heading": Sensor(())}
        if self.size is not None:
            out["panorama"] = Sensor(self.size, every=self.every)
        return out


def test_panorama_camera_reads_device_and_its_size():
    pano = np.random.default_rng(1).random((2, 4, 8)).astype(np.float32)
    dev = StubCamera(pano, np.array([10.0, 200.0]), (4, 8))
    g = make("panorama_camera", {}, device=dev)
    assert g.shapes == {"image": (4, 8), "heading": (1,)}
    g.reset(2)
    g.update({})
    np.testing.assert_array_equal(g.out["image"], pano)
    assert g.out["image"] is not pano                # a copy: the device may reuse its buffer
    np.testing.assert_array_equal(g.out["heading"], [[10.0], [200.0]])


def test_panorama_camera_size_sources():
    cam = StubCamera(None, None, (3, 16), every=4)
    g = make("panorama_camera", {}, device=cam)
    assert g.shapes["image"] == (3, 16)
    assert (g.p.every, g.p.phase) == (4, 0)            # the camera's frame period by default
    # explicit parameters win over the device
    g = make("panorama_camera", {}, device=cam, width=5, height=2, every=1)
    assert g.shapes["image"] == (2, 5) and g.p.every == 1
    with pytest.raises(ShapeError, match="declares no 'panorama' sensor"):
        make("panorama_camera", {}, device=StubCamera(None, None))
    with pytest.raises(ShapeError, match="needs a device"):
        make("panorama_camera", {})


def test_panorama_camera_rejects_a_panorama_of_the_wrong_size():
    dev = StubCamera(np.zeros((1, 4, 9), np.float32), np.zeros(1), (4, 8))
    g = make("panorama_camera", {}, device=dev)
    with pytest.raises(ShapeError, match="expected"):
        g.update({})


def test_panorama_camera_averages_a_colour_panorama_to_grey():
    # (B, H, W, 3) = (1, 1, 2, 3): (0.1 + 0.2 + 0.3) / 3 = 0.2, (1 + 0.5 + 0) / 3 = 0.5
    pano = np.array([[[[0.1, 0.2, 0.3], [1.0, 0.5, 0.0]]]])
    g = make("panorama_camera", {}, device=StubCamera(pano, np.array([0.0]), (1, 2)))
    g.update({})
    np.testing.assert_allclose(g.out["image"], [[[0.2, 0.5]]], rtol=1e-6)


# -- points_of_interest -------------------------------------------------------------------------
def test_points_fall_on_the_corners_of_rectangles():
    # 3 rectangles -> 12 corners; corners respond more than straight edges (an L-shaped ridge of
    # the gradient magnitude collects more of the centre Gaussian than a straight one), so the
    # 12 strongest points are the corners, including those of the rectangle across the seam.
    out = drive("points_of_interest", {"n": 12}, inputs={"image": rectangles(RECTS)[None]})
    pts, valid = out["points"][0, 0], out["valid"][0, 0]
    assert valid.tolist() == [1.0] * 12
    for corner in corners(RECTS):
        assert min(cyl_dist(corner, p) for p in pts) <= 2.0, corner
    np.testing.assert_array_equal(out["columns"][0, 0], pts[:, 1])
    np.testing.assert_array_equal(out["rows"][0, 0], pts[:, 0])
    s = out["strength"][0, 0]
    assert np.all(np.diff(s) <= 0) and s[-1] > 0            # strongest first


def test_points_compete_with_an_exclusion_radius_round_the_cylinder():
    img = rectangles(RECTS) + np.random.default_rng(2).normal(0, 0.05, (H, W))
    out = drive("points_of_interest", {"n": 30, "radius": 15.0, "margin": 10}, inputs={"image": img[None]})
    pts = out["points"][0, 0]
    assert out["valid"][0, 0].all()
    d = [cyl_dist(p, q) for i, p in enumerate(pts) for q in pts[i + 1:]]
    assert min(d) > 15.0
    assert pts[:, 0].min() >= 10 and pts[:, 0].max() <= H - 1 - 10   # inside the vertical band


def test_missing_points_are_marked():
    # a flat image has no gradient: nothing passes threshold 0
    out = drive("points_of_interest", {"n": 5}, inputs={"image": np.full((1, 40, 60), 0.5)})
    assert np.all(out["points"] == -1) and np.all(out["columns"] == -1) and np.all(out["rows"] == -1)
    assert np.all(out["valid"] == 0) and np.all(out["strength"] == 0)
    # one rectangle: 4 corners, then straight-edge maxima; a threshold between the two keeps 4
    img = rectangles([(10, 10, 30, 40)], h=40, w=60)
    full = drive("points_of_interest", {"n": 8, "margin": 2}, inputs={"image": img[None]})["strength"][0, 0]
    thr = 0.5 * (full[3] + full[4])
    out = drive("points_of_interest", {"n": 8, "margin": 2, "threshold": float(thr)}, inputs={"image": img[None]})
    assert out["valid"][0, 0].tolist() == [1.0] * 4 + [0.0] * 4
    assert np.all(out["points"][0, 0, 4:] == -1)


@pytest.mark.parametrize("sigma1, sigma2, expected", [(1.5, 3.0, 0.486348), (1.0, 2.0, 0.647258)])
def test_dog_response_of_a_single_bright_pixel_by_hand(sigma1, sigma2, expected):
    # one 1 on 0: the 3 x 3 Sobel magnitude |S| is 2 at the 4 neighbours and sqrt 2 at the 4
    # diagonals (0 at the pixel). R = G_sigma1 * |S| - G_sigma2 * |S| peaks at the pixel itself, where
    # G_s * |S| = 8 g(0) g(1) + 4 sqrt(2) g(1)^2, g(k) = exp(-k^2 / (2 s^2)) / Z the Gaussian cut at
    # 4 s and normalised (Z = sum over |k| <= 4 s):
    #   s = 1:   Z = 2.506621, g(0) = 0.398943, g(1) = 0.241971 -> 1.103473
    #   s = 1.5: Z = 3.759904, g(0) = 0.265964, g(1) = 0.212968 -> 0.709702
    #   s = 2:   Z = 5.013168, g(0) = 0.199475, g(1) = 0.176036 -> 0.456215
    #   s = 3:   Z = 7.519671, g(0) = 0.132985, g(1) = 0.125798 -> 0.223354
    # so R = 0.709702 - 0.223354 = 0.486348 (1.5, 3) and 1.103473 - 0.456215 = 0.647258 (1, 2)
    img = np.zeros((1, 40, 60))
    img[0, 20, 30] = 1.0
    out = drive("points_of_interest", {"n": 1, "sigma1": sigma1, "sigma2": sigma2, "margin": 2},
                inputs={"image": img})
    np.testing.assert_array_equal(out["points"][0, 0, 0], [20, 30])
    assert out["strength"][0, 0, 0] == pytest.approx(expected, rel=1e-5)


def test_margin_top_keeps_the_points_below_a_row():
    # one rectangle, rows 10..29 and columns 10..39 of a 40 x 60 image: its corners are the 4
    # strongest points (rows ~10 and ~29). With margin_top 20 the band is rows 20 .. 37 (margin 2
    # at the bottom): the top corners are out, the two strongest are the bottom corners
    img = rectangles([(10, 10, 30, 40)], h=40, w=60)
    both = drive("points_of_interest", {"n": 4, "margin": 2}, inputs={"image": img[None]})["points"][0, 0]
    assert sorted(both[:, 0] < 20) == [False, False, True, True]          # two top, two bottom corners
    low = drive("points_of_interest", {"n": 2, "margin": 2, "margin_top": 20}, inputs={"image": img[None]})
    pts = low["points"][0, 0]
    assert pts[:, 0].min() >= 20
    for corner in [(29, 10), (29, 39)]:
        assert min(cyl_dist(corner, q, w=60) for q in pts) <= 2.0, corner
    # 40 rows leave nothing inside margins 37 (top) and 2 (bottom)
    with pytest.raises(NetworkError, match="margins 37"):
        drive("points_of_interest", {"n": 2, "margin": 2, "margin_top": 37}, inputs={"image": img[None]})


def test_sigma_order_is_checked():
    with pytest.raises(ValueError, match="sigma2"):
        GROUP_TYPES["points_of_interest"].Params(sigma1=3.0, sigma2=2.0)


# -- rotation of the panorama -> azimuths -------------------------------------------------------
def chain_azimuths(images, headings, n=12):
    """points_of_interest then azimuth_code on a sequence of panoramas: (T, n) azimuths, sorted."""
    poi = drive("points_of_interest", {"n": n}, inputs={"image": np.asarray(images)})
    assert poi["valid"].all()
    az = drive("azimuth_code", {"width": W}, inputs={"columns": poi["columns"][:, 0],
                                                     "heading": np.asarray(headings, float)[:, None]})
    return np.sort(az["azimuth"][:, 0], axis=1)


@pytest.mark.parametrize("k", [1, 37, -250])
def test_rolling_the_panorama_shifts_every_azimuth(k):
    img = rectangles(RECTS)
    az = chain_azimuths([img, np.roll(img, k, axis=1)], [30.0, 30.0])
    # content at column c moves to column c + k: each azimuth grows by k * 360 / W = k / 2 degrees
    shifted = np.sort(np.mod(az[0] + k * 360.0 / W, 360.0))
    np.testing.assert_allclose(az[1], shifted, atol=1e-9)


@pytest.mark.parametrize("k", [5, -123])
def test_turning_on_the_spot_keeps_absolute_azimuths(k):
    # the robot turns by -k * 360 / W degrees: the world appears k columns further right
    img = rectangles(RECTS)
    az = chain_azimuths([img, np.roll(img, k, axis=1)], [30.0, 30.0 - k * 360.0 / W])
    np.testing.assert_allclose(az[1], az[0], atol=1e-9)


# -- azimuth_code -------------------------------------------------------------------------------
def test_azimuth_code_against_hand_values():
    # W = 720: column c looks at (c + 0.5) / 2 - 180 degrees from the heading.
    #   column 359, heading 90  -> 179.75 - 180 + 90 = 89.75
    #   column 0,   heading 0   -> 0.25 - 180       = -179.75 = 180.25
    #   column 719, heading 350 -> 359.75 - 180 + 350 = 529.75 = 169.75
    # A = 36 neurons, 10 degrees apart, sigma = 10:
    #   89.75:  neuron 9 (90 deg) d = 0.25 -> exp(-0.5 * 0.025^2) = exp(-0.0003125) = 0.99968755
    #           neuron 8 (80 deg) d = 9.75 -> exp(-0.5 * 0.975^2) = exp(-0.4753125) = 0.621691
    #   180.25: neuron 18 d = 0.25 -> 0.99968755; neuron 0 d = 179.75 -> exp(-161.55) ~ 0
    #   169.75: neuron 17 (170) d = 0.25 -> 0.99968755; neuron 16 (160) d = 9.75 -> 0.621691
    out = drive("azimuth_code", {"size": 36, "sigma": 10.0, "width": 720},
                inputs={"columns": [[359.0, 0.0, 719.0, -1.0, 12.0]], "heading": [[90.0]],
                        "valid": [[1, 1, 1, 1, 0]]})
    where = out["where"][0, 0]
    assert where[0, 9] == pytest.approx(math.exp(-0.0003125))
    assert where[0, 8] == pytest.approx(math.exp(-0.4753125))
    assert where[0, 10] == pytest.approx(math.exp(-0.5 * 1.025 ** 2))   # 100 deg: d = 10.25
    assert np.all(where[3] == 0) and np.all(where[4] == 0)              # column -1; valid 0
    assert out["azimuth"][0, 0, 3] == -1 and out["azimuth"][0, 0, 4] == -1
    two = drive("azimuth_code", {"size": 36, "sigma": 10.0, "width": 720},
                inputs={"columns": [[[0.0, 719.0], [0.0, 719.0]]], "heading": [[[0.0], [350.0]]]},
                batch=2)                                     # one tick, two robots
    np.testing.assert_allclose(two["azimuth"][0, 0], [180.25, 179.75])
    np.testing.assert_allclose(two["azimuth"][0, 1], [170.25, 169.75])
    assert two["where"][0, 0, 0, 18] == pytest.approx(0.99968755, abs=1e-8)
    assert two["where"][0, 0, 0, 0] < 1e-60
    assert two["where"][0, 1, 1, 17] == pytest.approx(0.99968755, abs=1e-8)
    assert two["where"][0, 1, 1, 16] == pytest.approx(0.621691, abs=1e-6)


# -- elevation_code -----------------------------------------------------------------------------
def test_elevation_code_against_hand_values():
    # H = 96, W = 720: f = 720 / (2 pi) = 114.5916 pixels a radian; row r looks at
    # atan((48 - r - 0.5) / f):
    #   row 47 -> atan(0.5 / 114.5916)  = atan(0.0043633) = 0.250000 deg
    #   row 0  -> atan(47.5 / 114.5916) = atan(0.4145157) = 22.5148 deg (tan 22.5 deg = 0.4142136)
    #   row 95 -> -22.5148 deg
    # 5 neurons from -20 to 20 (10 apart), sigma 5: row 47 gives neuron 2 (0 deg) d = 0.25
    # -> exp(-0.5 * 0.05^2) = exp(-0.00125) and neuron 3 (10 deg) d = 9.75 -> exp(-0.5 * 1.95^2)
    # = exp(-1.90125); row 0 gives neuron 4 (20 deg) d = 2.5148 -> exp(-0.5 * 0.50295^2)
    out = drive("elevation_code", {"size": 5, "sigma": 5.0, "low": -20.0, "high": 20.0, "width": 720, "height": 96},
                inputs={"rows": [[47.0, 0.0, 95.0, -1.0, 10.0]], "valid": [[1, 1, 1, 1, 0]]})
    el, where = out["elevation"][0, 0], out["where"][0, 0]
    top = math.degrees(math.atan(47.5 * 2 * math.pi / 720))
    assert top == pytest.approx(22.5148, abs=1e-4)
    np.testing.assert_allclose(el, [0.25, top, -top, -90.0, -90.0], atol=1e-5)
    assert where[0, 2] == pytest.approx(math.exp(-0.00125), rel=1e-6)
    assert where[0, 3] == pytest.approx(math.exp(-1.90125), rel=1e-5)
    assert where[1, 4] == pytest.approx(math.exp(-0.5 * ((top - 20.0) / 5.0) ** 2))
    assert where[2, 0] == pytest.approx(where[1, 4]) and where[2, 4] == pytest.approx(math.exp(-0.5 * ((top + 20.0) / 5.0) ** 2))
    assert np.all(where[3] == 0) and np.all(where[4] == 0)              # row -1; valid 0


def test_elevation_code_spans_the_panorama_by_default_and_reads_the_device():
    # no low/high: neuron 0 prefers the bottom row's elevation, neuron E - 1 the top row's; the
    # size comes from the device's panorama sensor (96 x 720)
    top = math.degrees(math.atan(47.5 * 2 * math.pi / 720))
    cam = StubCamera(None, 0.0, size=(H, W))
    g = make("elevation_code", {"rows": (3,)}, device=cam, size=3, sigma=2.0)
    np.testing.assert_allclose(g.preferred(), [-top, 0.0, top], atol=1e-12)
    g.update({"rows": np.array([[0.0, 47.0, 95.0]])})
    where = g.out["where"][0]
    assert where[0, 2] == pytest.approx(1.0) and where[2, 0] == pytest.approx(1.0)   # top row: neuron 2
    assert where[1, 1] == pytest.approx(math.exp(-0.5 * (0.25 / 2.0) ** 2))
    with pytest.raises(ShapeError, match="panorama's size"):
        make("elevation_code", {"rows": (3,)})
    with pytest.raises(ValueError, match="high"):
        GROUP_TYPES["elevation_code"].Params(low=10.0, high=5.0)
    with pytest.raises(ShapeError, match=r"low \(30 degrees\) must be below high \(22.5148"):
        make("elevation_code", {"rows": (3,)}, device=cam, low=30.0)     # above the top row's 22.5


def test_a_point_nearer_the_top_has_a_higher_elevation():
    # points_of_interest then elevation_code: the corners of a rectangle at rows 20 and 49 of a
    # 96-row panorama, above and below the horizon (row 47.5)
    img = rectangles([(20, 100, 50, 160)])
    poi = drive("points_of_interest", {"n": 4}, inputs={"image": img[None]})
    el = drive("elevation_code", {"width": W, "height": H},
               inputs={"rows": poi["rows"][:, 0], "valid": poi["valid"][:, 0]})["elevation"][0, 0]
    rows = poi["rows"][0, 0]
    assert set(np.round(rows).astype(int)) <= set(range(18, 23)) | set(range(47, 52))
    np.testing.assert_allclose(el, np.degrees(np.arctan((47.5 - rows) * 2 * np.pi / W)))
    assert np.all(el[rows < 30] > 10) and np.all(el[rows > 40] < 0)


# -- log_polar_views ----------------------------------------------------------------------------
def patch_image(patch, centre, h=64, w=200):
    img = np.full((h, w), 0.5)
    k = patch.shape[0] // 2
    r, c = centre
    img[r - k:r + k + 1, np.arange(c - k, c + k + 1) % w] = patch
    return img


def smooth_patch(n=31, seed=3):
    import cv2
    p = np.random.default_rng(seed).random((n, n))
    return cv2.GaussianBlur(p, (0, 0), 2.0)


def views(img, points, **params):
    params = {"size": [8, 16], "radius": 12.0, **params}
    out = drive("log_polar_views", params, inputs={"image": np.asarray(img)[None],
                                                   "points": np.asarray(points, float)[None]})
    return out["views"][0, 0]


def test_views_are_normalised_and_zero_for_missing_points():
    img = patch_image(smooth_patch(), (32, 100))
    v = views(img, [[32, 100], [-1, -1], [32, 150]])
    assert v.shape == (3, 8 * 16)
    assert v[0].mean() == pytest.approx(0, abs=1e-12) and np.linalg.norm(v[0]) == pytest.approx(1)
    assert np.all(v[1] == 0)
    assert np.all(v[2] == 0)                 # a flat region of the image has nothing to show


def test_log_polar_samples_of_a_ramp_by_hand():
    # image value c + 2 r (a plane: bilinear sampling is exact on it), no smoothing. size [2, 4],
    # inner 0.5, radius 8: r_i = 0.5 * 16 ** ((i + 0.5) / 2) = 1, 4 (whole pixels, sampled exactly
    # on OpenCV's 1/32-pixel interpolation grid); t_j = 0, 90, 180, 270 from +column towards +row.
    # Around (10, 20) a sample is 40 + r (cos t + 2 sin t): r (1, 2, -1, -2); the mean (40) goes,
    # the norm is sqrt(10 + 16 * 10) = sqrt(170)
    rr, cc = np.mgrid[0:20, 0:40]
    img = (cc + 2.0 * rr)[None]
    out = drive("log_polar_views", {"size": [2, 4], "inner": 0.5, "radius": 8.0, "smooth": 0.0},
                inputs={"image": img, "points": np.array([[[10.0, 20.0]]])})["views"][0, 0, 0]
    np.testing.assert_allclose(out, np.array([1, 2, -1, -2, 4, 8, -4, -8]) / math.sqrt(170), atol=1e-6)


def test_a_quarter_turn_of_the_patch_is_a_cyclic_shift_along_theta():
    # np.rot90: new(di, dj) = old(dj, -di). Sampling new at angle t (offsets r sin t, r cos t)
    # reads old at (r cos t, -r sin t), i.e. at angle t + 90: view_new[:, j] = view_old[:, j + T/4].
    patch = smooth_patch()
    a = views(patch_image(patch, (32, 100)), [[32, 100]]).reshape(8, 16)
    b = views(patch_image(np.rot90(patch), (32, 100)), [[32, 100]]).reshape(8, 16)
    np.testing.assert_allclose(b, np.roll(a, -4, axis=1), atol=1e-5)


def test_an_eighth_turn_is_roughly_a_shift_of_two_theta_steps():
    import cv2
    patch = smooth_patch(41)
    m = cv2.getRotationMatrix2D((20.0, 20.0), 45.0, 1.0)    # counter-clockwise on screen, like rot90
    rot = cv2.warpAffine(patch, m, (41, 41), borderMode=cv2.BORDER_REFLECT)
    a = views(patch_image(patch, (32, 100)), [[32, 100]], radius=10.0).reshape(8, 16)
    b = views(patch_image(rot, (32, 100)), [[32, 100]], radius=10.0).reshape(8, 16)
    corr = [float(np.sum(b * np.roll(a, s, axis=1))) for s in range(16)]
    assert int(np.argmax(corr)) == 16 - 2 and max(corr) > 0.9


def test_views_wrap_round_the_panorama():
    img = patch_image(smooth_patch(), (32, 3))                # the patch straddles the seam
    v_seam = views(img, [[32, 3]])
    v_moved = views(np.roll(img, 60, axis=1), [[32, 63]])
    assert np.linalg.norm(v_seam) > 0
    np.testing.assert_allclose(v_seam, v_moved, atol=1e-6)


# -- landmarks ----------------------------------------------------------------------------------
D = 16
E = np.eye(D)


def test_one_shot_recruitment_and_recognition():
    a, b, c = E[0], E[1], (E[2] + E[3]) / math.sqrt(2)
    noisy_a = a + 0.05 * E[5]                                   # cos = 1 / sqrt(1.0025) = 0.99875
    ticks = np.array([[a, b, 0 * a],                            # tick 0: a and b are learned
                      [noisy_a, c, a],                          # tick 1: a recognised, c learned
                      [b, -a, c]])                              # tick 2: nothing new (-a matches 0)
    valid = np.array([[1, 1, 1], [1, 1, 1], [1, 0, 1]])       # -a is marked invalid anyway
    out = drive("landmarks", {"capacity": 5, "vigilance": 0.9}, inputs={"views": ticks, "valid": valid})
    assert out["count"][:, 0, 0].tolist() == [2, 3, 3]
    act = out["activity"][:, 0]
    np.testing.assert_allclose(act[0], [[1, 0, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(act[1, 0], [1 / math.sqrt(1.0025), 0, 0, 0, 0])
    np.testing.assert_allclose(act[1, 1], [0, 0, 1, 0, 0])      # recognised in the tick it is learned
    np.testing.assert_allclose(act[2], [[0, 1, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 1, 0, 0]], atol=1e-12)


def test_the_vigilance_decides_recruitment():
    # E0 is learned at tick 0; at tick 1 the view 0.8 E0 + 0.6 E1 matches it by cos = 0.8:
    # vigilance 0.9 (0.8 < 0.9): recruited, count 2, it wins with match 1;
    # vigilance 0.7 (0.8 >= 0.7): recognised as landmark 0 with activity 0.8, count 1
    ticks = np.array([[E[0]], [0.8 * E[0] + 0.6 * E[1]]])
    for vigilance, count, act in ((0.9, 2, [0, 1, 0]), (0.7, 1, [0.8, 0, 0])):
        out = drive("landmarks", {"capacity": 3, "vigilance": vigilance}, inputs={"views": ticks})
        assert out["count"][1, 0, 0] == count
        np.testing.assert_allclose(out["activity"][1, 0, 0], act, atol=1e-12)


def test_views_of_one_tick_are_not_learned_twice_and_capacity_holds():
    out = drive("landmarks", {"capacity": 2, "vigilance": 0.9},
                inputs={"views": [[E[0], 2 * E[0], E[1], E[2]]]})
    assert out["count"][0, 0, 0] == 2                           # E0 once, E1, then full
    np.testing.assert_allclose(out["activity"][0, 0, :, 0], [1, 1, 0, 0])
    np.testing.assert_allclose(out["activity"][0, 0, 3], [0, 0])   # E2 matches neither


def test_all_matches_and_no_learning():
    g = make("landmarks", {"views": (2, D)}, capacity=4, vigilance=0.5, winner_only=False)
    g.update({"views": np.array([[E[0], E[1]]])})
    g.p = g.p.model_copy(update={"learning": False})
    # (E0 + E1 - E2) / sqrt(3): cos with E0 = cos with E1 = 1 / sqrt(3) = 0.57735
    g.update({"views": np.array([[E[0] + E[1] - E[2], -E[0]]])})
    np.testing.assert_allclose(g.out["activity"][0], [[1 / math.sqrt(3), 1 / math.sqrt(3), 0, 0],
                                                      [0, 0, 0, 0]])
    assert g.out["count"][0, 0] == 2


def test_state_dict_round_trip_and_batched_recognition(tmp_path):
    rng = np.random.default_rng(4)
    learned = rng.normal(size=(3, D))
    g = make("landmarks", {"views": (3, D)}, capacity=6, vigilance=0.9)
    g.update({"views": learned[None]})
    assert g.out["count"][0, 0] == 3
    np.savez(tmp_path / "w.npz", **g.state_dict())
    with np.load(tmp_path / "w.npz", allow_pickle=False) as f:
        state = {k: f[k] for k in f.files}
    h = make("landmarks", {"views": (3, D)}, capacity=6, vigilance=0.9)
    h.load_state_dict(state)
    h.reset(2)                                                # reset keeps the learned landmarks
    queries = np.stack([learned[::-1], rng.normal(size=(3, D))])
    h.update({"views": queries})                              # batch 2: recognition only
    assert h.out["count"][:, 0].tolist() == [3, 3]
    np.testing.assert_allclose(h.out["activity"][0, :, :3], np.fliplr(np.eye(3)), atol=1e-12)
    g.p = g.p.model_copy(update={"learning": False})
    g.update({"views": queries[1:]})
    np.testing.assert_allclose(h.out["activity"][1], g.out["activity"][0])
    bad = make("landmarks", {"views": (3, D)}, capacity=5)
    with pytest.raises(ValueError, match="shape"):
        bad.load_state_dict(state)


# -- the whole chain in a network -------------------------------------------------------------
def test_the_chain_as_a_network_file(tmp_path):
    """array_source -> points_of_interest -> log_polar_views -> landmarks, and azimuth_code."""
    from neurosim import testing
    img = rectangles(RECTS)
    testing._DATA["vision_img"] = np.stack([img, np.roll(img, 40, axis=1)])[:, None]
    testing._DATA["vision_heading"] = np.array([[[0.0]], [[-20.0]]])   # turned by -40 columns' worth
    net = {"name": "vision", "groups": {
        "cam": {"type": "array_source", "key": "vision_img"},
        "compass": {"type": "array_source", "key": "vision_heading"},
        "poi": {"type": "points_of_interest", "n": 12},
        "lp": {"type": "log_polar_views", "size": 16, "radius": 10.0},
        "what": {"type": "landmarks", "capacity": 50, "vigilance": 0.9},
        "where": {"type": "azimuth_code", "size": 36, "sigma": 10.0, "width": W}},
        "links": [{"from": "cam", "to": "poi", "port": "image"},
                  {"from": "cam", "to": "lp", "port": "image"},
                  {"from": "poi.points", "to": "lp", "port": "points"},
                  {"from": "lp.views", "to": "what", "port": "views"},
                  {"from": "poi.valid", "to": "what", "port": "valid"},
                  {"from": "poi.columns", "to": "where", "port": "columns"},
                  {"from": "compass", "to": "where", "port": "heading"},
                  {"from": "poi.valid", "to": "where", "port": "valid"}]}
    path = tmp_path / "net.yaml"
    path.write_text(yaml.safe_dump(net, sort_keys=False))
    eng = Engine(load_network(path))
    assert eng.groups["what"].shapes["activity"] == (12, 50)
    assert eng.groups["where"].shapes["where"] == (12, 36)
    eng.step()
    n0 = eng.output("what.count")[0, 0]
    az0 = np.sort(eng.output("where.azimuth")[0])
    assert 1 <= n0 <= 12
    eng.step()                                                  # the same scene after turning
    assert eng.output("what.count")[0, 0] == n0                 # every view recognised
    np.testing.assert_allclose(eng.output("what.activity")[0].max(axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.sort(eng.output("where.azimuth")[0]), az0, atol=1e-9)
