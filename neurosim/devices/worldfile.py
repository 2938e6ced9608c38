"""Reading world files: YAML checked against a device's world schema, errors with file:line.

Also the parts every device's world has, defined once: the reference route (:class:`RouteSpec`),
the start pose (:data:`START`) and :func:`route_and_start`, which turns them into a
:class:`~neurosim.route.Route` and a pose.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params, validate
from neurosim.route import Route
from neurosim.yamlio import load_file, loc_of

Point = tuple[float, float]


class RouteSpec(Params):
    """The ``route:`` section of a world file."""

    closed: bool = Field(True, description="a loop (false: an open path from the first to the last point)")
    points: list[Point] = Field(..., min_length=2, description="waypoints [x, y] in world units (arena2d: "
                                                               "pixels, pybullet: metres); the route is the "
                                                               "polyline through them")


#: The ``start:`` key of a world file: ``start: Optional[Pose] = START``.
Pose = Optional[tuple[float, float, float]]
START = Field(None, description="x, y, heading (deg) of the robots at reset (default: the first route "
                                "point, heading along the first segment)")


def route_and_start(world: Params, path: str | Path) -> tuple[Route, np.ndarray]:
    """The world's route and start pose ``(3,)`` (x, y, heading in degrees).

    A loop written back to its first point is not closed twice. A degenerate route is an error
    at ``route.points`` of the file ``path``.
    """
    pts = np.array(world.route.points, float)
    if world.route.closed and len(pts) > 2 and np.all(pts[0] == pts[-1]):
        pts = pts[:-1]
    try:
        route = Route(pts, world.route.closed)
    except ValueError as exc:
        where = loc_of(load_file(path)["route"], "points")
        raise NetworkError(f"world file ({world.type}): {exc}", where, key="route.points") from None
    if world.start is not None:
        return route, np.array(world.start, float)
    d = route.dir[0]
    return route, np.array([*route.points[0], np.degrees(np.arctan2(d[1], d[0]))])


def resolve(base_dir: str | Path, file: str | Path) -> Path:
    """A world file named in a network file is relative to that file (or to robots/worlds/)."""
    p = Path(file)
    if not p.is_absolute():
        p = Path(base_dir) / p
    return p


def load_world(path: str | Path, schema: type[Params], expect_type: str) -> Params:
    """Load a world file and validate it against ``schema`` (whose ``type`` must be ``expect_type``)."""
    path = Path(path)
    data = load_file(path)
    if not isinstance(data, dict):
        raise NetworkError("a world file must be a mapping", Loc(str(path), 1, 1))
    wtype = data.get("type")
    if wtype != expect_type:
        raise NetworkError(f"this device reads '{expect_type}' worlds, the file says type: {wtype!r}",
                           data.where("type") if "type" in data else data.loc, key="type")
    return validate(schema, data, f"world file ({expect_type})", data.loc)
