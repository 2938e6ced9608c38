"""Trajectory metrics of the paper's Section IV (docs/architecture.md §7).

``e_t`` (Eq. 6): distance from each point of the reproduced trajectory to the reference route
(point-to-segment), as a mean over the trajectory and as the integral ``sum * dt``.
``e_p`` (Eq. 7): mean over the route's points (densified every ``step``) of the distance to the
reproduced trajectory (point-to-segment distance to its polyline).

A trajectory is an array ``(T, 2)`` of x, y (extra columns such as a heading are ignored); rows
with NaN split it into pieces (no segment joins across them).
"""
from __future__ import annotations

import numpy as np

from neurosim.route import Route

CHUNK = 1 << 16          # points x segments handled at once (temporaries of 0.5 MB, that stay in cache)


def point_segment_distance(p, a, b) -> np.ndarray:
    """Distance from each point ``p`` (N, 2) to the nearest of the segments ``a[i] -> b[i]`` (S, 2).

    For each pair, ``t = clip(((p - a) . (b - a)) / |b - a|^2, 0, 1)`` and the distance is
    ``|p - a - t (b - a)|``, computed coordinate by coordinate on (n, S) arrays."""
    p, a, b = (np.asarray(v, float).reshape(-1, 2) for v in (p, a, b))
    ab = b - a
    len2 = np.einsum("sk,sk->s", ab, ab)
    inv = np.divide(1.0, len2, out=np.zeros_like(len2), where=len2 > 0)    # a point-segment: t = 0
    ax, ay, bx, by = a[:, 0], a[:, 1], ab[:, 0], ab[:, 1]
    out = np.empty(len(p))
    n = max(CHUNK // max(len(a), 1), 1)
    for i in range(0, len(p), n):
        qx = p[i:i + n, 0, None] - ax                                        # (n, S)
        qy = p[i:i + n, 1, None] - ay
        t = qx * bx
        t += qy * by
        t *= inv
        np.clip(t, 0.0, 1.0, out=t)
        qx -= t * bx                                                         # p - a - t (b - a)
        qy -= t * by
        qx *= qx
        qy *= qy
        qx += qy
        out[i:i + n] = np.sqrt(qx.min(axis=1))
    return out


def _points(traj) -> np.ndarray:
    xy = np.asarray(traj, float)[:, :2]
    return xy[np.all(np.isfinite(xy), axis=1)]


def _segments(traj) -> tuple[np.ndarray, np.ndarray]:
    xy = np.asarray(traj, float)[:, :2]
    a, b = xy[:-1], xy[1:]
    ok = np.all(np.isfinite(a) & np.isfinite(b), axis=1)
    a, b = a[ok], b[ok]
    alone = _points(traj)                          # isolated points count as point-segments
    return np.concatenate([a, alone]), np.concatenate([b, alone])


def route_distance(traj, route: Route) -> np.ndarray:
    """Distance from each (finite) trajectory point to the route."""
    return point_segment_distance(_points(traj), route.a, route.b)


def e_t(traj, route: Route, dt: float = 1.0) -> tuple[float, float]:
    """(mean, integral) over the trajectory of the distance to the route (paper Eq. 6)."""
    d = route_distance(traj, route)
    if not len(d):
        raise ValueError("e_t of an empty trajectory")
    return float(d.mean()), float(d.sum() * dt)


def e_p(traj, route: Route, step: float = 1.0) -> float:
    """Mean over the route's points, every ``step``, of the distance to the trajectory (paper Eq. 7)."""
    a, b = _segments(traj)
    if not len(a):
        raise ValueError("e_p of an empty trajectory")
    return float(point_segment_distance(route.densify(step), a, b).mean())


def max_deviation(traj, route: Route) -> float:
    """Largest distance from a trajectory point to the route."""
    return float(route_distance(traj, route).max())


def trajectory_metrics(traj, route: Route, dt: float = 1.0, step: float = 1.0) -> dict[str, float]:
    """``{"e_t", "e_t_integral", "e_p", "max_deviation"}`` for ``metrics.json``."""
    mean, integral = e_t(traj, route, dt)
    return {"e_t": mean, "e_t_integral": integral, "e_p": e_p(traj, route, step),
            "max_deviation": max_deviation(traj, route)}


def outside(traj, lo, hi) -> np.ndarray:
    """Whether each (finite) trajectory point lies outside the box ``lo``-``hi`` (the arena's bounds).

    The same test as the basin analysis's 'left the arena' (:func:`neurosim.analysis.basin.bounds`
    gives the box): a point on the border is inside.
    """
    xy = _points(traj)
    return np.any((xy < np.asarray(lo, float)) | (xy > np.asarray(hi, float)), axis=1)
