"""The loader (neurosim.network, neurosim.yamlio, neurosim.params): one test per bad input of the
validation issue, each checking the message, the line and column, the key and the did-you-mean;
then include, plugins, --set and safe loading.

Every network text starts at line 1 with its first line (the ``write`` fixture drops the newline
after the opening quotes); columns are 1-based and point at the key (or the item) to fix.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from neurosim import registry
from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.network import apply_override, load_network
from neurosim.yamlio import load_text

# two groups and a link, the smallest valid network; used where a test needs a good file
GOOD = """
name: good
groups:
  a: {type: constant, value: [1, 2]}
  b: {type: neurons, size: 2}
links:
  - {from: a, to: b}
record: [b]
"""


def test_good_network_loads(load):
    spec = load(GOOD)
    assert list(spec.groups) == ["a", "b"]
    assert [(ls.src, ls.output, ls.dst, ls.port) for ls in spec.links] == [("a", "out", "b", "input")]
    assert [(g, o) for g, o, _ in spec.record] == [("b", "out")]
    assert spec.groups["b"].loc.line == 4 and spec.links[0].loc.line == 6


# -- YAML ---------------------------------------------------------------------------------------
def test_yaml_syntax_error_flow(error):
    e = error("""
    groups:
      a: {type: constant, value: [1, 2}
    """)
    assert "YAML syntax error" in e.message
    assert "expected ',' or ']'" in e.message
    assert (e.loc.line, e.loc.col) == (2, 35)      # the '}' that should have been ']'
    assert e.loc.file.endswith("net.yaml")


def test_yaml_syntax_error_indentation(error):
    e = error("""
    groups:
      a:
        type: constant
       value: 3
    """)
    assert "YAML syntax error" in e.message
    assert (e.loc.line, e.loc.col) == (4, 4)       # the badly indented 'value'


def test_duplicate_key(error):
    e = error("""
    groups:
      a: {type: constant}
      a: {type: neurons}
    """)
    assert "duplicate key" in e.message
    assert (e.loc.line, e.loc.col, e.key) == (3, 3, "a")


def test_file_not_a_mapping(error):
    e = error("""
    - a
    - b
    """)
    assert "must be a mapping" in e.message
    assert e.loc.line == 1


def test_missing_file(tmp_path):
    with pytest.raises(NetworkError) as info:
        load_network(tmp_path / "nothere.yaml")
    assert "cannot read file" in info.value.message
    assert "nothere.yaml" in str(info.value)


# -- top level ----------------------------------------------------------------------------------
def test_unknown_top_level_key(error):
    e = error("""
    name: x
    grups:
      a: {type: constant}
    """)
    assert e.key == "grups"
    assert (e.loc.line, e.loc.col) == (2, 1)
    assert "unknown top-level key" in e.message
    assert "did you mean 'groups'?" in e.message


def test_unknown_top_level_key_lists_the_valid_ones(error):
    e = error("""
    groups:
      a: {type: constant}
    zzzz: 1
    """)
    assert e.key == "zzzz" and e.loc.line == 3
    for key in ("groups", "links", "record", "include", "plugins"):
        assert key in e.message


def test_section_of_the_wrong_kind(error):
    e = error("""
    groups: [a, b]
    """)
    assert e.message == "groups must be a mapping, got a list"
    assert (e.loc.line, e.loc.col) == (1, 9)


@pytest.mark.parametrize("section, value, expected", [
    ("record", "a", "record must be a list, got a string"),
    ("plugins", "mod", "plugins must be a list, got a string"),
    ("include", "3", "include must be a list, got a number"),
    ("links", "{a: b}", "links must be a list, got a mapping"),
    ("devices", "[x]", "devices must be a mapping, got a list"),
    ("run", "fast", "run must be a mapping, got a string"),
])
def test_section_given_a_scalar_points_at_its_key(error, section, value, expected):
    e = error(f"""
    groups:
      a: {{type: constant}}
    {section}: {value}
    """)
    assert e.message == expected and e.key == section
    assert e.loc.line == 3 and e.loc.col in (1, len(section) + 3)   # the key, or the value when it has a place


@pytest.mark.parametrize("text, line, col, key", [
    ("groups:\n  a: {type: [constant]}\n", 2, 7, "type"),
    ("groups:\n  a: {type: constant}\nlinks:\n  - {from: a, to: a, kind: [x]}\n", 4, 22, "kind"),
    ("devices:\n  w: {type: {x: 1}}\ngroups:\n  a: {type: constant}\n", 2, 7, "type"),
])
def test_type_that_is_not_a_name(error, text, line, col, key):
    e = error(text)
    assert (e.loc.line, e.loc.col, e.key) == (line, col, key) and "unknown" in e.message


def test_plugin_entry_that_is_not_a_name(error):
    e = error("""
    groups:
      a: {type: constant}
    plugins: [3]
    """)
    assert e.key == "plugins" and (e.loc.line, e.loc.col) == (3, 11) and "module name" in e.message


@pytest.mark.parametrize("text, key, line, expected", [
    ("groups:\n  a: {type: constant}\ndt: 0\n", "dt", 3, "dt must be a positive number (got 0)"),
    ("seed: -1\ngroups:\n  a: {type: constant}\n", "seed", 1, "seed must be a non-negative integer (got -1)"),
])
def test_dt_and_seed(error, text, key, line, expected):
    e = error(text)
    assert (e.key, e.loc.line, e.message) == (key, line, expected)


def test_no_groups(error):
    e = error("""
    name: empty
    groups: {}
    """)
    assert "at least one group" in e.message and e.key == "groups" and e.loc.line == 2


# -- groups -------------------------------------------------------------------------------------
def test_unknown_group_type(error):
    e = error("""
    groups:
      a: {type: constant}
      b: {type: neuron, size: 2}
    """)
    assert e.key == "type"
    assert (e.loc.line, e.loc.col) == (3, 7)
    assert "unknown group type 'neuron'" in e.message
    assert "did you mean 'neurons'?" in e.message


def test_group_without_type(error):
    e = error("""
    groups:
      a: {size: 2}
    """)
    assert "has no 'type'" in e.message and e.key == "a" and e.loc.line == 2


def test_unknown_parameter_flow(error):
    e = error("""
    groups:
      a: {type: neurons, sise: 2}
    """)
    assert e.key == "sise"
    assert (e.loc.line, e.loc.col) == (2, 22)
    assert "unknown parameter of group 'a' (neurons)" in e.message
    assert "did you mean 'size'?" in e.message


def test_unknown_parameter_block(error):
    e = error("""
    groups:
      a:
        type: neurons
        size: 2
        tranfer: relu
    """)
    assert e.key == "tranfer"
    assert (e.loc.line, e.loc.col) == (5, 5)
    assert "did you mean 'transfer'?" in e.message


def test_unknown_parameter_without_a_close_match_lists_the_parameters(error):
    e = error("""
    groups:
      a: {type: neurons, zzzzzz: 2}
    """)
    assert e.key == "zzzzzz" and e.loc.line == 2
    assert "did you mean" not in e.message
    for name in ("size", "transfer", "threshold", "every"):
        assert name in e.message


def test_wrong_type_of_value(error):
    e = error("""
    groups:
      a:
        type: neurons
        size: two
    """)
    assert e.key == "size"
    assert (e.loc.line, e.loc.col) == (4, 5)
    assert "valid integer" in e.message and "'two'" in e.message


def test_value_out_of_range(error):
    e = error("""
    groups:
      a:
        type: tst_ports
        size: 101
      b: {type: constant, size: 2}
    """)
    assert e.key == "size"
    assert (e.loc.line, e.loc.col) == (4, 5)
    assert "less than or equal to 100" in e.message and "(got 101)" in e.message


def test_value_out_of_range_common_key(error):
    e = error("""
    groups:
      a: {type: constant, every: 0}
    """)
    assert e.key == "every" and (e.loc.line, e.loc.col) == (2, 23)
    assert "greater than or equal to 1" in e.message


def test_value_not_among_the_choices(error):
    e = error("""
    groups:
      a:
        type: neurons
        transfer: reluu
    """)
    assert e.key == "transfer" and e.loc.line == 4
    assert "'relu'" in e.message and "(got 'reluu')" in e.message


def test_wrong_type_in_a_union_names_the_key_and_every_alternative(error):
    # Constant.value is `float | list[float]`: the key is 'value', not pydantic's 'value.float'
    e = error("""
    groups:
      a:
        type: constant
        value: abc
    """)
    assert e.key == "value"
    assert (e.loc.line, e.loc.col) == (4, 5)
    assert "valid number" in e.message and "valid list" in e.message


def test_wrong_item_in_a_list_points_at_the_item(error):
    e = error("""
    groups:
      a:
        type: constant
        value:
          - 1
          - x
    """)
    assert e.key == "value.1"
    assert (e.loc.line, e.loc.col) == (6, 9)
    assert "valid number" in e.message and "'x'" in e.message


def test_bad_link_init_points_at_the_nested_key(error):
    e = error("""
    groups:
      a: {type: constant, size: 2}
      b: {type: neurons, size: 2}
    links:
      - from: a
        to: b
        kind: one_to_all
        init: {dist: normall}
    """)
    assert e.key == "init.dist"
    assert (e.loc.line, e.loc.col) == (8, 12)
    assert "'normal'" in e.message


def test_group_names_a_missing_device(error):
    e = error("""
    groups:
      a: {type: constant, device: world}
    """)
    assert e.key == "device" and (e.loc.line, e.loc.col) == (2, 23)
    assert "no device named 'world'" in e.message


def test_unknown_device_type(error):
    e = error("""
    devices:
      world: {type: nosuchworld}
    groups:
      a: {type: constant}
    """)
    assert e.key == "type" and (e.loc.line, e.loc.col) == (2, 11)
    assert "unknown device type 'nosuchworld'" in e.message


# -- links --------------------------------------------------------------------------------------
TWO = """
groups:
  a: {type: tst_counter, size: 2}
  b: {type: tst_ports}
links:
"""  # links start at line 5


def test_link_from_a_missing_group(error):
    e = error(TWO + "  - {from: aa, to: b, port: a}\n")
    assert e.key == "from" and (e.loc.line, e.loc.col) == (5, 6)
    assert "no group named 'aa'" in e.message and "did you mean 'a'?" in e.message


def test_link_to_a_missing_group(error):
    e = error(TWO + "  - {from: a, to: bb, port: a}\n")
    assert e.key == "to" and (e.loc.line, e.loc.col) == (5, 15)
    assert "no group named 'bb'" in e.message and "did you mean 'b'?" in e.message


def test_link_from_a_missing_output(error):
    e = error(TWO + "  - {from: a.twise, to: b, port: a}\n")
    assert e.key == "from" and (e.loc.line, e.loc.col) == (5, 6)
    assert "has no output 'twise'" in e.message
    assert "did you mean 'twice'?" in e.message
    assert "outputs: out, twice" in e.message


def test_link_to_a_missing_port(error):
    e = error(TWO + "  - {from: a, to: b, port: aa}\n")
    assert e.key == "port" and (e.loc.line, e.loc.col) == (5, 22)
    assert "has no port 'aa'" in e.message
    assert "did you mean 'a'?" in e.message and "ports: a, b" in e.message


def test_link_to_a_group_without_ports(error):
    e = error(TWO + "  - {from: b, to: a}\n")
    assert e.key == "to" and e.loc.line == 5 and "takes no input" in e.message


def test_link_without_to(error):
    e = error(TWO + "  - {from: a}\n")
    assert e.key == "to" and e.loc.line == 5 and "a link needs 'to'" in e.message


def test_unknown_link_kind(error):
    e = error(TWO + "  - {from: a, to: b, port: a, kind: one_to_al}\n")
    assert e.key == "kind" and (e.loc.line, e.loc.col) == (5, 31)
    assert "unknown link kind 'one_to_al'" in e.message and "did you mean 'one_to_all'" in e.message


def test_unknown_link_key(error):
    e = error(TWO + "  - {from: a, to: b, port: a, wieght: 2}\n")
    assert e.key == "wieght" and (e.loc.line, e.loc.col) == (5, 31)
    assert "unknown parameter of link 1 (one_to_one)" in e.message and "did you mean 'weight'?" in e.message


def test_negative_delay(error):
    e = error(TWO + "  - {from: a, to: b, port: a, delay: -1}\n")
    assert e.key == "delay" and (e.loc.line, e.loc.col) == (5, 31)
    assert "greater than or equal to 0" in e.message


def test_required_port_left_unconnected(error):
    e = error(TWO + "  - {from: a, to: b, port: b}\n")
    assert e.key == "b" and (e.loc.line, e.loc.col) == (3, 3)   # the group whose port is empty
    assert "required port b.a" in e.message and "not connected" in e.message


def test_port_that_takes_one_link_given_two(error):
    e = error(TWO + "  - {from: a, to: b, port: a}\n"
                    "  - {from: a.twice, to: b, port: a}\n")
    assert e.key == "to" and (e.loc.line, e.loc.col) == (6, 5)     # the second link
    assert "port b.a takes one link and is given two" in e.message
    assert "line 5" in e.message                                   # where the first one is


def test_port_that_takes_several_links(load):
    spec = load(TWO + "  - {from: a, to: b, port: a}\n"
                      "  - {from: a, to: b, port: b}\n"
                      "  - {from: a.twice, to: b, port: b}\n")
    assert [ls.port for ls in spec.links] == ["a", "b", "b"]


def test_shapes_that_do_not_fit_the_link_kind(error):
    e = error("""
    groups:
      a: {type: constant, size: 2}
      b: {type: neurons, size: 3}
    links:
      - {from: a, to: b}
    """, build=True)
    assert (e.loc.line, e.loc.col) == (5, 5)
    assert e.key == "kind"
    assert "one_to_one needs equal shapes" in e.message and "(2,)" in e.message and "(3,)" in e.message


def test_dense_link_into_a_port_without_a_size(error):
    e = error("""
    groups:
      a: {type: constant, size: 2}
      b: {type: tst_probe}
    links:
      - {from: a, to: b, kind: one_to_all}
    """, build=True)
    assert e.loc.line == 5 and e.key == "kind"
    assert "one_to_all link needs a target port with a declared size" in e.message


def test_cycle_with_no_delay(error):
    e = error("""
    groups:
      a: {type: neurons, size: 2}
      b: {type: neurons, size: 2}
      c: {type: neurons, size: 2}
      d: {type: neurons, size: 2}
    links:
      - {from: d, to: a}
      - {from: a, to: b}
      - {from: b, to: c}
      - {from: c, to: a}
    """)
    assert e.key == "links"
    assert "cycle with no delay: a -> b -> c -> a" in e.message
    assert "delay" in e.message
    assert e.loc.line == 8 and e.loc.col == 5   # the first link of the cycle (a -> b)


def test_self_loop_with_no_delay(error):
    e = error("""
    groups:
      a: {type: neurons, size: 2}
    links:
      - {from: a, to: a}
    """)
    assert "cycle with no delay: a -> a" in e.message and e.loc.line == 4


def test_cycle_with_a_delay_is_fine(load):
    spec = load("""
    groups:
      a: {type: neurons, size: 2}
      b: {type: neurons, size: 2}
    links:
      - {from: a, to: b}
      - {from: b, to: a, delay: 1}
    """)
    assert len(spec.links) == 2


def test_cycle_through_a_learn_port_is_fine(load):
    spec = load("""
    groups:
      l: {type: tst_learner}
      n: {type: neurons}
    links:
      - {from: l, to: n}
      - {from: n, to: l, port: teach}
    """)
    assert len(spec.links) == 2


def test_record_of_a_missing_output(error):
    e = error("""
    groups:
      a: {type: constant, size: 2}
    record: [a, a.outt]
    """)
    assert e.key == "record" and (e.loc.line, e.loc.col) == (3, 13)
    assert "has no output 'outt'" in e.message and "did you mean 'out'?" in e.message


def test_record_of_a_missing_group(error):
    e = error("""
    groups:
      a: {type: constant, size: 2}
    record:
      - a
      - b.out
    """)
    assert e.key == "record" and (e.loc.line, e.loc.col) == (5, 5)
    assert "no group named 'b'" in e.message


def test_unknown_parameter_in_a_phase(error):
    e = error("""
    groups:
      a: {type: neurons, size: 2}
    run:
      phases:
        - {name: train, steps: 10, set: {a: {sise: 3}}}
    """)
    assert e.key == "run.phases" and e.loc.line == 4
    assert "unknown parameter 'sise'" in e.message and "did you mean 'size'?" in e.message


def test_bad_value_set_by_a_phase(error):
    e = error("""
    groups:
      a: {type: neurons, size: 2}
    run:
      phases:
        - {name: train, steps: 10}
        - {name: test, steps: 10, set: {a: {bias: abc}}}
    """)
    assert e.key == "bias" and e.loc.line == 4
    assert "phase 'test' sets group 'a'" in e.message and "valid number" in e.message


# -- plugins ------------------------------------------------------------------------------------
PLUGIN = '''
import numpy as np
from neurosim.group import Group, GroupParams
from neurosim.params import Field
from neurosim.registry import group_type

IMPORTED = True


@group_type("{type}")
class Ramp(Group):
    """out = tick * step."""

    class Params(GroupParams):
        step: float = Field(1.0, description="increment per tick")

    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def reset(self, batch):
        super().reset(batch)
        self.n = 0

    def update(self, x):
        self.n += 1
        self.out["out"] = np.full((self.batch, 1), self.n * self.p.step)
'''


def test_plugin_registers_a_group_type(load, plugin):
    module, type_name = plugin(PLUGIN)
    spec = load(f"""
    plugins: [{module}]
    groups:
      r: {{type: {type_name}, step: 0.5}}
    """)
    eng = Engine(spec)
    eng.run(3)
    assert eng.output("r").tolist() == [[1.5]]        # 3 ticks * 0.5
    assert registry.GROUP_TYPES[type_name].__module__ == module


def test_plugin_is_imported_only_when_named(load, plugin):
    module, type_name = plugin(PLUGIN)
    import sys
    load(GOOD)
    assert module not in sys.modules and type_name not in registry.GROUP_TYPES


def test_plugin_type_unknown_without_the_plugin(error, plugin):
    module, type_name = plugin(PLUGIN)
    e = error(f"""
    groups:
      r: {{type: {type_name}}}
    """)
    assert e.key == "type" and "unknown group type" in e.message


def test_plugin_that_cannot_be_imported(error):
    e = error("""
    plugins:
      - no_such_module_xyz
    groups:
      a: {type: constant}
    """)
    assert e.key == "plugins" and (e.loc.line, e.loc.col) == (2, 5)
    assert "cannot import plugin module 'no_such_module_xyz'" in e.message


def test_plugin_that_fails_while_importing(error, plugin):
    module, _ = plugin("raise RuntimeError('broken plugin')\n")
    e = error(f"""
    groups:
      a: {{type: constant}}
    plugins: [{module}]
    """)
    assert e.key == "plugins" and (e.loc.line, e.loc.col) == (3, 11)
    assert "broken plugin" in e.message


def test_plugin_named_in_an_included_fragment(write, load, plugin):
    module, type_name = plugin(PLUGIN)
    write(f"""
    plugins: [{module}]
    groups:
      r: {{type: {type_name}}}
    """, "frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
      a: {type: constant}
    """)
    assert spec.groups["frag/r"].cls.type_name == type_name


