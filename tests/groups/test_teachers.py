"""The simulated teachers against hand-worked values, with a stub device."""
import numpy as np
import pytest

from neurosim.errors import ShapeError
from neurosim.groups.angles import encode
from neurosim.groups.teachers import Teacher
from neurosim.route import Route


class StubWorld:
    """Ground truth only: robots at settable poses, and a route."""

    def __init__(self, points, closed=False):
        self._route = Route(points, closed)
        self.xy = np.zeros((1, 2))

    def pose(self):
        return np.column_stack([self.xy, np.zeros(len(self.xy))])

    def route(self):
        return self._route


STRAIGHT = [[0.0, 0.0], [1000.0, 0.0]]


def make(world, batch=1, **params):
    g = Teacher("teacher", Teacher.Params(**params), np.random.default_rng(0), device=world)
    g.shapes = g.output_shapes({})
    g.reset(batch)
    return g


def run(g, world, positions):
    """One tick per entry of ``positions`` (B, 2) (or (2,) for one robot); returns active (T, B)."""
    active = []
    for xy in positions:
        world.xy = np.atleast_2d(np.asarray(xy, float))
        g.update({})
        active.append(g.out["active"][:, 0].copy())
    return np.array(active)


def test_pursuit_heading_by_hand():
    world = StubWorld(STRAIGHT)
    g = make(world, strategy="prescriptive", lookahead=40.0, size=36, sigma=15.0)
    run(g, world, [[100.0, 30.0]])
    # projection s = 100, distance 30; target (140, 0); d = (40, -30) -> atan2(-30, 40) = -36.8699 deg
    expected = 360.0 - np.degrees(np.arctan2(30.0, 40.0))           # 323.1301
    assert g.out["heading"][0, 0] == pytest.approx(expected)
    np.testing.assert_allclose(g.out["action"][0], encode(expected, 36, 15.0))
    assert g.out["active"][0, 0] == 1.0


def test_proscriptive_hysteresis_and_strategies():
    world = StubWorld(STRAIGHT)
    g = make(world, strategy="proscriptive", threshold=20.0)          # release = 20 / 4 = 5
    # distances 30 (> 20: takes over), 10 (keeps: not yet < 5), 4 (< 5: releases), 10 (< 20: stays
    # released), 25 (> 20: takes over again)
    active = run(g, world, [[100.0, d] for d in (30, 10, 4, 10, 25)])
    np.testing.assert_array_equal(active[:, 0], [1, 1, 0, 0, 1])
    g.p = g.p.model_copy(update={"strategy": "none"})                  # a run phase changes it
    assert run(g, world, [[100.0, 30.0]])[0, 0] == 0
    assert not g.out["action"].any() and g.out["heading"][0, 0] == 0.0   # no trainer: nothing steered
    g.p = g.p.model_copy(update={"strategy": "prescriptive"})
    assert run(g, world, [[100.0, 0.0]])[0, 0] == 1


def test_proscriptive_per_robot():
    world = StubWorld(STRAIGHT)
    g = make(world, batch=2, strategy="proscriptive", threshold=20.0, release=2.0)
    # robot 0 displaced by 30 then back to 1; robot 1 stays at 3
    active = run(g, world, [[[100, 30], [50, 3]], [[110, 10], [60, 3]], [[120, 1], [70, 3]]])
    np.testing.assert_array_equal(active, [[1, 0], [1, 0], [0, 0]])


def test_human_model_demo_observe_react_correct():
    world = StubWorld(STRAIGHT)
    g = make(world, batch=2, strategy="human_model", demo_ticks=2, observe_ticks=10, reaction_ticks=2,
             reaction_jitter=0, min_correction_ticks=3, threshold=20.0)
    far, near, on = [100, 30], [100, 3], [300, 0]
    pos = [[far, on]] * 8 + [[near, on]] + [[far, on]] * 3
    active = run(g, world, pos)
    # robot 0: t0, t1 demonstration (active); t2 observing, too far for 1 tick; t3: 2 ticks;
    # t4: 3 ticks > reaction 2 -> intervenes; guides t4..t7 (>= 3 ticks, still far at t7);
    # t8: 4 ticks since the start and distance 3 < release 5 -> lets go; far again from t9, so
    # intervenes at t11. Robot 1 on the route: only the demonstrations.
    np.testing.assert_array_equal(active[:, 0], [1, 1, 0, 0, 1, 1, 1, 1, 0, 0, 0, 1])
    np.testing.assert_array_equal(active[:, 1], [1, 1] + [0] * 10)
    # t12 = 12 % (2 + 10) = 0: a new demonstration phase
    assert run(g, world, [[near, on]])[0].tolist() == [1, 1]


