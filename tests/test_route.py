"""The route's projection, and the last projection it remembers."""
import numpy as np

from neurosim.route import Route


def test_project_by_hand_and_the_remembered_projection():
    route = Route([[0, 0], [100, 0], [100, 100], [0, 100]], closed=True)
    xy = np.array([[50.0, -3.0], [104.0, 30.0]])
    # (50, -3): 3 from the first segment at s = 50; (104, 30): 4 from the second at s = 100 + 30
    dist, s = route.project(xy)
    np.testing.assert_allclose(dist, [3.0, 4.0])
    np.testing.assert_allclose(s, [50.0, 130.0])
    again = route.project(xy.copy())                       # the same points: the remembered results
    assert np.array_equal(again[0], dist) and np.array_equal(again[1], s)
    again[0][:] = -1.0                                     # copies: the caller may write into them
    assert np.array_equal(route.project(xy)[0], [3.0, 4.0])
    xy[0, 0] = 20.0                                        # other points (in the same array): computed
    np.testing.assert_allclose(route.project(xy)[1], [20.0, 130.0])
    np.testing.assert_allclose(route.project(xy[:1])[1], [20.0])          # another shape


def test_lap_counter_by_hand_and_in_blocks():
    # a 400-long square loop; robot 0 drives it forwards in steps of 7 (the closing point crossed the
    # short way round), robot 1 backwards in steps of 3. After 600 updates: 600 x 7 / 400 = 10.5
    # laps and -600 x 3 / 400 = -4.5. The positions are projected once PENDING positions wait (2 x
    # 64 here: every 64 updates; by default more than 600 x 2), once PENDING_UPDATES updates wait
    # (50 here) or when the laps are asked for: the same sums as one tick at a time (PENDING = 1),
    # bit for bit.
    from neurosim.route import LapCounter

    route = Route([[0, 0], [100, 0], [100, 100], [0, 100]], closed=True)
    s = np.stack([np.arange(1, 601) * 7.0, -np.arange(1, 601) * 3.0], axis=1)     # (600, 2) arc lengths
    xy = route.point_at(s)
    held, blocks, ticks, updates = (LapCounter(route, route.point_at(np.zeros(2))) for _ in range(4))
    blocks.PENDING, ticks.PENDING, updates.PENDING_UPDATES = 2 * 64, 1, 50
    for t in range(600):
        for counter in (held, blocks, ticks, updates):
            counter.update(xy[t])
        assert len(blocks._pending) < 64 and not ticks._pending and len(updates._pending) < 50
        if t < 99:
            assert len(blocks._pending) == (t + 1) % 64
        if t == 99:
            assert np.array_equal(held.laps(), ticks.laps())            # asked mid-block
            assert np.array_equal(blocks.laps(), ticks.laps())
    assert len(held._pending) == 500                                     # since it was asked
    np.testing.assert_allclose(held.laps(), [10.5, -4.5])
    assert np.array_equal(held.laps(), ticks.laps()) and np.array_equal(blocks.laps(), ticks.laps())
    assert np.array_equal(updates.laps(), ticks.laps())


def test_a_fine_route_under_many_positions_is_projected_in_bounded_memory():
    """A 2,000-point route under 5,000 positions (a basin's lap counter projects 4,096 ticks x its
    starts at once) took (N, S, 2) arrays of 160 MB each (a route of 20,000 points under a basin:
    terabytes, a MemoryError traceback); in blocks, the same results bit for bit."""
    import tracemalloc
    a = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    route = Route(np.c_[200 + 100 * np.cos(a), 200 + 100 * np.sin(a)])
    xy = np.random.default_rng(0).uniform(0, 400, (5000, 2))
    tracemalloc.start()
    dist, s = route.project(xy)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 32 * 2 ** 20, peak
    one = [route._project_flat(p[None]) for p in xy[::499]]                 # one point at a time
    assert np.array_equal(dist[::499], [d[0] for d, _ in one]) and np.array_equal(s[::499], [v[0] for _, v in one])
