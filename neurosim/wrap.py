"""The package's angle wraps: every angle (degrees) is wrapped by one of these two functions.

* :func:`wrap180` — a difference of angles into [-180, 180) (``wrap180(180) == -180``: a half
  turn counts as a clockwise one, so a robot facing exactly away from its goal turns clockwise);
* :func:`wrap360` — a direction into [0, 360).

``tests/test_contracts.py`` checks that no other module of the package wraps an angle itself.
"""
from __future__ import annotations

import numpy as np

#: Arrays of at least this many angles, all within [-360, 360), are wrapped by one masked shift
#: (see :func:`wrap360`); smaller ones by ``np.mod`` alone, whose call is cheaper than the check.
_SHIFT_WRAP = 256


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
    return wrap360(np.asarray(d, dtype=float) + 180.0) - 180.0


def wrap360(a):
    """Wrap directions (degrees) into [0, 360): ``wrap360(-90) == 270``, ``wrap360(360) == 0``."""
    a = np.asarray(a, dtype=float)
    if a.size >= _SHIFT_WRAP and -360.0 <= a.min() and a.max() < 360.0:
        # np.mod(a, 360) there is a itself, or a + 360 where a < 0 (fmod is exact within one turn),
        # and +0 for -0: the same numbers, bit for bit, without fmod's cost (tests/test_contracts.py)
        r = a + 0.0
        np.add(r, 360.0, out=r, where=r < 0.0)
    else:
        r = np.mod(a, 360.0)
    return np.where(r >= 360.0, 0.0, r)             # np.mod(-1e-20, 360) rounds to 360.0 itself
