"""Youngs' PLIC VOF (Youngs 1982; as used by Rudman 1997), on the shared split driver.

Each 1D sweep (:func:`trackers.vof.sweep.face_flux_sweep`) fluxes the pure donors' ``|a| C`` and,
for every mixed cell that donates fluid through one of its two faces along the sweep:

1. a normal from its 3x3 block (:mod:`trackers.vof.normals`: Youngs 1982 by default; MYC or
   ELVIRA with ``--param normal=myc|elvira``), neighbours within 1e-12 of 0 or 1 read as 0 or 1,
2. the exact line constant ``alpha`` by the closed-form inversion of Scardovelli & Zaleski 2000
   (:func:`trackers.vof.plic.line_constant`),
3. the exact fluid area in the strip of width ``|u| dt / dx`` next to the face
   (:func:`trackers.vof.plic.strip_fraction`): the Eulerian-implicit flux of Rider & Kothe 1998
   (J. Comput. Phys. 141:112) used in operator-split PLIC schemes,

and then the Weymouth & Yue 2010 update of the driver.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..registry import register
from ..base import Parameter
from .active import SNAP, pure_value, pure_value_ref
from .normals import METHODS, _block, normal_block, normal_ref
from .normals3d import METHODS_3D, block3, normal_block3
from .plic import line_constant, line_constant_ref, strip_fraction, strip_fraction_ref
from .plic3d import plane_constant, slab_fraction
from .split import MODE, SplitVOF
from .sweep import apply_fluxes_ref, face_flux_sweep

#: Cells with C <= PURE or C >= 1 - PURE donate ``|a|`` times 0 or 1 without a reconstruction.
PURE = SNAP


@njit(cache=True, inline="always")
def _pure_block(c, j, i, b):
    """The 3x3 block around (j, i) as the sweep sees it (:func:`trackers.vof.normals._block`, every
    neighbour through :func:`pure_value`): in one pass inside the grid, the copy then the pass at
    its edges. The centre is mixed (its pure value is itself)."""
    ny, nx = c.shape
    if j >= 1 and j < ny - 1 and i >= 1 and i < nx - 1:
        for q in range(3):
            for p in range(3):
                b[q, p] = pure_value(c[j - 1 + q, i - 1 + p])
    else:
        _block(c, j, i, b)
        for q in range(3):
            for p in range(3):
                b[q, p] = pure_value(b[q, p])


@njit(cache=True)
def youngs_outflows(c, r, i, alo, ahi, axis, prm, work):
    """Volumes (cell units) that the mixed cell (row ``r`` = j, column ``i``; 2D) gives through its
    lower face (if ``alo < 0``) and its upper face (if ``ahi > 0``) along ``axis``: steps 1-3 above,
    ``prm[0]`` the normal's number in :data:`METHODS`."""
    wn = -alo if alo < 0.0 else 0.0
    wp = ahi if ahi > 0.0 else 0.0
    if wn == 0.0 and wp == 0.0:
        return 0.0, 0.0
    _pure_block(c, r, i, work)
    mx, my = normal_block(work, int(prm[0]))
    alpha = line_constant(mx, my, c[r, i])
    # The strip lies along the sweep: its normal component first (index space, any aspect ratio).
    m_along, m_across = (mx, my) if axis == 1 else (my, mx)
    on = strip_fraction(m_along, m_across, alpha, 0.0, wn) if wn > 0.0 else 0.0
    op = strip_fraction(m_along, m_across, alpha, 1.0 - wp, 1.0) if wp > 0.0 else 0.0
    return on, op


@njit(cache=True)
def youngs_sweep(c, a, cc, axis, lo, hi, count, ring, prm, work):
    """One Youngs sweep (the :attr:`SplitVOF.kernel` of ``youngs``)."""
    return face_flux_sweep(c, a, cc, axis, lo, hi, count, ring, prm, work, youngs_outflows)


