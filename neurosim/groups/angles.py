"""Circular population codes of angles, shared by every group that codes a heading or an azimuth.

An angle (degrees, counter-clockwise, 0 = +x) is coded on ``n`` neurons; neuron k prefers
``k * 360 / n`` degrees and fires ``exp(-d^2 / (2 sigma^2))``, d the wrapped difference between
the angle and its preferred angle. A code is read back by its population vector.
"""
from __future__ import annotations

import functools

import numpy as np

from neurosim.wrap import wrap180, wrap360  # noqa: F401  (wrap180: re-exported for the groups)

#: Default width (degrees) of the action population code, shared by the teacher and the motor group
#: so that the trainer's code and the re-coded prediction have the same shape.
ACTION_SIGMA = 15.0


def preferred(n: int) -> np.ndarray:
    """Preferred angles ``(n,)`` in degrees: ``k * 360 / n``."""
    return np.arange(n) * (360.0 / n)


@functools.lru_cache(maxsize=None)
def _preferred(n: int) -> np.ndarray:
    """:func:`preferred`, computed once per ``n`` (read-only)."""
    pref = preferred(n)
    pref.flags.writeable = False
    return pref


@functools.lru_cache(maxsize=None)
def _axes(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``cos`` and ``sin`` of the :func:`preferred` angles ``(n,)``, computed once per ``n`` (read-only)."""
    phi = np.radians(_preferred(n))
    cos, sin = np.cos(phi), np.sin(phi)
    cos.flags.writeable = sin.flags.writeable = False
    return cos, sin


@functools.lru_cache(maxsize=8)
def _tiled(n: int, count: int) -> np.ndarray:
    """The :func:`preferred` angles repeated ``count`` times, flat ``(count * n,)`` (read-only)."""
    tiled = np.tile(_preferred(n), count)
    tiled.flags.writeable = False
    return tiled


#: Codes of at least this many values are wrapped by their absolute values (see :func:`encode`).
_MASKED_WRAP = 4096


def angle_diff(a, b) -> np.ndarray:
    """Signed angle from ``a`` to ``b``.

    Parameters
    ----------
    a, b : array_like
        Angles in degrees (broadcast together).

    Returns
    -------
    ndarray
        ``b - a`` wrapped into [-180, 180) (:func:`neurosim.wrap.wrap180`): ``angle_diff(350, 10) == 20``,
        ``angle_diff(0, 180) == -180``.
    """
    return wrap180(np.asarray(b, dtype=float) - np.asarray(a, dtype=float))


def encode(theta, n: int, sigma: float) -> np.ndarray:
    """Population code of angles on ``n`` neurons: a circular Gaussian of width ``sigma``.

    Parameters
    ----------
    theta : array_like (...)
        Angles in degrees.
    n : int
        Number of neurons; neuron k prefers ``k * 360 / n`` degrees.
    sigma : float
        Width of the Gaussian in degrees.

    Returns
    -------
    ndarray (..., n)
        ``exp(-d_k^2 / (2 sigma^2))``, d_k the wrapped difference between theta and k 360 / n.
    """
    theta = np.asarray(theta, dtype=float)
    # d wrapped to [-180, 180] (its sign is squared away) as d - 360 rint(d / 360) would. On large
    # arrays of angles within [-180, 540) (every caller's: azimuths and headings in [0, 360)), d is
    # within one turn and 360 - |d| is exact where |d| > 180 (Sterbenz), so min(|d|, 360 - |d|) is
    # |d| shifted by 360 towards 0 where |d| > 180, bit for bit; d is computed on the flat repeated
    # angles, whose subtraction has no short inner loop.
    if theta.size * n >= _MASKED_WRAP and -180.0 <= theta.min() and theta.max() < 540.0:
        d = theta.repeat(n)
        d -= _tiled(n, theta.size)
        np.abs(d, out=d)
        np.minimum(d, np.subtract(360.0, d), out=d)
        d = d.reshape(*theta.shape, n)
    else:
        d = np.subtract(theta[..., None], _preferred(n))
        d -= 360.0 * np.rint(d * (1.0 / 360.0))
    d *= 1.0 / sigma
    d *= d
    d *= -0.5
    return np.exp(d, out=d)


def decode(code) -> tuple[np.ndarray, np.ndarray]:
    """Read codes back by their population vector.

    Parameters
    ----------
    code : array_like (..., n)
        Activities of n neurons, neuron k preferring ``phi_k = k * 360 / n`` degrees.

    Returns
    -------
    angle : ndarray (...)
        ``atan2(sum_k a_k sin phi_k, sum_k a_k cos phi_k)`` in [0, 360) degrees.
    length : ndarray (...)
        Length of the population vector; an all-zero code gives 0 (and angle 0), so test the
        length before trusting the angle.
    """
    code = np.asarray(code, dtype=float)
    cos, sin = _axes(code.shape[-1])
    c, s = code @ cos, code @ sin
    return wrap360(np.degrees(np.arctan2(s, c))), np.hypot(c, s)

