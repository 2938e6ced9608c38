"""The package's angle wraps: every angle (degrees) is wrapped by one of these two functions.

* :func:`wrap180` — a difference of angles into [-180, 180) (``wrap180(180) == -180``: a half
  turn counts as a clockwise one, so a robot facing exactly away from its goal turns clockwise);
* :func:`wrap360` — a direction into [0, 360).

``tests/test_contracts.py`` checks that no other module of the package wraps an angle itself.
"""
from __future__ import annotations

import numpy as np


def wrap180(d):
    """Wrap angle differences (degrees) into [-180, 180).

    Parameters
    ----------
    d : array_like

    Returns
    -------
    ndarray
        ``d - 360 k`` in [-180, 180), ``k`` an integer: ``wrap180(190) == -170``,
        ``wrap180(180) == -180``, ``wrap180(-180) == -180``.
    """
    r = np.mod(np.asarray(d, dtype=float) + 180.0, 360.0)
    return np.where(r >= 360.0, 0.0, r) - 180.0     # np.mod(-1e-20, 360) rounds to 360.0 itself


def wrap360(a):
    """Wrap directions (degrees) into [0, 360): ``wrap360(-90) == 270``, ``wrap360(360) == 0``."""
    r = np.mod(np.asarray(a, dtype=float), 360.0)
    return np.where(r >= 360.0, 0.0, r)             # np.mod(-1e-20, 360) rounds to 360.0 itself
