"""PLIC geometry in a unit cube: the volume under a plane, and the exact plane constant.

A PLIC interface in a cell is the plane ``mx x + my y + mz z = alpha`` in cell-local coordinates
``(x, y, z) in [0, 1]^3`` (index space, so any cell aspect ratio), with the fluid on the side
``m . x <= alpha``; ``m`` points out of the fluid (it is ``-grad C``), as in 2D
(:mod:`trackers.vof.plic`).

The closed forms are those of Scardovelli & Zaleski 2000 (J. Comput. Phys. 164:228-237,
"Analytical relations connecting linear interfaces and volume fractions in rectangular grids",
section 3). A negative component is reflected first (``x -> 1 - x``), which shifts ``alpha`` by
``-min(m, 0)``; the components are then scaled to ``m1 + m2 + m3 = 1`` and sorted,
``m1 <= m2 <= m3``, and the symmetry ``V(alpha) = 1 - V(1 - alpha)`` leaves ``alpha <= 1/2``.
With ``m12 = m1 + m2`` and ``F(s) = max(s, 0)^3`` the volume is their eq. (3.4),

    V = [alpha^3 - F(alpha - m1) - F(alpha - m2) - F(alpha - m3)
         + F(alpha - m12)] / (6 m1 m2 m3)              (alpha <= 1/2),

which on the pieces of ``[0, 1/2]`` reads, with no division by a component that can vanish there:

* ``alpha <= m1``:                     ``V = alpha^3 / (6 m1 m2 m3)``;
* ``m1 <= alpha <= m2``:               ``V = (3 alpha^2 - 3 alpha m1 + m1^2) / (6 m2 m3)``;
* ``m2 <= alpha <= min(m3, m12)``:     the same minus ``(alpha - m2)^3 / (6 m1 m2 m3)``;
* ``m3 <= m12``, ``m3 <= alpha``:      the same minus ``(alpha - m3)^3 / (6 m1 m2 m3)`` as well;
* ``m12 <= m3``, ``m12 <= alpha``:     ``V = (alpha - m12 / 2) / m3`` (linear).

The inverse (their section 3.2) is in closed form on each piece: a cube root on the first, a square
root on the second, the linear map on the last, and on the two cubic pieces the real root of a
cubic in its interval by the trigonometric (Viete) formula. The volume of the fluid in a slab of
the cube (a sweep's face flux) is the volume under the same plane in a cuboid, which maps onto
the unit cube: :func:`slab_fraction`.

The kernels use numba's ``error_model="numpy"``: no division here can be by zero (each is
guarded), and without the per-division checks of the default model ``cut_volume`` takes 72 ns
instead of 154 ns.

Every kernel here has a plain numpy reference (``*_ref``), written from a different formula: the
volume from the sum over the cube's eight vertices of eq. (2.3) of Scardovelli & Zaleski 2000
(the inclusion-exclusion form), and the plane constant by bisection on it. ``tests/test_vof_plic3d.py``
checks both against each other and against an independent integration of the exact 2D slice
areas over z.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .plic import reflect, reflect_shift, unit_clamp


@njit(cache=True, inline="always", error_model="numpy")
def _sort3(a, b, c):
    """``(a, b, c)`` in increasing order."""
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
    if a > b:
        a, b = b, a
    return a, b, c


@njit(cache=True, inline="always", error_model="numpy")
def _volume_lower_half(m1, m2, m3, alpha):
    """Volume under ``m . x <= alpha`` in the unit cube for sorted ``0 <= m1 <= m2 <= m3``,
    ``m1 + m2 + m3 = 1`` and ``0 <= alpha <= 1/2`` (the pieces in the module docstring)."""
    if alpha <= m1:
        return alpha * alpha * alpha / (6.0 * m1 * m2 * m3) if alpha > 0.0 else 0.0
    if m2 <= 0.0:                  # m1 = m2 = 0: the plane z = alpha (m3 = 1)
        return alpha
    base = (3.0 * alpha * alpha - 3.0 * alpha * m1 + m1 * m1) / (6.0 * m2 * m3)
    if alpha <= m2:
        return base
    m12 = m1 + m2
    if m3 >= m12:
        if alpha >= m12:
            return (alpha - 0.5 * m12) / m3
        d = alpha - m2
        return base - d * d * d / (6.0 * m1 * m2 * m3)
    d = alpha - m2
    v = base - d * d * d / (6.0 * m1 * m2 * m3)
    if alpha > m3:
        e = alpha - m3
        v -= e * e * e / (6.0 * m1 * m2 * m3)
    return v


@njit(cache=True, error_model="numpy")
def cut_volume(mx, my, mz, alpha):
    """Fraction of the unit cube with ``mx x + my y + mz z <= alpha`` (Scardovelli & Zaleski 2000, eq. 3.4).

    Any signs of the components; ``(0, 0, 0)`` gives 1 if ``alpha >= 0`` else 0.
    """
    mx, a = reflect(mx, alpha)
    my, a = reflect(my, a)
    mz, a = reflect(mz, a)
    s = mx + my + mz
    if s <= 0.0:
        return 1.0 if a >= 0.0 else 0.0
    a /= s
    if a <= 0.0:
        return 0.0
    if a >= 1.0:
        return 1.0
    m1, m2, m3 = _sort3(mx / s, my / s, mz / s)
    if a <= 0.5:
        return _volume_lower_half(m1, m2, m3, a)
    return 1.0 - _volume_lower_half(m1, m2, m3, 1.0 - a)


@njit(cache=True, inline="always", error_model="numpy")
def _cubic_root_in(b, c, d, lo, hi):
    """The root in ``[lo, hi]`` of ``x^3 + b x^2 + c x + d`` (three real roots there: the volume is
    monotone in alpha on the piece), by Viete's trigonometric formula: ``x = t - b/3``,
    ``t^3 + p t + q = 0``, ``t_k = 2 sqrt(-p/3) cos(phi/3 - 2 pi k / 3)``,
    ``cos(phi) = (3 q / (2 p)) sqrt(-3 / p)``. Of the three, the one nearest the interval, clamped."""
    p = c - b * b / 3.0
    q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d
    shift = -b / 3.0
    if p >= 0.0:                   # one real root (a degenerate piece): Cardano
        s = math.sqrt(q * q / 4.0 + p * p * p / 27.0)
        x = math.copysign(abs(-q / 2.0 + s) ** (1.0 / 3.0), -q / 2.0 + s) \
            + math.copysign(abs(-q / 2.0 - s) ** (1.0 / 3.0), -q / 2.0 - s) + shift
        return min(max(x, lo), hi)
    r = math.sqrt(-p / 3.0)
    arg = (3.0 * q / (2.0 * p)) / r
    arg = min(max(arg, -1.0), 1.0)
    phi = math.acos(arg)
    best = 0.0
    dist = np.inf
    for k in range(3):
        x = 2.0 * r * math.cos(phi / 3.0 - 2.0 * math.pi * k / 3.0) + shift
        e = lo - x if x < lo else (x - hi if x > hi else 0.0)
        if e < dist:
            dist = e
            best = x
    return min(max(best, lo), hi)


@njit(cache=True, inline="always", error_model="numpy")
def _alpha_lower_half(m1, m2, m3, v):
    """The ``alpha`` in [0, 1/2] with volume ``v <= 1/2`` (sorted, normalised components):
    Scardovelli & Zaleski 2000, section 3.2, piece by piece."""
    if v <= 0.0:
        return 0.0
    if m2 <= 0.0:                  # m1 = m2 = 0: the plane z = alpha
        return v
    m12 = m1 + m2
    v1 = m1 * m1 / (6.0 * m2 * m3)                               # at alpha = m1
    if v <= v1:
        return (6.0 * m1 * m2 * m3 * v) ** (1.0 / 3.0)
    v2 = (3.0 * m2 * m2 - 3.0 * m1 * m2 + m1 * m1) / (6.0 * m2 * m3)   # at alpha = m2
    if v <= v2:
        return 0.5 * m1 + math.sqrt(max(2.0 * m2 * m3 * v - m1 * m1 / 12.0, 0.0))
    six = 6.0 * m1 * m2 * m3
    if m3 >= m12:
        v3 = 0.5 * m12 / m3                                      # at alpha = m12
        if v >= v3:
            return m3 * v + 0.5 * m12
        # alpha^3 - 3 m12 alpha^2 + 3 (m1^2 + m2^2) alpha - (m1^3 + m2^3) + 6 m1 m2 m3 v = 0
        return _cubic_root_in(-3.0 * m12, 3.0 * (m1 * m1 + m2 * m2), six * v - (m1 ** 3 + m2 ** 3), m2, m12)
    v3 = _volume_lower_half(m1, m2, m3, m3)                      # at alpha = m3
    if v <= v3:
        return _cubic_root_in(-3.0 * m12, 3.0 * (m1 * m1 + m2 * m2), six * v - (m1 ** 3 + m2 ** 3), m2, m3)
    # -2 alpha^3 + 3 alpha^2 - 3 (m1^2 + m2^2 + m3^2) alpha + (m1^3 + m2^3 + m3^3) - 6 m1 m2 m3 v = 0
    sq = m1 * m1 + m2 * m2 + m3 * m3
    cu = m1 ** 3 + m2 ** 3 + m3 ** 3
    return _cubic_root_in(-1.5, 1.5 * sq, 0.5 * (six * v - cu), m3, 0.5)


@njit(cache=True, error_model="numpy")
def plane_constant(mx, my, mz, c):
    """The ``alpha`` with ``cut_volume(mx, my, mz, alpha) == c``: Scardovelli & Zaleski 2000's inverse in 3D.

    ``c`` is clamped to [0, 1]. The components are reflected to be >= 0 and scaled to sum 1, the
    piece of the volume function holding ``min(c, 1 - c)`` found by its end values, and ``alpha``
    taken from the piece's closed form; then scaled and shifted back.
    """
    c = unit_clamp(c)
    ax, shift = reflect_shift(mx, 0.0)
    ay, shift = reflect_shift(my, shift)
    az, shift = reflect_shift(mz, shift)
    s = ax + ay + az
    if s <= 0.0:
        return shift
    m1, m2, m3 = _sort3(ax / s, ay / s, az / s)
    if c <= 0.5:
        a = _alpha_lower_half(m1, m2, m3, c)
    else:
        a = 1.0 - _alpha_lower_half(m1, m2, m3, 1.0 - c)
    return a * s + shift


@njit(cache=True, error_model="numpy")
def slab_fraction(m_along, m_b, m_c, alpha, x0, x1):
    """Fluid volume in the slab ``x0 <= x <= x1`` of the unit cube (``x`` the coordinate along
    ``m_along``), as a fraction of the cube.

    With ``x = x0 + w s`` (``w = x1 - x0``) the slab maps onto the unit cube and the plane becomes
    ``(m_along w) s + m_b y + m_c z = alpha - m_along x0``, so the volume is
    ``w * cut_volume(m_along w, m_b, m_c, alpha - m_along x0)``: the volume under a plane in a cuboid.
    """
    w = x1 - x0
    if w <= 0.0:
        return 0.0
    return w * cut_volume(m_along * w, m_b, m_c, alpha - m_along * x0)


# ----------------------------------------------------------------------------
# Plain numpy references, for the tests.

_VERTICES = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)


def cut_volume_ref(mx, my, mz, alpha):
    """numpy reference of :func:`cut_volume` (broadcasts), from the vertex sum (Scardovelli & Zaleski
    2000, eq. 2.3): with all components > 0, ``V = sum_v (-1)^|v| max(alpha - m . v, 0)^3 / (6 m1 m2 m3)``
    over the cube's vertices ``v``. A component below 1e-6 of the sum is raised to it (the volume
    is continuous in ``m``; the references are compared away from that edge); the result is clipped
    to [0, 1]."""
    mx, my, mz, alpha = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (mx, my, mz, alpha)))
    a = alpha - np.minimum(mx, 0.0) - np.minimum(my, 0.0) - np.minimum(mz, 0.0)
    m = np.stack([np.abs(mx), np.abs(my), np.abs(mz)], axis=-1)
    s = m.sum(axis=-1, keepdims=True)
    s = np.where(s > 0, s, 1.0)
    m = np.maximum(m / s, 1e-6)
    a = a / s[..., 0]
    total = np.zeros(a.shape)
    for v in _VERTICES:
        sign = (-1.0) ** v.sum()
        total += sign * np.maximum(a - m @ v, 0.0) ** 3
    out = total / (6.0 * m.prod(axis=-1))
    return np.clip(np.where(a <= 0, 0.0, np.where(a >= m.sum(axis=-1), 1.0, out)), 0.0, 1.0)


def plane_constant_ref(mx, my, mz, c, iterations=200):
    """numpy reference of :func:`plane_constant` (broadcasts): bisection on :func:`cut_volume_ref`."""
    mx, my, mz, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (mx, my, mz, c)))
    c = np.clip(c, 0.0, 1.0)
    lo = np.minimum(mx, 0.0) + np.minimum(my, 0.0) + np.minimum(mz, 0.0)
    hi = np.maximum(mx, 0.0) + np.maximum(my, 0.0) + np.maximum(mz, 0.0)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        below = cut_volume_ref(mx, my, mz, mid) < c
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def slab_fraction_ref(m_along, m_b, m_c, alpha, x0, x1):
    """numpy reference of :func:`slab_fraction` (broadcasts)."""
    m_along, m_b, m_c, alpha, x0, x1 = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (m_along, m_b, m_c, alpha, x0, x1)))
    w = x1 - x0
    return np.where(w <= 0.0, 0.0, w * cut_volume_ref(m_along * w, m_b, m_c, alpha - m_along * x0))