def test_human_model_observe_react_correct_then_demo():
    world = StubWorld(STRAIGHT)
    g = make(world, batch=2, strategy="human_model", demo_ticks=2, observe_ticks=10, reaction_ticks=2,
             reaction_jitter=0, min_correction_ticks=3, threshold=20.0, demo_first=False)   # release 5
    far, near, on = [100, 30], [100, 3], [300, 0]
    pos = [[far, on]] * 5 + [[near, on]] + [[far, on]] * 9
    active = run(g, world, pos)
    # no first demonstration (first_demo_laps = 0) and demo_first false: the cycle starts with 10
    # ticks of observation.
    # Robot 0: too far at t0 (1 tick), t1 (2); t2: 3 ticks > reaction 2 -> intervenes; guides
    # t2..t4; t5: 3 ticks since the start (>= 3) and distance 3 < release 5 -> lets go (no
    # settling). Far again from t6: t6 (1), t7 (2), t8 (3 > 2) -> intervenes at t8, t9. t10, t11:
    # 10 % 12 and 11 % 12 >= 10: the demonstration phase (active; the correction is over). t12:
    # observing again, the count restarts: t12 (1), t13 (2), t14 (3) -> intervenes at t14.
    # Robot 1 on the route: only the demonstration.
    np.testing.assert_array_equal(active[:, 0], [0, 0, 1, 1, 1, 0, 0, 0, 1, 1, 1, 1, 0, 0, 1])
    np.testing.assert_array_equal(active[:, 1], [0] * 10 + [1, 1] + [0] * 3)


def test_human_model_first_demonstration_lap():
    # a closed 100 x 100 square (400 long): the first demonstration lasts one lap of progress
    world = StubWorld([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]], closed=True)
    g = make(world, strategy="human_model", first_demo_laps=1.0, demo_ticks=0, observe_ticks=100,
             reaction_ticks=0, reaction_jitter=0)
    # arc lengths 50, 150, 250, 350, 395, then 40 (across the closing point: +45), 60:
    # progress 0, 100, 200, 300, 345, 390 (< 400: still demonstrating), 410 (>= 400: observes;
    # on the route, so he lets the robot act)
    pts = [[50, 0], [100, 50], [50, 100], [0, 50], [0, 5], [40, 0], [60, 0]]
    np.testing.assert_array_equal(run(g, world, pts)[:, 0], [1, 1, 1, 1, 1, 1, 0])
    np.testing.assert_allclose(g._lap.progress, [410.0])


def test_human_model_final_demonstration():
    # the 400-long square: a first demonstration lap, then observation only (demo_ticks 0), and
    # from 2 laps of progress on (final_demo_after) demonstration again to the end; on the route
    # the trainer holds control only while demonstrating
    world = StubWorld([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]], closed=True)
    kw = dict(strategy="human_model", first_demo_laps=1.0, demo_ticks=0, observe_ticks=100,
              reaction_ticks=0, reaction_jitter=0)
    # progress 0, 100, 200, 300, 390 | 410, 500, 600, 700, 790 | 810, 900, 1000, 1100, 1190 | 1210
    pts = [[50, 0], [100, 50], [50, 100], [0, 50], [40, 0]] + [[60, 0], [100, 50], [50, 100], [0, 50], [40, 0]] * 2 + [[60, 0]]
    active = run(make(world, final_demo_after=2.0, **kw), world, pts)[:, 0]
    np.testing.assert_array_equal(active, [1] * 5 + [0] * 5 + [1] * 6)
    # 1.5 laps: from progress 600 on
    active = run(make(world, final_demo_after=1.5, **kw), world, pts)[:, 0]
    np.testing.assert_array_equal(active, [1] * 5 + [0, 0] + [1] * 9)
    # None (the default): he observes on
    np.testing.assert_array_equal(run(make(world, **kw), world, pts)[:, 0], [1] * 5 + [0] * 11)
    # a demonstration supersedes a correction: far off the route after 2 laps he steers with
    # `lookahead`, not `correction_lookahead`
    g = make(world, final_demo_after=2.0, lookahead=40.0, correction_lookahead=10.0, threshold=5.0, **kw)
    run(g, world, pts[:-1] + [[60, 20]])                         # progress 1210, 20 inside the bottom side
    # projection s = 60, target s = 100 -> the corner (100, 0): d = (40, -20)
    assert g.out["heading"][0, 0] == pytest.approx(360.0 - np.degrees(np.arctan2(20.0, 40.0)))


