"""Rudman's FCT-VOF (Rudman 1997, Int. J. Numer. Meth. Fluids 24:671), on the split driver.

Each 1D sweep is one flux-corrected transport step (Zalesak 1979, J. Comput.
Phys. 31:335: the two fluxes, the antidiffusive flux and the limiter) with face fluxes in cell units:

* low order: donor cell, ``FL = a C_donor`` (``a = u dt / dx`` on the face);
* high order: downwind, ``FH = a C_acceptor`` (Rudman's choice: compressive,
  unstable on its own, made bounded by the limiter);
* antidiffusive flux ``A = FH - FL``;
* transported-diffused solution, with the Weymouth & Yue 2010 divergence term
  of the driver: ``CL = C + FL[-] - FL[+] - cc (a[-] - a[+])``;
* bounds ``Cmax, Cmin`` from the neighbourhood: the max/min of ``C`` and
  ``CL`` over the cell and its two neighbours along the sweep (``bounds=sweep``,
  the 1D form of Zalesak's bounds) or over its 3x3 block (``bounds=box``),
  then held inside [0, 1];
* Zalesak's limiter: ``P+`` (``P-``) the sum of antidiffusive fluxes into
  (out of) a cell, ``Q+ = Cmax - CL``, ``Q- = CL - Cmin``,
  ``R+- = min(1, Q+- / P+-)`` (0 where ``P = 0``), and on each face
  ``k = min(R+ (acceptor), R- (donor))`` of the flux's direction;
* ``C = CL - (k A)[+] + (k A)[-]``.

The faces on the domain edge carry no antidiffusive flux (the outside is empty).

Deviation from the paper: Rudman's own split update treats the dilatation term
differently; here every VOF tracker shares Weymouth & Yue's, so that ``sum C``
is conserved to round-off (see :mod:`trackers.vof.split`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..base import Parameter
from ..registry import register
from .active import pure_value, pure_value_ref, run_bounds
from .split import MODE, SplitVOF
from .sweep import U, along, face_base, sweep_geometry

BOUNDS = ("sweep", "box")


@njit(cache=True, inline="always")
def _fluxes(ai, cm, cp):
    """(donor-cell flux, antidiffusive flux) on a face between cells ``cm`` (below) and ``cp`` (above)."""
    if ai > 0.0:
        fl = ai * cm
        fa = ai * cp - fl
    else:
        fl = ai * cp
        fa = ai * cm - fl
    return fl, fa


@njit(cache=True, inline="always")
def _ratio(cl, hi, lo, am, ap):
    """Zalesak's (R+, R-) of one cell from its bounds and its two face antidiffusive fluxes."""
    hi = min(hi, 1.0)
    lo = max(lo, 0.0)
    pin = max(am, 0.0) - min(ap, 0.0)
    pout = max(ap, 0.0) - min(am, 0.0)
    rp = min(1.0, max(hi - cl, 0.0) / pin) if pin > 0.0 else 0.0
    rm = min(1.0, max(cl - lo, 0.0) / pout) if pout > 0.0 else 0.0
    return rp, rm


@njit(cache=True, inline="always")
def _widen(hi, lo, cv, clv):
    """Zalesak's bounds widened by one neighbour's ``C`` and ``CL``."""
    return max(hi, max(cv, clv)), min(lo, min(cv, clv))


