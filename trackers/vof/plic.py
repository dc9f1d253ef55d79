"""PLIC geometry in a unit cell: cut areas and the exact line constant.

A PLIC interface in a cell is the line ``mx x + my y = alpha`` in cell-local
coordinates ``(x, y) in [0, 1]^2`` (index space, so any cell aspect ratio), with
the fluid on the side ``mx x + my y <= alpha``; ``(mx, my)`` points out of the
fluid (it is ``-grad C``).

The closed forms are those of Scardovelli & Zaleski 2000 (J. Comput. Phys.
164:228-237, "Analytical relations connecting linear interfaces and volume
fractions in rectangular grids"): the area function
specialised to 2D, and its inverse (in 2D a piecewise
quadratic/linear map, inverted by square roots). A negative component of the
normal is reflected first (``x -> 1 - x``), which shifts ``alpha`` by
``-min(m, 0)``. The sorted components ``m1 <= m2`` split the area function
into three pieces:

* ``0 <= alpha <= m1``: a triangle, ``A = alpha^2 / (2 m1 m2)``;
* ``m1 <= alpha <= m2``: a trapezoid, ``A = (alpha - m1 / 2) / m2``;
* ``m2 <= alpha <= m1 + m2``: the complement of a triangle,
  ``A = 1 - (m1 + m2 - alpha)^2 / (2 m1 m2)``.

Every function here has a numba kernel (used by the sweeps) and a plain numpy
reference (``*_ref``, vectorised) that the tests compare with it.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def reflect(m, a):
    """``(|m|, a - min(m, 0))``: a negative normal component reflected (``x -> 1 - x``) and the
    line (plane) constant ``a`` moved with it, as the area and volume functions take them."""
    if m < 0.0:
        return -m, a - m
    return m, a


@njit(cache=True, inline="always")
def reflect_shift(m, shift):
    """``(|m|, shift + min(m, 0))``: the reflection of :func:`reflect` for an inverse, which adds
    the ``shift`` back to the constant it finds."""
    if m < 0.0:
        return -m, shift + m
    return m, shift


@njit(cache=True, inline="always")
def unit_clamp(c):
    """``c`` held in [0, 1] (a NaN stays NaN), as the inverses take a fraction."""
    if c < 0.0:
        return 0.0
    if c > 1.0:
        return 1.0
    return c


@njit(cache=True, inline="always")
def _area_sorted(m1, m2, alpha):
    """Area under ``m1 x + m2 y <= alpha`` in the unit square, ``0 <= m1 <= m2``."""
    if alpha <= 0.0:
        return 0.0
    s = m1 + m2
    if alpha >= s:
        return 1.0
    if alpha <= m1:                      # triangle (m1 > 0 here since alpha > 0)
        return alpha * alpha / (2.0 * m1 * m2)
    if alpha <= m2:                      # trapezoid
        return (alpha - 0.5 * m1) / m2
    d = s - alpha                        # complement of a triangle
    return 1.0 - d * d / (2.0 * m1 * m2)


@njit(cache=True)
def cut_area(mx, my, alpha):
    """Fraction of the unit square with ``mx x + my y <= alpha``.

    Scardovelli & Zaleski 2000, the 2D area function. Any signs of ``mx, my``;
    ``(0, 0)`` gives 1 if ``alpha >= 0`` else 0.
    """
    mx, a = reflect(mx, alpha)
    my, a = reflect(my, a)
    if mx <= my:
        return _area_sorted(mx, my, a)
    return _area_sorted(my, mx, a)


@njit(cache=True)
def line_constant(mx, my, c):
    """The ``alpha`` with ``cut_area(mx, my, alpha) == c``: Scardovelli & Zaleski 2000 (2D inverse).

    Closed form: with ``m1 <= m2`` the reflected, sorted components and
    ``c1 = m1 / (2 m2)`` the area at ``alpha = m1``,

    * ``c <= c1``:      ``alpha = sqrt(2 m1 m2 c)``
    * ``c <= 1 - c1``:  ``alpha = m2 c + m1 / 2``
    * otherwise:        ``alpha = m1 + m2 - sqrt(2 m1 m2 (1 - c))``

    then shifted back by the reflection. ``c`` is clamped to [0, 1].
    """
    c = unit_clamp(c)
    ax, shift = reflect_shift(mx, 0.0)
    ay, shift = reflect_shift(my, shift)
    if ax <= ay:
        m1 = ax
        m2 = ay
    else:
        m1 = ay
        m2 = ax
    if m2 <= 0.0:
        return shift
    c1 = 0.5 * m1 / m2
    if c <= c1:
        a = np.sqrt(2.0 * m1 * m2 * c)
    elif c <= 1.0 - c1:
        a = m2 * c + 0.5 * m1
    else:
        a = m1 + m2 - np.sqrt(2.0 * m1 * m2 * (1.0 - c))
    return a + shift


@njit(cache=True)
def strip_fraction(mx, my, alpha, x0, x1):
    """Fluid area in the strip ``x0 <= x <= x1`` of the unit cell, as a fraction of the cell.

    With ``x = x0 + w s`` (``w = x1 - x0``) the strip maps onto the unit square and
    the line becomes ``(mx w) s + my y = alpha - mx x0``, so the area is
    ``w * cut_area(mx w, my, alpha - mx x0)``. For a strip in ``y`` call it with
    ``(my, mx)``.
    """
    w = x1 - x0
    if w <= 0.0:
        return 0.0
    return w * cut_area(mx * w, my, alpha - mx * x0)


# ----------------------------------------------------------------------------
# Plain numpy references (vectorised), for the tests.

def cut_area_ref(mx, my, alpha):
    """numpy reference of :func:`cut_area` (broadcasts)."""
    mx, my, alpha = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (mx, my, alpha)))
    a = alpha - np.minimum(mx, 0.0) - np.minimum(my, 0.0)
    m1 = np.minimum(np.abs(mx), np.abs(my))
    m2 = np.maximum(np.abs(mx), np.abs(my))
    s = m1 + m2
    with np.errstate(divide="ignore", invalid="ignore"):
        tri = a * a / (2.0 * m1 * m2)
        trap = (a - 0.5 * m1) / m2
        comp = 1.0 - (s - a) ** 2 / (2.0 * m1 * m2)
    out = np.where(a <= m1, tri, np.where(a <= m2, trap, comp))
    out = np.where(a <= 0.0, 0.0, np.where(a >= s, 1.0, out))
    return out


def line_constant_ref(mx, my, c):
    """numpy reference of :func:`line_constant` (broadcasts)."""
    mx, my, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (mx, my, c)))
    c = np.clip(c, 0.0, 1.0)
    shift = np.minimum(mx, 0.0) + np.minimum(my, 0.0)
    m1 = np.minimum(np.abs(mx), np.abs(my))
    m2 = np.maximum(np.abs(mx), np.abs(my))
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = 0.5 * m1 / m2
    a = np.where(c <= c1, np.sqrt(2.0 * m1 * m2 * c),
                 np.where(c <= 1.0 - c1, m2 * c + 0.5 * m1, m1 + m2 - np.sqrt(2.0 * m1 * m2 * (1.0 - c))))
    a = np.where(m2 <= 0.0, 0.0, a)
    return a + shift


def strip_fraction_ref(mx, my, alpha, x0, x1):
    """numpy reference of :func:`strip_fraction` (broadcasts)."""
    mx, my, alpha, x0, x1 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (mx, my, alpha, x0, x1)))
    w = x1 - x0
    out = w * cut_area_ref(mx * w, my, alpha - mx * x0)
    return np.where(w <= 0.0, 0.0, out)