# -- include ------------------------------------------------------------------------------------
FRAG = """
groups:
  x: {type: constant, value: [1, 2]}
  y: {type: neurons, size: 2}
links:
  - {from: x, to: y}
  - {from: y, to: main_out}
record: [y]
"""


def test_include_under_a_prefix(write, load):
    write(FRAG, "parts/frag.yaml")
    spec = load("""
    include:
      - {file: parts/frag.yaml, prefix: left}
      - {file: parts/frag.yaml, prefix: right}
    groups:
      main_out: {type: neurons, size: 2}
    links:
      - {from: left/y, to: main_out, delay: 1}
    record: [main_out]
    """)
    assert list(spec.groups) == ["main_out", "left/x", "left/y", "right/x", "right/y"]
    names = [(ls.src, ls.dst) for ls in spec.links]
    # the file's own link first, then each fragment's, renamed; a name that is not the
    # fragment's own (main_out) is left as it is
    assert names == [("left/y", "main_out"), ("left/x", "left/y"), ("left/y", "main_out"),
                     ("right/x", "right/y"), ("right/y", "main_out")]
    assert [g for g, _, _ in spec.record] == ["main_out", "left/y", "right/y"]
    # locations point into the fragment
    assert spec.groups["left/y"].loc.file.endswith("frag.yaml") and spec.groups["left/y"].loc.line == 3
    assert spec.links[1].loc.file.endswith("frag.yaml") and spec.links[1].loc.line == 5
    rec_loc = spec.record[1][2]
    assert rec_loc.file.endswith("frag.yaml") and (rec_loc.line, rec_loc.col) == (7, 10)
    # the resolved file has no include left
    assert "include" not in spec.data and "left/x" in spec.data["groups"]


