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
from .active import edge_outflow, whole_grid_levels
from .split import MODE, SplitVOF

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
def _face(c, a, axis, j, i):
    """(donor-cell flux, antidiffusive flux) on face (j, i) of a sweep along ``axis``; none on the grid's edges.

    """
    ny, nx = c.shape
    ai = a[j, i]
    k = i if axis == 1 else j
    last = nx if axis == 1 else ny
    dj = 1 - axis
    di = axis
    if k == 0:
        fl = min(ai, 0.0) * c[j, i]
        fa = 0.0
    elif k == last:
        fl = max(ai, 0.0) * c[j - dj, i - di]
        fa = 0.0
    else:
        fl, fa = _fluxes(ai, c[j - dj, i - di], c[j, i])
    return fl, fa


@njit(cache=True, inline="always")
def _bounds_box(c, cl, j, i):
    """Zalesak's (Cmax, Cmin) of cell (j, i) over its 3x3 box, before holding them in [0, 1]
    (outside the grid counts as empty)."""
    ny, nx = c.shape
    hi = max(c[j, i], cl[j, i])
    lo = min(c[j, i], cl[j, i])
    for dj in range(-1, 2):
        for di in range(-1, 2):
            jj = j + dj
            ii = i + di
            if jj < 0 or jj >= ny or ii < 0 or ii >= nx:
                lo = min(lo, 0.0)
            else:
                hi = max(hi, max(c[jj, ii], cl[jj, ii]))
                lo = min(lo, min(c[jj, ii], cl[jj, ii]))
    return hi, lo


@njit(cache=True, inline="always")
def _bounds_line(c, cl, axis, j, i):
    """Zalesak's (Cmax, Cmin) of cell (j, i) over its two neighbours along the sweep (the split
    form), before holding them in [0, 1]: the same expressions as the fused line kernels."""
    ny, nx = c.shape
    hi = max(c[j, i], cl[j, i])
    lo = min(c[j, i], cl[j, i])
    dj = 1 - axis
    di = axis
    pos = i if axis == 1 else j
    last = (nx if axis == 1 else ny) - 1
    if pos > 0:
        hi = max(hi, max(c[j - dj, i - di], cl[j - dj, i - di]))
        lo = min(lo, min(c[j - dj, i - di], cl[j - dj, i - di]))
    else:
        lo = min(lo, 0.0)
    if pos < last:
        hi = max(hi, max(c[j + dj, i + di], cl[j + dj, i + di]))
        lo = min(lo, min(c[j + dj, i + di], cl[j + dj, i + di]))
    else:
        lo = min(lo, 0.0)
    return hi, lo


@njit(cache=True)
def fct_sweep_on(c, a, cc, axis, box, fl, anti, cl, rp, rm, k, lo, hi, count):
    """One FCT-VOF sweep in place on active levels 1-3 (trackers/vof/active.py); returns the edge outflow.

    Stage by stage, each on the cells (or their faces) that the next one reads:
    fluxes on the faces of level 3, the low-order ``cl`` on level 3, ``R+-`` on
    level 2, the limited fluxes on the faces of level 1, the update of level 1.
    ``fl``, ``anti``, ``k`` are shaped like ``a``; ``cl``, ``rp``, ``rm`` like ``c``.
    With every level the whole grid it is the three-pass full-grid sweep.
    """
    ny, nx = c.shape
    dj = 1 - axis
    di = axis
    for j in range(ny):
        for q in range(count[3, j]):
            s = lo[3, j, q]
            e = hi[3, j, q]
            if axis == 1:
                for i in range(s, e + 1):
                    fl[j, i], anti[j, i] = _face(c, a, 1, j, i)
            else:
                for i in range(s, e):
                    fl[j, i], anti[j, i] = _face(c, a, 0, j, i)
                    fl[j + 1, i], anti[j + 1, i] = _face(c, a, 0, j + 1, i)
    for j in range(ny):
        for q in range(count[3, j]):
            for i in range(lo[3, j, q], hi[3, j, q]):
                cl[j, i] = c[j, i] + ((fl[j, i] - fl[j + dj, i + di]) - cc[j, i] * (a[j, i] - a[j + dj, i + di]))
    # Two loops rather than a test of ``box`` per cell: the test in the loop cost 5x here
    # (0.33 against 1.68 ms at 256^2).
    for j in range(ny):
        for q in range(count[2, j]):
            if box:
                for i in range(lo[2, j, q], hi[2, j, q]):
                    up, dn = _bounds_box(c, cl, j, i)
                    rp[j, i], rm[j, i] = _ratio(cl[j, i], up, dn, anti[j, i], anti[j + dj, i + di])
            else:
                for i in range(lo[2, j, q], hi[2, j, q]):
                    up, dn = _bounds_line(c, cl, axis, j, i)
                    rp[j, i], rm[j, i] = _ratio(cl[j, i], up, dn, anti[j, i], anti[j + dj, i + di])
    for j in range(ny):
        for q in range(count[1, j]):
            s = lo[1, j, q]
            e = hi[1, j, q]
            for f in range(2):
                if axis == 1 and f == 1:
                    break
                jf = j + f
                for i in range(s, e + axis):
                    if (axis == 1 and (i == 0 or i == nx)) or (axis == 0 and (jf == 0 or jf == ny)):
                        k[jf, i] = 0.0
                        continue
                    av = anti[jf, i]
                    if av >= 0.0:
                        k[jf, i] = min(rp[jf, i], rm[jf - dj, i - di]) * av
                    else:
                        k[jf, i] = min(rp[jf - dj, i - di], rm[jf, i]) * av
    edge = 0.0
    for j in range(ny):
        for q in range(count[1, j]):
            s = lo[1, j, q]
            e = hi[1, j, q]
            for i in range(s, e):
                c[j, i] = cl[j, i] + k[j, i] - k[j + dj, i + di]
            edge += edge_outflow(fl, axis, j, s, e, ny, nx)
    return edge


