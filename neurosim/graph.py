"""Drawing a network like the paper's Fig. 2 (``neurosim graph``).

Groups are boxes (name and type), links arrows labelled with their kind; learnable links are
drawn thick and marked ``(learn)``, links into modulation ports dashed, delayed links curved and
marked ``z^-k``. Layers follow the execution order. ``.dot`` writes Graphviz text instead.
"""
from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np

from neurosim.fileio import save_figure, write_text
from neurosim.spec import NetworkSpec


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


def _positions(spec: NetworkSpec) -> dict[str, tuple[float, float]]:
    """Layers left to right (execution order), spread in 2-D by a force layout started from them."""
    layer = _layers(spec)
    columns: dict[int, list[str]] = {}
    for name in spec.groups:
        columns.setdefault(layer[name], []).append(name)
    start = {name: (x * 1.0, j - (len(names) - 1) / 2) for x, names in columns.items()
             for j, name in enumerate(names)}
    g = nx.Graph()
    g.add_nodes_from(spec.groups)
    g.add_edges_from((ls.src, ls.dst) for ls in spec.links if ls.src != ls.dst)
    if len(g) > 2:
        pos = nx.kamada_kawai_layout(g, pos=start)
    else:
        pos = start
    arr = np.array(list(pos.values()), dtype=float)
    span = np.ptp(arr, axis=0)
    span[span == 0] = 1.0
    scale = np.array([max(3.0 * np.sqrt(len(g)), 4.0), max(2.2 * np.sqrt(len(g)), 2.5)]) / span
    return {n: tuple((np.asarray(p) - arr.min(axis=0)) * scale) for n, p in pos.items()}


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
        write_text(out, to_dot(spec))
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    pos = _positions(spec)
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    width, height = max(xs) - min(xs) + 3.2, max(ys) - min(ys) + 2.4
    fig, ax = plt.subplots(figsize=(min(max(width * 0.9, 6), 30), min(max(height * 0.9, 4), 24)))
    for name, (x, y) in pos.items():
        ax.add_patch(FancyBboxPatch((x - 0.85, y - 0.32), 1.7, 0.64, boxstyle="round,pad=0.05",
                                    fc="#eef3fb", ec="#2b4c7e", lw=1.2, zorder=2))
        ax.text(x, y + 0.1, name, ha="center", va="center", fontsize=9, weight="bold", zorder=3)
        ax.text(x, y - 0.14, spec.groups[name].cls.type_name, ha="center", va="center", fontsize=7,
                color="#444", zorder=3)
    seen: dict[tuple[str, str], int] = {}
    for ls, role, label in _edges(spec):
        (x0, y0), (x1, y1) = pos[ls.src], pos[ls.dst]
        dashed = role == "modulation" or ls.params.kind == "modulation"
        n = seen.get((ls.src, ls.dst), 0)
        seen[(ls.src, ls.dst)] = n + 1
        rad = 0.15 * n + (0.3 if ls.params.delay else 0.0)
        colour = "#b5462f" if ls.params.learn else "#333"
        arrow = FancyArrowPatch((x0, y0), (x1, y1), connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>",
                                mutation_scale=12, shrinkA=28, shrinkB=28, lw=2.4 if ls.params.learn else 1.0,
                                ls="--" if dashed else "-", color=colour, zorder=1)
        ax.add_patch(arrow)
        mx, my = (x0 + x1) / 2 - rad * (y1 - y0) / 2, (y0 + y1) / 2 + rad * (x1 - x0) / 2
        ax.text(mx, my, label, fontsize=6.5, ha="center", va="center", color=colour, zorder=4,
                bbox=dict(fc="white", ec="none", alpha=0.8, pad=0.4))
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 1.6, max(xs) + 1.6)
    ax.set_ylim(min(ys) - 1.4, max(ys) + 1.4)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"{spec.name}: solid = link, thick red = learnable, dashed = modulation, z^-k = delay",
                 fontsize=9)
    fig.tight_layout()
    save_figure(fig, out, dpi=130)
    plt.close(fig)