@njit(cache=True, error_model="numpy")
def fct_sweep(field, courant, dilatation, axis, lo, hi, count, ring, prm, work):
    """One FCT-VOF sweep in place along ``axis`` (any axis, any dimension: trackers/vof/sweep.py's
    layout; the :attr:`SplitVOF.kernel` of ``fct``, ``prm[0]`` = 1 for the box bounds); returns the
    volume (cell units) that left through the grid's edges.

    Row by row, each stage on the cells (or their lower faces) that the next one reads, ``lag``
    rows behind the one before it, in a ring of rows: at row step ``r``, the fluxes ``FL``, ``A``
    on the lower faces of row ``r`` (active level 4), the low-order ``CL`` of row ``r - roff``
    (level 3), Zalesak's ``R+-`` and the limited fluxes ``k A`` of row ``r - roff - breach``
    (level 2), and the final ``C = CL + (k A)[-] - (k A)[+]`` of row ``r - lag`` (level 1), where
    ``roff`` rows separate a cell from its upper neighbour along ``axis`` and the bounds reach
    ``breach`` rows (along the sweep: ``roff``; the 3x3 box: 1). ``lag`` is the first row step at
    which no stage still reads the row's ``C``. With every level the whole grid this is the
    full-grid sweep, streaming memory along rows for every axis.
    """
    c, a, cc, nx, rows, cs, fup, roff, na, reach, last = sweep_geometry(field, courant, dilatation, axis)
    box = prm[0] != 0.0
    breach = reach if box else roff
    l_cl = roff
    l_r = roff + breach
    lag = max(2 * breach + roff, breach + 2 * roff)
    depth = lag + 2
    w = nx + 2
    size = (depth + 1) * w
    fl = ring[:size]
    an = ring[size:2 * size]
    cl = ring[2 * size:3 * size]
    rp = ring[3 * size:4 * size]
    rm = ring[4 * size:5 * size]
    kf = ring[5 * size:6 * size]
    zero = depth * w + 1                    # zero antidiffusive and limited fluxes: beyond the grid's edges
    for q in range(zero - 1, zero + nx + 1):
        an[q] = 0.0
        kf[q] = 0.0
    if last:                                # faces 0 and nx of every row carry no limited flux
        for q in range(depth):
            kf[q * w + 1] = 0.0
            kf[q * w + nx + 1] = 0.0
    edge = 0.0
    for step in range(rows + lag):
        # 1. FL = a C_donor, A = a C_acceptor - FL on the lower faces of row r (C of pure cells 0 or 1).
        r = step
        if r < rows:
            sl = (r % depth) * w + 1
            fb = face_base(r, nx, last, roff, na)
            bottom = False if last else along(r, roff, na) == 0
            for k in range(count[4, r]):
                s, e = run_bounds(lo, hi, 4, r, k)
                if bottom or (last and s == 0):     # the grid's lower edge: nothing flows in, A = 0
                    for i in range(s, e if bottom else 1):
                        fl[sl + i] = min(a[fb + i], 0.0) * pure_value(c[r * nx + i])
                        an[sl + i] = 0.0
                    if bottom:
                        continue
                cb = r * nx
                for i in range(max(s, 1) if last else s, e):
                    fl[U(sl + i)], an[U(sl + i)] = _fluxes(a[U(fb + i)], pure_value(c[U(cb + i - cs)]),
                                                         pure_value(c[U(cb + i)]))
                if last and e == nx:                # the upper edge along x: the face beyond cell nx - 1
                    fl[sl + nx] = max(a[fb + nx], 0.0) * pure_value(c[r * nx + nx - 1])
                    an[sl + nx] = 0.0
        # 2. CL = C + (FL[-] - FL[+]) - cc (a[-] - a[+]), and what leaves through the grid's edges.
        r = step - l_cl
        if 0 <= r < rows:
            sl = (r % depth) * w + 1
            cb = r * nx
            fb = face_base(r, nx, last, roff, na)
            m = 0 if last else along(r, roff, na)
            up = sl + 1 if last else ((r + roff) % depth) * w + 1
            top = not last and m == na - 1
            out = 0.0
            for k in range(count[3, r]):
                s, e = run_bounds(lo, hi, 3, r, k)
                if top:                     # the grid's upper edge: FL[+] = a+ C, nothing beyond
                    for i in range(s, e):
                        fhi = max(a[U(fb + fup + i)], 0.0) * pure_value(c[U(cb + i)])
                        cl[U(sl + i)] = c[U(cb + i)] + ((fl[U(sl + i)] - fhi)
                                                        - cc[U(cb + i)] * (a[U(fb + i)] - a[U(fb + fup + i)]))
                        out += fhi
                else:
                    # Differences first, so that a full cell among full ones gets an exact zero.
                    for i in range(s, e):
                        cl[U(sl + i)] = c[U(cb + i)] + ((fl[U(sl + i)] - fl[U(up + i)])
                                                        - cc[U(cb + i)] * (a[U(fb + i)] - a[U(fb + fup + i)]))
                if (not last and m == 0) or (last and s == 0):
                    for i in range(s, e if not last else s + 1):
                        out -= fl[sl + i]
                if last and e == nx:
                    out += fl[sl + nx]
            edge += out
        # 3. Zalesak's R+- from the bounds (over the neighbours along the sweep, or the 3x3 box), and
        # 4. the limited antidiffusive flux k A on the lower faces of the same row.
        r = step - l_r
        if 0 <= r < rows:
            sl = (r % depth) * w + 1
            cb = r * nx
            m = 0 if last else along(r, roff, na)
            dn = sl - 1 if last else ((r - roff) % depth) * w + 1
            up = sl + 1 if last else ((r + roff) % depth) * w + 1
            anti_up = up if last or m < na - 1 else zero
            inner = last or 0 < m < na - 1  # both neighbours along the sweep inside the grid (but at x's ends)
            for k in range(count[2, r]):
                s, e = run_bounds(lo, hi, 2, r, k)
                if box:
                    for i in range(s, e):
                        hv, lv = _box_bounds(c, cl, r, i, nx, rows, sl, ((r - 1) % depth) * w + 1,
                                             ((r + 1) % depth) * w + 1)
                        rp[sl + i], rm[sl + i] = _ratio(cl[sl + i], hv, lv, an[sl + i], an[anti_up + i])
                else:
                    if inner:               # both neighbours along the sweep inside the grid: no tests
                        for i in range(max(s, 1) if last else s, min(e, nx - 1) if last else e):
                            p = cb + i
                            hv = max(c[U(p)], cl[U(sl + i)])
                            lv = min(c[U(p)], cl[U(sl + i)])
                            hv, lv = _widen(hv, lv, c[U(p - cs)], cl[U(dn + i)])
                            hv, lv = _widen(hv, lv, c[U(p + cs)], cl[U(up + i)])
                            rp[U(sl + i)], rm[U(sl + i)] = _ratio(cl[U(sl + i)], hv, lv, an[U(sl + i)],
                                                                  an[U(anti_up + i)])
                    # The cells next to the grid's edges along the sweep (outside counts as empty).
                    if not inner:
                        for i in range(s, e):
                            _edge_ratio(c, cl, an, rp, rm, cb + i, cs, sl + i, dn + i, up + i, anti_up + i,
                                        m > 0, m < na - 1)
                    elif last:
                        if s == 0:
                            _edge_ratio(c, cl, an, rp, rm, cb, cs, sl, dn, up, anti_up, False, nx > 1)
                        if e == nx and nx > 1:
                            i = nx - 1
                            _edge_ratio(c, cl, an, rp, rm, cb + i, cs, sl + i, dn + i, up + i, anti_up + i,
                                        True, False)
                if not last and m == 0:             # the grid's lower edge carries no limited flux
                    for i in range(s, e):
                        kf[U(sl + i)] = 0.0
                    continue
                for i in range(max(s, 1) if last else s, e):
                    av = an[U(sl + i)]
                    rpu = rp[U(sl + i)]
                    rmu = rm[U(sl + i)]
                    rpd = rp[U(dn + i)]
                    rmd = rm[U(dn + i)]
                    kf[U(sl + i)] = (min(rpu, rmd) if av >= 0.0 else min(rpd, rmu)) * av
        # 5. C = CL + (k A)[-] - (k A)[+] on level 1: no stage reads this row's C any more.
        r = step - lag
        if r >= 0:
            sl = (r % depth) * w + 1
            up = sl + 1 if last else (((r + roff) % depth) * w + 1 if along(r, roff, na) < na - 1 else zero)
            cb = r * nx
            for k in range(count[1, r]):
                s, e = run_bounds(lo, hi, 1, r, k)
                for i in range(s, e):
                    c[U(cb + i)] = cl[U(sl + i)] + kf[U(sl + i)] - kf[U(up + i)]
    return edge


