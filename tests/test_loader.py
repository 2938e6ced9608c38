"""The loader (neurosim.loader, neurosim.params): one test per bad input, each checking the message,
the line and column, the key and the did-you-mean; then --set.

Every network text starts at line 1 with its first line (the ``write`` fixture drops the newline
after the opening quotes); columns are 1-based and point at the key (or the item) to fix.
"""
from __future__ import annotations

import re

import pytest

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


@pytest.mark.parametrize("body", ["import sys\nsys.exit(0)\n", "raise SystemExit(3)\n"])
def test_plugin_that_exits_while_importing(error, plugin, body):
    """An exit inside a plugin's import used to end check/run with its status (0: silently)."""
    module, _ = plugin(body)
    e = error(f"""
    groups:
      a: {{type: constant}}
    plugins: [{module}]
    """)
    assert e.key == "plugins" and (e.loc.line, e.loc.col) == (3, 11)
    assert e.message == f"plugin module {module!r} exited during import"


def test_plugin_interrupted_while_importing_is_not_swallowed(load, plugin):
    module, _ = plugin("raise KeyboardInterrupt\n")
    with pytest.raises(KeyboardInterrupt):
        load(f"groups:\n  a: {{type: constant}}\nplugins: [{module}]\n")


@pytest.mark.parametrize("text, key, line, expected", [
    ("groups:\n  a: {type: constant}\ndt: 0\n", "dt", 3, "dt must be a positive number (got 0)"),
    ("seed: -1\ngroups:\n  a: {type: constant}\n", "seed", 1, "seed must be a non-negative integer (got -1)"),
    # an int too large for a float: refused as an infinite one is, not an OverflowError
    ("dt: " + "9" * 400 + "\ngroups:\n  a: {type: constant}\n", "dt", 1,
     "dt must be a positive number (got " + "9" * 97 + "...)"),
])
def test_dt_and_seed(error, text, key, line, expected):
    e = error(text)
    assert (e.key, e.loc.line, e.message) == (key, line, expected)


@pytest.mark.parametrize("name, text", [
    ("net.script", "%!ignore_include \nnombre de groupes = 238\n%Les commentaires doivent etre mis ici.\n"),
    ("net.yaml", "nombre de groupes = 70\ngroupe = 0 , type = 14 , nbre neurones = 1 , seuil = 0.000000\n"),
    ("net.net", "ordinateur\n\tlocal\n"),
])
def test_a_promethe_file_is_named_as_such(tmp_path, name, text):
    (tmp_path / name).write_text(text)
    with pytest.raises(NetworkError) as e:
        load_network(str(tmp_path / name))
    assert e.value.message.endswith("this looks like a Promethe script (.script, .symb, .net), not a neurosim "
                                    "network: neurosim reads YAML files of groups and links (docs/architecture.md)")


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
    assert e.key is None                                   # the link's line, not a key it does not have
    assert "one_to_one needs equal shapes" in e.message and "(2,)" in e.message and "(3,)" in e.message


def test_dense_link_into_a_port_without_a_size(error):
    e = error("""
    groups:
      a: {type: constant, size: 2}
      b: {type: tst_probe}
    links:
      - {from: a, to: b, kind: one_to_all}
    """, build=True)
    assert e.loc.line == 5 and e.key is None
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
    assert e.key == "sise" and e.loc.line == 5 and e.loc.col == 42     # the phase's own key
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
    assert e.key == "bias" and e.loc.line == 6 and e.loc.col == 41     # the phase's own key
    assert "phase 'test' sets group 'a'" in e.message and "valid number" in e.message


RUN_NET = """
groups:
  a: {type: neurons, size: 2}
run:
  phases: PHASES
  report: REPORT
"""


@pytest.mark.parametrize("phases, report, key, line, match", [
    # quiet: with no max_steps never ended when the output stayed on (or quiet_ticks: 99999999999)
    ("[{name: a, steps: 5, quiet: a, quiet_ticks: 3}]", "{}", "run.phases.0.quiet", 4, "no max_steps"),
    ("[{name: a, steps: 5, max_steps: 9, quiet: a, quiet_ticks: 99999999999}]", "{}",
     "run.phases.0.quiet_ticks", 4, r"quiet_ticks \(99999999999\) must be below max_steps \(9\)"),
    ("[{name: a, steps: 5}, {name: a, steps: 2}]", "{}", "run.phases.1.name", 4, "two phases are named 'a'"),
    ("[{name: a}]", "{}", "run.phases.0", 4, "neither steps nor laps"),                      # ran 0 ticks
    ("[{name: a, steps: 5, laps: 2}]", "{}", "run.phases.0", 4, "both steps and laps"),
    ("[{name: a, steps: 5}]", "{status: {output: a}}", "run.report.status", 5, "metrics.json has its own"),
    ("[{name: a, steps: 5}]", "{ticks: {output: a}}", "run.report.ticks", 5, "metrics.json has its own"),
    ("[{name: a, steps: 5}]", "{e_t: {output: a}}", "run.report.e_t", 5, "metrics.json has its own"),  # was dropped
    ("[{name: a, steps: 5}]", "{x: {output: a, phases: [nothere]}}", "run.report.x.phases", 5,
     "no phase named 'nothere'; phases: a"),
    ("[]", "{x: {output: a, phases: [test]}}", "run.report.x.phases", 5, "phases: run"),       # the one default phase
])
def test_a_run_section_that_would_hang_or_lose_figures_is_refused(error, phases, report, key, line, match):
    e = error(RUN_NET.replace("PHASES", phases).replace("REPORT", report))
    assert e.key == key and e.loc.line == line and re.search(match, e.message), str(e)


