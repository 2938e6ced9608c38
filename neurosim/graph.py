"""The layout of a network in execution layers, like the paper's Fig. 2 (``neurosim graph``).

One column per execution layer: a group's layer is the longest path to it over zero-delay links
into update ports, so sources (sensors, the trainer) are in column 0, every such link goes left to
right, and the actuators end up on the right. A link that spans several columns passes through a
free slot of each column it crosses (it never crosses a box). Delayed links and links into a port
read when learning are *feedback*: they leave to the gap beside their source, run along a lane
below (or above) the drawing and come back in through the gap beside their target.

:func:`layout` gives each group's ``(x, y)`` (inches; y upwards), :func:`edge_styles` each link's
style, :func:`plan` the whole drawing (boxes, paths, labels), which :func:`draw` renders with
matplotlib and the live page draws too (docs/graph.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from neurosim.fileio import write_text
from neurosim.spec import LinkSpec, NetworkSpec, orders_update

BOX_W, PITCH = 1.3, 2.8           # box width and column pitch (inches): 1.5 in of gap for labels
SLOT, GAP, DUMMY = 0.2, 0.45, 0.2  # height per attached link, space between boxes, height of a passing link
LANE = 0.22                       # spacing of the feedback lanes
COLOURS = {"plain": "#333333", "learnable": "#c0392b", "modulation": "#2e6fd0"}
FILLS = {"sensor": "#e3f1e6", "actuator": "#fde9cf", "group": "#eef3fb"}


@dataclass(frozen=True)
class EdgeStyle:
    """How one link is drawn: its category, colour, line and labels."""

    index: int                    # the link's index in ``spec.links``
    src: str
    output: str
    dst: str
    port: str
    kind: str
    learnable: bool
    modulation: bool              # into a modulation port, or a modulation link
    feedback: bool                # delayed, or into a port read when learning
    delay: int
    colour: str
    dashed: bool
    width: float
    port_label: str               # drawn at the target: the port (the first one only beside others of its role), the kind
    output_label: str             # drawn at the source: the output when it is not the first one
    lane_label: str               # drawn on a feedback lane: z^-k or "learn"


@dataclass
class Box:
    name: str
    type_name: str
    role: str                     # 'sensor', 'actuator' or 'group'
    layer: int
    x: float
    y: float
    h: float
    outputs: dict[str, float] = field(default_factory=dict)   # output -> y of its departure point


@dataclass
class Drawing:
    boxes: dict[str, Box]
    edges: list[tuple[EdgeStyle, list[tuple[float, float]]]]   # style and waypoints
    layers: int
    lanes: list[tuple[float, str]]                              # (y, label) of each feedback lane
    laned: set[int]                                             # links drawn along a lane


def _is_update(spec: NetworkSpec, ls: LinkSpec) -> bool:
    return orders_update(spec.groups, ls)


def layers(spec: NetworkSpec) -> dict[str, int]:
    """Execution layer of each group: the longest path to it in the update graph."""
    graph = spec.update_graph()
    preds = {n: list(graph.predecessors(n)) for n in spec.groups}
    layer: dict[str, int] = {}

    def visit(n: str) -> int:                        # the loader has refused zero-delay cycles
        if n not in layer:
            layer[n] = max((visit(p) + 1 for p in preds[n]), default=0)
        return layer[n]

    for n in spec.groups:
        visit(n)
    return layer


def edge_styles(spec: NetworkSpec) -> list[EdgeStyle]:
    """One :class:`EdgeStyle` per link, in file order."""
    styles = []
    for i, ls in enumerate(spec.links):
        cls = spec.groups[ls.dst].cls
        port = cls.ports[ls.port]
        modulation = port.role == "modulation" or ls.params.kind == "modulation"
        learnable = bool(ls.params.learn)
        category = "learnable" if learnable else "modulation" if modulation else "plain"
        kind = ls.params.kind if ls.params.kind not in ("one_to_one", "modulation") else ""
        first = next(iter(cls.ports))
        # the first port goes unlabelled, unless another port has the same role (product's a, b ...)
        same_role = sum(p.role == cls.ports[first].role for p in cls.ports.values()) > 1
        port_label = " ".join(s for s in (kind, ls.port if ls.port != first or same_role else "") if s)
        output_label = ls.output if ls.output != spec.groups[ls.src].cls.outputs[0] else ""
        lane = f"z^-{ls.params.delay}" if ls.params.delay else ("learn" if port.at == "learn" else "")
        styles.append(EdgeStyle(i, ls.src, ls.output, ls.dst, ls.port, ls.params.kind, learnable, modulation,
                                not _is_update(spec, ls), ls.params.delay, COLOURS[category], modulation,
                                2.2 if learnable else 1.0, port_label, output_label, lane))
    return styles


def _role(spec: NetworkSpec, name: str) -> str:
    gs = spec.groups[name]
    if gs.cls.actuator:
        return "actuator"
    return "sensor" if gs.params.device else "group"


def _place(desired: list[float], seps: list[float]) -> list[float]:
    """Ys nearest ``desired`` (top to bottom) with ``y[i] - y[i+1] >= seps[i]`` (isotonic regression)."""
    offs = [0.0]
    for s in seps:
        offs.append(offs[-1] + s)
    target = [d + o for d, o in zip(desired, offs)]          # z = y + offset must not increase
    blocks: list[list[float]] = []                           # [mean, count]
    for v in target:
        blocks.append([v, 1])
        while len(blocks) > 1 and blocks[-2][0] < blocks[-1][0]:
            (m2, c2), (m1, c1) = blocks.pop(), blocks.pop()
            blocks.append([(m1 * c1 + m2 * c2) / (c1 + c2), c1 + c2])
    z = [m for m, c in blocks for _ in range(int(c))]
    return [zi - o for zi, o in zip(z, offs)]


def plan(spec: NetworkSpec) -> Drawing:
    """Boxes, link paths and feedback lanes of the network's drawing."""
    layer = layers(spec)
    styles = edge_styles(spec)
    n_layers = max(layer.values(), default=-1) + 1
    # items of each column: groups, and a slot ('~', link index) per column a long link crosses
    columns: list[list] = [[] for _ in range(n_layers)]
    for name in spec.groups:
        columns[layer[name]].append(name)
    # feedback that goes backwards (or within a column) runs along a lane; forwards, like any link
    laned = {st.index for st in styles if st.feedback and layer[st.src] >= layer[st.dst]}
    chains: dict[int, list] = {}
    for st in styles:
        if st.index not in laned:
            chains[st.index] = [("~", st.index, c) for c in range(layer[st.src] + 1, layer[st.dst])]
            for d in chains[st.index]:
                columns[d[2]].append(d)
    nbrs: dict = {item: [] for col in columns for item in col}
    for st in styles:
        if st.index not in laned:
            path = [st.src, *chains[st.index], st.dst]
            for a, b in zip(path, path[1:]):
                nbrs[a].append(b)
                nbrs[b].append(a)
    n_in = {n: sum(1 for st in styles if st.dst == n) for n in spec.groups}
    n_out = {n: len({st.output for st in styles if st.src == n}) for n in spec.groups}
    height = {item: DUMMY if isinstance(item, tuple) else max(0.6, SLOT * (max(n_in[item], n_out[item]) + 1))
              for col in columns for item in col}
    y = _heights(columns, nbrs, height)
    boxes = {n: Box(n, spec.groups[n].cls.type_name, _role(spec, n), layer[n], layer[n] * PITCH, y[n],
                    height[n]) for n in spec.groups}
    return _route(styles, boxes, chains, y, height, n_layers, laned)


