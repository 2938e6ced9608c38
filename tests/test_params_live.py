"""Every parameter of every group type takes effect from the next tick after it changes (issue 9).

For each registered type (``neurosim.*``) and each parameter that is neither fixed (its shape
parameters and ``device``) nor declared inert (``Group.inert_params``, with a reason), two
identical engines run a few ticks, the parameter is changed in one of them with
``Engine.set_param``, and what the group computes (its outputs, and the network's weights and
learned state) must differ within ``WINDOW`` ticks; a declared-inert parameter must change
nothing. The table ``CASES`` must cover every such parameter of every type, so a new type or a
new parameter without a case fails ``test_every_parameter_has_a_case``.
"""
from __future__ import annotations

import numpy as np
import pytest

from neurosim import registry
from neurosim.device import Device, Sensor
from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.loader import load_network
from neurosim.params import Field, Params
from neurosim.registry import device_type
from neurosim.testing import _DATA

registry.load_builtins()
T = 16              # ticks of every input sequence
AT = 3              # the change happens after this many ticks (odd, so that `every: 2` skips the next one)
WINDOW = 2          # ... and must show within this many ticks (the next one, or its learning step)
GENERIC = ("every", "phase", "learning")   # changed the same way for every type (see _generic)


@device_type("tst_pano")
class StubPanorama(Device):
    """A camera that sees a new random (4, 16) panorama each tick."""

    class Params(Params):
        seed: int = Field(0, description="of the images")

    def reset(self, seed, batch=1, poses=None):
        super().reset(seed, batch, poses)
        self.rng = np.random.default_rng(self.p.seed)

    def sensors(self):
        return {"panorama": Sensor((4, 16)), "heading": Sensor(())}

    def sense(self):
        return {"panorama": self.rng.random((self.batch, 4, 16)), "heading": self.rng.uniform(0, 360, self.batch)}

    def act(self, commands):
        pass

    def advance(self, dt):
        pass


def seq(*shape, lo=0.0, hi=1.0, seed=0):
    return np.random.default_rng(seed).uniform(lo, hi, size=(T, *shape))


def onehot(n, seed=0):
    return np.eye(n)[np.random.default_rng(seed).integers(0, n, size=T)]


def const(value, *shape):
    return np.full((T, *shape), float(value))


WORLD = """
type: arena2d
size: [240, 240]
landmarks: [[20, 20], [220, 30], [120, 220], [30, 200]]
route: {closed: true, points: [[0, 0], [200, 0], [200, 200], [0, 200]]}
start: [START]
robot: {speed: 2.0, max_turn: 15.0}
"""
STRAIGHT = "100, 30, 10"         # 30 off the route's straight bottom side, drifting away
CORNER = "15, 15, 0"             # 15 off the route, near its corner at (0, 0)
HUMAN = {"strategy": "human_model", "demo_ticks": 0, "observe_ticks": 400, "reaction_ticks": 4,
         "reaction_jitter": 0, "threshold": 20.0}
# the trainer drives the robot (through heading_actuator) so that it comes back to the route:
# from tick 0 it corrects (30 > 20 at once), is back within release = 5 at tick 18 and settles
# for 6 ticks (observing again at tick 24)
STEER = {"strategy": "human_model", "demo_ticks": 0, "observe_ticks": 400, "reaction_ticks": 0,
         "reaction_jitter": 0, "threshold": 20.0, "release": 5.0, "min_correction_ticks": 10,
         "settle_ticks": 6, "correction_lookahead": 10.0}
POI_IMAGE = np.kron(seq(5, 15, seed=3) > 0.5, np.ones((1, 4, 4))).astype(float)   # (T, 20, 60) blocks
VIEW_POINTS = np.tile([[6.0, 10.0], [10.0, 30.0], [12.0, 50.0]], (T, 1, 1))


FAR = {"PM": const(0.9, 1), "Ea": const(40, 1)}