def test_include_by_name_uses_the_file_stem(write, load):
    write(FRAG, "frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
      main_out: {type: neurons, size: 2}
    """)
    assert "frag/x" in spec.groups and "frag/y" in spec.groups


def test_include_into_a_file_with_no_links_or_record(write, load):
    write(FRAG, "frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
      main_out: {type: neurons, size: 2}
    """)
    assert [(ls.src, ls.dst) for ls in spec.links] == [("frag/x", "frag/y"), ("frag/y", "main_out")]
    assert [g for g, _, _ in spec.record] == ["frag/y"]


def test_include_into_a_file_with_empty_sections(write, load):
    write("""
    groups:
      x: {type: constant}
    """, "frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
    links:
    """)
    assert list(spec.groups) == ["frag/x"]


def test_nested_include(write, load):
    write("""
    groups:
      leaf: {type: constant, value: [3, 4]}
    """, "leaf.yaml")
    write("""
    include: [{file: leaf.yaml, prefix: inner}]
    groups:
      mid: {type: neurons, size: 2}
    links:
      - {from: inner/leaf, to: mid}
    record: [inner/leaf]
    """, "mid.yaml")
    spec = load("""
    include: [{file: mid.yaml, prefix: outer}]
    groups:
      top: {type: neurons, size: 2}
    links:
      - {from: outer/mid, to: top}
    """)
    assert set(spec.groups) == {"top", "outer/mid", "outer/inner/leaf"}
    assert {(ls.src, ls.dst) for ls in spec.links} == {("outer/inner/leaf", "outer/mid"), ("outer/mid", "top")}
    assert [g for g, _, _ in spec.record] == ["outer/inner/leaf"]
    eng = Engine(spec)
    eng.run(1)
    assert eng.output("top").tolist() == [[3.0, 4.0]]


def test_include_that_cannot_be_found(error):
    e = error("""
    groups:
      a: {type: constant}
    include:
      - {file: nothere.yaml, prefix: p}
    """)
    assert e.key == "file" and (e.loc.line, e.loc.col) == (4, 6)
    assert "include file not found" in e.message and "nothere.yaml" in e.message


def test_include_of_itself(error):
    e = error("""
    include:
      - {file: net.yaml, prefix: p}
    groups:
      a: {type: constant}
    """)
    assert e.key == "file" and (e.loc.line, e.loc.col) == (2, 6)
    assert "include cycle: net.yaml -> net.yaml" in e.message


def test_include_cycle_through_another_file(write, error):
    write("""
    include: [{file: net.yaml, prefix: back}]
    groups:
      x: {type: constant}
    """, "other.yaml")
    e = error("""
    groups:
      a: {type: constant}
    include: [{file: other.yaml, prefix: o}]
    """)
    assert "include cycle: net.yaml -> other.yaml -> net.yaml" in e.message
    assert e.loc.file.endswith("other.yaml") and (e.loc.line, e.loc.col) == (1, 12)


def test_error_inside_an_included_file_names_that_file(write, error):
    write("""
    groups:
      x: {type: constant, sise: 2}
    """, "frag.yaml")
    e = error("""
    include: [frag.yaml]
    groups:
      a: {type: constant}
    """)
    assert e.loc.file.endswith("frag.yaml") and (e.loc.line, e.loc.col) == (2, 23) and e.key == "sise"


def test_bad_record_entry_of_an_included_file_points_into_it(write, error):
    write("""
    groups:
      x: {type: constant}
    record:
      - x
      - x.nope
    """, "frag.yaml")
    e = error("""
    include: [frag.yaml]
    groups:
      a: {type: constant}
    """)
    assert e.loc.file.endswith("frag.yaml") and (e.loc.line, e.loc.col) == (5, 5)
    assert "group 'frag/x' (constant) has no output 'nope'" in e.message


def test_include_with_a_key_a_fragment_may_not_have(write, error):
    write("""
    seed: 3
    groups:
      x: {type: constant}
    """, "frag.yaml")
    e = error("""
    include: [frag.yaml]
    groups:
      a: {type: constant}
    """)
    assert e.key == "seed" and e.loc.file.endswith("frag.yaml") and e.loc.line == 1


def test_include_item_with_an_unknown_key(write, error):
    write(FRAG, "frag.yaml")
    e = error("""
    include:
      - {file: frag.yaml, prefx: p}
    groups:
      main_out: {type: neurons, size: 2}
    """)
    assert e.key == "prefx" and (e.loc.line, e.loc.col) == (2, 23) and "did you mean 'prefix'?" in e.message


def test_included_group_that_clashes(write, error):
    write("""
    groups:
      x: {type: constant}
    """, "frag.yaml")
    e = error("""
    include: [{file: frag.yaml, prefix: p}]
    groups:
      p/x: {type: constant}
    """)
    assert e.key == "p/x" and "clashes" in e.message


# -- --set --------------------------------------------------------------------------------------
SET_NET = """
name: setme
seed: 1
groups:
  a: {type: constant, value: [1, 2]}
  b: {type: neurons, size: 2, transfer: linear}
links:
  - {from: a, to: b}
"""


def test_set_nested_key(load):
    spec = load(SET_NET, ["groups.b.transfer=relu", "groups.b.threshold=1.5", "seed=7"])
    assert spec.groups["b"].params.transfer == "relu"
    assert spec.groups["b"].params.threshold == 1.5
    assert spec.seed == 7


def test_set_value_is_parsed_as_yaml(load):
    spec = load(SET_NET, ["groups.a.value=[3, 4.5]", "links.0.weight=0.5", "name=other"])
    assert spec.groups["a"].params.value == [3.0, 4.5]
    assert spec.links[0].params.weight == 0.5
    assert spec.name == "other"
    assert spec.data["groups"]["a"]["value"] == [3, 4.5]      # the resolved file has it


def test_set_list_index_and_new_key(load):
    spec = load(SET_NET, ["links.0.delay=2", "groups.b.every=3"])
    assert spec.links[0].params.delay == 2
    assert spec.groups["b"].params.every == 3


def test_set_a_whole_group(load):
    spec = load(SET_NET, ["groups.c={type: neurons, size: 1}"])
    assert spec.groups["c"].cls.type_name == "neurons"


def test_set_on_an_included_group(write, load):
    write(FRAG, "frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
      main_out: {type: neurons, size: 2}
    """, ["groups.frag/y.transfer=tanh"])
    assert spec.groups["frag/y"].params.transfer == "tanh"