def _heights(columns: list[list], nbrs: dict, height: dict) -> dict:
    """The y of every item: barycentre sweeps, left to right then right to left, each column
    ordered by the mean height of its neighbours in the column before and placed as near it as
    the spacing allows; the whole centred on 0."""
    col_of = {item: c for c, col in enumerate(columns) for item in col}
    y = {}
    for col in columns:                                      # start: stacked in file order
        for item, v in zip(col, _place([0.0] * len(col), _seps(col, height))):
            y[item] = v
    for sweep in range(8):
        order = range(len(columns)) if sweep % 2 == 0 else reversed(range(len(columns)))
        side = -1 if sweep % 2 == 0 else 1
        for c in order:
            col = columns[c]
            want = {}
            for item in col:
                ys = [y[o] for o in nbrs[item] if col_of[o] == c + side] or [y[o] for o in nbrs[item]]
                want[item] = sum(ys) / len(ys) if ys else y[item]
            col.sort(key=lambda it: (-want[it], -y[it]))
            for item, v in zip(col, _place([want[it] for it in col], _seps(col, height))):
                y[item] = v
    shift = sum(y.values()) / max(len(y), 1)
    return {k: v - shift for k, v in y.items()}


def _seps(col: list, height: dict) -> list[float]:
    return [(height[a] + height[b]) / 2 + GAP for a, b in zip(col, col[1:])]