def test_human_model_demonstrates_by_route_stretches_alternating_laps():
    # the 400-long square, a first demonstration lap, then 3 stretches a lap (133.3 each) by route
    # progress: k = floor((laps - 1) * 3); demo_first false demonstrates odd k. Lap 2 is
    # observe / demo / observe, lap 3 demo / observe / demo (the complement), lap 4 as lap 2;
    # on the route the trainer holds control only while demonstrating
    world = StubWorld([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]], closed=True)
    g = make(world, strategy="human_model", first_demo_laps=1.0, demo_segments=3, demo_first=False,
             reaction_ticks=0, reaction_jitter=0)
    square = [[50, 0], [100, 50], [50, 100], [0, 50]]            # s = 50, 150, 250, 350
    lap1 = square + [[40, 0]]                                   # progress 0 .. 390: the first lap
    # progress 410 (k 0), 500 (0), 600 (1), 700 (2), 790 (2), then lap 3: 810 (3), 900 (3),
    # 1000 (4), 1100 (5), 1190 (5), lap 4: 1210 (6)
    laps = [[60, 0], [100, 50], [50, 100], [0, 50], [40, 0]] * 2 + [[60, 0]]
    active = run(g, world, lap1 + laps)[:, 0]
    np.testing.assert_array_equal(active[:5], [1, 1, 1, 1, 1])
    np.testing.assert_array_equal(active[5:], [0, 0, 1, 0, 0, 1, 1, 0, 1, 1, 0])
    np.testing.assert_allclose(g._lap.progress, [1210.0])
    # demo_first: the even stretches instead
    g = make(world, strategy="human_model", first_demo_laps=1.0, demo_segments=3, demo_first=True,
             reaction_ticks=0, reaction_jitter=0)
    np.testing.assert_array_equal(run(g, world, lap1 + laps)[5:, 0], [1, 1, 0, 1, 1, 0, 0, 1, 0, 0, 1])


def test_human_model_settles_after_a_correction():
    world = StubWorld(STRAIGHT)
    pos = [[100, 30], [110, 3], [120, 3], [130, 3], [140, 3]]
    # far at t0: intervenes at once (no delay); t1: back within release 5 after >= 0 ticks, then
    # guides on along the route for settle_ticks = 2 (t1, t2: 0 and 1 tick of settling), lets
    # go at t3 (2 ticks). Without settling he lets go at t1.
    kw = dict(strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0, reaction_jitter=0,
              min_correction_ticks=0, threshold=20.0)
    np.testing.assert_array_equal(run(make(world, settle_ticks=2, **kw), world, pos)[:, 0], [1, 1, 1, 0, 0])
    np.testing.assert_array_equal(run(make(world, settle_ticks=0, **kw), world, pos)[:, 0], [1, 0, 0, 0, 0])


def test_human_threshold_is_the_humans_only():
    world = StubWorld(STRAIGHT)
    # 12 from the route: beyond the human's own tolerance (8), within the shared threshold (20)
    human = make(world, strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0,
                 reaction_jitter=0, threshold=20.0, human_threshold=8.0)
    assert run(human, world, [[100.0, 12.0]])[0, 0] == 1
    pros = make(world, strategy="proscriptive", threshold=20.0, human_threshold=8.0)
    assert run(pros, world, [[100.0, 12.0]])[0, 0] == 0
    default = make(world, strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0,
                   reaction_jitter=0, threshold=20.0)          # human_threshold unset: threshold
    assert run(default, world, [[100.0, 12.0]])[0, 0] == 0