@njit(cache=True, error_model="numpy")
def youngs_outflows_3d(c, r, i, alo, ahi, axis, prm, work):
    """:func:`youngs_outflows` on a 3D field (row ``r`` = k ny + j, column ``i``; ``axis`` 0 z, 1 y,
    2 x): the normal from the 3x3x3 block (:mod:`trackers.vof.normals3d`), the plane constant of
    Scardovelli & Zaleski 2000 in 3D (:func:`trackers.vof.plic3d.plane_constant`), and the fluid
    volume in the slab of width ``|a|`` next to the face (:func:`trackers.vof.plic3d.slab_fraction`:
    the volume under the plane in a cuboid)."""
    wn = -alo if alo < 0.0 else 0.0
    wp = ahi if ahi > 0.0 else 0.0
    if wn == 0.0 and wp == 0.0:
        return 0.0, 0.0
    ny = c.shape[1]
    k = r // ny
    j = r - k * ny
    block3(c, k, j, i, work)
    for s in range(3):           # the neighbours as the sweep sees them: pure within 1e-12 of 0 or 1
        for q in range(3):
            for p in range(3):
                work[s, q, p] = pure_value(work[s, q, p])
    mx, my, mz = normal_block3(work, int(prm[0]))
    alpha = plane_constant(mx, my, mz, c[k, j, i])
    # The slab lies along the sweep: its normal component first (index space, any aspect ratio).
    if axis == 2:
        m_along, m_b, m_c = mx, my, mz
    elif axis == 1:
        m_along, m_b, m_c = my, mx, mz
    else:
        m_along, m_b, m_c = mz, mx, my
    on = slab_fraction(m_along, m_b, m_c, alpha, 0.0, wn) if wn > 0.0 else 0.0
    op = slab_fraction(m_along, m_b, m_c, alpha, 1.0 - wp, 1.0) if wp > 0.0 else 0.0
    return on, op


@njit(cache=True)
def youngs_sweep_3d(c, a, cc, axis, lo, hi, count, ring, prm, work):
    """One Youngs sweep on a 3D field (the :attr:`SplitVOF.kernel_3d` of ``youngs``)."""
    return face_flux_sweep(c, a, cc, axis, lo, hi, count, ring, prm, work, youngs_outflows_3d)


# ----------------------------------------------------------------------------
# numpy reference of one sweep

def plic_face_flux_ref(c, a, axis, method="youngs"):
    """Plain numpy PLIC face fluxes (cell units, signed along the axis), for the tests.

    Returns an array shaped like ``a``: (ny, nx + 1) for ``axis=1``, (ny + 1, nx) for ``axis=0``.
    """
    c = np.asarray(c, dtype=float)
    m = normal_ref(pure_value_ref(c), method)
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
    out_r = np.where(pure, pure_value_ref(c) * ap, strip_fraction_ref(mx, my, alpha, 1.0 - ap, 1.0))
    out_l = np.where(pure, pure_value_ref(c) * an, strip_fraction_ref(mx, my, alpha, 0.0, an))
    f = np.zeros((ny, nx + 1))
    pos = a > 0.0
    f[:, 1:] = np.where(pos[:, 1:], out_r, 0.0)
    f[:, :-1] = np.where(~pos[:, :-1], -out_l, f[:, :-1])
    f[:, 0] = np.where(pos[:, 0], 0.0, f[:, 0])
    return f


def plic_sweep_ref(c, a, cc, axis, method="youngs"):
    """numpy reference of a whole sweep; returns the new field."""
    return apply_fluxes_ref(c, plic_face_flux_ref(c, a, axis, method), np.asarray(a), cc, axis)


@register
class Youngs(SplitVOF):
    """Youngs' PLIC VOF: 3x3 normal, exact line constant, exact split fluxes.

    Youngs 1982; Rudman 1997 (Int. J. Numer. Meth. Fluids 24:671) for
    its use as an operator-split scheme; Scardovelli & Zaleski 2000 for the
    closed-form PLIC inversion; Weymouth & Yue 2010 for the split update.
    """

    name = "youngs"
    description = "Youngs 1982 PLIC, exact line constant (Scardovelli & Zaleski 2000), split WY 2010"
    dims = (2, 3)
    cfl_limit = 0.5
    #: The Courant numbers its sweeps read lie on the faces of level-1 cells (the fluxes, the update).
    courant_level = 1
    parameters = {
        "normal": Parameter("youngs", "interface normal: youngs (the paper), myc or elvira", str, choices=METHODS),
        "mode": MODE,
    }
    kernel = staticmethod(youngs_sweep)
    kernel_3d = staticmethod(youngs_sweep_3d)

    def __init__(self, grid, **params):
        super().__init__(grid, **params)
        if grid.dims == 3 and self.params["normal"] not in METHODS_3D:
            raise ValueError(f"youngs: normal={self.params['normal']} has no 3D form here; on a 3D grid use "
                             f"normal={' or normal='.join(METHODS_3D)}")

    def kernel_parameters(self):
        return np.array([METHODS.index(self.params["normal"])], dtype=float)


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