@njit(cache=True, inline="always")
def _edge_ratio(c, cl, an, rp, rm, p, cs, q, qd, qu, qa, has_lower, has_upper):
    """Zalesak's ``R+-`` of the cell ``p`` (ring position ``q``) next to a grid edge along the sweep:
    the bounds over the neighbours that exist, the outside counting as empty."""
    hv = max(c[p], cl[q])
    lv = min(c[p], cl[q])
    if has_lower:
        hv, lv = _widen(hv, lv, c[p - cs], cl[qd])
    else:
        lv = min(lv, 0.0)
    if has_upper:
        hv, lv = _widen(hv, lv, c[p + cs], cl[qu])
    else:
        lv = min(lv, 0.0)
    rp[q], rm[q] = _ratio(cl[q], hv, lv, an[q], an[qa])


@njit(cache=True, inline="always")
def _box_bounds(c, cl, j, i, nx, ny, sl, dn, up):
    """Zalesak's (Cmax, Cmin) of cell (j, i) over its 3x3 box (2D; outside the grid counts as empty),
    before holding them in [0, 1]; ``CL`` of rows ``j - 1``, ``j``, ``j + 1`` at ring rows ``dn``,
    ``sl``, ``up``."""
    p = j * nx + i
    hv = max(c[p], cl[sl + i])
    lv = min(c[p], cl[sl + i])
    for dj in range(-1, 2):
        jj = j + dj
        row = dn if dj < 0 else (sl if dj == 0 else up)
        for di in range(-1, 2):
            ii = i + di
            if jj < 0 or jj >= ny or ii < 0 or ii >= nx:
                lv = min(lv, 0.0)
            else:
                hv, lv = _widen(hv, lv, c[jj * nx + ii], cl[row + ii])
    return hv, lv