def test_a_run_section_with_good_phases_and_report_loads(load):
    spec = load(RUN_NET.replace("PHASES", "[{name: a, steps: 5, max_steps: 9, quiet: a, quiet_ticks: 2}, "
                                          "{name: b, max_steps: 3}, {name: c, laps: 1, max_steps: 5}]")
                .replace("REPORT", "{x: {output: a, phases: [a, c]}}"))
    assert [ph.name for ph in spec.run.phases] == ["a", "b", "c"] and spec.run.report["x"].phases == ["a", "c"]


@pytest.mark.parametrize("key, line, words", [
    ("5", 3, ["group name 5 is read as a number", 'quote it: "5"']),          # was a KeyError '5' (every:)
    ("True", 4, ["group name True is read as a boolean", "yes, no, on, off"]),
])
def test_a_group_name_is_a_string(error, key, line, words):
    e = error("""
    groups:
      a: {type: constant, value: 1.0}
      5: {type: neurons, size: 1, every: a}
      yes: {type: neurons, size: 1}
    links:
      - {from: a, to: "5"}
    """.replace("  5:" if key == "True" else "  yes:", "  q:"))
    assert e.key == key and e.loc.line == line and all(w in e.message for w in words), str(e)


@pytest.mark.parametrize("name", ["x.y", "../x", "/tmp/x", "x/", "a//b", "a\\\\b", "a\\tb", "a ", ""])
def test_a_group_name_that_would_name_a_path_or_break_a_line_is_refused(error, name):
    """A sweep over ``groups./tmp/x.size`` wrote its runs to /tmp/x.size=1/, outside its --out."""
    e = error(f'groups:\n  "{name}": {{type: neurons, size: 1}}\n')
    assert e.loc.line == 2 and "a group name must be non-empty and contain no '.', '\\'" in e.message, e.message


def test_a_group_name_may_hold_a_slash_between_parts_as_included_groups_do(tmp_path):
    net = tmp_path / "n.yaml"
    net.write_text('groups:\n  "a/b": {type: neurons, size: 1}\n  "c+": {type: neurons, size: 1}\n')
    assert set(load_network(net).groups) == {"a/b", "c+"}


def test_group_names_that_meet_after_str_are_not_merged(error):
    e = error("""
    groups:
      1: {type: constant, value: 1.0}
      "1": {type: neurons, size: 1}
    """)
    assert e.key == "1" and e.loc.line == 2 and "read as a number" in e.message


@pytest.mark.parametrize("name", ["a.b", "", "/tmp/x", "a\\\\b", "a\\nb", " a"])
def test_a_device_name_has_no_dot_slash_or_control_character(error, name):
    e = error(f"""
    devices:
      "{name}": {{type: arena2d, file: ../robots/worlds/arena_square.yaml}}
    groups:
      a: {{type: constant, value: 1.0}}
    """)
    name = name.replace("\\\\", "\\").replace("\\n", "\n")      # as YAML reads the quoted name
    assert e.key == name and e.loc.line == 2 and "a device name must be non-empty and contain no '.'" in e.message


def test_a_long_bad_value_is_not_echoed_whole(error):
    e = error("groups:\n  a: {type: neurons, size: " + "[" * 100 + "]" * 100 + "}\n")
    assert e.key == "size" and "(got [[[[" in e.message and len(e.message) < 200 and e.message.endswith("...)")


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


@pytest.mark.parametrize("assignment, key, words", [
    ("groups.bb.size=3", "groups.bb.size", ["no group named 'bb'", "did you mean 'b'?"]),
    ("grups.b.size=3", "grups.b.size", ["no top-level key 'grups'", "did you mean 'groups'?"]),
    ("sed=3", "sed", ["no top-level key 'sed'", "did you mean 'seed'?"]),
    ("links.3.delay=1", "links.3.delay", ["no item '3' in a list of 1"]),
    ("links.-1.delay=1", "links.-1.delay", ["no item '-1' in a list of 1 (items count from 0)"]),  # was the last
    ("name=../../escaped", "name", ["names its run directory", "got '../../escaped'"]),   # runs/../../escaped-...
    ("name=.hidden", "name", ["not start with '.'"]),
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


# -- a network given as a mapping ------------------------------------------------------------
def test_load_network_takes_a_mapping(tmp_path):
    spec = load_network({"groups": {"a": {"type": "constant", "value": [1, 2]},
                                    "b": {"type": "neurons", "size": 2}},
                         "links": [{"from": "a", "to": "b"}]}, base_dir=tmp_path)
    assert list(spec.groups) == ["a", "b"] and spec.name == "network"
    assert spec.base_dir == tmp_path


def test_mapping_errors_name_the_key():
    with pytest.raises(NetworkError) as e:
        load_network({"groups": {"a": {"type": "constant", "valeu": 1}}})
    assert e.value.key == "valeu" and "did you mean 'value'" in e.value.message
    assert str(e.value).startswith("<mapping>:")


@pytest.mark.parametrize("override, key", [("links.0=null", "from"), ("links.0={a: 1}", "from"),
                                           ("run.phases.0=null", "phases.0"), ("run.phases.0=3", "phases.0")])
def test_a_list_item_replaced_by_set_is_blamed_on_set_not_the_file(tmp_path, override, key):
    net = tmp_path / "net.yaml"
    net.write_text(GOOD + "run: {phases: [{steps: 1}]}\n")
    with pytest.raises(NetworkError) as e:
        load_network(net, [override])
    assert str(e.value.loc) == "--set" and e.value.key == key, str(e.value)
