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
        self._strip: np.ndarray | None = None     # stitch's buffers, allocated at its first call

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

    def stitch(self, views_rgba: list[np.ndarray], out: np.ndarray | None = None) -> np.ndarray:
        """The panorama ``(height, width)`` float32 in [0, 1] from the ``views`` RGBA (or RGB) images,
        in the order of :attr:`centres`; written into ``out`` if given.

        Each view is converted to grey straight into its place in a strip of the views side by side
        (a buffer kept between calls), the strip is remapped onto the cylinder into a second kept
        buffer, and the grey levels are scaled into ``out``: no concatenation, no temporary arrays.
        The result is bit for bit that of concatenating the views' RGB channels, converting to grey
        (``cv2.COLOR_RGB2GRAY``), remapping and computing ``grey.astype(float32) * float32(1/255)``
        (``tests/devices/test_pybullet.py`` checks it).
        """
        w = self.view_w
        if self._strip is None:
            self._strip = np.empty((self.view_h, self.views * w), np.uint8)
            self._grey = np.empty((self.height, self.width), np.uint8)
        for k, v in enumerate(views_rgba):
            v = np.asarray(v, np.uint8)
            if v.shape[:2] != (self.view_h, self.view_w):     # cv2 would silently write elsewhere
                raise ValueError(f"view {k} is {v.shape[:2]}, expected {(self.view_h, self.view_w)}")
            code = cv2.COLOR_RGBA2GRAY if v.shape[-1] == 4 else cv2.COLOR_RGB2GRAY
            cv2.cvtColor(v, code, dst=self._strip[:, k * w:(k + 1) * w])
        cv2.remap(self._strip, self.map_x, self.map_y, cv2.INTER_LINEAR, dst=self._grey,
                  borderMode=cv2.BORDER_REPLICATE)
        if out is None:
            out = np.empty((self.height, self.width), np.float32)
        return np.multiply(self._grey, np.float32(1.0 / 255.0), out=out)
