"""neurosim.analysis.field: the starts beside the route and the approach, by hand."""
import numpy as np
import pytest

from neurosim.analysis.field import approach, field_starts
from neurosim.route import Route


def test_starts_lie_beside_the_route_heading_along_it():
    # a 10 x 4 rectangle driven counter-clockwise from (0, 0): left of travel is inside
    route = Route([[0, 0], [10, 0], [10, 4], [0, 4]], closed=True)
    poses, s, y = field_starts(route, spacing=6.0, offsets=[1.0])
    assert sorted(set(s.tolist())) == [0.0, 6.0, 12.0, 18.0, 24.0]      # 28 m of route, every 6 m
    assert sorted(set(y.tolist())) == [-1.0, 0.0, 1.0]
    by = {(a, b): p for a, b, p in zip(s, y, poses)}
    np.testing.assert_allclose(by[(6.0, 0.0)], [6, 0, 0], atol=1e-12)        # on the south side, heading east
    np.testing.assert_allclose(by[(6.0, 1.0)], [6, 1, 0], atol=1e-12)        # 1 m to its left: north, inside
    np.testing.assert_allclose(by[(6.0, -1.0)], [6, -1, 0], atol=1e-12)
    np.testing.assert_allclose(by[(12.0, 1.0)], [9, 2, 90], atol=1e-12)      # the east side (s 10-14), north
    np.testing.assert_allclose(by[(18.0, 1.0)], [6, 3, 180], atol=1e-12)     # the north side, heading west
    np.testing.assert_allclose(by[(24.0, -1.0)], [-1, 4, -90], atol=1e-12)   # the west side from (0, 4), south; outside
    assert poses.shape == (15, 3)


def test_offsets_count_once_whatever_their_sign():
    route = Route([[0, 0], [10, 0], [10, 10], [0, 10]], closed=True)
    _, _, y = field_starts(route, spacing=10.0, offsets=[2.0, -2.0, 1.0])
    assert sorted(set(y.tolist())) == [-2.0, -1.0, 0.0, 1.0, 2.0]


@pytest.mark.parametrize("turn, y, expected", [
    (-90.0, 1.0, 1.0),       # left of the route, heading straight right, back to it
    (90.0, 1.0, -1.0),       # ... straight left: away from it
    (30.0, -2.0, 0.5),       # right of it, 30 degrees to the left: half a metre back per metre driven
    (0.0, 3.0, 0.0),         # parallel
    (-45.0, 0.0, 0.0),       # on the route: no side to come back from
])
def test_approach_by_hand(turn, y, expected):
    assert approach(np.array([turn]), np.array([y]))[0] == pytest.approx(expected, abs=1e-12)


def test_the_field_of_a_vehicle_that_always_heads_east(tmp_path, cli):
    """A network commanding heading 0 whatever it sees, on the counter-clockwise square of
    arena_square.yaml (sides heading 0, 90, 180, 270; arena2d turns 15 degrees a tick): after 15
    ticks every robot heads east, so on the east side (heading north) the turn is -90 and a robot
    left of it (inside, west of it) heads back (approach +1), one right of it away (-1); on the
    west side the reverse; on the south side no turn, on the north side a half turn: approach 0."""
    import json

    from tests.conftest import east_network

    net = east_network(tmp_path)
    run = tmp_path / "run"
    assert cli("run", net, "--out", run, "--quiet")[0] == 0
    status, out, _ = cli("field", run, "--spacing", "100", "--offsets", "10", "--ticks", "15")
    assert status == 0 and "field.json" in out
    f = json.loads((run / "field.json").read_text())
    assert f["starts"] == 8 * 3 and f["ticks"] == 15 and f["offsets"] == [10.0]
    pts = f["points"]
    expected = {0: 0.0, 100: 0.0, 200: 1.0, 300: 1.0, 400: 0.0, 500: 0.0, 600: -1.0, 700: -1.0}   # at y = +10
    for s, y, turn, appr in zip(pts["s"], pts["y"], pts["turn"], pts["approach"]):
        assert appr == pytest.approx(np.sign(y) * expected[int(s)], abs=1e-6), (s, y)
        if 200 <= s < 400:
            assert turn == pytest.approx(-90.0, abs=1e-6)
    rows = {r["offset"]: r for r in f["by_offset"]}
    assert set(rows) == {-10.0, 0.0, 10.0}
    assert rows[10.0]["back"] == rows[10.0]["away"] == rows[-10.0]["back"] == rows[-10.0]["away"] == 2
    assert rows[0.0]["back"] is None
    assert rows[10.0]["approach"] == pytest.approx(0.0, abs=1e-6)          # as many back as away
    assert (run / "field.png").stat().st_size > 0


def test_the_field_needs_a_device_and_a_finite_route(tmp_path, cli, write):
    from pathlib import Path

    from tests.analysis.test_basin import point_route_world
    from tests.conftest import NET

    run = tmp_path / "run"
    assert cli("run", write(NET), "--out", run, "--quiet")[0] == 0          # a network without a device
    status, _, err = cli("field", run)
    assert status == 2 and "error: the field analysis needs a network with a device" in err, err
    net2d = Path(__file__).resolve().parents[2] / "scripts" / "perac_2d.yaml"
    assert cli("run", net2d, "--out", tmp_path / "run2d", "--steps", 3, "--quiet")[0] == 0
    world = point_route_world(tmp_path)
    status, _, err = cli("field", tmp_path / "run2d", "--world", world, "--ticks", 1)
    assert status == 2 and f"{world}:29:22: error: 'route.points.1': route.points.1 [50, 50] repeats the point before it" in err, err
