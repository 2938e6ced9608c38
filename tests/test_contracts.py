"""The contracts between engine, groups, links and devices (docs/CONTRIBUTING-internal.md), and the
facts kept in one place: the angle wrap, the route schema, the run's device, the update graph."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import neurosim
from neurosim import registry, wrap
from neurosim.device import Device, Sensor
from neurosim.devices.arena2d import Arena2D
from neurosim.devices.worldfile import RouteSpec
from neurosim.errors import NetworkError, ShapeError  # noqa: F401
from neurosim.group import Group, GroupParams
from neurosim.links.base import Link, LinkParams
from neurosim.params import validate
from neurosim.registry import link_kind
from neurosim.testing import drive

registry.load_builtins()
ROOT = Path(__file__).resolve().parents[1]
WORLDS = ROOT / "robots" / "worlds"


def make_link(kind, src_shape, port_shape, **opts):
    cls = registry.LINK_KINDS[kind]
    p = validate(cls.Params, {"from": "a", "to": "b", "kind": kind, **opts}, f"link ({kind})")
    link = cls(p, p, np.random.default_rng(0))
    link.out_shape = link.build(tuple(src_shape), tuple(port_shape))
    return link


# -- a learnable link: apply_delta -----------------------------------------------------------------
def test_apply_delta_adds_the_change_to_a_dense_link():
    link = make_link("one_to_all", (2,), (2,), learn=True, init={"dist": "constant", "value": 1.0})
    before = link.W
    link.apply_delta([[0.5, -1.0], [2.0, 0.0]])
    np.testing.assert_array_equal(link.W, [[1.5, 0.0], [3.0, 1.0]])      # 1 + dW
    assert link.W is before                                              # in place
    assert link.matrix


def test_apply_delta_keeps_the_mask_of_a_random_link():
    link = make_link("random", (3,), (2,), p=0.5, learn=True, init={"dist": "constant", "value": 1.0})
    link.mask = np.array([[True, False, True], [False, True, False]])   # set by hand: known values
    link.W = link.mask * 1.0
    link.apply_delta(np.full((2, 3), 0.25))
    # masked entries grow by 0.25, the others stay 0: [[1.25, 0, 1.25], [0, 1.25, 0]]
    np.testing.assert_array_equal(link.W, [[1.25, 0.0, 1.25], [0.0, 1.25, 0.0]])
    assert link.matrix


def test_apply_delta_by_columns_changes_only_those_columns():
    link = make_link("one_to_all", (3,), (2,), learn=True, init={"dist": "constant", "value": 1.0})
    link.apply_delta([[0.5], [-2.0]], columns=np.array([2]))
    np.testing.assert_array_equal(link.W, [[1.0, 1.0, 1.5], [1.0, 1.0, -1.0]])   # column 2 only
    link.apply_delta([[1.0, 1.0], [1.0, 1.0]], columns=slice(0, 2))
    np.testing.assert_array_equal(link.W, [[2.0, 2.0, 1.5], [2.0, 2.0, -1.0]])   # a slice: columns 0, 1
    with pytest.raises(ValueError, match=r"shape \(2, 2\) for the weights \(2, 1\)"):
        link.apply_delta(np.zeros((2, 2)), columns=np.array([0]))


def test_apply_delta_by_columns_keeps_the_mask_of_a_random_link():
    link = make_link("random", (3,), (2,), p=0.5, learn=True, init={"dist": "constant", "value": 1.0})
    link.mask = np.array([[True, False, True], [False, True, False]])
    link.W = link.mask * 1.0
    link.apply_delta(np.full((2, 2), 0.25), columns=np.array([1, 2]))
    # column 1: only (1, 1) is connected -> 1.25; column 2: only (0, 2) -> 1.25; column 0 untouched
    np.testing.assert_array_equal(link.W, [[1.0, 0.0, 1.25], [0.0, 1.25, 0.0]])
    link.apply_delta(np.full((2, 1), 0.25), columns=slice(0, 1))
    np.testing.assert_array_equal(link.W, [[1.25, 0.0, 1.25], [0.0, 1.25, 0.0]])  # (1, 0) stays 0


def test_support_gives_the_few_non_zero_columns_or_none():
    from neurosim.links.base import SPARSE_SIZE, support
    post = np.ones(-(-SPARSE_SIZE // 100))              # a product of 100 x that: just large enough
    one_hot = np.zeros(100); one_hot[5] = 0.7
    assert support(one_hot, post) == slice(5, 6)                          # one column: a slice
    np.testing.assert_array_equal(support(np.zeros(100), post), np.zeros(0, int))   # nothing to change
    quarter = np.zeros(100); quarter[:25] = -1.0
    np.testing.assert_array_equal(support(quarter, post), np.arange(25))           # 25 of 100: the limit
    quarter[25] = 1.0
    assert support(quarter, post) is None                                          # 26: the whole product
    assert support(one_hot[:50], post) is None                                     # a small product
    assert support(one_hot, np.r_[post[1:], np.inf]) is None                       # inf x 0 = NaN everywhere
    assert support(one_hot, np.r_[post[1:], np.nan]) is None
    assert support(one_hot, np.r_[post[2:], 1e308, 1e308]) == slice(5, 6)         # finite (no overflow warning)


def test_apply_delta_refuses_a_link_without_weights_or_a_change_of_another_shape():
    with pytest.raises(ValueError, match="no weights"):
        make_link("modulation", (3,), (1,)).apply_delta(np.zeros(1))
    with pytest.raises(ValueError, match="shape"):
        make_link("one_to_all", (2,), (3,), learn=True).apply_delta(np.zeros((2, 3)))
    assert not make_link("one_to_one", (2,), (2,), learn=True).matrix


@link_kind("tst_upper")
class UpperTriangle(Link):
    """A test kind only the contract describes: dense ``W @ x`` whose weights below the diagonal
    stay 0 (its own structure, kept by its own ``_masked``)."""

    Params = LinkParams
    matrix = True

    def build(self, src_shape, port_shape):
        n = int(np.prod(src_shape))
        self._keep = np.triu(np.ones((n, n)))
        self.W = self.init_weights((n, n)) * self._keep
        return (n,)

    def forward(self, x):
        self.pre = x
        return x @ self.W.T

    def _masked(self, dW):
        return dW * self._keep


def test_lms_learns_any_matrix_link_through_the_contract():
    # lms with rate 1, x = [1, 1], d = [1, 1], W = 0: s = 0, dW = (d - s) x^T = all ones; the new kind
    # keeps only the upper triangle: W = [[1, 1], [0, 1]]
    engines = []
    drive("lms", {"size": 2, "rate": 1.0}, inputs={"input": [[1.0, 1.0]], "desired": [[1.0, 1.0]]},
          links={"input": {"kind": "tst_upper", "learn": True}}, engine_out=engines)
    np.testing.assert_array_equal(engines[0].links[0].W, [[1.0, 1.0], [0.0, 1.0]])


# -- what a group is given when it is built ----------------------------------------------------------
def test_engine_builds_groups_with_base_dir_learning_switch_and_rng(engine):
    eng = engine("""
        name: t
        groups:
          n: {type: tst_noise, size: 2}
          l: {type: tst_learner}
        links:
          - {from: n, to: l, kind: one_to_all}
        """, learning=False)
    g = eng.groups["l"]
    assert g.base_dir == str(eng.spec.base_dir)
    assert not g.learning_on                          # the engine's flag, read through the documented property
    eng.learning = True
    assert g.learning_on
    eng.set_param("l", "learning", False)
    assert not g.learning_on                          # the group's own key
    for grp in eng.groups.values():                   # nothing private written on the groups
        assert not {"_x", "_engine_learning"} & set(vars(grp))
    noise = eng.groups["n"]
    rng = noise.rng
    eng.step()
    first = noise.out["out"].copy()
    eng.reset()
    assert noise.rng is rng                           # the same generator, rewound
    eng.step()
    np.testing.assert_array_equal(noise.out["out"], first)


def test_a_group_built_alone_may_learn():
    g = Group("g", GroupParams(), np.random.default_rng(0))
    assert g.learning_on and g.base_dir == "."


# -- a device declares its sensors ---------------------------------------------------------------------
def test_arena2d_declares_the_shapes_it_senses():
    dev = Arena2D("arena", Arena2D.Params(file=str(WORLDS / "arena_loop.yaml")))
    assert dev.sensors() == {"azimuth": Sensor((14,)), "azimuth_ego": Sensor((14,)), "visible": Sensor((14,)),
                             "heading": Sensor(())}
    dev.reset(0, batch=3)
    obs = dev.observe()                               # checked against the declaration
    assert obs["azimuth"].shape == (3, 14) and obs["heading"].shape == (3,)


def test_pybullet_declares_its_camera_shape_and_frame_period():
    pytest.importorskip("pybullet")
    from neurosim.devices.pybullet_robot import PyBulletRobot

    dev = PyBulletRobot("robot", PyBulletRobot.Params(file="room_10x7.yaml"), ".")
    # room_10x7.yaml: camera {width: 720, height: 96, every: 2}; nothing is rendered to say so
    assert dev.sensors() == {"panorama": Sensor((96, 720), every=2), "heading": Sensor(()),
                             "azimuth_ego": Sensor((len(dev.world.objects),))}
    assert dev.cid is None
    dev.close()


class Liar(Device):
    type_name = "liar"

    def sensors(self):
        return {"x": Sensor((2,))}

    def sense(self):
        return {"x": np.zeros((self.batch, 3))}


def test_a_device_that_senses_other_shapes_than_it_declares_is_stopped():
    dev = Liar("liar", None)
    dev.reset(0)
    with pytest.raises(ShapeError, match=r"sensor 'x' gives \(3,\) per sample, but declares \(2,\)"):
        dev.observe()
    with pytest.raises(NotImplementedError, match="does not declare its sensors"):
        Device("d", None).sensors()


class Camera(Device):
    type_name = "tst_camera"

    def sensors(self):
        return {"panorama": Sensor((4, 8), every=3), "heading": Sensor(())}


def test_azimuth_code_takes_the_panorama_width_from_its_device():
    cls = registry.GROUP_TYPES["azimuth_code"]
    g = cls("where", cls.Params(size=4, sigma=10.0), np.random.default_rng(0), device=Camera("cam", None))
    g.shapes = g.output_shapes({"columns": [(1,)], "heading": [(1,)], "valid": []})
    g.reset(1)
    # W = 8 (the device's panorama): column 3, heading 0 -> (3 + 0.5) * 45 - 180 = -22.5 -> 337.5
    g.update({"columns": np.array([[3.0]]), "heading": np.array([[0.0]])})
    assert g.out["azimuth"][0, 0] == 337.5
    with pytest.raises(ShapeError, match="panorama's width"):
        cls("w", cls.Params(), np.random.default_rng(0)).output_shapes({"columns": [(1,)], "valid": []})


# -- every: <group> ----------------------------------------------------------------------------------
def test_every_names_the_group_whose_ticks_to_follow(engine, events):
    eng = engine("""
        name: t
        groups:
          a: {type: tst_counter, every: 3, phase: 1}
          b: {type: tst_counter, every: a}
          c: {type: tst_counter, every: b}
        links: []
        """)
    assert [(g.p.every, g.p.phase) for g in eng.groups.values()] == [(3, 1), (3, 1), (3, 1)]
    eng.run(6)
    assert [(n, k) for _, n, k in events] == [("a", 1), ("b", 1), ("c", 1), ("a", 2), ("b", 2), ("c", 2)]


def test_followers_move_with_their_leader_when_a_phase_changes_it(engine):
    eng = engine("""
        name: t
        groups:
          a: {type: tst_counter, every: 2}
          b: {type: tst_counter, every: a}
          c: {type: tst_counter}
        links: []
        """)
    eng.set_param("a", "every", 3)
    assert (eng.groups["b"].p.every, eng.groups["b"].p.phase) == (3, 0)
    eng.set_param("c", "every", "b")                  # a live every: <group> follows too
    assert eng.groups["c"].p.every == 3
    eng.set_param("b", "every", 5)                    # a period of its own: b stops following a
    eng.set_param("a", "every", 4)
    assert [eng.groups[n].p.every for n in "abc"] == [4, 5, 5]
    with pytest.raises(NetworkError, match="in a loop: b -> c -> b"):
        eng.set_param("b", "every", "c")                  # c follows b
    with pytest.raises(NetworkError, match="no group named 'd'"):
        eng.set_param("a", "every", "d")
    assert eng.groups["a"].p.every == 4               # a refused change changes nothing


@pytest.mark.parametrize("groups, line, match", [
    ("a: {type: tst_counter, every: cam}\n  cam2: {type: tst_counter}", 3, "no group named 'cam'; did you mean 'cam2'"),
    ("a: {type: tst_counter, every: b}\n  b: {type: tst_counter, every: a}", 4, "in a loop: a -> b -> a"),
])
def test_every_refuses_an_unknown_group_or_a_loop(error, groups, line, match):
    err = error(f"name: t\ngroups:\n  {groups}\nlinks: []\n")
    assert err.loc.line == line and match in err.message


def test_every_with_a_group_takes_its_phase_too(error):
    err = error("name: t\ngroups:\n  a: {type: tst_counter, every: 2}\n  b: {type: tst_counter, every: a, phase: 1}\n")
    assert "give no phase" in err.message and err.loc.line == 4


# -- one angle wrap --------------------------------------------------------------------------------------
def test_wrap180_and_wrap360_by_hand():
    np.testing.assert_array_equal(wrap.wrap180([190.0, -190.0, 180.0, -180.0, 540.0, 0.0, 359.0]),
                                  [-170.0, 170.0, -180.0, -180.0, -180.0, 0.0, -1.0])
    assert wrap.wrap180(-180.0 - 1e-14) < 180.0        # never 180, even where np.mod rounds to 360
    np.testing.assert_array_equal(wrap.wrap360([-90.0, 360.0, 725.0, -1e-20]), [270.0, 0.0, 5.0, 0.0])


def test_the_shift_wrap_of_large_arrays_is_np_mod_bit_for_bit():
    """Arrays of >= _SHIFT_WRAP angles within [-360, 360) are wrapped by one shift: the numbers of
    the np.mod formulas, compared as 64-bit integers (the sign of a zero counts), at the edges."""
    def mod360(a):
        r = np.mod(np.asarray(a, dtype=float), 360.0)
        return np.where(r >= 360.0, 0.0, r)

    def mod180(d):
        return mod360(np.asarray(d, dtype=float) + 180.0) - 180.0

    edges = [0.0, -0.0, -1e-20, 1e-20, -5e-324, 5e-324, -360.0, np.nextafter(-360.0, 0), np.nextafter(360.0, 0),
             -180.0, 180.0, np.nextafter(-180.0, -360), np.nextafter(180.0, 360), 179.99999999999997]
    rng = np.random.default_rng(3)
    for scale in (1.0, 180.0, 359.9, 360.0, 540.0, 1e6):       # 540 and 1e6 take np.mod (outside one turn)
        a = np.concatenate([edges, rng.uniform(-scale, scale, wrap._SHIFT_WRAP)])
        assert (a.min() >= -360.0 and a.max() < 360.0) == (scale <= 360.0)  # which path: as the comment says
        for f, g in ((wrap.wrap360, mod360), (wrap.wrap180, mod180)):
            assert np.array_equal(f(a).view(np.int64), g(a).view(np.int64)), (f.__name__, scale)
    assert np.isnan(wrap.wrap360(np.full(wrap._SHIFT_WRAP, np.nan))).all()


ANGLE_WRAP = re.compile(r"%\s*360|\b(?:f?mod|remainder)\(.*360")


def test_every_angle_wrap_in_the_package_is_neurosim_wrap():
    pkg = Path(neurosim.__file__).parent
    offenders = [f"{p.relative_to(pkg)}:{i}: {line.strip()}"
                 for p in sorted(pkg.rglob("*.py")) if p.name != "wrap.py"
                 for i, line in enumerate(p.read_text().splitlines(), 1) if ANGLE_WRAP.search(line)]
    assert offenders == []
    assert ANGLE_WRAP.search("h = (h + 180.0) % 360.0") and ANGLE_WRAP.search("np.mod(np.degrees(a), 360.0)")
    # and the modules that wrap use that one function
    from neurosim.devices import arena2d
    from neurosim.devices.pybullet_robot import device
    from neurosim.groups import angles, coding
    from neurosim import route
    for module in (arena2d, device, angles, coding, route):
        assert module.wrap180 is wrap.wrap180


# -- one route schema, one run device, one update graph ---------------------------------------------------
def test_both_devices_read_the_route_and_start_with_one_schema():
    from neurosim.devices import arena2d
    from neurosim.devices.pybullet_robot import schema
    for world in (arena2d.World, schema.World):
        assert world.model_fields["route"].annotation is RouteSpec
        assert world.model_fields["start"].description.startswith("x, y, heading (deg) of the robots at reset")


def test_run_device_is_run_device_else_the_first(load, tmp_path):
    net = """
        name: t
        devices:
          a: {type: tst_device}
          b: {type: tst_device}
        groups:
          s: {type: tst_sensor, device: a}
        links: []
        """
    assert load(net).run_device() == "a"
    assert load(net.replace("links: []", "links: []\n        run: {device: b}")).run_device() == "b"
    assert load("name: t\ngroups:\n  s: {type: tst_counter}\nlinks: []\n").run_device() is None


def test_update_graph_has_the_links_that_order_a_tick(load):
    spec = load("""
        name: t
        groups:
          a: {type: tst_counter}
          b: {type: tst_probe}
          c: {type: tst_learner}
        links:
          - {from: a, to: b}
          - {from: b, to: c, delay: 1}
          - {from: a, to: c, port: teach}
        """)
    # a -> b orders the updates; b -> c is delayed; a -> c.teach is read only when learning
    assert sorted(spec.update_graph().edges) == [("a", "b")]
    assert spec.update_graph().edges["a", "b"]["link"] is spec.links[0]