def case(value, **how):
    """A change to ``value`` with its own set-up: ``params`` (merged), ``inputs``, ``start``, ``at``."""
    return {"value": value, **how}


#: type -> the network around one group ``g`` and, for each parameter, the value it changes to.
#: ``inputs`` feed the ports from array sources (one_to_one unless ``links`` says otherwise);
#: ``world`` gives ``g`` an arena2d device starting at that pose; ``steer`` drives it by g.heading;
#: ``command`` is a person's command given to a ``teacher`` before the first tick (``Teacher.command``).
CASES = {
    "array_source": dict(params={"key": "tst_live:a"}, change={"key": "tst_live:b"}),
    "constant": dict(params={"value": 1.0, "size": 3}, change={"value": 5.0}),
    "leaky_integrator": dict(inputs={"input": seq(4)}, change={"decay": 0.9}),
    "neurons": dict(params={"size": 4, "transfer": "sigmoid"}, inputs={"input": seq(4, lo=-1)},
                    change={"transfer": "tanh", "threshold": 0.5, "slope": 3.0, "bias": 1.0}),
    "signal": dict(params={"waveform": "sine", "period": 7.0, "size": 2},
                   change={"period": 5.0, "amplitude": 2.0, "offset": 1.0, "waveform": "square",
                           "start": 10, "duration": 2,                      # off from tick 3 on
                           "file": case("SIG2", params={"waveform": None, "file": "SIG1"}),
                           "loop": case(True, params={"waveform": None, "file": "SIG1"})}),
    "wta": dict(inputs={"input": seq(5)}, change={"k": 2, "keep_values": True}),
    "population_code": dict(params={"size": 5, "sigma": 0.2}, inputs={"input": seq(1)},
                            change={"sigma": 0.5, "tuning": "triangular", "circular": True, "range": (0.0, 2.0)}),
    "decode": dict(params={"size": 5}, inputs={"input": seq(5)},
                   change={"method": "argmax", "circular": True, "range": (0.0, 2.0),
                           "sigma": 3.0, "tuning": "triangular"}),          # the last two: inert
    "lms": dict(params={"size": 3}, inputs={"input": seq(4), "desired": seq(3, seed=1)},
                links={"input": {"kind": "one_to_all", "learn": True}}, change={"rate": 0.5}),
    "hebb": dict(params={"size": 3}, inputs={"input": seq(4)},
                 links={"input": {"kind": "one_to_all", "learn": True, "init": {"dist": "normal", "std": 0.5}}},
                 change={"rate": 0.5, "decay": 0.1, "rule": "oja"}),
    "neural_field": dict(params={"size": 8, "w_inh": 0.5}, inputs={"input": seq(8, hi=3)},
                         change={"tau": 5.0, "dt": 2.0, "h": -1.0, "beta": 2.0, "w_exc": 9.0, "sigma_exc": 1.0,
                                 "w_inh": 1.5, "sigma_inh": 3.0, "w_global": 0.5, "noise": 0.5}),
    "landmark_percepts": dict(world=STRAIGHT, change={"sigma": 40.0, "egocentric": True}),
    "merge": dict(inputs={"what": seq(3, 2), "where": seq(3, 4, seed=1)}, change={}),
    "place_cells": dict(params={"capacity": 10}, inputs={"input": seq(6), "vigilance": const(1, 1)}, change={}),
    # winners 0, 1, 2, 2 ...: skipping tick 3, or running it instead of tick 2, changes eps there
    "transition": dict(inputs={"input": np.eye(4)[[0, 1, 2, 2, 2, 3, 3, 0, 0, 1, 1, 2, 2, 3, 3, 0]]}, change={}),
    "mean_movement": dict(inputs={"input": seq(4), "epsilon": seq(1, seed=1)}, change={}),
    "lms_vigilance": dict(params={"size": 3},
                          inputs={"input": onehot(4), "desired": seq(3, seed=1), "vigilance": const(1, 1),
                                  "epsilon": const(1, 1)},
                          links={"input": {"kind": "one_to_all", "learn": True}}, change={
                              "rate": 0.5,
                              # visits of 2 ticks (eps every other tick, V = 0): min_visit 3 stops their delayed term
                              "min_visit": case(3, inputs={"input": np.eye(2)[np.arange(T) // 2 % 2], "desired": seq(3, seed=1),
                                                           "vigilance": const(0, 1), "epsilon": (np.arange(T)[:, None] % 2 == 0) * 1.0})}),
    "sensorimotor_error": dict(inputs={"input": seq(36), "desired": seq(36, seed=1)}, change={}),
    # V = H0((tP+ - P_M) ([E_a - tEa+]^+ + [tP- - P_M]^+)): P_M = 0.9, E_a = 40 gives 0.05 * 10 > 0
    "vigilance": dict(inputs={"PM": const(0.9, 1), "Ea": np.tile([[40.0], [20.0]], (T // 2, 1))},  # V = 1, 0, 1 ...
                      change={"tP_plus": case(0.5, inputs=FAR), "tEa_plus": case(50.0, inputs=FAR),   # -> V = 0
                              "tP_minus": case(0.95, inputs={"PM": const(0.9, 1), "Ea": const(20, 1)})}),  # 0 -> 1
    "motor": dict(inputs={"input": seq(36)}, change={"sigma": 30.0}),
    "heading_actuator": dict(inputs={"input": seq(1, hi=360)}, world=STRAIGHT, change={}),
    "teacher": dict(params={"strategy": "proscriptive", "threshold": 20.0}, world=STRAIGHT, change={
        "strategy": "none", "sigma": 30.0, "lookahead": 80.0,
        "correction_lookahead": 10.0,                                     # it holds control (30 > 20)
        "threshold": case(20.0, params={"threshold": 40.0}),              # 30 < 40: takes control at 20
        "release": 35.0,                                                  # 30 < 35: lets go
        "first_demo_laps": case(5.0, params=HUMAN),                       # observing -> demonstrating
        "final_demo_after": case(0.0, params=HUMAN),                      # observing -> demonstrating
        "demo_ticks": case(10, params=HUMAN),
        "observe_ticks": case(2, params={**HUMAN, "demo_ticks": 200, "demo_first": False}),
        "demo_first": case(False, params={**HUMAN, "demo_ticks": 200}),
        "demo_segments": case(1, params=HUMAN),                           # stretch 0 of route progress: demonstrating
        "reaction_ticks": case(0, params=HUMAN),                          # reacts at once
        "reaction_jitter": case(5, params=HUMAN),                         # inert: read at the next reaction
        "human_threshold": case(50.0, params=HUMAN),                      # 30 < 50: no reaction at tick 4
        "bend_threshold": case(50.0, params={**HUMAN, "threshold": 20.0}, start=CORNER),
        "bend_angle": case(100.0, params=HUMAN, start=CORNER),            # the corner's 90 degrees no longer count
        "bend_window": case(5.0, params=HUMAN, start=CORNER),             # the corner is out of reach
        # drifting away at 45 degrees, 16.4 off at tick 1 (< 20): he judges where it will be 30 updates on (58.8 > 20)
        "bend_anticipation": case(30.0, params={**HUMAN, "reaction_ticks": 0, "bend_threshold": 20.0}, start="15, 15, 45", at=1),
        # the same drift in the middle of the bottom side, a straight part: 16.4 off at tick 1, 56 thirty updates on
        "straight_anticipation": case(30.0, params={**HUMAN, "reaction_ticks": 0}, start="100, 15, 45", at=1),
        "min_correction_ticks": case(30, params=STEER, steer=True, at=17),   # back at 18: still correcting
        "settle_ticks": case(30, params=STEER, steer=True, at=23),           # at 24: still settling
        "person_turn": case(30.0, params={"strategy": "person"}, command=(True, 0.5)),   # heading + 0.5 x 30
    }),
    "product": dict(inputs={"a": seq(3), "b": seq(3, seed=1)}, change={}),
    "concat": dict(inputs={"a": seq(2), "b": seq(3, seed=1)}, change={}),
    "select": dict(params={"index": 1}, inputs={"input": seq(3, 3)},
                   change={"index": 2, "axis": 1, "range": case([1, 3], params={"index": None, "range": [0, 2]})}),
    "noise": dict(params={"size": 3}, change={"mean": 1.0, "std": 2.0, "dist": "uniform",
                                                "low": case(0.5, params={"dist": "uniform"}),
                                                "high": case(3.0, params={"dist": "uniform"})}),
    "turn_actuator": dict(inputs={"input": seq(1, lo=-10, hi=10)}, world=STRAIGHT, change={}),
    "wheel_actuator": dict(inputs={"input": seq(2, hi=3)}, world=STRAIGHT, change={}),
    "panorama_camera": dict(params={"width": 16, "height": 4}, device="tst_pano", change={}),
    "points_of_interest": dict(params={"n": 4, "margin": 2}, inputs={"image": POI_IMAGE},
                               change={"sigma1": 2.0, "sigma2": 5.0, "radius": 30.0, "margin": 6, "margin_top": 8,
                                       "threshold": 1.0}),
    "log_polar_views": dict(params={"size": 4, "radius": 5.0}, inputs={"image": POI_IMAGE, "points": VIEW_POINTS},
                            change={"radius": 3.0, "inner": 0.5, "smooth": 0.0}),
    "landmarks": dict(params={"capacity": 20, "vigilance": 0.5}, inputs={"views": seq(3, 8, lo=-1)},
                      change={"vigilance": 0.99, "winner_only": False}),
    "azimuth_code": dict(params={"width": 720}, inputs={"columns": seq(3, hi=700), "heading": seq(1, hi=360, seed=1)},
                         change={"sigma": 40.0, "width": 360}),
    "elevation_code": dict(params={"width": 720, "height": 96}, inputs={"rows": seq(3, hi=95)},
                           change={"sigma": 10.0, "low": -5.0, "high": 5.0, "width": 360, "height": 48}),
}


def _types():
    return sorted(n for n, cls in registry.GROUP_TYPES.items() if cls.__module__.startswith("neurosim."))


def _live(cls) -> set[str]:
    """The parameters of ``cls`` a running network may change."""
    return set(cls.Params.model_fields) - set(cls.fixed_params())


def _case_list():
    out = []
    for name in _types():
        cls = registry.GROUP_TYPES[name]
        for param in sorted(_live(cls)):
            if param in GENERIC or param in CASES.get(name, {}).get("change", {}):
                out.append((name, param))
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("live")
    np.save(d / "sig1.npy", np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]))
    np.save(d / "sig2.npy", np.array([[-1.0, 0.5], [7.0, 8.0], [9.0, 1.0]]))
    _DATA["tst_live:a"] = seq(1, 3)
    _DATA["tst_live:b"] = seq(1, 3, seed=1)
    return d


def _resolve(v, files):
    return {"SIG1": str(files / "sig1.npy"), "SIG2": str(files / "sig2.npy")}.get(v, v) if isinstance(v, str) else v


def build(name: str, how: dict, files, params: dict | None = None, inputs=None, start=None, steer=False) -> Engine:
    """The network around group ``g`` of type ``name`` (see ``CASES``)."""
    p = {k: _resolve(v, files) for k, v in {**how.get("params", {}), **(params or {})}.items()}
    groups = {"g": {"type": name, **{k: v for k, v in p.items() if v is not None}}}
    links, devices = [], {}
    for port, arr in {**how.get("inputs", {}), **(inputs or {})}.items():
        key = f"tst_live:{name}:{port}:{id(arr)}"
        _DATA[key] = np.asarray(arr, float)[:, None]
        groups[f"src_{port}"] = {"type": "array_source", "key": key}
        links.append({"from": f"src_{port}", "to": "g", "port": port, **how.get("links", {}).get(port, {})})
    if "world" in how:
        world = files / f"world_{abs(hash(start or how['world']))}.yaml"
        world.write_text(WORLD.replace("START", start or how["world"]))
        devices["robot"] = {"type": "arena2d", "file": str(world)}
        groups["g"]["device"] = "robot"
    if "device" in how:
        devices["dev"] = {"type": how["device"]}
        groups["g"]["device"] = "dev"
    if steer:
        groups["act"] = {"type": "heading_actuator", "device": "robot"}
        links.append({"from": "g.heading", "to": "act"})
    net = {"name": f"live_{name}", "seed": 3, "groups": groups, "links": links, "devices": devices}
    return Engine(load_network(net))


def _generic(param: str, how: dict):
    """``(value, set-up)`` of the change of a parameter every group has."""
    if param == "every":
        return 2, {}                                   # tick AT (odd) is skipped
    if param == "phase":
        return 1, {"params": {"every": 2}}             # ticks 0, 2 ... become 1, 3 ...
    return False, {}                                   # learning


def _computed(eng: Engine) -> dict:
    g = eng.groups["g"]
    return {**{f"out:{k}": np.array(v) for k, v in g.out.items()}, **eng.state_dict()}


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def _pair(name, param, files):
    how = CASES[name]
    if param in how["change"]:
        change = how["change"][param]
        value, setup = (change["value"], change) if isinstance(change, dict) and "value" in change else (change, {})
    else:
        value, setup = _generic(param, how)
    kw = dict(params=setup.get("params"), inputs=setup.get("inputs"), start=setup.get("start"),
              steer=setup.get("steer", False))
    a, b = build(name, how, files, **kw), build(name, how, files, **kw)
    if setup.get("command"):
        for eng in (a, b):
            eng.groups["g"].command(*setup["command"])
    return a, b, _resolve(value, files), setup.get("at", AT)


def test_every_type_and_parameter_has_a_case():
    """A new type or parameter must say how to change it, or why it cannot matter."""
    for name in _types():
        cls = registry.GROUP_TYPES[name]
        assert name in CASES, f"group type {name!r} has no case in tests/test_params_live.py"
        missing = _live(cls) - set(GENERIC) - set(CASES[name]["change"])
        assert not missing, f"{name}: no case for parameter(s) {sorted(missing)}"
        for param, reason in cls.inert_params.items():
            assert param in cls.Params.model_fields and reason, (name, param)
        assert ("learning" in cls.inert_params) == (cls.learn is None and name != "landmarks"), name


@pytest.mark.parametrize("name,param", _case_list())
def test_a_change_takes_effect_from_the_next_tick(name, param, files):
    a, b, value, at = _pair(name, param, files)
    for _ in range(at):
        a.step()
        b.step()
    assert _same(_computed(a), _computed(b))
    old, new = b.set_param("g", param, value)
    assert new != old
    assert getattr(b.groups["g"].p, param) == new
    inert = param in registry.GROUP_TYPES[name].inert_params
    changed = []
    for _ in range(WINDOW):
        a.step()
        b.step()
        changed.append(not _same(_computed(a), _computed(b)))
    if inert:
        assert not any(changed), f"{name}.{param} is declared inert but changed what the group computes"
    else:
        assert any(changed), f"{name}.{param}: changed from {old!r} to {new!r}, the group computes the same"


@pytest.mark.parametrize("name", _types())
def test_fixed_parameters_are_refused_and_nothing_changes(name, files):
    cls = registry.GROUP_TYPES[name]
    eng = build(name, CASES[name], files)
    eng.step()
    before = eng.groups["g"].p
    for param, why in cls.fixed_params().items():
        with pytest.raises(NetworkError, match=f"'{param}' of group 'g' {why}"):
            eng.set_param("g", param, getattr(before, param))
        assert eng.groups["g"].p is before
