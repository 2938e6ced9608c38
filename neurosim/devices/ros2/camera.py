"""From a camera image to the panorama the vision groups read.

The vision groups expect the convention of :mod:`neurosim.devices.pybullet_robot.panorama`: ``width`` columns
over 360 degrees, column ``c`` at relative azimuth ``(c + 0.5) * 360 / width - 180`` degrees
counter-clockwise from the heading (straight ahead in the middle). Two kinds of camera give that:

* a panoramic camera whose image already is such a cylinder (resized to ``width`` x ``height``
  if it differs; ``yaw_offset`` turns it if its middle column is not straight ahead);
* an omnidirectional (catadioptric or fisheye) camera: its ring between two radii around
  ``centre`` is unwrapped onto the cylinder (:class:`Unwrap`).
"""
from __future__ import annotations

import math

import cv2
import numpy as np


class Unwrap:
    """Cylindrical unwrap of an omnidirectional image by a lookup table (``cv2.remap``, bilinear).

    Parameters
    ----------
    centre : (x, y)
        Centre of the mirror in the image, pixels (x to the right, y down).
    radius_top, radius_bottom : float
        Radii (pixels) seen on the panorama's top and bottom rows (top row ``radius_top``; a mirror
        seen from below usually has the horizon outside, so ``radius_top > radius_bottom``).
    width, height : int
        Size of the panorama.
    forward : float
        Angle of the robot's forward direction in the image, degrees counter-clockwise from the
        image's +x axis as displayed (y up on the screen).
    mirror : bool
        Whether the image is mirrored (objects to the robot's left appear clockwise of forward).
    """

    def __init__(self, centre, radius_top: float, radius_bottom: float, width: int, height: int,
                 forward: float = 90.0, mirror: bool = False):
        self.width, self.height = int(width), int(height)
        az = np.radians((np.arange(self.width) + 0.5) * 360.0 / self.width - 180.0)       # (W,) CCW from forward
        theta = math.radians(forward) + (-az if mirror else az)                           # angle in the image
        frac = (np.arange(self.height) + 0.5) / self.height                               # (H,) top -> bottom
        r = radius_top + (radius_bottom - radius_top) * frac
        cx, cy = centre
        self.map_x = (cx + r[:, None] * np.cos(theta)[None, :]).astype(np.float32)
        self.map_y = (cy - r[:, None] * np.sin(theta)[None, :]).astype(np.float32)

    def __call__(self, grey: np.ndarray) -> np.ndarray:
        return cv2.remap(np.ascontiguousarray(grey), self.map_x, self.map_y, cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def to_panorama(grey: np.ndarray, width: int, height: int, unwrap: Unwrap | None = None,
                yaw_offset: float = 0.0) -> np.ndarray:
    """The ``(height, width)`` uint8 panorama of a grey camera image.

    ``yaw_offset``: relative azimuth (degrees, counter-clockwise) of the input's middle column; the
    panorama is turned so that straight ahead is in its middle.
    """
    img = unwrap(grey) if unwrap is not None else grey
    if img.shape != (height, width):
        img = cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)
    shift = int(round(yaw_offset * width / 360.0))
    return np.roll(img, shift, axis=1) if shift else img
