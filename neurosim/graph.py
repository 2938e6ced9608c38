"""Drawing a network like the paper's Fig. 2 (``neurosim graph``).

Groups are boxes (name and type), links arrows labelled with their kind; learnable links are
drawn thick and marked ``(learn)``, links into modulation ports dashed, delayed links curved and
marked ``z^-k``. Layers follow the execution order. ``.dot`` writes Graphviz text instead.
"""
from __future__ import annotations

from pathlib import Path

import networkx as nx

from neurosim.network import NetworkSpec


def _edges(spec: NetworkSpec):
    for ls in spec.links:
        role = ls.dst and spec.groups[ls.dst].cls.ports[ls.port].role
        label = ls.params.kind + (" (learn)" if ls.params.learn else "")
        if ls.params.delay:
            label += f" z^-{ls.params.delay}"
        if ls.port != next(iter(spec.groups[ls.dst].cls.ports)):
            label += f" -> {ls.port}"
        yield ls, role, label


def _layers(spec: NetworkSpec) -> dict[str, int]:
    g = nx.DiGraph()
    g.add_nodes_from(spec.groups)
    for ls in spec.links:
        if ls.params.delay == 0 and spec.groups[ls.dst].cls.ports[ls.port].at == "update":
            g.add_edge(ls.src, ls.dst)
    return {n: i for i, layer in enumerate(nx.topological_generations(g)) for n in layer}


def to_dot(spec: NetworkSpec) -> str:
    lines = [f'digraph "{spec.name}" {{', "  rankdir=LR;", '  node [shape=box, style=rounded];']
    for name, gs in spec.groups.items():
        lines.append(f'  "{name}" [label="{name}\\n{gs.cls.type_name}"];')
    for ls, role, label in _edges(spec):
        style = []
        if role == "modulation" or ls.params.kind == "modulation":
            style.append("style=dashed")
        if ls.params.learn:
            style.append("penwidth=2.5")
        if ls.params.delay:
            style.append("constraint=false")
        lines.append(f'  "{ls.src}" -> "{ls.dst}" [label="{label}"{", " if style else ""}{", ".join(style)}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw(spec: NetworkSpec, out: Path) -> None:
    out = Path(out)
    if out.suffix.lower() == ".dot":
        out.write_text(to_dot(spec))
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    layer = _layers(spec)
    columns: dict[int, list[str]] = {}
    for name in spec.groups:
        columns.setdefault(layer[name], []).append(name)
    pos = {}
    for x, names in columns.items():
        for j, name in enumerate(names):
            pos[name] = (x * 3.2, -(j - (len(names) - 1) / 2) * 1.6)
    width = max(len(columns) * 3.2, 6)
    height = max(max(len(v) for v in columns.values()) * 1.6, 3)
    fig, ax = plt.subplots(figsize=(min(width * 1.1, 40), min(height * 1.2, 30)))
    for name, (x, y) in pos.items():
        ax.add_patch(FancyBboxPatch((x - 1.1, y - 0.42), 2.2, 0.84, boxstyle="round,pad=0.05",
                                    fc="#eef3fb", ec="#2b4c7e", lw=1.2, zorder=2))
        ax.text(x, y + 0.12, name, ha="center", va="center", fontsize=9, weight="bold", zorder=3)
        ax.text(x, y - 0.2, spec.groups[name].cls.type_name, ha="center", va="center", fontsize=7,
                color="#444", zorder=3)
    for ls, role, label in _edges(spec):
        (x0, y0), (x1, y1) = pos[ls.src], pos[ls.dst]
        dashed = role == "modulation" or ls.params.kind == "modulation"
        rad = 0.35 if (ls.params.delay or x1 <= x0) else 0.0
        arrow = FancyArrowPatch((x0 + 1.1, y0), (x1 - 1.1, y1) if x1 > x0 else (x1, y1 - 0.42),
                                connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>", mutation_scale=12,
                                lw=2.4 if ls.params.learn else 1.0, ls="--" if dashed else "-",
                                color="#b5462f" if ls.params.learn else "#333", zorder=1)
        ax.add_patch(arrow)
        ax.text((x0 + x1) / 2 + 0.3 * rad, (y0 + y1) / 2 + 0.18 + rad, label, fontsize=6.5, ha="center",
                color="#b5462f" if ls.params.learn else "#333", zorder=4,
                bbox=dict(fc="white", ec="none", alpha=0.7, pad=0.5))
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 1.6, max(xs) + 1.6)
    ax.set_ylim(min(ys) - 1.4, max(ys) + 1.4)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"{spec.name}: solid = link, thick red = learnable, dashed = modulation, z^-k = delay",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)
