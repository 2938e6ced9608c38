import math

import numpy as np
import pytest

from neurosim.analysis.metrics import e_p, e_t, max_deviation, point_segment_distance, trajectory_metrics
from neurosim.route import Route


def circle(r, n=4000, start=0.0, stop=2 * np.pi, endpoint=False):
    a = np.linspace(start, stop, n, endpoint=endpoint)
    return np.stack([200 + r * np.cos(a), 200 + r * np.sin(a)], axis=1)


SQUARE = Route([[0, 0], [100, 0], [100, 100], [0, 100]], closed=True)


def test_point_segment_distance_by_hand():
    # segment (0,0)-(10,0): (5,3) -> 3 (foot inside); (13,4) -> |(3,4)| = 5 (beyond b); (-1,0) -> 1
    d = point_segment_distance([[5, 3], [13, 4], [-1, 0]], [[0, 0]], [[10, 0]])
    assert d == pytest.approx([3, 5, 1])
    # a zero-length segment is a point
    assert point_segment_distance([[3, 4]], [[0, 0]], [[0, 0]]) == pytest.approx([5])


def test_on_route_is_zero():
    traj = SQUARE.densify(0.5)
    m = trajectory_metrics(traj, SQUARE)
    assert m["e_t"] == pytest.approx(0, abs=1e-12)
    assert m["e_p"] == pytest.approx(0, abs=1e-12)
    assert m["max_deviation"] == pytest.approx(0, abs=1e-12)


@pytest.mark.parametrize("d", [-7.0, 5.0, 20.0])
def test_circle_offset_by_d(d):
    # route: a circle of radius 100 as a 4000-gon; trajectory: the concentric circle of radius 100 + d.
    # Every point of one is |d| from the other, up to the sagitta of a chord, 100 (1 - cos(pi/4000)) ~ 3e-5.
    route = Route(circle(100.0), closed=True)
    traj = circle(100.0 + d, n=3000)
    mean, integral = e_t(traj, route, dt=0.5)
    assert mean == pytest.approx(abs(d), abs=1e-3)
    assert integral == pytest.approx(abs(d) * 3000 * 0.5, rel=1e-4)
    assert e_p(traj, route, step=1.0) == pytest.approx(abs(d), abs=1e-3)
    assert max_deviation(traj, route) == pytest.approx(abs(d), abs=1e-3)


def test_square_shifted_by_3():
    # Trajectory: the square (0,0)-(100,100) shifted by +3 in x, sampled uniformly by arc length.
    # e_t, distance of the shifted square to the square, integrated along its 400 px:
    #   bottom (x in [3, 103], y = 0): 0 on [3, 100], x - 100 beyond: int_0^3 u du = 4.5
    #   right (x = 103): 3 all along: 300
    #   top: 4.5 (as bottom)
    #   left (x = 3, y in [0, 100]): min(3, y, 100 - y): 4.5 + 3 * 94 + 4.5 = 291
    #   total 600 / 400 = 1.5
    # e_p, the square's distance to the shifted square: the same four pieces mirrored, 600 / 400 = 1.5
    # max deviation: 3 (the right side)
    traj = Route([[3, 0], [103, 0], [103, 100], [3, 100]], closed=True).densify(0.05)
    m = trajectory_metrics(traj, SQUARE, step=0.05)
    assert m["e_t"] == pytest.approx(1.5, abs=1e-3)
    assert m["e_p"] == pytest.approx(1.5, abs=1e-3)
    assert m["max_deviation"] == pytest.approx(3.0, abs=1e-9)
    assert m["e_t_integral"] == pytest.approx(1.5 * len(traj), rel=1e-3)


def test_e_p_penalises_half_a_route():
    # Route: the circle of radius R = 100; trajectory: only its lower half (angles pi..2pi).
    # e_t = 0. For e_p, a point of the upper half at angle phi from the nearer end of the lower half is
    # 2 R sin(phi / 2) away, so e_p = (1 / 2pi) * 2 * int_0^{pi/2} 2R sin(phi/2) dphi
    #                           = 4R (1 - cos(pi/4)) / pi = 37.292...
    R = 100.0
    route = Route(circle(R), closed=True)
    traj = circle(R, n=2001, start=np.pi, stop=2 * np.pi, endpoint=True)
    assert e_t(traj, route)[0] == pytest.approx(0, abs=1e-3)
    assert e_p(traj, route, step=0.5) == pytest.approx(4 * R * (1 - np.cos(np.pi / 4)) / np.pi, abs=0.05)