# Kept beside the staged fct_sweep_on: that one on whole-grid levels is bit-identical but 4.0-4.4x slower.
@njit(cache=True)
def fct_sweep_x_line(c, a, cc):
    """Fused FCT-VOF x sweep with bounds along the sweep: one pass over each row, in row buffers."""
    ny, nx = c.shape
    fl = np.empty(nx + 1)
    an = np.empty(nx + 1)
    cl = np.empty(nx)
    rp = np.empty(nx)
    rm = np.empty(nx)
    edge = 0.0
    for j in range(ny):
        fl[0] = min(a[j, 0], 0.0) * c[j, 0]
        an[0] = 0.0
        for i in range(1, nx):
            fl[i], an[i] = _fluxes(a[j, i], c[j, i - 1], c[j, i])
        fl[nx] = max(a[j, nx], 0.0) * c[j, nx - 1]
        an[nx] = 0.0
        edge += fl[nx] - fl[0]
        for i in range(nx):
            # Differences first, so that a full cell among full ones gets an exact zero (trackers/vof/active.py).
            cl[i] = c[j, i] + ((fl[i] - fl[i + 1]) - cc[j, i] * (a[j, i] - a[j, i + 1]))
        for i in range(nx):
            hi = max(c[j, i], cl[i])
            lo = min(c[j, i], cl[i])
            if i > 0:
                hi = max(hi, max(c[j, i - 1], cl[i - 1]))
                lo = min(lo, min(c[j, i - 1], cl[i - 1]))
            else:
                lo = min(lo, 0.0)
            if i < nx - 1:
                hi = max(hi, max(c[j, i + 1], cl[i + 1]))
                lo = min(lo, min(c[j, i + 1], cl[i + 1]))
            else:
                lo = min(lo, 0.0)
            rp[i], rm[i] = _ratio(cl[i], hi, lo, an[i], an[i + 1])
        fprev = 0.0
        for i in range(1, nx + 1):
            f = 0.0
            if i < nx:
                av = an[i]
                if av >= 0.0:
                    f = min(rp[i], rm[i - 1]) * av
                else:
                    f = min(rp[i - 1], rm[i]) * av
            c[j, i - 1] = cl[i - 1] + fprev - f
            fprev = f
    return edge


