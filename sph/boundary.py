"""Rigid walls: their geometry, the paper's repulsive and image particles, and the wall-crossing check.

Li et al. 2011 sec. 1.5 uses two kinds of virtual particles together:

* boundary particles on the wall exert the Lennard-Jones repulsion of Monaghan 1994
  (:func:`sph.terms.lennard_jones`);
* each fluid particle within kappa h (kappa = 2, the kernel support) of a wall gets a mirror
  image across it with the same density, pressure and smoothing length and "an equal but
  opposite velocity" (paper, sec. 1.5; Libersky et al. 1993, J. Comput. Phys. 109:67);
  ``image_velocity='mirror'`` reflects only the normal component (free slip).  Near a corner
  of two perpendicular walls a doubly reflected image is added as well.

Walls are axis-aligned segments ``Wall(axis, pos, lo, hi, side)``: axis 0 is the line y = pos for
lo <= x <= hi with the fluid on the side ``side`` (+1: y > pos), axis 1 the line x = pos.  An end
may be infinite (a floor without edges, a tank's side wall without a top): its particles are laid
where the fluid is, on a lattice through ``anchor``.
"""
from dataclasses import dataclass
import math

import numpy as np
from numba import njit


@dataclass(frozen=True)
class Wall:
    axis: int       # 0: horizontal line y = pos; 1: vertical line x = pos
    pos: float
    lo: float       # extent along the wall (may be -inf / inf)
    hi: float
    side: int = 1   # fluid on the + side (+1) or - side (-1)
    anchor: float = math.nan   # a lattice point of its particles (default: a finite end, else 0)

    def normal_coord(self, x, y):
        return y if self.axis == 0 else x

    def tangent_coord(self, x, y):
        return x if self.axis == 0 else y

    @property
    def origin(self):
        if not math.isnan(self.anchor):
            return self.anchor
        return self.lo if math.isfinite(self.lo) else (self.hi if math.isfinite(self.hi) else 0.0)

    def lattice(self, spacing, shift, t_lo, t_hi):
        """The tangential coordinates ``origin + (k + shift) spacing`` within [t_lo, t_hi]."""
        k0 = math.ceil((t_lo - self.origin) / spacing - shift - 1e-9)
        k1 = math.floor((t_hi - self.origin) / spacing - shift + 1e-9)
        return self.origin + (np.arange(k0, k1 + 1) + shift) * spacing


def reach_ranges(walls, x, y, reach):
    """Per wall, the tangential range ``(lo, hi)`` of the fluid within ``reach`` of its line,
    widened by ``reach``, or None where no fluid is that near."""
    out = []
    for w in walls:
        d = np.abs(w.normal_coord(x, y) - w.pos)
        t = w.tangent_coord(x, y)[d < reach]
        out.append(None if t.size == 0 else (t.min() - reach, t.max() + reach))
    return out


def wall_particles(walls, spacing, ranges=None):
    """Positions of the Lennard-Jones boundary particles (both ends of a finite wall included,
    corners once), over each wall's extent or over ``ranges`` (:func:`reach_ranges`)."""
    xs, ys = [], []
    for k, w in enumerate(walls):
        rng = (w.lo, w.hi) if ranges is None else ranges[k]
        if rng is None:
            continue
        t = w.lattice(spacing, 0.0, max(w.lo, rng[0]), min(w.hi, rng[1]))
        s = np.full(t.size, w.pos)
        xs.append(t if w.axis == 0 else s)
        ys.append(s if w.axis == 0 else t)
    if not xs:
        return np.zeros(0), np.zeros(0)
    x, y = np.concatenate(xs), np.concatenate(ys)
    # a corner shared by two walls once (compared rounded, kept exact)
    _, keep = np.unique(np.round(np.column_stack([x, y]), 12), axis=0, return_index=True)
    keep = np.sort(keep)
    return x[keep].copy(), y[keep].copy()


def wall_arrays(walls):
    """The walls as five float arrays (axis, pos, lo, hi, side) for the numba kernels."""
    return tuple(np.array([getattr(w, k) for w in walls], float) for k in ("axis", "pos", "lo", "hi", "side"))


@njit(cache=True, inline="always")
def _qualifies(axis, pos, lo, hi, side, x, y, reach, margin):
    """Whether a point is within ``reach`` in front of a wall and within its extent (Li et al. 2011
    sec. 1.5: the fluid particles that get an image), every bound widened by ``margin``."""
    nrm = y if axis == 0 else x
    t = x if axis == 0 else y
    d = side * (nrm - pos)
    return d >= -margin and d < reach + margin and t >= lo - margin and t <= hi + margin


