"""A panoramic camera made of several pinhole views remapped onto a cylinder.

The panorama has ``width`` columns over 360 degrees and ``height`` rows. Column ``c`` looks at
relative azimuth ``(c + 0.5) * 360 / width - 180`` degrees, counter-clockwise from the heading
(column ``width / 2`` is straight ahead, ``3 * width / 4`` is the robot's left). The cylinder has
square pixels at the horizon: its focal length is ``f = width / (2 pi)`` pixels per radian, and
row ``r`` looks at elevation ``atan((height / 2 - r - 0.5) / f)`` (so 96 rows of a 720-column
panorama cover about +-22.7 degrees).

``views`` pinhole cameras look at relative azimuths ``k * 360 / views`` (k = 0 straight ahead),
each with a horizontal field of view of ``360 / views + margin`` degrees and the same focal length
at its centre as the cylinder. Each panorama pixel takes its grey level from the view whose axis
is nearest to its azimuth, through a lookup table computed once (``cv2.remap``, bilinear).

This module knows nothing of pybullet: :meth:`Panorama.stitch` takes the rendered views.
"""
from __future__ import annotations

import math

import cv2
import numpy as np


class Panorama:
    """Geometry of the views and the lookup table from views to the cylinder.

    Attributes
    ----------
    view_w, view_h : int
        Size in pixels of each pinhole view.
    fov_v : float
        Vertical field of view of each view, degrees (what ``computeProjectionMatrixFOV`` wants).
    aspect : float
        ``view_w / view_h``.
    centres : ndarray (views,)
        Relative azimuth of each view's axis, degrees.
    """

    def __init__(self, width: int, height: int, views: int = 4, margin: float = 10.0):
        if views < 3:
            raise ValueError("a panorama needs at least 3 views (each view must be narrower than 180 degrees)")
        self.width, self.height, self.views = int(width), int(height), int(views)
        f = self.width / (2 * math.pi)                              # pixels per radian at the horizon
        half_h = math.radians(180.0 / views + margin / 2.0)        # half horizontal field of a view
        self.view_w = 2 * math.ceil(f * math.tan(half_h))
        tan_el = (self.height / 2.0) / f                           # tan of the top row's elevation
        edge = math.radians(180.0 / views + margin / 4.0)          # farthest azimuth a view serves (+ slack)
        self.view_h = 2 * math.ceil(f * tan_el / math.cos(edge) + 1)
        self.tan_h = self.view_w / (2 * f)                         # tan(half horizontal fov), exactly
        self.tan_v = self.view_h / (2 * f)
        self.fov_v = math.degrees(2 * math.atan(self.tan_v))
        self.aspect = self.view_w / self.view_h
        self.centres = np.arange(views) * 360.0 / views
        self.map_x, self.map_y = self._maps(f)

    def relative_azimuths(self) -> np.ndarray:
        """Relative azimuth (degrees) of each column."""
        return (np.arange(self.width) + 0.5) * 360.0 / self.width - 180.0

    def _maps(self, f: float) -> tuple[np.ndarray, np.ndarray]:
        az = np.radians(self.relative_azimuths())[None, :]                        # (1, W)
        tan_el = ((self.height / 2.0 - (np.arange(self.height) + 0.5)) / f)[:, None]  # (H, 1)
        theta_all = (az[..., None] - np.radians(self.centres)[None, None, :] + np.pi) % (2 * np.pi) - np.pi
        k = np.argmin(np.abs(theta_all), axis=-1)                                   # (1, W) nearest view
        theta = np.take_along_axis(theta_all, k[..., None], axis=-1)[..., 0]        # angle from its axis
        # a ray at angle theta left of the view axis, elevation el: right/forward = -tan(theta),
        # up/forward = tan(el) / cos(theta); NDC = those over tan(half fov); pixel centres at (i + 0.5)
        x_ndc = -np.tan(theta) / self.tan_h
        y_ndc = tan_el / np.cos(theta) / self.tan_v
        u = (x_ndc + 1.0) * self.view_w / 2.0 - 0.5 + k * self.view_w               # views side by side
        v = (1.0 - y_ndc) * self.view_h / 2.0 - 0.5
        u, v = np.broadcast_arrays(u, v)
        return u.astype(np.float32), v.astype(np.float32)

    def stitch(self, views_rgb: list[np.ndarray]) -> np.ndarray:
        """The panorama ``(height, width)`` float32 in [0, 1] from the ``views`` RGB(A) images,
        in the order of :attr:`centres`."""
        strip = np.concatenate([np.asarray(v)[..., :3] for v in views_rgb], axis=1)
        grey = cv2.cvtColor(np.ascontiguousarray(strip, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
        out = cv2.remap(grey, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return out.astype(np.float32) * np.float32(1.0 / 255.0)
