"""The drawing of a network (neurosim.graph): columns are execution layers, zero-delay links go
left to right, feedback goes along lanes, styles say learnable / modulation, nothing collides."""
from __future__ import annotations

from pathlib import Path

import pytest

from neurosim.graph import BOX_W, PITCH, edge_styles, layers, layout, plan
from neurosim.loader import load_network

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"

CHAIN = """
name: chain
groups:
  a: {type: constant, size: 2}
  b: {type: neurons, size: 2}
  c: {type: neurons, size: 2}
  d: {type: neurons, size: 2}
  l: {type: tst_learner, size: 3}
links:
  - {from: a, to: b}
  - {from: b, to: c}
  - {from: a, to: c}                     # skips column 1: passes beside b
  - {from: c, to: b, delay: 1}           # feedback
  - {from: c, to: d}
  - {from: c, to: l, kind: one_to_all, learn: true}
"""


def _update_links(spec):
    return [ls for ls in spec.links
            if ls.params.delay == 0 and spec.groups[ls.dst].cls.ports[ls.port].at == "update"]


def test_layers_are_longest_paths_by_hand(load):
    spec = load(CHAIN)
    # a: a source; b after a; c after b (a -> c is shorter); d and l after c; c -> b is delayed
    assert layers(spec) == {"a": 0, "b": 1, "c": 2, "d": 3, "l": 3}
    pos = layout(spec)
    assert {n: x for n, (x, _) in pos.items()} == {"a": 0.0, "b": PITCH, "c": 2 * PITCH, "d": 3 * PITCH,
                                                   "l": 3 * PITCH}


def test_edge_styles_by_hand(load):
    st = {(s.src, s.dst): s for s in edge_styles(load(CHAIN))}
    assert st["c", "b"].feedback and st["c", "b"].delay == 1 and st["c", "b"].lane_label == "z^-1"
    assert not st["a", "b"].feedback and not st["a", "b"].learnable and not st["a", "b"].dashed
    assert st["c", "l"].learnable and st["c", "l"].width > st["a", "b"].width
    assert st["c", "l"].colour != st["a", "b"].colour and st["c", "l"].port_label == "one_to_all"
    assert st["a", "b"].port_label == "" and st["a", "b"].output_label == ""   # default port and output


def test_feedback_runs_along_a_lane_only_when_it_goes_backwards(load):
    text = CHAIN.replace("links:\n", "  t: {type: constant, size: 3}\nlinks:\n")
    spec = load(text + "  - {from: t, to: l, port: teach}\n")          # read when learning, forwards
    d = plan(spec)
    st = {(s.src, s.dst): s for s in edge_styles(spec)}
    assert st["t", "l"].feedback and st["t", "l"].lane_label == "learn"
    assert d.laned == {st["c", "b"].index}
    (lane_y, label), = d.lanes
    assert label == "z^-1"
    (_, pts), = [(s, p) for s, p in d.edges if (s.src, s.dst) == ("c", "b")]
    assert [y for _, y in pts].count(lane_y) == 2           # out to the lane, along it, back in
    assert pts[0][0] > d.boxes["c"].x and pts[-1][0] < d.boxes["b"].x


def test_a_long_link_passes_beside_the_boxes_it_skips(load):
    d = plan(load(CHAIN))
    (_, pts), = [(s, p) for s, p in d.edges if (s.src, s.dst) == ("a", "c")]
    b = d.boxes["b"]
    through = [(x, y) for x, y in pts if abs(x - b.x) <= BOX_W / 2 + 1e-9]
    assert len(through) == 2                           # enters and leaves column 1 at one height ...
    assert all(abs(y - b.y) > b.h / 2 for _, y in through)    # ... outside b's box


