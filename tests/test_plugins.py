"""What a plugin author gets wrong: a group type or link kind that breaks its contract is named —
its module, its type, the group of the network file and its line — not met as a traceback deep in
the engine, a silent replacement or a weights file that does not load back.

The types are defined here, in-process, under names starting with ``plug_``; the ``register``
fixture removes every one it registered.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from neurosim import registry
from neurosim.engine import Engine
from neurosim.group import Group, GroupParams, Port
from neurosim.links.base import Link, LinkParams
from neurosim.params import Field, Params
from neurosim.registry import group_type, link_kind


@pytest.fixture
def register():
    """``register(cls, name, kind="group")``: register ``cls`` (as the decorator would) and remove it
    from the registry after the test."""
    added = []

    def _register(cls, name, kind="group"):
        table = registry.GROUP_TYPES if kind == "group" else registry.LINK_KINDS
        deco = group_type(name) if kind == "group" else link_kind(name)
        try:
            return deco(cls)
        finally:
            if table.get(name) is cls:
                added.append((table, name))
    yield _register
    for table, name in added:
        del table[name]


def one_output(name="out"):
    """A minimal valid group type: no input, one output (1,) of zeros."""
    class Valid(Group):
        outputs = (name,)

        def output_shapes(self, inputs):
            return {name: (1,)}

        def update(self, x):
            self.out[name] = np.zeros((self.batch, 1))
    return Valid


# -- declarations, checked when the type is registered ------------------------------------------
def _with(**attrs):
    return type("Broken", (one_output(),), attrs)


class NotGroupParams(Params):
    size: int = Field(1, description="a size")


class NoLoad(Group):
    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def update(self, x):
        pass

    def state_dict(self):
        return {"m": np.zeros(1)}


@pytest.mark.parametrize("cls, match", [
    (_with(Params=NotGroupParams), "its Params must be a subclass of neurosim.group.GroupParams"),
    (_with(Params=dict), "its Params must be a subclass"),
    (_with(outputs=()), "outputs must be a non-empty tuple of distinct names"),
    (_with(outputs="out"), r"outputs must be a non-empty tuple .* \(got 'out'\)"),
    (_with(outputs=("out", "out")), "distinct names"),
    (_with(ports=["input"]), "ports must be a dict of name -> Port"),
    (_with(ports={"input": "input"}), "ports must be a dict of name -> Port"),
    (_with(ports={"input": Port("inptu")}), "port 'input': role must be one of input, desired, modulation"),
    (_with(ports={"input": Port(at="lern")}), "at 'update' or 'learn'"),
    (_with(shape_params=("sise",)), "shape_params .* name its parameters"),
    (_with(shape_params="size"), "shape_params .* name its parameters"),
    (_with(update=Group.update), r"it defines no update\(\)"),
    (_with(output_shapes=Group.output_shapes), r"it defines no output_shapes\(\)"),
    (NoLoad, r"defines state_dict\(\) but not load_state_dict\(\): its state would be saved in weights.npz "
             "and never restored"),
    (dict, "a group type is a subclass of neurosim.group.Group"),
])
def test_a_group_type_that_breaks_its_contract_is_refused_when_registered(register, cls, match):
    # before: most were accepted and failed later (an AttributeError in pydantic, a KeyError in the
    # engine's plan, outputs 'o', 'u', 't'), or never (weights saved and not restored by --load)
    with pytest.raises(TypeError, match=match) as info:
        register(cls, "plug_broken")
    assert "group type 'plug_broken' (" in str(info.value)
    assert "plug_broken" not in registry.GROUP_TYPES


def test_a_valid_group_type_registers(register):
    cls = register(one_output(), "plug_valid")
    assert registry.GROUP_TYPES["plug_valid"] is cls and cls.type_name == "plug_valid"


@pytest.mark.parametrize("name", [None, "", " plug_x", "plug\nx", 3])
def test_group_type_needs_its_name(name):
    with pytest.raises(TypeError, match=r"@group_type\(name\) takes the group type's name"):
        group_type(name)


def test_group_type_without_its_name_is_refused_not_a_silent_function():
    # before: @group_type on the class returned the decorator: the class became a function, and
    # no type was registered ('unknown group type' in the network file)
    with pytest.raises(TypeError, match=r"@group_type\(\"my_name\"\)"):
        @group_type
        class Forgot(Group):
            pass


def test_a_name_or_a_class_registered_twice_is_refused(register):
    cls = register(one_output(), "plug_once")
    with pytest.raises(ValueError, match="group type 'constant' registered twice"):
        register(one_output(), "constant")                  # a plugin shadowing a built-in
    assert registry.GROUP_TYPES["constant"].__module__ == "neurosim.groups.core"
    with pytest.raises(ValueError, match="already registered as group type 'plug_once'"):
        register(cls, "plug_alias")                         # before: its type_name became 'plug_alias'
    assert cls.type_name == "plug_once"


def test_a_plugin_module_with_a_broken_type_is_named_at_its_line(error, plugin):
    module, type_name = plugin('''
        from neurosim.group import Group
        from neurosim.registry import group_type

        @group_type("{type}")
        class Ramp(Group):
            outputs = "out"

            def output_shapes(self, inputs):
                return {"out": (1,)}

            def update(self, x):
                pass
        ''')
    e = error(f"""
    groups:
      a: {{type: {type_name}}}
    plugins: [{module}]
    """)
    assert e.key == "plugins" and (e.loc.line, e.loc.col) == (3, 11)
    assert f"cannot import plugin module {module!r}: group type {type_name!r} ({module}.Ramp): outputs must be" \
           in e.message


class Kind(Link):
    def build(self, src_shape, port_shape):
        return tuple(src_shape)

    def forward(self, x):
        return x


def test_a_link_kind_without_params_takes_the_keys_every_link_has(register, engine):
    # before: Link.Params was the bare Params: 'from': unknown parameter of link 1 (plug_kind); parameters:
    register(Kind, "plug_kind", kind="link")
    eng = engine("""
    groups:
      a: {type: constant, value: [1, 2]}
      b: {type: neurons, size: 2}
    links:
      - {from: a, to: b, kind: plug_kind}
    """)
    eng.step()
    assert eng.output("b").tolist() == [[1.0, 2.0]]


@pytest.mark.parametrize("attrs, match", [
    ({"Params": NotGroupParams}, "its Params must be a subclass of neurosim.links.base.LinkParams"),
    ({"forward": Link.forward}, r"it defines no forward\(\)"),
])
def test_a_link_kind_that_breaks_its_contract_is_refused_when_registered(register, attrs, match):
    with pytest.raises(TypeError, match=match):
        register(type("Broken", (Kind,), attrs), "plug_broken_kind", kind="link")
    assert "plug_broken_kind" not in registry.LINK_KINDS


def test_a_plugin_imported_before_the_built_ins_cannot_shadow_one(tmp_path):
    # a script that imports its plugin first: before, 'constant' was taken by the plugin, and the
    # built-in module failed later, inside load_network, with a traceback
    import subprocess
    import sys
    from pathlib import Path

    (tmp_path / "shadow_plugin.py").write_text(
        "from neurosim.group import Group\nfrom neurosim.registry import group_type\n\n"
        "@group_type('constant')\nclass Mine(Group):\n"
        "    def output_shapes(self, inputs):\n        return {'out': (1,)}\n\n"
        "    def update(self, x):\n        pass\n")
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, "-c", "import shadow_plugin"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env={"PYTHONPATH": f"{root}:{tmp_path}", "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 1
    assert "ValueError: group type 'constant' registered twice (<class 'neurosim.groups.core.Constant'> and " \
           "<class 'shadow_plugin.Mine'>)" in proc.stderr, proc.stderr


# -- what a group type gives the engine, checked when the network is built ----------------------
def returning(shapes=None, port=None):
    """A group type with an optional port ``input`` whose output_shapes gives ``shapes`` (and
    port_shape ``port``)."""
    class Gives(one_output()):
        ports = {"input": Port("input", required=False)}

        def port_shape(self, name):
            return port

        def output_shapes(self, inputs):
            return shapes
    return Gives


@pytest.mark.parametrize("shapes, match", [
    ({"out": (-1,)}, r"output_shapes\(\) gave \(-1,\) for 'out', not a tuple of non-negative integers"),
    ({"out": (2.5,)}, r"gave \(2.5,\) for 'out'"),           # before: 'its shapes depend on inputs ... a loop'
    ({"out": 3}, r"gave 3 for 'out'"),                      # before: TypeError: 'int' object is not iterable
    ({"out": "ab"}, r"gave 'ab' for 'out'"),                # before: ValueError: invalid literal for int()
    ({"out": (1,), "extra": (2,)}, "gave a shape for 'extra', not one of its outputs"),
    ({"output": (1,)}, "gave no shape for output.s. out"),
    ([("out", (1,))], "not a dict output -> shape"),
    (None, r"gave None .* though the shapes of all its inputs are known"),   # before: 'in a loop'
])
def test_output_shapes_that_are_not_shapes_are_named_at_the_group_line(register, error, shapes, match):
    register(returning(shapes), "plug_shapes")
    e = error("""
    groups:
      c: {type: constant}
      g: {type: plug_shapes}
    """, build=True)
    assert e.key == "g" and e.loc.line == 3
    assert e.message.startswith(f"group 'g' (plug_shapes, from {__name__}): ") and "a bug of the group type" in \
        e.message
    assert re.search(match, e.message), e.message


def test_a_port_shape_that_is_not_a_shape_is_named(register, error):
    # before: TypeError: 'int' object is not iterable, inside the one_to_all link's build
    register(returning({"out": (1,)}, port=3), "plug_port")
    e = error("""
    groups:
      c: {type: constant, value: [1, 2]}
      g: {type: plug_port}
    links:
      - {from: c, to: g, kind: one_to_all}
    """, build=True)
    assert e.key == "g" and e.loc.line == 3
    assert "port_shape('input') gave 3, not None or a tuple of non-negative integers" in e.message


class Raises(Group):
    """Raises RuntimeError in the method named by its parameter ``where``."""

    class Params(GroupParams):
        where: str = Field("update", description="the method that raises")

    outputs = ("out",)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._raise("__init__")

    def _raise(self, method):
        if self.p.where == method:
            raise RuntimeError(f"a bug in {method}")

    def output_shapes(self, inputs):
        self._raise("output_shapes")
        return {"out": (1,)}

    def reset(self, batch):
        super().reset(batch)
        self._raise("reset")

    def update(self, x):
        self._raise("update")
        self.out["out"] = np.zeros((self.batch, 1))


@pytest.mark.parametrize("where, when", [
    ("__init__", "while the network was built"), ("output_shapes", "while the network was built"),
    ("reset", "when the network was reset (batch 1)"), ("update", "at tick 0"),
])
def test_an_error_of_a_group_types_own_code_names_the_group_and_its_line(register, load, where, when):
    # its traceback is kept (the bug is in the type's code), with a note saying which group of the
    # file it is; before: the bare traceback, which named neither
    register(Raises, "plug_raises")
    spec = load(f"""
    groups:
      c: {{type: constant}}
      g: {{type: plug_raises, where: {where}}}
    """)
    with pytest.raises(RuntimeError, match=f"a bug in {where}") as info:
        Engine(spec).step()
    assert info.value.__notes__ == [f"raised in {where}() of group 'g' (plug_raises, from {__name__}) at "
                                    f"{spec.path}:3:3, {when}"]


def test_an_error_of_a_link_kinds_forward_names_the_link_and_its_line(register, load):
    class Broken(Kind):
        def forward(self, x):
            raise RuntimeError("a bug in forward")
    register(Broken, "plug_broken_forward", kind="link")
    spec = load("""
    groups:
      a: {type: constant, value: [1, 2]}
      b: {type: neurons, size: 2}
    links:
      - {from: a, to: b, kind: plug_broken_forward}
    """)
    eng = Engine(spec)
    with pytest.raises(RuntimeError, match="a bug in forward") as info:
        eng.step()
    assert info.value.__notes__ == [f"raised in forward() of the plug_broken_forward link a.out->b.input at "
                                    f"{spec.path}:5:5, at tick 0"]


@pytest.mark.parametrize("value, got", [
    (lambda b: np.zeros((b, 1), dtype=complex), "as dtype complex128"),
    (lambda b: np.array([[None]] * b, dtype=object), "as dtype object"),
    (lambda b: np.array([["a"]] * b), "as dtype <U1"),
    (lambda b: [[0.0]] * b, "as a list"),
])
def test_an_output_that_is_not_an_array_of_real_numbers_stops_the_run_after_tick_1(register, cli, write, tmp_path,
                                                                                    value, got):
    # before: complex outputs were learned into complex weights that --load refused, object arrays
    # made record.npz unreadable without pickle, strings failed in the next group's arithmetic
    class Writes(one_output()):
        def update(self, x):
            self.out["out"] = value(self.batch)
    register(Writes, "plug_dtype")
    net = write("name: dtypes\ngroups:\n  a: {type: plug_dtype}\nrecord: [a]\nrun: {steps: 5}\n")
    status, _, err = cli("run", net, "--out", tmp_path / "run", "--quiet")
    assert status == 2, err
    assert f"net.yaml:3:3: error: 'a': group 'a' (plug_dtype, from {__name__}) wrote its output 'out' {got}, " \
           "not a numpy array of real numbers (float, int or bool): a bug of the group type" in err, err
    assert "failed at tick 1: saved weights, record and metrics" in err


# -- neurosim.testing.drive, the harness a plugin author tests a type with -----------------------
@pytest.mark.parametrize("kwargs, key, match", [
    ({"inputs": {"input": np.ones((0, 2))}}, "input", r"has shape \(0, 2\); it needs \(T, \*shape\)"),
    ({"inputs": {"input": 1.0}}, "input", r"has shape \(\); it needs \(T, \*shape\)"),
    ({"inputs": {"input": [["a", "b"]]}}, "input", "is not an array of numbers"),
    ({"inputs": {"input": [[1.0, 2.0], [1.0]]}}, "input", "is not an array of numbers"),
    ({"inputs": {"input": np.ones((3, 3, 2))}, "batch": 2, "learning": False}, "input",
     r"has shape \(3, 3, 2\); it needs \(T, B=2, \*shape\)"),
    ({"inputs": {"input": np.ones((3, 2))}, "steps": 0}, "steps", "steps must be an integer >= 1"),
])
def test_drive_names_an_input_it_cannot_play(kwargs, key, match):
    # before: 'need at least one array to stack', an IndexError, numpy's broadcasting error
    from neurosim.errors import NetworkError
    from neurosim.testing import drive

    with pytest.raises(NetworkError, match=match) as info:
        drive("neurons", {"size": 2}, **kwargs)
    assert info.value.key == key and str(info.value.loc) == "drive"


def test_drive_checks_what_the_group_writes_after_the_first_tick(register):
    # before: drive returned the (1, 7) rows of a group declared (1,); a run refuses it after tick 1
    from neurosim.errors import NetworkError
    from neurosim.testing import drive

    class Wide(one_output()):
        def update(self, x):
            self.out["out"] = np.zeros((self.batch, 7))
    register(Wide, "plug_wide")
    with pytest.raises(NetworkError, match=r"wrote its output 'out' with shape \(1, 7\), not the \(1, 1\)"):
        drive("plug_wide", steps=2)


# -- learned state: what weights.npz holds and reads back -----------------------------------------
class Keeps(one_output()):
    """Counts its updates into ``n``; its state is ``{"n": [n]}``, restored strictly."""

    def reset(self, batch):
        super().reset(batch)
        self.n = getattr(self, "n", 0)

    def update(self, x):
        self.n += 1
        self.out["out"] = np.full((self.batch, 1), float(self.n))

    def state_dict(self):
        return {"n": np.array([self.n])}

    def load_state_dict(self, state):
        if set(state) != {"n"}:
            raise KeyError(f"expected the key n, got {sorted(state)}")
        self.n = int(state["n"][0])


@pytest.mark.parametrize("state, match", [
    (None, "state_dict\\(\\) gave NoneType, not a dict key -> array"),
    ({"a:b": np.zeros(1)}, "gave the key 'a:b': keys are non-empty strings without ':'"),
    ({3: np.zeros(1)}, "gave the key 3"),
    ({"m": np.array([None, 1], dtype=object)}, "gave 'm' as ndarray of dtype object, not an array of real numbers"),
    ({"m": {"x": np.zeros(2)}}, "gave 'm' as dict of dtype object"),
    ({"m": np.zeros(2, complex)}, "dtype complex128"),
    ({"m": "text"}, "gave 'm' as str"),
])
def test_a_state_that_a_weights_file_cannot_hold_is_refused_when_the_network_is_built(register, error, state, match):
    # before: the run went on and saved a weights.npz that --load refused ('cannot read weights
    # (truncated or corrupt?): Object arrays ...'), keys it gave back as other keys (3 as '3'), or
    # an AttributeError at the save that left no metrics.json
    class Gives(Keeps):
        def state_dict(self):
            return state
    register(Gives, "plug_state")
    e = error("groups:\n  c: {type: constant}\n  g: {type: plug_state}\n", build=True)
    assert e.key == "g" and e.loc.line == 3 and re.search(match, e.message), e.message
    assert e.message.startswith(f"group 'g' (plug_state, from {__name__}): state_dict() gave ")


def test_weights_load_back_into_groups_whose_names_extend_each_other(register, load, tmp_path):
    # 'group:a:' is also the start of group 'a:b's keys: before, group a was given {'n', 'b:n'} and
    # refused the weights file the same network had just saved
    register(Keeps, "plug_keeps")
    spec = load('groups:\n  a: {type: plug_keeps}\n  "a:b": {type: plug_keeps}\n')
    eng = Engine(spec)
    eng.run(3)
    eng.groups["a:b"].n = 7
    eng.save(tmp_path / "w.npz")
    back = Engine(spec)
    back.load(tmp_path / "w.npz")
    assert (back.groups["a"].n, back.groups["a:b"].n) == (3, 7)


def test_a_state_that_fails_at_the_save_keeps_the_rest_of_the_run(register, cli, write, tmp_path):
    # before: the save stopped at weights.npz: no record.npz, no metrics.json, no message
    class Late(Keeps):
        def state_dict(self):
            return {"n": np.array([self.n])} if self.n < 3 else None
    register(Late, "plug_late")
    net = write("name: late\ngroups:\n  g: {type: plug_late}\nrecord: [g]\nrun: {steps: 5}\n")
    status, _, err = cli("run", net, "--out", tmp_path / "run", "--quiet")
    assert status == 2 and "state_dict() gave NoneType" in err, err
    assert f"weights.npz not written" in err and f"the rest of the run is saved in {tmp_path / 'run'}" in err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "finished" and "state_dict() gave NoneType" in metrics["unsaved"]["weights.npz"]
    assert (tmp_path / "run" / "record.npz").exists() and not (tmp_path / "run" / "weights.npz").exists()


# -- the Python API: what a script gets wrong ------------------------------------------------------
NET = {"name": "api", "groups": {"a": {"type": "constant", "value": [1.0, 2.0]}, "b": {"type": "neurons", "size": 2}},
       "links": [{"from": "a", "to": "b"}], "record": ["b"], "run": {"steps": 3}}


@pytest.mark.parametrize("kwargs, match", [
    ({"batch": 1.5}, r"batch must be >= 1, an integer \(got 1.5\)"),   # before: TypeError in Group.reset
    ({"batch": "2"}, r"batch must be >= 1, an integer \(got '2'\)"),   # before: TypeError '<' str and int
    ({"batch": True}, r"\(got True\)"),
    ({"batch": None}, r"\(got None\)"),
    ({"batch": 0}, r"batch must be >= 1"),
    ({"seed": -1}, r"the seed must be >= 0, an integer \(got -1\)"),   # before: ValueError in numpy
    ({"seed": 1.5}, r"\(got 1.5\)"),                                     # before: seed 1, silently
    ({"seed": "x"}, r"\(got 'x'\)"),
])
def test_engine_refuses_a_batch_or_seed_that_is_not_one(kwargs, match):
    from neurosim.errors import NetworkError
    from neurosim.loader import load_network

    with pytest.raises(NetworkError, match=match):
        Engine(load_network(NET), learning=False, **kwargs)


def test_engine_reset_refuses_a_batch_that_is_not_one_and_keeps_its_own():
    # before: reset(0) gave outputs of no sample, reset(-3) a ValueError in a group's reset
    from neurosim.errors import NetworkError
    from neurosim.loader import load_network

    eng = Engine(load_network(NET), learning=False)
    for batch in (0, -3, 2.5):
        with pytest.raises(NetworkError, match="batch must be >= 1, an integer"):
            eng.reset(batch)
    assert eng.batch == 1 and eng.output("b").shape == (1, 2)


def test_load_network_takes_numpy_values_and_names_what_it_cannot_take(tmp_path):
    from neurosim.errors import NetworkError
    from neurosim.loader import load_network

    # before: yaml's RepresenterError for numpy scalars, arrays and paths
    spec = load_network({"groups": {"a": {"type": "constant", "value": np.array([0.5, 1.0])},
                                    "b": {"type": "neurons", "size": np.int64(2), "learning": np.bool_(False)}},
                         "links": [{"from": "a", "to": "b"}], "dt": np.float32(0.5)})
    assert spec.groups["a"].params.value == [0.5, 1.0] and spec.groups["b"].params.size == 2 and spec.dt == 0.5
    with pytest.raises(NetworkError, match="a network given as a mapping holds set") as info:
        load_network({"groups": {"a": {"type": "constant", "value": {1.0}}}})      # before: [1.0], silently
    assert info.value.key == "groups.a.value"
    with pytest.raises(NetworkError, match="load_network takes a network file's name or a mapping, got list"):
        load_network([NET])                                                   # before: TypeError in pathlib


def test_a_run_runs_once(tmp_path):
    # before: with force, a second execute() cleared the first run and went on from its last tick,
    # its devices closed, its metrics saying 6 ticks and two phases 'run'
    from neurosim.errors import NetworkError
    from neurosim.loader import load_network
    from neurosim.run import Run

    run = Run(load_network(NET), out=tmp_path / "run", quiet=True, force=True)
    assert run.execute()["ticks"] == 3
    with pytest.raises(NetworkError, match=r"this Run has run already \(status finished, into .*\); a Run runs once"):
        run.execute()
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["ticks"] == 3


def test_set_params_refuses_what_is_not_a_mapping():
    from neurosim.errors import NetworkError
    from neurosim.loader import load_network

    eng = Engine(load_network(NET))
    with pytest.raises(NetworkError, match="set_params takes a dict key -> value, got list"):
        eng.set_params("b", [("slope", 2.0)])                 # before: AttributeError 'list' ... 'get'
    assert eng.groups["b"].p.slope == 1.0