def test_e_p_uses_segments_not_points():
    # A trajectory of two points (0, 5) and (100, 5) over the route (0,0)-(100,0): the polyline is 5 away
    # from every route point (point-to-point would give up to hypot(50, 5) ~ 50.2).
    route = Route([[0, 0], [100, 0]], closed=False)
    assert e_p([[0, 5], [100, 5]], route, step=1.0) == pytest.approx(5.0)
    assert e_t([[0, 5], [100, 5]], route, dt=2.0) == pytest.approx((5.0, 20.0))


def test_nan_rows_split_the_trajectory():
    # Two pieces (0,5)-(40,5) and (60,5)-(100,5): the gap 40..60 is not bridged, so route points
    # x in (40, 60) are hypot(min(x-40, 60-x), 5) away; without the split they would be 5 away.
    # e_p = (80 * 5 + 2 int_0^10 sqrt(u^2 + 25) du) / 100, with int sqrt(u^2+a^2) = u/2 sqrt(u^2+a^2)
    #     + a^2/2 ln(u + sqrt(u^2+a^2)): 2 * (55.9017 + 38.1636 - 20.1180) = 147.894, e_p = 5.4789
    route = Route([[0, 0], [100, 0]], closed=False)
    traj = np.array([[0, 5], [40, 5], [np.nan, np.nan], [60, 5], [100, 5]])
    assert e_t(traj, route)[0] == pytest.approx(5.0)
    assert e_p(traj, route, step=0.01) == pytest.approx(5.4789, abs=1e-3)
    assert e_p(np.array([[0, 5], [40, 5], [60, 5], [100, 5]]), route, step=0.01) == pytest.approx(5.0)


def test_chunking_gives_the_same(monkeypatch):
    import neurosim.analysis.metrics as metrics
    route = Route(circle(100.0, n=50), closed=True)
    traj = circle(110.0, n=777)
    full = e_p(traj, route), *e_t(traj, route)
    monkeypatch.setattr(metrics, "CHUNK", 100)
    assert (e_p(traj, route), *e_t(traj, route)) == pytest.approx(full)


def test_point_segment_distance_against_the_formula_pair_by_pair():
    # each pair by the docstring's formula in plain Python floats, the min over the segments; a
    # zero-length segment is a point (t = 0). The vectorised chunks must give the same bits.
    rng = np.random.default_rng(5)
    p, a = rng.uniform(-50, 50, (40, 2)), rng.uniform(-50, 50, (30, 2))
    b = a + rng.normal(0, 10, (30, 2))
    b[3] = a[3]
    want = []
    for px, py in p.tolist():
        best = math.inf
        for (ax, ay), (bx, by) in zip(a.tolist(), b.tolist()):
            ux, uy = bx - ax, by - ay
            len2 = ux * ux + uy * uy
            t = ((px - ax) * ux + (py - ay) * uy) * (1.0 / len2) if len2 > 0 else 0.0
            t = min(max(t, 0.0), 1.0)
            rx, ry = (px - ax) - t * ux, (py - ay) - t * uy
            best = min(best, rx * rx + ry * ry)
        want.append(math.sqrt(best))
    np.testing.assert_array_equal(point_segment_distance(p, a, b), want)


def test_outside_by_hand():
    from neurosim.analysis.metrics import outside
    # box (0, 0)-(10, 5): (5, 2) inside; (10, 5) on the corner: inside; (10.5, 2) right of it;
    # (3, -1) below; the NaN row is dropped (as in e_t)
    traj = [[5, 2], [10, 5], [10.5, 2], [np.nan, np.nan], [3, -1]]
    assert outside(traj, (0, 0), (10, 5)).tolist() == [False, False, True, True]
