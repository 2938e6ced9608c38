"""Plugins and includes (neurosim.loader): a plugin registers types only when named; a fragment's
groups come in under a prefix; errors inside a fragment name the fragment's file and line.
"""
from __future__ import annotations

import pytest

from neurosim import registry
from neurosim.engine import Engine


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
    load("groups: {a: {type: constant}}")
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


def test_set_on_an_included_group(write, load):
    write(FRAG, "frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
      main_out: {type: neurons, size: 2}
    """, ["groups.frag/y.transfer=tanh"])
    assert spec.groups["frag/y"].params.transfer == "tanh"


@pytest.mark.parametrize("prefix", ['""', "[1]", "a.b"])
def test_include_prefix_must_be_a_name(write, error, prefix):
    """prefix: "" gave a group '/c', prefix: [1] a group '[1]/c'."""
    write("""
    groups:
      c: {type: constant, value: 1.0}
    """, "frag.yaml")
    e = error(f"""
    include: [{{file: frag.yaml, prefix: {prefix}}}]
    groups:
      x: {{type: constant, value: 1.0}}
    """)
    assert e.key == "prefix" and e.loc.line == 1 and "non-empty string without '.'" in e.message


@pytest.mark.parametrize("prefix", ["'  '", "' p'", "'p '", '"a\\nb"', '"\\t"'])
def test_a_blank_padded_or_control_character_prefix_is_refused_at_its_key(write, error, prefix):
    write("""
    groups: {c: {type: constant, value: 1.0}}
    """, "frag.yaml")
    err = error(f"""
    groups: {{a: {{type: constant, value: 1.0}}}}
    include:
      - {{file: frag.yaml, prefix: {prefix}}}
    """)
    assert err.key == "prefix" and (err.loc.line, err.loc.col) == (3, 23), (err.loc, err)
    assert "must not be blank, start or end with a space, or hold control characters" in err.message
