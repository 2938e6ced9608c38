"""Rendering a :class:`neurosim.graph.Drawing` with matplotlib (PNG or SVG)."""
from __future__ import annotations

import re
from pathlib import Path

from neurosim.fileio import save_figure
from neurosim.graph import BOX_W, COLOURS, FILLS, PITCH, Drawing
from neurosim.spec import NetworkSpec

FONT = 7.5


def _tex(label: str) -> str:
    """``z^-1`` as matplotlib mathtext."""
    return re.sub(r"z\^-(\d+)", r"$z^{-\1}$", label)


def _path(points, feedback: bool):
    """A matplotlib Path through ``points``: S-curves with horizontal ends between columns,
    straight where a link passes through a column, a polyline along a feedback lane."""
    from matplotlib.path import Path as MPath

    verts, codes = [points[0]], [MPath.MOVETO]
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if feedback or y0 == y1:
            verts.append((x1, y1))
            codes.append(MPath.LINETO)
        else:
            mx = (x0 + x1) / 2
            verts += [(mx, y0), (mx, y1), (x1, y1)]
            codes += [MPath.CURVE4] * 3
    return MPath(verts, codes)


def render(spec: NetworkSpec, d: Drawing, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Patch

    ys = [b.y + s * b.h / 2 for b in d.boxes.values() for s in (-1, 1)] + [y for y, _ in d.lanes]
    lo, hi = min(ys) - 0.35, max(ys) + 0.55
    xs = [x for _, pts in d.edges for x, _ in pts] + [b.x + s * BOX_W / 2 for b in d.boxes.values() for s in (-1, 1)]
    left, right = min(xs) - 0.3, max(xs) + 0.3
    widen = max(0.0, 7.5 - (right - left)) / 2           # room for the legend and the title
    left, right = left - widen, right + widen
    ncol = 6 if right - left > 15 else 3
    legend_h = 0.55 if ncol == 6 else 0.75
    fig = plt.figure(figsize=(right - left, hi - lo + legend_h + 0.35))
    ax = fig.add_axes((0, legend_h / (hi - lo + legend_h + 0.35), 1, (hi - lo) / (hi - lo + legend_h + 0.35)))
    ax.set_xlim(left, right)
    ax.set_ylim(lo, hi)
    ax.axis("off")
    for c in range(d.layers):
        ax.text(c * PITCH, hi - 0.12, f"layer {c}", ha="center", va="top", fontsize=FONT, color="#888")
    for st, pts in d.edges:
        laned = st.index in d.laned
        ax.add_patch(FancyArrowPatch(path=_path(pts, laned), arrowstyle="-|>", mutation_scale=9,
                                     color=st.colour, lw=st.width, ls=(0, (4, 2.5)) if st.dashed else "-",
                                     shrinkA=0, shrinkB=0, zorder=1, joinstyle="round", capstyle="round"))
        label = st.port_label + (f" ({st.lane_label})" if st.lane_label and not laned else "")
        if label:
            x, y = pts[-1]
            ax.text(x - 0.16, y + 0.02, _tex(label), ha="right", va="bottom", fontsize=FONT - 1,
                    color=st.colour, zorder=4, bbox=dict(fc="white", ec="none", pad=0.2, alpha=0.8))
        if laned and st.lane_label:
            (x0, y0), (x1, _) = pts[2], pts[3]
            ax.text((x0 + x1) / 2, y0 + 0.015, _tex(st.lane_label), ha="center", va="bottom", fontsize=FONT - 1,
                    color=st.colour, zorder=4, bbox=dict(fc="white", ec="none", pad=0.3, alpha=0.9))
    for b in d.boxes.values():
        ax.add_patch(FancyBboxPatch((b.x - BOX_W / 2, b.y - b.h / 2), BOX_W, b.h, fc=FILLS[b.role], ec="#2b4c7e",
                                    boxstyle="round,pad=0,rounding_size=0.08", lw=1.1, zorder=2))
        ax.text(b.x, b.y + 0.07, b.name, ha="center", va="bottom", fontsize=FONT + 1.5, weight="bold", zorder=3)
        ax.text(b.x, b.y - 0.03, b.type_name, ha="center", va="top", fontsize=FONT, color="#444", zorder=3)
        for o, y in b.outputs.items():
            if o != spec.groups[b.name].cls.outputs[0]:
                ax.text(b.x + BOX_W / 2 + 0.05, y + 0.02, o, ha="left", va="bottom", fontsize=FONT - 1,
                        color="#555", style="italic", zorder=4, bbox=dict(fc="white", ec="none", pad=0.2, alpha=0.8))
    handles = [Line2D([], [], color=COLOURS["plain"], lw=1.0, label="link (left to right: same tick)"),
               Line2D([], [], color=COLOURS["learnable"], lw=2.2, label="learnable link"),
               Line2D([], [], color=COLOURS["modulation"], lw=1.0, ls=(0, (4, 2.5)), label="modulation"),
               Line2D([], [], color="#777", lw=1.0, label="feedback lane: delayed (z^-k) or read when learning"),
               Patch(fc=FILLS["sensor"], ec="#2b4c7e", label="reads a device"),
               Patch(fc=FILLS["actuator"], ec="#2b4c7e", label="drives a device")]
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=FONT, frameon=False,
               bbox_to_anchor=(0.5, 0.0), handlelength=2.6)
    fig.suptitle(f"{spec.name}: groups in execution layers, sensors to actuators", fontsize=FONT + 2, y=0.995)
    save_figure(fig, out, dpi=110)
    plt.close(fig)