@pytest.mark.parametrize("assignment, key, words", [
    ("groups.bb.size=3", "groups.bb.size", ["no group named 'bb'", "did you mean 'b'?"]),
    ("grups.b.size=3", "grups.b.size", ["no top-level key 'grups'", "did you mean 'groups'?"]),
    ("sed=3", "sed", ["no top-level key 'sed'", "did you mean 'seed'?"]),
    ("links.3.delay=1", "links.3.delay", ["no item '3' in a list of 1"]),
    ("groups.b.size", "groups.b.size", ["expected KEY=VALUE"]),
    ("groups.a.value=[1, 2", "groups.a.value", ["YAML syntax error"]),
    ("name.x=1", "name.x", ["name is not a mapping or list"]),
])
def test_set_errors(error, assignment, key, words):
    e = error(SET_NET, [assignment])
    assert e.key == key
    assert str(e.loc) == "--set"
    for w in words:
        assert w in e.message


@pytest.mark.parametrize("assignment, key, words", [
    ("groups.b.sise=3", "sise", ["unknown parameter of group 'b'", "did you mean 'size'?"]),
    ("groups.b.size=0", "size", ["greater than or equal to 1", "(got 0)"]),
    ("seed=abc", "seed", ["seed must be a non-negative integer"]),
])
def test_set_value_errors_name_the_command_line(error, assignment, key, words):
    # the value came from --set, so the message points there and not at the file
    e = error(SET_NET, [assignment])
    assert e.key == key and str(e.loc) == "--set"
    for w in words:
        assert w in e.message


