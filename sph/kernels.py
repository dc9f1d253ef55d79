"""Cubic-spline smoothing kernel in 2D.

Monaghan, J. J. & Lattanzio, J. C. 1985, A&A 149:135, eq. (2.1)-(2.4): the M4 B-spline with
support 2h and the 2D normalisation sigma = 10 / (7 pi h^2).  The paper (Li et al. 2011, sec. 3.1)
uses h = 1.5 dx.
"""
import math

import numpy as np
from numba import njit

SUPPORT = 2.0  # kernel support radius in units of h (the paper's kappa)


@njit(cache=True, inline="always")
def w_cubic(r, h):
    """Kernel value W(r, h) (Monaghan & Lattanzio 1985, eq. 2.1, 2D normalisation)."""
    q = r / h
    s = 10.0 / (7.0 * math.pi * h * h)
    if q < 1.0:
        return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return s * 0.25 * t * t * t
    return 0.0


@njit(cache=True, inline="always")
def w_cubic_q(q, wnorm):
    """Kernel value from ``q = r / h`` (``0 <= q < 2``, checked by the caller's cut-off) and the
    2D normalisation ``wnorm = 10 / (7 pi h^2)`` (Monaghan & Lattanzio 1985, eq. 2.1), for pair
    loops that hoist ``1 / h`` and ``wnorm`` out of the loop."""
    if q < 1.0:
        return wnorm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    tq = 2.0 - q
    return wnorm * 0.25 * tq * tq * tq


@njit(cache=True, inline="always")
def dw_cubic_q(q, dwnorm):
    """Radial derivative dW/dr from ``q = r / h`` (``0 <= q < 2``) and ``dwnorm = wnorm / h``:
    :func:`dw_cubic` for pair loops that hoist ``1 / h`` and the normalisation, as :func:`w_cubic_q`."""
    if q < 1.0:
        return dwnorm * (-3.0 * q + 2.25 * q * q)
    tq = 2.0 - q
    return -dwnorm * 0.75 * tq * tq


@njit(cache=True, inline="always")
def dw_cubic(r, h):
    """Radial derivative dW/dr (negative inside the support); grad_i W_ij = dW/dr * r_ij / r."""
    q = r / h
    s = 10.0 / (7.0 * math.pi * h * h * h)
    if q < 1.0:
        return s * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -s * 0.75 * t * t
    return 0.0


def w_cubic_np(r, h):
    """Plain numpy reference of :func:`w_cubic` (vectorised)."""
    q = np.asarray(r, float) / h
    s = 10.0 / (7.0 * np.pi * h * h)
    return s * np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3,
                        np.where(q < 2.0, 0.25 * np.clip(2.0 - q, 0, None) ** 3, 0.0))


def dw_cubic_np(r, h):
    """Plain numpy reference of :func:`dw_cubic` (vectorised)."""
    q = np.asarray(r, float) / h
    s = 10.0 / (7.0 * np.pi * h**3)
    return s * np.where(q < 1.0, -3.0 * q + 2.25 * q**2,
                        np.where(q < 2.0, -0.75 * np.clip(2.0 - q, 0, None) ** 2, 0.0))
