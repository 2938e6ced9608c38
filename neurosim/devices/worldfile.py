"""Reading world files: YAML checked against a device's world schema, errors with file:line.

Also the parts every device's world has, defined once: the reference route (:class:`RouteSpec`),
the start pose (:data:`START`), :func:`route_and_start`, which turns them into a
:class:`~neurosim.route.Route` and a pose, and :func:`check_inside`, which keeps the route, the
start and what stands in the world inside its arena or room.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import numpy as np

from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params, validate
from neurosim.route import Route
from neurosim.yamlio import load_file, loc_of

#: The largest coordinate or extent in a world file, in its units: beyond, a position has no
#: precision left for a robot's step (and squared distances overflow to infinity).
LARGEST = 1e6
Coordinate = Annotated[float, Field(ge=-LARGEST, le=LARGEST)]
Extent = Annotated[float, Field(gt=0, le=LARGEST)]
Point = tuple[Coordinate, Coordinate]


class RouteSpec(Params):
    """The ``route:`` section of a world file."""

    closed: bool = Field(True, description="a loop (false: an open path from the first to the last point)")
    points: list[Point] = Field(..., min_length=2, description="waypoints [x, y] in world units (arena2d: "
                                                               "pixels, pybullet: metres); the route is the "
                                                               "polyline through them")


#: A heading in degrees, within a turn either way (as an object's yaw): 1e300 was taken, and wrapped
#: to whatever heading its last digits made.
Heading = Annotated[float, Field(ge=-360, le=360)]
#: The ``start:`` key of a world file: ``start: Optional[Pose] = START``.
Pose = Optional[tuple[Coordinate, Coordinate, Heading]]
START = Field(None, description="x, y, heading (deg) of the robots at reset (default: the first route "
                                "point, heading along the first segment); the heading from -360 to 360")


def route_and_start(world: Params, path: str | Path) -> tuple[Route, np.ndarray]:
    """The world's route and start pose ``(3,)`` (x, y, heading in degrees).

    A loop written back to its first point is not closed twice. A degenerate route is an error
    at ``route.points`` of the file ``path``.
    """
    pts = np.array(world.route.points, float)
    if world.route.closed and len(pts) > 2 and np.all(pts[0] == pts[-1]):
        pts = pts[:-1]
    _check_no_repeat(pts, world.route.closed, path)
    try:
        route = Route(pts, world.route.closed)
    except ValueError as exc:
        where = loc_of(load_file(path)["route"], "points")
        raise NetworkError(f"world file ({world.type}): {exc}", where, key="route.points") from None
    if world.start is not None:
        return route, np.array(world.start, float)
    d = route.dir[0]
    return route, np.array([*route.points[0], np.degrees(np.arctan2(d[1], d[0]))])


def _check_no_repeat(pts: np.ndarray, closed: bool, path) -> None:
    """Refuse a route point equal to the one before it (a segment of no length), at its line."""
    seg = np.diff(np.vstack([pts, pts[:1]]) if closed else pts, axis=0)
    same = np.flatnonzero(~np.any(seg, axis=1))
    if len(same):
        i = int(same[0]) + 1                      # the closing segment's end: the file's last point
        name, loc = place_of(load_file(path), ("route", "points", i))
        x, y = pts[i % len(pts)]
        raise NetworkError(f"{name} [{x:g}, {y:g}] repeats the point before it: a route has no two equal "
                           "consecutive points", loc, key=name)


def check_inside(data, size, places, area: str = "room") -> None:
    """Refuse the first of ``places`` outside ``[0, width] x [0, height]``, at its line in the file.

    Parameters
    ----------
    data : LocDict
        The world file as read (:func:`neurosim.yamlio.load_file`), for the lines.
    size : (float, float)
        The width and height of the arena or room.
    places : iterable of (tuple, (float, float))
        The key path of each point in ``data`` (``("route", "points", 1)``) and its x, y.
    area : str
        What the extent is called in the message (``"room"``, ``"arena"``).
    """
    sx, sy = size
    for path, (x, y) in places:
        if not (0 <= x <= sx and 0 <= y <= sy):
            name, loc = place_of(data, path)
            raise NetworkError(f"{name} [{x:g}, {y:g}] is outside the {area} [0, {sx:g}] x [0, {sy:g}]",
                               loc, key=name)


def place_of(data, path: tuple) -> tuple[str, Loc]:
    """The dotted name of the key path ``path`` in the world file ``data`` (``"route.points.1"``) and its place."""
    node = data
    for k in path[:-1]:
        node = node[k]
    return ".".join(str(k) for k in path), loc_of(node, path[-1], data.loc)


def route_places(world: Params) -> list[tuple[tuple, Point]]:
    """The route's points and the start, as :func:`check_inside` takes them."""
    places = [(("route", "points", i), p) for i, p in enumerate(world.route.points)]
    if world.start is not None:
        places.append((("start",), world.start[:2]))
    return places


def resolve(base_dir: str | Path, file: str | Path) -> Path:
    """A world file named in a network file is relative to that file (or to robots/worlds/)."""
    p = Path(file)
    if not p.is_absolute():
        p = Path(base_dir) / p
    return p


def world_data(path: str | Path, expect_type: str):
    """A world file as read (:func:`neurosim.yamlio.load_file`), once it is a mapping of ``type``
    ``expect_type``: a world of another kind is named as such before any of its keys is checked."""
    path = Path(path)
    data = load_file(path)
    if not isinstance(data, dict):
        raise NetworkError("a world file must be a mapping", Loc(str(path), 1, 1))
    wtype = data.get("type")
    if wtype != expect_type:
        raise NetworkError(f"this device reads '{expect_type}' worlds, the file says type: {wtype!r}",
                           data.where("type") if "type" in data else data.loc, key="type")
    return data


def load_world(path: str | Path, schema: type[Params], expect_type: str) -> tuple[Params, dict]:
    """A world file validated against ``schema`` (whose ``type`` must be ``expect_type``), and the
    mapping read (its places, for the checks that follow): the file is parsed once."""
    data = world_data(path, expect_type)
    return validate(schema, data, f"world file ({expect_type})", data.loc), data