def _route(styles, boxes, chains, y, height, n_layers, laned) -> Drawing:
    """Waypoints of every link: out of a departure point on the source's right side, into an
    arrival point of its own on the target's left side; feedback verticals share the middle of
    each gap between columns (the labels are near the boxes)."""
    top = max(v + height[k] / 2 for k, v in y.items())
    bottom = min(v - height[k] / 2 for k, v in y.items())
    centre = (top + bottom) / 2
    lanes, gap_use = [], {}
    lane_y = {}
    for st in styles:
        if st.index in laned:
            below = (boxes[st.src].y + boxes[st.dst].y) / 2 <= centre
            k = sum(1 for _, b in lanes if b == below)
            lane_y[st.index] = (bottom - 0.35 - k * LANE) if below else (top + 0.35 + k * LANE)
            lanes.append((st.index, below))
    # departure points: one per output, ordered by where its links go
    first = {st.index: (y[chains[st.index][0]] if chains.get(st.index) else boxes[st.dst].y)
             if st.index not in laned else lane_y[st.index] for st in styles}
    last = {st.index: (y[chains[st.index][-1]] if chains.get(st.index) else boxes[st.src].y)
            if st.index not in laned else lane_y[st.index] for st in styles}
    for b in boxes.values():
        outs: dict[str, list[float]] = {}
        for st in styles:
            if st.src == b.name:
                outs.setdefault(st.output, []).append(first[st.index])
        order = sorted(outs, key=lambda o: -sum(outs[o]) / len(outs[o]))
        for i, o in enumerate(order):
            b.outputs[o] = b.y + b.h / 2 - (i + 1) * b.h / (len(order) + 1)
    arrival = {}
    for b in boxes.values():
        ins = sorted((st for st in styles if st.dst == b.name), key=lambda st: (-last[st.index], st.index))
        for i, st in enumerate(ins):
            arrival[st.index] = b.y + b.h / 2 - (i + 1) * b.h / (len(ins) + 1)
    edges = []
    for st in styles:
        s, d = boxes[st.src], boxes[st.dst]
        start, end = (s.x + BOX_W / 2, s.outputs[st.output]), (d.x - BOX_W / 2, arrival[st.index])
        if st.index not in laned:
            mids = [pt for item in chains[st.index]
                    for pt in ((item[2] * PITCH - BOX_W / 2, y[item]), (item[2] * PITCH + BOX_W / 2, y[item]))]
            edges.append((st, [start, *mids, end]))
            continue
        gaps = (s.layer, d.layer - 1)                        # the gap right of the source, left of the target
        for j, g in enumerate(gaps):
            gap_use.setdefault(g, []).append((st.index, j))
        edges.append((st, [start, gaps, lane_y[st.index], end]))
    for i, (st, pts) in enumerate(edges):                    # x of each vertical: centred in its gap
        if st.index in laned:
            start, gaps, ly, end = pts
            gx = [g * PITCH + PITCH / 2 + 0.09 * (gap_use[g].index((st.index, j)) - (len(gap_use[g]) - 1) / 2)
                  for j, g in enumerate(gaps)]
            edges[i] = (st, [start, (gx[0], start[1]), (gx[0], ly), (gx[1], ly), (gx[1], end[1]), end])
    lane_list = [(lane_y[i], next(st.lane_label for st in styles if st.index == i)) for i, _ in lanes]
    return Drawing(boxes, edges, n_layers, lane_list, laned)


def layout(spec: NetworkSpec) -> dict[str, tuple[float, float]]:
    """Centre ``(x, y)`` of each group's box, in inches (x = column * pitch, y upwards)."""
    return {n: (b.x, b.y) for n, b in plan(spec).boxes.items()}


def dot_quote(text) -> str:
    """``text`` as a quoted DOT string: ``\\`` and ``"`` escaped, a line break as ``\\n`` (group and
    network names may hold any of them)."""
    text = str(text).replace("\\", "\\\\").replace('"', '\\"')
    return '"' + text.replace("\r\n", "\\n").replace("\n", "\\n").replace("\r", "\\n") + '"'


def to_dot(spec: NetworkSpec) -> str:
    """Graphviz text with the same layers (``rank=same`` per column) and edge styles."""
    q = dot_quote
    lines = [f'digraph {q(spec.name)} {{', "  rankdir=LR;", '  node [shape=box, style="rounded,filled"];']
    layer = layers(spec)
    for name, gs in spec.groups.items():
        label = q(name)[:-1] + "\\n" + q(gs.cls.type_name)[1:]
        lines.append(f'  {q(name)} [label={label}, fillcolor={q(FILLS[_role(spec, name)])}];')
    for c in range(max(layer.values(), default=-1) + 1):
        lines.append("  { rank=same; " + " ".join(f'{q(n)};' for n in spec.groups if layer[n] == c) + " }")
    for st in edge_styles(spec):
        label = " ".join(s for s in (st.output_label, st.port_label, st.lane_label) if s)
        label += " (learn)" if st.learnable else ""
        attrs = [f'label={q(label)}', f'color={q(st.colour)}', f"penwidth={st.width}"]
        if st.dashed:
            attrs.append("style=dashed")
        if st.feedback:
            attrs.append("constraint=false")
        lines.append(f'  {q(st.src)} -> {q(st.dst)} [{", ".join(attrs)}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw(spec: NetworkSpec, out: Path) -> None:
    """Write the drawing to ``out`` (.png, .svg, or Graphviz .dot)."""
    out = Path(out)
    if out.suffix.lower() == ".dot":
        write_text(out, to_dot(spec))
        return
    from neurosim.graph_draw import render
    render(spec, plan(spec), out)
