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
    g.p.strategy = "none"                                              # a run phase changes it
    assert run(g, world, [[100.0, 30.0]])[0, 0] == 0
    g.p.strategy = "prescriptive"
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


def test_human_model_stricter_near_bends():
    world = StubWorld([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    g = make(world, batch=2, strategy="human_model", demo_ticks=0, observe_ticks=100, reaction_ticks=0,
             reaction_jitter=0, threshold=20.0, bend_threshold=10.0, bend_angle=30.0, bend_window=40.0)
    # both 15 from the route. Robot 0 at s = 50: tangents at s = 10 and 90 both (1, 0) -> straight,
    # limit 20, not far. Robot 1 at s = 90: tangents at 50 (1, 0) and 130 (0, 1) -> turns 90 > 30,
    # limit 10, far -> with no reaction delay it intervenes at once.
    active = run(g, world, [[[50, -15], [90, -15]]])
    np.testing.assert_array_equal(active[0], [0, 1])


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