@pytest.mark.parametrize("script", ["perac_2d.yaml", "perac_nav.yaml", "demo_field.yaml"])
def test_scripts_columns_follow_execution_layers(script):
    spec = load_network(SCRIPTS / script)
    d = plan(spec)
    pos = layout(spec)
    sources = {n for n in spec.groups} - {ls.dst for ls in _update_links(spec)}
    for n in sources:
        assert pos[n][0] == 0.0, n                     # every source in column 0
    for ls in _update_links(spec):
        assert pos[ls.src][0] < pos[ls.dst][0], ls.name     # every zero-delay link left to right
    for st, pts in d.edges:
        assert st.feedback == (spec.links[st.index].params.delay > 0 or
                               spec.groups[st.dst].cls.ports[st.port].at == "learn")
    # boxes of one column do not overlap, and leave room between them
    for c in range(d.layers):
        col = sorted((b for b in d.boxes.values() if b.layer == c), key=lambda b: b.y)
        for lo, hi in zip(col, col[1:]):
            assert hi.y - hi.h / 2 - (lo.y + lo.h / 2) >= 0.4, (lo.name, hi.name)
    # the links into one box arrive at distinct heights (their port labels cannot sit on each other)
    for b in d.boxes.values():
        ys = sorted(pts[-1][1] for st, pts in d.edges if st.dst == b.name)
        assert all(y1 - y0 >= 0.15 for y0, y1 in zip(ys, ys[1:])), b.name
    # no link runs through a box: where a link is inside a column's width (passing it, or its
    # feedback verticals), it is above or below every box of that column
    for st, pts in d.edges:
        for x, y in pts[1:-1]:
            for b in d.boxes.values():
                if abs(x - b.x) <= BOX_W / 2:
                    assert abs(y - b.y) > b.h / 2, (st.src, st.dst, b.name)
    # feedback lanes are outside every box, one height each
    lanes = [y for y, _ in d.lanes]
    assert len(set(lanes)) == len(lanes)
    for y in lanes:
        assert all(abs(y - b.y) > b.h / 2 for b in d.boxes.values())


def test_perac_2d_runs_from_percepts_to_wheels():
    pos = layout(load_network(SCRIPTS / "perac_2d.yaml"))
    assert pos["percepts"][0] == pos["teacher"][0] == 0.0
    assert pos["wheels"][0] == max(x for x, _ in pos.values()) - PITCH      # vigilance ends the last column
    assert pos["places"][0] < pos["pa"][0] < pos["motor"][0] < pos["wheels"][0]


def test_draw_png_svg(load, tmp_path):
    from neurosim.graph import draw
    spec = load(CHAIN)
    draw(spec, tmp_path / "g.png")
    draw(spec, tmp_path / "g.svg")
    assert (tmp_path / "g.png").read_bytes().startswith(b"\x89PNG")
    svg = (tmp_path / "g.svg").read_text()
    assert "<svg" in svg and "layer 3" in svg


def test_the_first_port_is_labelled_beside_ports_of_the_same_role(tmp_path):
    # concat's operands a, b have one role: both are labelled (the order matters); a place_cells
    # input beside its vigilance (a modulation) is not
    spec = load_network({"groups": {"x": {"type": "constant", "value": [1.0]},
                                    "y": {"type": "constant", "value": [2.0]},
                                    "c": {"type": "concat"}},
                         "links": [{"from": "x", "to": "c", "port": "a"}, {"from": "y", "to": "c", "port": "b"}]},
                        base_dir=tmp_path)
    labels = sorted(st.port_label for st in edge_styles(spec))
    assert labels == ["a", "b"]


def test_dot_quotes_names_with_quotes_backslashes_and_line_breaks(tmp_path):
    from neurosim.graph import dot_quote, to_dot

    assert dot_quote('x"y') == r'"x\"y"' and dot_quote("a\\b") == r'"a\\b"' and dot_quote("a\nb") == r'"a\nb"'
    assert dot_quote("a\\") == r'"a\\"' and dot_quote("a\nb") != dot_quote("a\\nb")
    # the loader refuses group names with a backslash or a line break; quotes and <>& stay
    net = tmp_path / "names.yaml"
    net.write_text("""name: 'n"a<me>&'
groups:
  'x"y': {type: constant, value: 1.0}
  'a<b>&': {type: neurons, size: 1}
  '"q"': {type: neurons, size: 1}
links:
  - {from: 'x"y', to: 'a<b>&'}
  - {from: 'a<b>&', to: '"q"'}
""")
    text = to_dot(load_network(net))
    assert text.startswith('digraph "n\\"a<me>&" {\n')
    assert '  "x\\"y" [label="x\\"y\\nconstant"' in text and '"a<b>&" -> "\\"q\\""' in text
    # every line is one statement: each quoted string closes on its line (an odd count of
    # unescaped quotes would leave one open)
    import re
    for line in text.splitlines():
        assert len(re.findall(r'(?<!\\)(?:\\\\)*"', line)) % 2 == 0, line
    assert len(text.splitlines()) == 3 + 3 + 3 + 2 + 1
