"""Interface normals in 3D from a 3x3x3 block of volume fractions.

The 3D forms of :mod:`trackers.vof.normals`. A block is ``b[dk + 1, dj + 1, di + 1]`` (z, y, x, as
the grid's arrays); a normal is ``(mx, my, mz)`` in index space, points out of the fluid (along
``-grad C``) and is scaled so that ``|mx| + |my| + |mz| = 1``. Cells outside the grid count as
empty (C = 0), as in the split driver.

* ``youngs`` (method 0): Youngs 1982 in 3D (as used by Rider & Kothe 1998, J. Comput. Phys.
  141:112, and Aulisa et al. 2007): the gradient at the cell's eight vertices, each from the
  2x2x2 cells around it, averaged; the cell-centred stencil with weights ``w = (1, 2, 1)`` across
  the derivative's direction,
  ``mx = -sum_{q, r} w_q w_r (b[q, r, 2] - b[q, r, 0])``, and likewise ``my``, ``mz``.
* ``myc`` (method 1): the mixed Youngs-centred normal of Aulisa, Manservisi, Scardovelli &
  Zaleski 2007 (J. Comput. Phys. 225:2301-2319, section 3). For each axis ``d`` a centred-column
  ("CC") normal treats the interface as a height function over the other two axes: the column
  sums along ``d`` (3 cells) at the four neighbouring positions give the two tangential components
  by centred differences, ``m_t = (h[t - 1] - h[t + 1]) / 2``, the ``d`` component is ``+-1``
  (positive when the lower 5-cell cross of the block along ``d`` holds more fluid than the upper
  one); each is scaled to ``|m|_1 = 1``. Of the three, the one with the largest ``|m_d|`` (the
  column direction nearest the normal) is kept, and it is replaced by the Youngs normal when its
  largest component is larger than Youngs' (a CC normal more grid-aligned than Youngs' usually
  comes from columns that the interface leaves): the rule of the 2D MYC, in 3D.

ELVIRA has no 3D form here (its 3D analogue, LVIRA, is a least-squares fit); ``normal=elvira`` is
refused on a 3D grid.

Each has a numba kernel on a block and a numpy reference over a whole field.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .normals import _blocks_ref, _norm_ref

#: The normals with a 3D form, by their number in :data:`trackers.vof.normals.METHODS`.
METHODS_3D = ("youngs", "myc")


@njit(cache=True, error_model="numpy")
def block3(c, k, j, i, b):
    """Copy the 3x3x3 block around (k, j, i) into ``b[dk + 1, dj + 1, di + 1]`` (zero outside the grid)."""
    nz, ny, nx = c.shape
    if 1 <= k < nz - 1 and 1 <= j < ny - 1 and 1 <= i < nx - 1:
        for s in range(3):
            for q in range(3):
                for p in range(3):
                    b[s, q, p] = c[k - 1 + s, j - 1 + q, i - 1 + p]
        return
    for s in range(3):
        kk = k - 1 + s
        for q in range(3):
            jj = j - 1 + q
            for p in range(3):
                ii = i - 1 + p
                inside = 0 <= kk < nz and 0 <= jj < ny and 0 <= ii < nx
                b[s, q, p] = c[kk, jj, ii] if inside else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _normalise3(mx, my, mz):
    s = abs(mx) + abs(my) + abs(mz)
    if s > 0.0:
        return mx / s, my / s, mz / s
    return 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def youngs_block3(b):
    """Youngs 1982 normal of a 3x3x3 block ``b[dk + 1, dj + 1, di + 1]``, ``|m|_1 = 1``."""
    mx = 0.0
    my = 0.0
    mz = 0.0
    for s in range(3):
        ws = 2.0 if s == 1 else 1.0
        for q in range(3):
            w = ws * (2.0 if q == 1 else 1.0)
            mx -= w * (b[s, q, 2] - b[s, q, 0])      # x: across (z, y)
            my -= w * (b[s, 2, q] - b[s, 0, q])      # y: across (z, x)
            mz -= w * (b[2, s, q] - b[0, s, q])      # z: across (y, x)
    return _normalise3(mx, my, mz)


@njit(cache=True, error_model="numpy")
def _cc_block3(b):
    """The centred-column normal of a block whose column direction carries the largest component."""
    # Columns along x: heights h(y, z) = sum over x of b[z, y, :].
    lo = b[1, 1, 0] + b[0, 1, 0] + b[2, 1, 0] + b[1, 0, 0] + b[1, 2, 0]
    hi = b[1, 1, 2] + b[0, 1, 2] + b[2, 1, 2] + b[1, 0, 2] + b[1, 2, 2]
    ax, ay, az = _normalise3(1.0 if lo > hi else -1.0,
                             0.5 * ((b[1, 0, 0] + b[1, 0, 1] + b[1, 0, 2]) - (b[1, 2, 0] + b[1, 2, 1] + b[1, 2, 2])),
                             0.5 * ((b[0, 1, 0] + b[0, 1, 1] + b[0, 1, 2]) - (b[2, 1, 0] + b[2, 1, 1] + b[2, 1, 2])))
    # Columns along y: heights h(x, z) = sum over y of b[z, :, x].
    lo = b[1, 0, 1] + b[0, 0, 1] + b[2, 0, 1] + b[1, 0, 0] + b[1, 0, 2]
    hi = b[1, 2, 1] + b[0, 2, 1] + b[2, 2, 1] + b[1, 2, 0] + b[1, 2, 2]
    bx, by, bz = _normalise3(0.5 * ((b[1, 0, 0] + b[1, 1, 0] + b[1, 2, 0]) - (b[1, 0, 2] + b[1, 1, 2] + b[1, 2, 2])),
                             1.0 if lo > hi else -1.0,
                             0.5 * ((b[0, 0, 1] + b[0, 1, 1] + b[0, 2, 1]) - (b[2, 0, 1] + b[2, 1, 1] + b[2, 2, 1])))
    # Columns along z: heights h(x, y) = sum over z of b[:, y, x].
    lo = b[0, 1, 1] + b[0, 0, 1] + b[0, 2, 1] + b[0, 1, 0] + b[0, 1, 2]
    hi = b[2, 1, 1] + b[2, 0, 1] + b[2, 2, 1] + b[2, 1, 0] + b[2, 1, 2]
    cx, cy, cz = _normalise3(0.5 * ((b[0, 1, 0] + b[1, 1, 0] + b[2, 1, 0]) - (b[0, 1, 2] + b[1, 1, 2] + b[2, 1, 2])),
                             0.5 * ((b[0, 0, 1] + b[1, 0, 1] + b[2, 0, 1]) - (b[0, 2, 1] + b[1, 2, 1] + b[2, 2, 1])),
                             1.0 if lo > hi else -1.0)
    if abs(ax) >= abs(by) and abs(ax) >= abs(cz):
        return ax, ay, az
    if abs(by) >= abs(cz):
        return bx, by, bz
    return cx, cy, cz


@njit(cache=True, error_model="numpy")
def myc_block3(b):
    """Mixed Youngs-centred normal (Aulisa et al. 2007) of a 3x3x3 block, ``|m|_1 = 1``."""
    cx, cy, cz = _cc_block3(b)
    yx, yy, yz = youngs_block3(b)
    if max(abs(cx), abs(cy), abs(cz)) > max(abs(yx), abs(yy), abs(yz)):
        return yx, yy, yz
    return cx, cy, cz


@njit(cache=True, error_model="numpy")
def normal_block3(b, method):
    """Dispatch: 0 Youngs, 1 MYC."""
    if method == 1:
        return myc_block3(b)
    return youngs_block3(b)


# ----------------------------------------------------------------------------
# numpy references over a whole field

def youngs3_ref(c):
    """numpy reference of the 3D Youngs normal field, shape (3, nz, ny, nx): (mx, my, mz)."""
    b = _blocks_ref(c)
    w = np.array([1.0, 2.0, 1.0])
    ww = np.outer(w, w)
    mx = -np.einsum("...sq,sq->...", b[..., 2] - b[..., 0], ww)
    my = -np.einsum("...sq,sq->...", b[..., :, 2, :] - b[..., :, 0, :], ww)
    mz = -np.einsum("...sq,sq->...", b[..., 2, :, :] - b[..., 0, :, :], ww)
    return np.stack(_norm_ref(mx, my, mz))


def _cc3_ref(b, d):
    """The CC normal with columns along array axis ``d`` of the block (0 z, 1 y, 2 x): (mx, my, mz), shape (3, ...)."""
    # Move the column axis last: blocks[..., t1, t2, d].
    axes = [a for a in range(3) if a != d]
    bb = np.moveaxis(b, [b.ndim - 3 + axes[0], b.ndim - 3 + axes[1], b.ndim - 3 + d], [-3, -2, -1])
    h = bb.sum(axis=-1)                                          # heights h[t1, t2]

    def cross(e):
        return bb[..., 1, 1, e] + bb[..., 0, 1, e] + bb[..., 2, 1, e] + bb[..., 1, 0, e] + bb[..., 1, 2, e]
    sign = np.where(cross(0) > cross(2), 1.0, -1.0)
    t1 = 0.5 * (h[..., 0, 1] - h[..., 2, 1])
    t2 = 0.5 * (h[..., 1, 0] - h[..., 1, 2])
    comp = {d: sign, axes[0]: t1, axes[1]: t2}                  # by array axis
    return np.stack(_norm_ref(comp[2], comp[1], comp[0]))


def myc3_ref(c):
    """numpy reference of the 3D MYC normal field, shape (3, nz, ny, nx)."""
    b = _blocks_ref(c)
    cand = [_cc3_ref(b, 2), _cc3_ref(b, 1), _cc3_ref(b, 0)]     # columns along x, y, z
    own = [np.abs(cand[0][0]), np.abs(cand[1][1]), np.abs(cand[2][2])]
    pick = np.where((own[0] >= own[1]) & (own[0] >= own[2]), 0, np.where(own[1] >= own[2], 1, 2))
    cc = np.choose(pick, cand)
    y = youngs3_ref(c)
    take_y = np.abs(cc).max(axis=0) > np.abs(y).max(axis=0)
    return np.where(take_y, y, cc)


def normal3_ref(c, method):
    """numpy reference dispatch by name or number."""
    if isinstance(method, str):
        method = METHODS_3D.index(method)
    return (youngs3_ref, myc3_ref)[method](c)
