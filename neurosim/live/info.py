"""What the page is told once: groups and outputs, the network's drawing, the world, parameters."""
from __future__ import annotations

import numpy as np

from neurosim.docs import _first_paragraph
from neurosim.graph import BOX_W, plan
from neurosim.live.frames import panorama_refs
from neurosim.live.params import names_file
from neurosim.params import describe


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, np.generic):
        return v.item()
    return v


def static_info(run) -> dict:
    """``/api/info``: everything the page draws that does not change while the run goes on."""
    spec, eng = run.spec, run.engine
    groups = [{"name": n, "type": g.type_name, "doc": _first_paragraph(type(g)),
               "outputs": {o: list(g.shapes[o]) for o in g.outputs}} for n, g in eng.groups.items()]
    world = None
    if run.device is not None:
        world = _plain(run.device.summary())
        if run.route is not None:
            world["route_points"] = _plain(run.route.points)
            world["closed"] = bool(run.route.closed)
    pano = panorama_refs(spec)
    persons = [n for n, g in eng.groups.items() if g.type_name == "teacher"]
    return {"name": spec.name, "dt": spec.dt, "groups": groups, "graph": graph_info(spec), "world": world,
            "panorama": list(pano) if pano else None, "teachers": persons,
            "record": [f"{g}.{o}" for g, o, _ in spec.record]}


def graph_info(spec) -> dict:
    """The drawing of ``neurosim graph`` (:func:`neurosim.graph.plan`): boxes, link paths, lanes (inches, y up)."""
    d = plan(spec)
    boxes = {n: {"x": b.x, "y": b.y, "h": b.h, "role": b.role, "layer": b.layer} for n, b in d.boxes.items()}
    edges = [{"src": st.src, "dst": st.dst, "colour": st.colour, "dashed": st.dashed, "width": st.width,
              "label": st.port_label or st.lane_label, "learn": st.learnable, "modulation": st.modulation,
              "points": [[float(x), float(y)] for x, y in pts]} for st, pts in d.edges]
    return {"box_w": BOX_W, "boxes": boxes, "edges": edges, "lanes": [[float(y), lab] for y, lab in d.lanes]}


def param_rows(group) -> list[dict]:
    """Each parameter of a group: its declaration (as ``neurosim groups`` lists it), its value, and
    why it cannot change (``fixed``: it sets a shape, or names a file), if so."""
    rows, fixed = [], group.fixed_params()
    for row in describe(type(group.p)):
        value = getattr(group.p, row["name"], None)
        rows.append({**{k: _plain(v) for k, v in row.items()}, "value": _plain(value),
                     "fixed": fixed.get(row["name"]) or ("names a file" if names_file(row["name"]) else None)})
    return rows
