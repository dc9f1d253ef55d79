"""Youngs' PLIC VOF (Youngs 1982; as used by Rudman 1997), on the shared split driver.

Each 1D sweep (:meth:`trackers.vof.split.SplitVOF.sweep`) does, for every cell
that donates fluid through one of its two faces in the sweep direction:

1. a normal from its 3x3 block (:mod:`trackers.vof.normals`: Youngs 1982 by
   default; MYC or ELVIRA with ``--param normal=myc|elvira``),
2. the exact line constant ``alpha`` by the closed-form inversion of
   Scardovelli & Zaleski 2000 (:func:`trackers.vof.plic.line_constant`),
3. the exact fluid area in the strip of width ``|u| dt / dx`` next to the face
   (:func:`trackers.vof.plic.strip_fraction`): the Eulerian-implicit flux of
   Rider & Kothe 1998 (J. Comput. Phys. 141:112) used in operator-split
   PLIC schemes,

and then the Weymouth & Yue 2010 update of the driver. A pure cell (C = 0 or 1,
to 1e-12) donates ``C |u| dt / dx`` with no reconstruction, which is exact.

The two sweep kernels fuse the flux computation with the update and touch
the grid row by row (``c[j, :]`` is contiguous), so the y sweep streams through
memory like the x sweep. The update of row ``j - 1`` is deferred until the
fluxes of row ``j`` have been computed, so every 3x3 block is read before any
of its cells is changed, with no copy of the field.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..registry import register
from ..base import Parameter
from .normals import METHODS, _block, normal_block, normal_ref
from .plic import line_constant, line_constant_ref, strip_fraction, strip_fraction_ref
from .split import MODE, SplitVOF, apply_fluxes_on, donor_fluxes_on

#: Cells with C <= PURE or C >= 1 - PURE donate ``C |a|`` without a reconstruction.
PURE = 1e-12


@njit(cache=True, inline="never")
def _outflows(c, j, i, aneg, apos, axis, method, b):
    """Volumes (cell units) leaving cell (j, i) through its lower face (if ``aneg < 0``)
    and its upper face (if ``apos > 0``) in the sweep direction."""
    v = c[j, i]
    wn = -aneg if aneg < 0.0 else 0.0
    wp = apos if apos > 0.0 else 0.0
    if v <= PURE or v >= 1.0 - PURE:
        return wn * v, wp * v
    if wn == 0.0 and wp == 0.0:
        return 0.0, 0.0
    _block(c, j, i, b)
    mx, my = normal_block(b, method)
    alpha = line_constant(mx, my, v)
    on = 0.0
    op = 0.0
    if axis == 1:
        if wn > 0.0:
            on = strip_fraction(mx, my, alpha, 0.0, wn)
        if wp > 0.0:
            op = strip_fraction(mx, my, alpha, 1.0 - wp, 1.0)
    else:
        if wn > 0.0:
            on = strip_fraction(my, mx, alpha, 0.0, wn)
        if wp > 0.0:
            op = strip_fraction(my, mx, alpha, 1.0 - wp, 1.0)
    return on, op


@njit(cache=True)
def plic_sweep_x(c, a, cc, method):
    """One x sweep in place: PLIC fluxes on the x faces and the Weymouth-Yue update.

    Returns the volume (cell units) that left through the grid's two x edges.

    ``a`` is (ny, nx + 1), the face Courant numbers; ``cc`` the frozen indicator.
    Each row first gets the donor-cell fluxes ``a C_donor`` (exact for pure
    donors, a branch-free loop), then the faces of mixed donors are overwritten
    with the PLIC fluxes.
    """
    ny, nx = c.shape
    fp = np.zeros(nx + 1)
    fc = np.zeros(nx + 1)
    b = np.empty((3, 3))
    edge = 0.0
    for j in range(ny + 1):
        if j < ny:
            fc[0] = min(a[j, 0], 0.0) * c[j, 0]
            for i in range(1, nx):
                ai = a[j, i]
                fc[i] = max(ai, 0.0) * c[j, i - 1] + min(ai, 0.0) * c[j, i]
            fc[nx] = max(a[j, nx], 0.0) * c[j, nx - 1]
            for i in range(nx):
                v = c[j, i]
                if v > PURE and v < 1.0 - PURE:
                    an = a[j, i]
                    ap = a[j, i + 1]
                    on, op = _outflows(c, j, i, an, ap, 1, method, b)
                    if an <= 0.0:
                        fc[i] = -on
                    if ap > 0.0:
                        fc[i + 1] = op
            edge += fc[nx] - fc[0]
        if j >= 1:
            r = j - 1
            for i in range(nx):
                c[r, i] += fp[i] - fp[i + 1] - cc[r, i] * (a[r, i] - a[r, i + 1])
        fp, fc = fc, fp
    return edge


# Kept beside plic_sweep_x: that kernel on a transposed view is bit-identical but 2.7x (256^2) to 56x (1024^2) slower.
@njit(cache=True)
def plic_sweep_y(c, a, cc, method):
    """One y sweep in place: PLIC fluxes on the y faces and the Weymouth-Yue update; returns the edge outflow.

    ``a`` is (ny + 1, nx). Works row by row, so that memory is read along rows
    as in the x sweep: the flux through face ``j`` (below row ``j``) is first
    the donor-cell flux, then overwritten where its donor (row ``j - 1`` or
    row ``j``) is mixed. Row ``j - 1`` is updated once face ``j`` is known.
    """
    ny, nx = c.shape
    gp = np.zeros(nx)      # flux through face j - 1
    gc = np.zeros(nx)      # flux through face j
    up = np.zeros(nx)      # upward outflow of each cell of row j - 1 (zero below the grid)
    wp = np.zeros(nx)      # divergence term cc (a[j] - a[j + 1]) of row j - 1
    wc = np.zeros(nx)      # ... of row j
    b = np.empty((3, 3))
    edge = 0.0
    for j in range(ny + 1):
        if j < ny:
            # Face j: from row j - 1 if the flow goes up, else from row j (donor cell for now).
            # Then the upward outflows of row j, donor cell for now, and row j's divergence term.
            for i in range(nx):
                ai = a[j, i]
                aj = a[j + 1, i]
                v = c[j, i]
                gc[i] = up[i] if ai > 0.0 else ai * v
                up[i] = max(aj, 0.0) * v
                wc[i] = cc[j, i] * (ai - aj)
            # Mixed cells of row j: PLIC outflows through both faces.
            for i in range(nx):
                v = c[j, i]
                if v > PURE and v < 1.0 - PURE:
                    an = a[j, i]
                    on, op = _outflows(c, j, i, an, a[j + 1, i], 0, method, b)
                    if an <= 0.0:
                        gc[i] = -on
                    up[i] = op
            if j == 0:
                for i in range(nx):
                    edge -= gc[i]
        else:
            for i in range(nx):
                gc[i] = up[i] if a[ny, i] > 0.0 else 0.0
                edge += gc[i]
        if j >= 1:
            r = j - 1
            for i in range(nx):
                c[r, i] += gp[i] - gc[i] - wp[i]
        gp, gc = gc, gp
        wp, wc = wc, wp
    return edge


@njit(cache=True)
def plic_sweep_on(c, a, cc, axis, flux, method, lo, hi, count):
    """One sweep on the active set (trackers/vof/active.py): :func:`plic_fluxes_on`, then the update
    of level 1, in one numba call; returns the edge outflow."""
    plic_fluxes_on(c, a, axis, flux, method, lo, hi, count)
    return apply_fluxes_on(c, flux, a, cc, axis, lo, hi, count, 1)


@njit(cache=True)
def plic_fluxes_on(c, a, axis, flux, method, lo, hi, count):
    """The face fluxes of :func:`plic_sweep_x` / :func:`plic_sweep_y` on the faces of active level 1.

    Donor-cell fluxes first, then the PLIC outflows of the mixed donors (all in level 1)
    (trackers/vof/active.py), with the same expressions as the full-grid sweeps.
    """
    donor_fluxes_on(c, a, axis, flux, lo, hi, count, 1)
    b = np.empty((3, 3))
    ny = c.shape[0]
    for j in range(ny):
        # Mixed donors lie in level 1: the marked cells and the cells this step changed.
        for k in range(count[1, j]):
            for i in range(lo[1, j, k], hi[1, j, k]):
                v = c[j, i]
                if v > PURE and v < 1.0 - PURE:
                    an = a[j, i]
                    ap = a[j, i + 1] if axis == 1 else a[j + 1, i]
                    on, op = _outflows(c, j, i, an, ap, axis, method, b)
                    if an <= 0.0:
                        flux[j, i] = -on
                    if ap > 0.0:
                        if axis == 1:
                            flux[j, i + 1] = op
                        else:
                            flux[j + 1, i] = op


# ----------------------------------------------------------------------------
# numpy reference of one sweep

def plic_face_flux_ref(c, a, axis, method="youngs"):
    """Plain numpy PLIC face fluxes (cell units, signed along the axis), for the tests.

    Returns an array shaped like ``a``: (ny, nx + 1) for ``axis=1``, (ny + 1, nx) for ``axis=0``.
    """
    c = np.asarray(c, dtype=float)
    m = normal_ref(c, method)
    mx, my = m[0], m[1]
    alpha = line_constant_ref(mx, my, c)
    if axis == 0:                     # work on the transpose: y plays x
        ft = plic_face_flux_ref_x(c.T, np.asarray(a).T, my.T, mx.T, alpha.T)
        return ft.T
    return plic_face_flux_ref_x(c, np.asarray(a), mx, my, alpha)


def plic_face_flux_ref_x(c, a, mx, my, alpha):
    """Fluxes on x faces from given reconstructions (numpy)."""
    ny, nx = c.shape
    pure = (c <= PURE) | (c >= 1.0 - PURE)
    # Donor on the left of face i is cell i - 1 (for a > 0); on the right, cell i (a < 0).
    ap = np.clip(a[:, 1:], 0.0, None)          # right faces of cells 0..nx-1
    an = np.clip(-a[:, :-1], 0.0, None)        # left faces
    out_r = np.where(pure, c * ap, strip_fraction_ref(mx, my, alpha, 1.0 - ap, 1.0))
    out_l = np.where(pure, c * an, strip_fraction_ref(mx, my, alpha, 0.0, an))
    f = np.zeros((ny, nx + 1))
    pos = a > 0.0
    f[:, 1:] = np.where(pos[:, 1:], out_r, 0.0)
    f[:, :-1] = np.where(~pos[:, :-1], -out_l, f[:, :-1])
    f[:, 0] = np.where(pos[:, 0], 0.0, f[:, 0])
    return f


def plic_sweep_ref(c, a, cc, axis, method="youngs"):
    """numpy reference of a whole sweep; returns the new field."""
    f = plic_face_flux_ref(c, a, axis, method)
    a = np.asarray(a)
    if axis == 1:
        return c + f[:, :-1] - f[:, 1:] - cc * (a[:, :-1] - a[:, 1:])
    return c + f[:-1, :] - f[1:, :] - cc * (a[:-1, :] - a[1:, :])


@register
class Youngs(SplitVOF):
    """Youngs' PLIC VOF: 3x3 normal, exact line constant, exact split fluxes.

    Youngs 1982; Rudman 1997 (Int. J. Numer. Meth. Fluids 24:671) for
    its use as an operator-split scheme; Scardovelli & Zaleski 2000 for the
    closed-form PLIC inversion; Weymouth & Yue 2010 for the split update.
    """

    name = "youngs"
    description = "Youngs 1982 PLIC, exact line constant (Scardovelli & Zaleski 2000), split WY 2010"
    cfl_limit = 0.5
    #: Its sweeps on the active set read face Courant numbers on the faces of level 1 only (the donor
    #: and reconstructed fluxes, the update): trackers/vof/band_courant.py evaluates no others.
    courant_level = 1
    parameters = {
        "normal": Parameter("youngs", "interface normal: youngs (the paper), myc or elvira", str, choices=METHODS),
        "mode": MODE,
    }

    def sweep(self, c, courant, cc, axis):
        method = METHODS.index(self.params["normal"])
        act = self.active
        if act is not None:
            edge = plic_sweep_on(c, courant, cc, axis, self.face_buffer(courant), method, act.lo, act.hi, act.count)
        elif axis == 1:
            edge = plic_sweep_x(c, courant, cc, method)
        else:
            edge = plic_sweep_y(c, courant, cc, method)
        self.outflow_volume += edge * self.grid.cell_area


class YoungsReference(Youngs):
    """Youngs through the plain numpy reference sweep (:func:`plic_sweep_ref`); not registered.

    The same driver, options and normals as ``youngs``, for cross-checking the
    fused numba sweeps over whole runs (tests/test_vof_youngs.py,
    benchmarks/vof_gap.py). About 100x slower; it does not count edge outflow.
    """

    name = "youngs-reference"
    parameters = {"mode": Parameter("full", "full only: the numpy sweep updates every cell", str, choices=("full",))}

    def sweep(self, c, courant, cc, axis):
        c[...] = plic_sweep_ref(c, courant, cc, axis, self.params["normal"])


Youngs.reference_class = YoungsReference
