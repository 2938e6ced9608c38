"""A reference route: the polyline through waypoints, open or closed.

Shared by devices (lap counting), simulated teachers (where the route is, which way it goes) and
metrics (point-to-segment distances). Everything is vectorised over a batch of points.
"""
from __future__ import annotations

import numpy as np

from neurosim.wrap import wrap180


class Route:
    """The polyline through ``points`` ``(P, 2)``; ``closed`` joins the last point to the first.

    Attributes
    ----------
    a, b : ndarray (S, 2)
        Start and end of each segment.
    s0 : ndarray (S,)
        Arc length at the start of each segment.
    length : float
        Total length.
    """

    _last = None      # (points, dist, s) of the last projection

    def __init__(self, points, closed: bool = True):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("a route needs at least two points [x, y]")
        self.points = pts
        self.closed = bool(closed)
        self.a = pts if closed else pts[:-1]
        self.b = np.roll(pts, -1, axis=0) if closed else pts[1:]
        seg = self.b - self.a
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        if np.any(self.seg_len == 0):
            raise ValueError("a route has two equal consecutive points")
        self.dir = seg / self.seg_len[:, None]
        self.s0 = np.concatenate([[0.0], np.cumsum(self.seg_len)[:-1]])
        self.length = float(self.seg_len.sum())

    def project(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """Distance to the route and arc length of the closest point, for points ``(..., 2)``.

        The last projection is remembered: the same points again (a device's lap counter after a
        move, then a teacher at the next tick) give copies of the same results without computing.
        """
        xy = np.asarray(xy, dtype=float)
        last = self._last
        if last is not None and last[0].shape == xy.shape and np.array_equal(last[0], xy):
            return last[1].copy(), last[2].copy()
        dist, s = self._project(xy)
        self._last = (xy.copy(), dist, s)
        return dist.copy(), s.copy()

    #: (point, segment) pairs projected at once: a finely sampled route (10^4 points) under the
    #: positions a lap counter holds (a basin's 400 starts x 4,096 ticks) took terabytes in one go.
    PAIRS = 1 << 18

    def _project(self, xy):
        flat = xy.reshape(-1, 2)
        n = max(self.PAIRS // len(self.a), 1)
        if len(flat) > n:
            parts = [self._project_flat(flat[i:i + n]) for i in range(0, len(flat), n)]
            dist, s = (np.concatenate(v) for v in zip(*parts))
        else:
            dist, s = self._project_flat(flat)
        return dist.reshape(xy.shape[:-1]), s.reshape(xy.shape[:-1])

    def _project_flat(self, flat):
        """Distance and arc length of the closest route point, for points ``(N, 2)``."""
        rel = flat[:, None, :] - self.a[None]                      # (N, S, 2)
        t = np.clip(np.einsum("nsk,sk->ns", rel, self.dir), 0.0, self.seg_len[None])
        closest = self.a[None] + t[..., None] * self.dir[None]
        d = np.hypot(*(flat[:, None, :] - closest).transpose(2, 0, 1))
        best = np.argmin(d, axis=1)
        idx = np.arange(len(flat))
        return d[idx, best], self.s0[best] + t[idx, best]

    def distance(self, xy) -> np.ndarray:
        """Point-to-segment distance from each point ``(..., 2)`` to the route."""
        return self.project(xy)[0]

    def wrap(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        return np.mod(s, self.length) if self.closed else np.clip(s, 0.0, self.length)

    def point_at(self, s) -> np.ndarray:
        """Point ``(..., 2)`` at arc length ``s`` (wrapped on a closed route, clipped on an open one)."""
        s = self.wrap(s)
        i = np.clip(np.searchsorted(self.s0, s, side="right") - 1, 0, len(self.s0) - 1)
        return self.a[i] + (s - self.s0[i])[..., None] * self.dir[i]

    def tangent_at(self, s) -> np.ndarray:
        """Unit direction ``(..., 2)`` of the route at arc length ``s``."""
        s = self.wrap(s)
        i = np.clip(np.searchsorted(self.s0, s, side="right") - 1, 0, len(self.s0) - 1)
        return self.dir[i]

    def turn_near(self, s, window: float) -> np.ndarray:
        """Absolute change of direction (degrees) of the route within ``window`` of arc length ``s``.

        Large in bends, zero on straight parts; used by teachers that are stricter near bends.
        """
        h0 = np.degrees(np.arctan2(*self.tangent_at(np.asarray(s) - window).T[::-1]))
        h1 = np.degrees(np.arctan2(*self.tangent_at(np.asarray(s) + window).T[::-1]))
        return np.abs(wrap180(h1 - h0))

    def densify(self, step: float) -> np.ndarray:
        """Points every ``step`` along the route (for e_p)."""
        n = max(int(np.ceil(self.length / step)), 1)      # intervals of at most ``step``
        s = np.linspace(0.0, self.length, n, endpoint=False) if self.closed \
            else np.linspace(0.0, self.length, n + 1)     # an open route keeps both ends
        return self.point_at(s)


class LapCounter:
    """Laps driven along a route by a batch of robots: the projected arc length, unwrapped each tick.

    On a closed route a step across the closing point counts as the short way round, so a robot
    driving the loop gains one lap per circuit (and loses one driving it backwards).

    The positions given to :meth:`update` are projected when the laps are asked for, or once
    ``PENDING`` positions (robots x updates) or ``PENDING_UPDATES`` updates wait, all at once: the
    same projections and the same sums as one tick at a time. A basin never asks (its runs stop
    after a number of ticks), so its 400 starts x 2,000 ticks are held (13 MB) and never projected.
    """

    PENDING = 1 << 21                               # positions held at most: 32 MB
    PENDING_UPDATES = 4096                          # updates held at most (one robot's: 0.5 MB of arrays)

    def __init__(self, route: Route, xy=None, s=None):
        self.route = route
        self._s = route.project(np.asarray(xy, dtype=float))[1] if s is None else np.asarray(s, dtype=float)
        self.progress = np.zeros(len(self._s))
        self._pending: list[np.ndarray] = []       # positions (B, 2) not projected yet

    def update(self, xy) -> None:
        """Move on to positions ``xy`` (B, 2)."""
        self._pending.append(np.array(xy, dtype=float))
        if len(self._pending) * len(self._s) >= self.PENDING or len(self._pending) >= self.PENDING_UPDATES:
            self._project_pending()

    def _project_pending(self) -> None:
        if not self._pending:
            return
        xy, self._pending = self._pending, []
        if len(xy) == 1:             # as (B, 2): a teacher projecting the same poses next finds them
            self._step(self.route.project(xy[0])[1])
        else:
            for s in self.route.project(np.stack(xy))[1]:
                self._step(s)

    def advance(self, s) -> None:
        """Move on to arc lengths ``s`` (B,), already projected."""
        self._project_pending()
        self._step(s)

    def _step(self, s) -> None:
        ds = s - self._s
        if self.route.closed:
            half = self.route.length / 2
            ds = (ds + half) % self.route.length - half
        self.progress += ds
        self._s = s

    def laps(self) -> np.ndarray:
        """(B,) laps completed since the counter was made (progress / length)."""
        self._project_pending()
        return self.progress / self.route.length