# Kept beside fct_sweep_x_line: that kernel on a transposed view is bit-identical but 3.8x (256^2)
# to 9.9x (1024^2) slower.
@njit(cache=True)
def fct_sweep_y_line(c, a, cc):
    """Fused FCT-VOF y sweep with bounds along the sweep, pipelined over rows.

    At row step ``j`` it computes the fluxes of face ``j``, the low-order row
    ``j - 1``, the limiter ratios of row ``j - 2``, the limited flux of face
    ``j - 2`` and the final row ``j - 3``; ring buffers of 2-3 rows hold the
    rest, and each row is overwritten only after its last reader.
    """
    ny, nx = c.shape
    FL = np.zeros((2, nx))
    A = np.zeros((3, nx))
    CL = np.zeros((3, nx))
    RP = np.zeros((2, nx))
    RM = np.zeros((2, nx))
    K = np.zeros((2, nx))
    edge = 0.0
    for j in range(ny + 4):
        f1 = j
        if f1 <= ny:
            fl = FL[f1 % 2]
            an = A[f1 % 3]
            if f1 == 0:
                for i in range(nx):
                    fl[i] = min(a[0, i], 0.0) * c[0, i]
                    an[i] = 0.0
                    edge -= fl[i]
            elif f1 == ny:
                for i in range(nx):
                    fl[i] = max(a[ny, i], 0.0) * c[ny - 1, i]
                    an[i] = 0.0
                    edge += fl[i]
            else:
                for i in range(nx):
                    fl[i], an[i] = _fluxes(a[f1, i], c[f1 - 1, i], c[f1, i])
        r = j - 1
        if r >= 0 and r < ny:
            flo = FL[r % 2]
            fhi = FL[(r + 1) % 2]
            clr = CL[r % 3]
            for i in range(nx):
                clr[i] = c[r, i] + ((flo[i] - fhi[i]) - cc[r, i] * (a[r, i] - a[r + 1, i]))
        r = j - 2
        if r >= 0 and r < ny:
            clr = CL[r % 3]
            am = A[r % 3]
            ap = A[(r + 1) % 3]
            rpr = RP[r % 2]
            rmr = RM[r % 2]
            cld = CL[(r + 2) % 3]       # row r - 1 (unused at r = 0)
            clu = CL[(r + 1) % 3]       # row r + 1 (unused at r = ny - 1)
            for i in range(nx):
                hi = max(c[r, i], clr[i])
                lo = min(c[r, i], clr[i])
                if r > 0:
                    hi = max(hi, max(c[r - 1, i], cld[i]))
                    lo = min(lo, min(c[r - 1, i], cld[i]))
                else:
                    lo = min(lo, 0.0)
                if r < ny - 1:
                    hi = max(hi, max(c[r + 1, i], clu[i]))
                    lo = min(lo, min(c[r + 1, i], clu[i]))
                else:
                    lo = min(lo, 0.0)
                rpr[i], rmr[i] = _ratio(clr[i], hi, lo, am[i], ap[i])
        f = j - 2
        if f >= 0 and f <= ny:
            k = K[f % 2]
            if f == 0 or f == ny:
                for i in range(nx):
                    k[i] = 0.0
            else:
                av_row = A[f % 3]
                rp_up = RP[f % 2]
                rm_up = RM[f % 2]
                rp_dn = RP[(f - 1) % 2]
                rm_dn = RM[(f - 1) % 2]
                for i in range(nx):
                    av = av_row[i]
                    if av >= 0.0:
                        k[i] = min(rp_up[i], rm_dn[i]) * av
                    else:
                        k[i] = min(rp_dn[i], rm_up[i]) * av
        r = j - 3
        if r >= 0 and r < ny:
            clr = CL[r % 3]
            klo = K[r % 2]
            khi = K[(r + 1) % 2]
            for i in range(nx):
                c[r, i] = clr[i] + klo[i] - khi[i]
    return edge


def fct_sweep(c, a, cc, axis, box, scratch, act=None):
    """One FCT-VOF sweep in place; returns the volume (cell units) that left through the grid's edges.

    ``scratch``: dict of work arrays, filled on first use; ``act``: the active set
    (trackers/vof/active.py), or None for the whole grid.

    On the whole grid, bounds along the sweep use the fused kernels; the 3x3 box
    bounds and the active set the staged one (:func:`fct_sweep_on`).
    """
    if act is None and not box:
        if axis == 1:
            return fct_sweep_x_line(c, a, cc)
        return fct_sweep_y_line(c, a, cc)
    key = (axis, c.shape)
    if key not in scratch:
        ny, nx = c.shape
        if "cells" not in scratch:
            scratch["cells"] = (np.zeros(c.shape), np.zeros(c.shape), np.zeros(c.shape))
            # One flat buffer per face quantity, viewed as x faces or y faces.
            scratch["faces"] = tuple(np.zeros((ny + 1) * (nx + 1)) for _ in range(3))
        if act is None and "whole" not in scratch:
            scratch["whole"] = whole_grid_levels(ny, nx, 3)
        scratch[key] = tuple(f[:a.size].reshape(a.shape) for f in scratch["faces"])
    fl, anti, k = scratch[key]
    cl, rp, rm = scratch["cells"]
    lv = act if act is not None else scratch["whole"]
    return fct_sweep_on(c, a, cc, axis, box, fl, anti, cl, rp, rm, k, lv.lo, lv.hi, lv.count)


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
    cp = np.pad(c, ((0, 0), (1, 1)))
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
    cfl_limit = 0.5
    #: The limiter reads two cells further than a donor flux does (trackers/vof/active.py).
    active_levels = 3
    #: Its sweeps on the active set read face Courant numbers on the faces of level 3 only (the fluxes
    #: and the low-order solution): trackers/vof/band_courant.py evaluates no others.
    courant_level = 3
    parameters = {
        "bounds": Parameter("sweep", "neighbourhood of the FCT bounds: sweep (1D, the split form) or box (3x3)",
                            str, choices=BOUNDS),
        "mode": MODE,
    }

    def initialize(self, shape):
        super().initialize(shape)
        self._scratch = {}

    def sweep(self, c, courant, cc, axis):
        edge = fct_sweep(c, courant, cc, axis, self.params["bounds"] == "box", self._scratch, self.active)
        self.outflow_volume += edge * self.grid.cell_area


class FCTReference(FCT):
    """FCT-VOF through the plain numpy sweep (:func:`fct_sweep_ref`); not registered.

    For the numba-against-numpy ratio of ``trackbench bench --numpy``; it does not count edge outflow.
    """

    name = "fct-reference"
    parameters = {"mode": Parameter("full", "full only: the numpy sweep updates every cell", str, choices=("full",))}

    def sweep(self, c, courant, cc, axis):
        c[...] = fct_sweep_ref(c, courant, cc, axis, self.params["bounds"] == "box")


FCT.reference_class = FCTReference