# ----------------------------------------------------------------------------
# numpy reference (x sweep; the y sweep is the transpose)

def fct_sweep_ref(c, a, cc, axis, box=False):
    """Plain numpy FCT-VOF sweep; returns the new field."""
    c = np.asarray(c, dtype=float)
    a = np.asarray(a, dtype=float)
    cc = np.asarray(cc, dtype=float)
    if axis == 0:
        return _fct_ref_x(c.T, a.T, cc.T, box).T
    return _fct_ref_x(c, a, cc, box)


def _fct_ref_x(c, a, cc, box):
    ny, nx = c.shape
    cp = np.pad(pure_value_ref(c), ((0, 0), (1, 1)))
    left, right = cp[:, :-1], cp[:, 1:]              # the cells either side of each x face
    fl = np.where(a > 0, a * left, a * right)
    fh = np.where(a > 0, a * right, a * left)
    anti = fh - fl
    anti[:, 0] = anti[:, -1] = 0.0
    cl = c + ((fl[:, :-1] - fl[:, 1:]) - cc * (a[:, :-1] - a[:, 1:]))

    def neighbourhood(f, op):
        p = np.pad(f, 1)
        offs = [(q, r) for q in range(3) for r in range(3)] if box else [(1, 0), (1, 1), (1, 2)]
        return op.reduce([p[q:q + ny, r:r + nx] for q, r in offs])

    hi = np.minimum(np.maximum(neighbourhood(c, np.maximum), neighbourhood(cl, np.maximum)), 1.0)
    lo = np.maximum(np.minimum(neighbourhood(c, np.minimum), neighbourhood(cl, np.minimum)), 0.0)
    am, ap = anti[:, :-1], anti[:, 1:]
    pin = np.maximum(am, 0) - np.minimum(ap, 0)
    pout = np.maximum(ap, 0) - np.minimum(am, 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        rp = np.where(pin > 0, np.minimum(1.0, np.maximum(hi - cl, 0) / pin), 0.0)
        rm = np.where(pout > 0, np.minimum(1.0, np.maximum(cl - lo, 0) / pout), 0.0)
    rpp = np.pad(rp, ((0, 0), (1, 1)))
    rmp = np.pad(rm, ((0, 0), (1, 1)))
    k = np.where(anti >= 0, np.minimum(rpp[:, 1:], rmp[:, :-1]), np.minimum(rpp[:, :-1], rmp[:, 1:]))
    f = k * anti
    return cl + f[:, :-1] - f[:, 1:]


@register
class FCT(SplitVOF):
    """Rudman 1997 FCT-VOF: donor-cell plus Zalesak-limited downwind flux, split sweeps."""

    name = "fct"
    description = "Rudman 1997 FCT-VOF: donor cell + Zalesak-limited downwind flux, split WY 2010"
    #: The sweep is written once for any number of axes; in 3D with the split form's bounds only.
    dims = (2, 3)
    cfl_limit = 0.5
    #: The limiter reads two cells further than a donor flux does, and its face fluxes come from the
    #: lower faces of one level further out (trackers/vof/active.py).
    active_levels = 4
    #: The Courant numbers its sweeps read lie on the faces of level-3 cells (the fluxes and the
    #: low-order solution).
    courant_level = 3
    parameters = {
        "bounds": Parameter("sweep", "neighbourhood of the FCT bounds: sweep (1D, the split form) or box (3x3)",
                            str, choices=BOUNDS),
        "mode": MODE,
    }
    kernel = staticmethod(fct_sweep)
    kernel_3d = staticmethod(fct_sweep)

    def __init__(self, grid, **params):
        super().__init__(grid, **params)
        if grid.dims == 3 and self.params["bounds"] == "box":
            raise ValueError("fct: bounds=box is the 3x3 box of a 2D grid; on a 3D grid use bounds=sweep")

    def kernel_parameters(self):
        return np.array([float(self.params["bounds"] == "box")])


class FCTReference(FCT):
    """FCT-VOF through the plain numpy sweep (:func:`fct_sweep_ref`); not registered.

    For the numba-against-numpy ratio of ``trackbench bench --numpy``; it does not count edge outflow.
    """

    name = "fct-reference"
    parameters = {"mode": Parameter("full", "full only: the numpy sweep updates every cell", str, choices=("full",))}

    def sweep(self, c, courant, cc, axis):
        c[...] = fct_sweep_ref(c, courant, cc, axis, self.params["bounds"] == "box")


FCT.reference_class = FCTReference
