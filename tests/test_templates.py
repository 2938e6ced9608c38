"""YAML anchors in `templates:` and `x-...` keys: accepted by the loader, expanded, then dropped."""
from __future__ import annotations

import yaml

from neurosim.engine import Engine

TEMPLATES = """
name: t
templates:
  field: &field {type: neural_field, size: 8, tau: 5.0, h: -1.0}
  weights: &w [[1.0, 0.0], [0.0, 1.0]]
x-sensor: &sensor {type: neurons, size: 2, transfer: relu}
groups:
  f1: *field
  f2: {<<: *field, tau: 9.0}
  s1: *sensor
  s2: *sensor
links:
  - {from: s1, to: s2, kind: one_to_all, init: {matrix: *w}}
"""


def test_anchors_expand_and_templates_are_dropped(load):
    spec = load(TEMPLATES)
    assert list(spec.groups) == ["f1", "f2", "s1", "s2"]
    assert spec.groups["f1"].params.tau == 5.0 and spec.groups["f1"].params.size == 8
    assert spec.groups["f2"].params.tau == 9.0 and spec.groups["f2"].params.h == -1.0   # merged, overridden
    assert spec.groups["s2"].params.transfer == "relu"
    text = spec.resolved_yaml()                     # what a run saves as network.yaml
    assert "&" not in text and "*" not in text      # no anchors left: every user has its copy
    dumped = yaml.safe_load(text)
    assert "templates" not in dumped and "x-sensor" not in dumped
    assert dumped["groups"]["s2"] == {"type": "neurons", "size": 2, "transfer": "relu"}
    np_w = Engine(spec).links[0].W
    assert np_w.tolist() == [[1.0, 0.0], [0.0, 1.0]]


def test_set_changes_one_user_of_a_template_only(load):
    # s1 and s2 are the same YAML object (*sensor): --set of one must not change the other
    spec = load(TEMPLATES, overrides=["groups.s1.size=3", "groups.f1.tau=2.0"])
    assert spec.groups["s1"].params.size == 3 and spec.groups["s2"].params.size == 2
    assert spec.groups["f1"].params.tau == 2.0 and spec.groups["f2"].params.tau == 9.0


def test_error_in_a_template_points_at_the_template(error):
    e = error("""
    templates:
      bad: &bad {type: neurons, size: 0}
    groups:
      a: *bad
    """)
    assert (e.loc.line, e.key) == (2, "size") and "greater than or equal to 1" in e.message


def test_set_of_a_template_is_refused(error):
    e = error(TEMPLATES, overrides=["templates.field.tau=3"])
    assert "templates cannot be changed with --set" in e.message and e.key == "templates.field.tau"
    e = error(TEMPLATES, overrides=["x-sensor.size=3"])
    assert "templates cannot be changed" in e.message


def test_unknown_top_level_key_still_refused_and_mentions_x_keys(error):
    e = error("""
    templats: {}
    groups:
      a: {type: constant}
    """)
    assert "unknown top-level key" in e.message and "did you mean 'templates'?" in e.message
    assert "x-..." in e.message


def test_templates_in_an_included_fragment(write, load):
    write("""
    templates:
      n: &n {type: neurons, size: 3}
    x-other: 1
    groups:
      a: *n
      b: *n
    links:
      - {from: a, to: b, kind: one_to_all}
    """, name="frag.yaml")
    spec = load("""
    include: [frag.yaml]
    groups:
      c: {type: constant, size: 3}
    """)
    assert sorted(spec.groups) == ["c", "frag/a", "frag/b"]
    assert spec.groups["frag/b"].params.size == 3


def test_a_key_repeated_beside_a_merge_is_still_a_duplicate(error):
    e = error("""
    templates:
      t: &t {type: neurons, size: 2}
    groups:
      a: {<<: *t, size: 3, size: 4}
    """)
    assert "duplicate key 'size'" in e.message and e.loc.line == 4


def test_cli_check_of_templates_and_a_bad_template(write, capsys):
    from neurosim.cli import main

    assert main(["check", str(write(TEMPLATES))]) == 0
    out = capsys.readouterr().out
    assert "f2: neural_field" in out and "templates" not in out
    net = write("""
    templates:
      s: &s {type: select, index: 5}
    groups:
      a: {type: constant, size: 3}
      b: *s
    links:
      - {from: a, to: b}
    """, name="bad.yaml")
    assert main(["check", str(net)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{net}:5:3: error: ") and "index 5 is outside axis 0 of size 3" in err


def test_cli_groups_lists_the_generic_pieces(capsys):
    from neurosim.cli import main

    assert main(["groups"]) == 0
    out = capsys.readouterr().out
    for name in ("product", "concat", "select", "noise", "turn_actuator", "wheel_actuator"):
        assert f"\n{name}: " in out
    assert main(["groups", "signal"]) == 0
    assert "start (int, default 0, >= 0, <= 1000000000)" in capsys.readouterr().out