def test_apply_override_directly():
    data = load_text("groups:\n  a: {type: constant, value: [1, 2]}\n")
    apply_override(data, "groups.a.value.1=5")
    assert data["groups"]["a"]["value"] == [1, 5]


# -- safe loading -------------------------------------------------------------------------------
def test_python_tags_are_rejected_not_executed(error, tmp_path):
    marker = tmp_path / "executed"
    e = error(f"""
    groups:
      a: !!python/object/apply:os.system ["touch {marker}"]
    """)
    assert not marker.exists()
    assert (e.loc.line, e.loc.col) == (2, 6)
    assert "python/object/apply:os.system" in e.message
    assert "safe" in e.message


def test_python_object_tag_is_rejected(error):
    e = error("""
    groups:
      a: !!python/object:neurosim.errors.Loc {file: x}
    """)
    assert isinstance(e, NetworkError) and e.loc.line == 2 and "not allowed" in e.message


def test_plain_yaml_values_are_read(load):
    spec = load("""
    groups:
      a: {type: constant, value: [1.0e-3, .5, -2]}
    """)
    assert np.allclose(spec.groups["a"].params.value, [0.001, 0.5, -2.0])


def test_no_unsafe_loader_in_the_package():
    import neurosim
    root = os.path.dirname(neurosim.__file__)
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith(".py"):
                text = open(os.path.join(dirpath, f), encoding="utf-8").read()
                for bad in ("yaml.unsafe_load", "yaml.full_load", "Loader=yaml.Loader", "Loader=yaml.FullLoader",
                            "Loader=yaml.UnsafeLoader", "allow_pickle=True"):
                    assert bad not in text, f"{f} uses {bad}"