def test_human_model_stricter_near_bends():
    world = StubWorld([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    g = make(world, batch=2, strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0,
             reaction_jitter=0, threshold=20.0, bend_threshold=10.0, bend_angle=30.0, bend_window=40.0)
    # both 15 from the route. Robot 0 at s = 50: tangents at s = 10 and 90 both (1, 0) -> straight,
    # limit 20, not far. Robot 1 at s = 90: tangents at 50 (1, 0) and 130 (0, 1) -> turns 90 > 30,
    # limit 10, far -> with no reaction delay it intervenes at once.
    active = run(g, world, [[[50, -15], [90, -15]]])
    np.testing.assert_array_equal(active[0], [0, 1])


def test_human_model_anticipates_near_bends():
    # a 135 deg corner at (300, 0): the route goes on towards (250, 50). Both robots move 2 per tick
    # (dx, dy from t0 to t1). Robot 0, on the straight part (s = 102: tangents at 62 and 142 both
    # (1, 0)), heads off the route by (2, 5) a tick: 15 ticks ahead it would be at (132, 80), but
    # off bends only its distance now counts (5 < 20). Robot 1 runs straight into the corner
    # (s = 282: the tangent at 322 is on the next leg, a 135 deg turn > 30): 15 ticks ahead it would
    # be at (312, 0), 12 from the route (the corner is the nearest point) > bend_threshold 10, so
    # he takes over at t1 although the robot is on the route. With 10 ticks ahead: (302, 0), 2
    # away: not far. At t0 he has not seen it move yet: its distance now (0) counts.
    world = StubWorld([[0.0, 0.0], [300.0, 0.0], [250.0, 50.0]])
    kw = dict(strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0, reaction_jitter=0,
              threshold=20.0, bend_threshold=10.0, bend_angle=30.0, bend_window=40.0)
    pos = [[[100, 0], [280, 0]], [[102, 5], [282, 0]]]
    np.testing.assert_array_equal(run(make(world, batch=2, bend_anticipation=15, **kw), world, pos), [[0, 0], [0, 1]])
    np.testing.assert_array_equal(run(make(world, batch=2, bend_anticipation=10, **kw), world, pos), [[0, 0], [0, 0]])
    np.testing.assert_array_equal(run(make(world, batch=2, **kw), world, pos), [[0, 0], [0, 0]])   # default 0


def test_human_model_anticipates_on_straights():
    # the two robots of the test above. straight_anticipation 15: robot 0, on the straight part, would
    # be at (132, 80) 15 ticks ahead, at least 52 from the route > threshold 20, so he takes over at
    # t1; robot 1, near the corner, is judged by bend_anticipation (0 here): its distance now, 0.
    # With 2 ticks ahead robot 0 would be at (106, 15), at most 15 away: not far. Both together: both.
    world = StubWorld([[0.0, 0.0], [300.0, 0.0], [250.0, 50.0]])
    kw = dict(strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0, reaction_jitter=0,
              threshold=20.0, bend_threshold=10.0, bend_angle=30.0, bend_window=40.0)
    pos = [[[100, 0], [280, 0]], [[102, 5], [282, 0]]]
    np.testing.assert_array_equal(run(make(world, batch=2, straight_anticipation=15, **kw), world, pos),
                                  [[0, 0], [1, 0]])
    np.testing.assert_array_equal(run(make(world, batch=2, straight_anticipation=2, **kw), world, pos),
                                  [[0, 0], [0, 0]])
    np.testing.assert_array_equal(run(make(world, batch=2, straight_anticipation=15, bend_anticipation=15, **kw),
                                      world, pos), [[0, 0], [1, 1]])


def test_human_model_reaction_variability():
    world = StubWorld(STRAIGHT)
    g = make(world, batch=64, strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=2,
             reaction_jitter=3)
    active = run(g, world, [[[100, 30]] * 64] * 8)
    onset = active.argmax(axis=0)          # far from t0: intervenes after 2 + (0..3) ticks
    assert onset.min() >= 2 and onset.max() <= 5 and len(set(onset)) > 1


def test_teacher_needs_a_route():
    class NoRoute(StubWorld):
        def route(self):
            return None
    with pytest.raises(ShapeError):
        make(NoRoute(STRAIGHT))
    with pytest.raises(ShapeError):
        Teacher("t", Teacher.Params(), np.random.default_rng(0)).output_shapes({})


def test_correction_lookahead():
    world = StubWorld(STRAIGHT)
    along = 360.0 - np.degrees(np.arctan2(30.0, 40.0))      # (100, 30) -> (140, 0): 323.1301
    back = 360.0 - np.degrees(np.arctan2(30.0, 10.0))       # (100, 30) -> (110, 0): 288.4349
    # proscriptive: it only ever corrects, so it steers at the point 10 ahead
    g = make(world, strategy="proscriptive", lookahead=40.0, correction_lookahead=10.0)
    run(g, world, [[100.0, 30.0]])
    assert g.out["active"][0, 0] == 1 and g.out["heading"][0, 0] == pytest.approx(back)
    # prescriptive: always demonstrating, 40 ahead
    g = make(world, strategy="prescriptive", lookahead=40.0, correction_lookahead=10.0)
    run(g, world, [[100.0, 30.0]])
    assert g.out["heading"][0, 0] == pytest.approx(along)
    # human: a demonstration (t0) drives along, a correction (t1, no reaction delay) steers back;
    # once back within release (t2) the settling demonstration drives along again
    g = make(world, strategy="human_model", lookahead=40.0, correction_lookahead=10.0, demo_ticks=1,
             observe_ticks=100, demo_first=False, reaction_ticks=0, reaction_jitter=0, min_correction_ticks=0,
             settle_ticks=5)
    g._t[:] = 100                                            # the next tick is the demonstration one
    headings = []
    for xy in ([100.0, 30.0], [100.0, 30.0], [100.0, 3.0]):
        run(g, world, [xy])
        headings.append(g.out["heading"][0, 0])
    np.testing.assert_array_equal(np.array(run(g, world, [[100.0, 3.0]]))[:, 0], [1])
    assert headings[0] == pytest.approx(along) and headings[1] == pytest.approx(back)
    assert headings[2] == pytest.approx(360.0 - np.degrees(np.arctan2(3.0, 40.0)))


def test_human_model_no_first_demonstration_when_driving_backwards():
    # first_demo_laps = 0: no first demonstration, even while the progress along the route is
    # negative (the robot drives it backwards: laps < 0)
    world = StubWorld(STRAIGHT)
    g = make(world, strategy="human_model", first_demo_laps=0.0, demo_ticks=0, observe_ticks=100,
             reaction_ticks=0, reaction_jitter=0)
    np.testing.assert_array_equal(run(g, world, [[500, 1], [490, 1], [480, 1]])[:, 0], [0, 0, 0])
    assert g._lap.laps()[0] < 0


def test_teacher_action_code_by_hand():
    # on the route at (100, 0): target (140, 0), heading 0; size 4 (0, 90, 180, 270), sigma 90:
    # d = 0, -90, -180, 90 -> 1, exp(-0.5), exp(-2), exp(-0.5)
    world = StubWorld(STRAIGHT)
    g = make(world, strategy="prescriptive", size=4, sigma=90.0)
    run(g, world, [[100.0, 0.0]])
    h = np.exp(-0.5)
    np.testing.assert_allclose(g.out["action"][0], [1.0, h, np.exp(-2.0), h])


def test_person_steers_from_the_robots_heading():
    class Turned(StubWorld):
        def pose(self):
            return np.column_stack([self.xy, np.full(len(self.xy), 350.0)])   # heading 350

    world = Turned(STRAIGHT)
    g = make(world, strategy="person", size=4, sigma=90.0, person_turn=30.0)
    run(g, world, [[100.0, 30.0]])
    # no command yet: not driving, straight on -> heading 350 + 0 x 30 = 350, inactive
    assert g.out["active"][0, 0] == 0 and g.out["heading"][0, 0] == pytest.approx(350.0)
    g.command(True, 0.5)
    run(g, world, [[100.0, 30.0]])
    # 350 + 0.5 x 30 = 365 -> 5; d to 0, 90, 180, 270 = 5, -85, -175, 95 -> exp(-d^2 / 16200)
    assert g.out["active"][0, 0] == 1 and g.out["heading"][0, 0] == pytest.approx(5.0)
    np.testing.assert_allclose(g.out["action"][0], np.exp(-np.array([25.0, 7225.0, 30625.0, 9025.0]) / 16200))
    g.command(True, -3.0)                                    # clipped to -1: 350 - 30 = 320
    run(g, world, [[100.0, 30.0]])
    assert g.out["heading"][0, 0] == pytest.approx(320.0)