@njit(cache=True)
def potential_images(wa_axis, wa_pos, wa_lo, wa_hi, wa_side, x, y, reach, margin):
    """The images that could qualify while no particle moves more than ``margin``: ``(src, wa,
    wb)``, the fluid particle, the wall, and the second wall of a corner image (or -1)."""
    nw = wa_axis.shape[0]
    n = x.shape[0]
    q = np.zeros((nw, n), np.bool_)
    src, wa, wb = [], [], []
    for k in range(nw):
        for i in range(n):
            q[k, i] = _qualifies(wa_axis[k], wa_pos[k], wa_lo[k], wa_hi[k], wa_side[k], x[i], y[i], reach, margin)
            if q[k, i]:
                src.append(i)
                wa.append(k)
                wb.append(-1)
    for a in range(nw):
        for b in range(a + 1, nw):
            if wa_axis[a] != wa_axis[b]:
                hw, vw = (a, b) if wa_axis[a] == 0 else (b, a)
                for i in range(n):
                    if q[hw, i] and q[vw, i]:
                        src.append(i)
                        wa.append(hw)
                        wb.append(vw)
    return np.array(src, np.int64), np.array(wa, np.int64), np.array(wb, np.int64)


@njit(cache=True)
def fill_images(S, off, src, wa, wb, w_axis, w_pos, w_lo, w_hi, w_side, reach, mirror,
                x, y, u, v, rho, p, dp, m):
    """Records of the potential images at rows ``off + k``: image k of fluid ``src[k]`` through
    wall ``wa[k]``, or through the corner of walls ``wa[k]`` (horizontal) and ``wb[k]``; it takes
    part (kind image) where the fluid particle qualifies now, else it is inactive.  ``mirror``:
    free-slip velocity.  Returns the number of active images."""
    na = 0
    for k in range(src.shape[0]):
        s, a, b = src[k], wa[k], wb[k]
        xk, yk = x[s], y[s]
        ok = _qualifies(w_axis[a], w_pos[a], w_lo[a], w_hi[a], w_side[a], xk, yk, reach, 0.0)
        if b >= 0:
            ok = ok and _qualifies(w_axis[b], w_pos[b], w_lo[b], w_hi[b], w_side[b], xk, yk, reach, 0.0)
            xi, yi, ui, vi = 2.0 * w_pos[b] - xk, 2.0 * w_pos[a] - yk, -u[s], -v[s]
        elif w_axis[a] == 0:
            xi, yi, ui, vi = xk, 2.0 * w_pos[a] - yk, u[s] if mirror else -u[s], -v[s]
        else:
            xi, yi, ui, vi = 2.0 * w_pos[a] - xk, yk, -u[s], v[s] if mirror else -v[s]
        set_record(S, off + k, xi, yi, ui, vi, rho[s], p[s], dp[s], m[s], 1.0 if ok else 5.0)
        na += ok
    return na


@njit(cache=True, inline="always")
def set_record(S, i, x, y, u, v, rho, p, dp, m, kind):
    """One particle record (columns of :mod:`sph.rates`)."""
    S[i, 0] = x
    S[i, 1] = y
    S[i, 2] = u
    S[i, 3] = v
    S[i, 4] = rho
    S[i, 5] = p
    S[i, 6] = m
    S[i, 7] = p / (rho * rho)
    S[i, 8] = dp / (rho * rho)
    S[i, 9] = m / rho
    S[i, 10] = kind
    S[i, 11] = 1.0 / rho


def behind_walls(walls, x, y):
    """Mask of the fluid particles on the far side of a wall line within the wall's extent."""
    bad = np.zeros(np.shape(x), bool)
    for w in walls:
        t = w.tangent_coord(x, y)
        bad |= (w.side * (w.normal_coord(x, y) - w.pos) < 0.0) & (t >= w.lo) & (t <= w.hi)
    return bad


@njit(cache=True)
def reflect(w_axis, w_pos, w_lo, w_hi, w_side, x, y, u, v, m, g):
    """Put fluid particles that crossed a wall line back on the fluid side, in place; returns
    ``(how many, the potential energy m g dy it added)``.

    A safeguard of the Adami et al. 2012 wall (and of a wall of images alone), whose pressure
    does not stop every thin, fast jet particle that grazes the wall: the position is mirrored
    across the wall line and the normal velocity pointed back into the fluid (an elastic
    reflection: the kinetic energy is unchanged, the potential energy changes by the mirrored
    distance, which the run books).  The run counts the reflections (``n_wall_reflections``).
    """
    n = 0
    de = 0.0
    for k in range(w_axis.shape[0]):
        for i in range(x.shape[0]):
            nrm = y[i] if w_axis[k] == 0 else x[i]
            t = x[i] if w_axis[k] == 0 else y[i]
            if w_side[k] * (nrm - w_pos[k]) < 0.0 and t >= w_lo[k] and t <= w_hi[k]:
                n += 1
                if w_axis[k] == 0:
                    de += m[i] * g * (2.0 * (w_pos[k] - y[i]))
                    y[i] = 2.0 * w_pos[k] - y[i]
                    v[i] = w_side[k] * abs(v[i])
                else:
                    x[i] = 2.0 * w_pos[k] - x[i]
                    u[i] = w_side[k] * abs(u[i])
    return n, de
