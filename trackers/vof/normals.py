"""Interface normals from a 3x3 block of volume fractions.

Every normal is in index space (``(mx, my)`` per cell width), points out of the
fluid (along ``-grad C``), and is scaled so that ``|mx| + |my| = 1``. Cells
outside the grid count as empty (C = 0), as in the split driver.

* ``youngs`` (method 0): Youngs 1982 ("Time-dependent multi-material flow with
  large fluid distortion", in Numerical Methods for Fluid Dynamics, Morton &
  Baines eds.): the gradient at the four cell corners by centred differences,
  averaged, which is the 1-2-1 weighted stencil
  ``mx = -[(C[j+1,i+1] + 2 C[j,i+1] + C[j-1,i+1]) - (C[j+1,i-1] + 2 C[j,i-1] + C[j-1,i-1])]``.
* ``myc`` (method 1): mixed Youngs-centred, Aulisa, Manservisi, Scardovelli &
  Zaleski 2007 (J. Comput. Phys. 225:2301; in 2D Scardovelli & Zaleski
  2003, Int. J. Numer. Meth. Fluids 41:251). Two centred-column ("CC") normals
  come from the column sums in y and the row sums in x; of the two, the one
  whose column direction carries the larger normal component is kept, and it is
  replaced by the Youngs normal when the CC normal is the less tilted of the two
  (a CC normal that looks more grid-aligned than Youngs' usually comes from a
  3-cell column the interface leaves, near 45 degrees).
* ``elvira`` (method 2): Pilliod & Puckett 2004 (J. Comput. Phys. 199:465,
  ELVIRA): six candidate slopes (backward, centred and forward differences of
  the column sums in both directions); each gives a line through the centre
  cell with the right fraction, extended over the block, and the one whose
  fractions differ least from the block's in the L2 sense wins.

Each has a numba kernel on ``(c, j, i)`` and a numpy reference over a whole field.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .plic import cut_area, cut_area_ref, line_constant, line_constant_ref

METHODS = ("youngs", "myc", "elvira")


@njit(cache=True, inline="always")
def _at(c, j, i):
    ny, nx = c.shape
    if j < 0 or j >= ny or i < 0 or i >= nx:
        return 0.0
    return c[j, i]


@njit(cache=True)
def _block(c, j, i, b):
    """Copy the 3x3 block around (j, i) into ``b[dj + 1, di + 1]`` (zero outside the grid)."""
    ny, nx = c.shape
    if j >= 1 and j < ny - 1 and i >= 1 and i < nx - 1:
        for q in range(3):
            for p in range(3):
                b[q, p] = c[j - 1 + q, i - 1 + p]
    else:
        for q in range(3):
            for p in range(3):
                b[q, p] = _at(c, j - 1 + q, i - 1 + p)


@njit(cache=True, inline="always")
def _normalise(mx, my):
    s = abs(mx) + abs(my)
    if s > 0.0:
        return mx / s, my / s
    return 0.0, 0.0


@njit(cache=True)
def youngs_block(b):
    """Youngs 1982 normal of a 3x3 block ``b[dj + 1, di + 1]``, ``|m|_1 = 1``."""
    mx = -((b[2, 2] + 2.0 * b[1, 2] + b[0, 2]) - (b[2, 0] + 2.0 * b[1, 0] + b[0, 0]))
    my = -((b[2, 2] + 2.0 * b[2, 1] + b[2, 0]) - (b[0, 2] + 2.0 * b[0, 1] + b[0, 0]))
    return _normalise(mx, my)


@njit(cache=True)
def _cc_block(b):
    """The better of the two centred-column normals of a block, ``|m|_1 = 1``."""
    # Columns along y: heights S_k = sum over the column's three cells; sign from bottom vs top.
    s0 = b[0, 0] + b[1, 0] + b[2, 0]
    s2 = b[0, 2] + b[1, 2] + b[2, 2]
    sy = 1.0 if (b[0, 0] + b[0, 1] + b[0, 2]) >= (b[2, 0] + b[2, 1] + b[2, 2]) else -1.0
    m1x, m1y = _normalise(-0.5 * (s2 - s0), sy)
    # Rows along x: widths R_k; sign from left vs right.
    r0 = b[0, 0] + b[0, 1] + b[0, 2]
    r2 = b[2, 0] + b[2, 1] + b[2, 2]
    sx = 1.0 if (b[0, 0] + b[1, 0] + b[2, 0]) >= (b[0, 2] + b[1, 2] + b[2, 2]) else -1.0
    m2x, m2y = _normalise(sx, -0.5 * (r2 - r0))
    if abs(m1y) >= abs(m2x):
        return m1x, m1y
    return m2x, m2y


@njit(cache=True)
def myc_block(b):
    """Mixed Youngs-centred normal (Aulisa et al. 2007) of a block, ``|m|_1 = 1``."""
    cx, cy = _cc_block(b)
    yx, yy = youngs_block(b)
    if max(abs(cx), abs(cy)) > max(abs(yx), abs(yy)):
        return yx, yy
    return cx, cy


@njit(cache=True)
def _block_misfit(b, mx, my):
    alpha = line_constant(mx, my, b[1, 1])
    err = 0.0
    for q in range(3):
        for p in range(3):
            d = cut_area(mx, my, alpha - mx * (p - 1) - my * (q - 1)) - b[q, p]
            err += d * d
    return err


@njit(cache=True)
def elvira_block(b):
    """ELVIRA normal (Pilliod & Puckett 2004) of a block, ``|m|_1 = 1``."""
    s0 = b[0, 0] + b[1, 0] + b[2, 0]
    s1 = b[0, 1] + b[1, 1] + b[2, 1]
    s2 = b[0, 2] + b[1, 2] + b[2, 2]
    sy = 1.0 if (b[0, 0] + b[0, 1] + b[0, 2]) >= (b[2, 0] + b[2, 1] + b[2, 2]) else -1.0
    r0 = b[0, 0] + b[0, 1] + b[0, 2]
    r1 = b[1, 0] + b[1, 1] + b[1, 2]
    r2 = b[2, 0] + b[2, 1] + b[2, 2]
    sx = 1.0 if s0 >= s2 else -1.0
    best = np.inf
    bx = 0.0
    by = 0.0
    for k in range(6):
        if k == 0:
            mx, my = -(s1 - s0), sy
        elif k == 1:
            mx, my = -0.5 * (s2 - s0), sy
        elif k == 2:
            mx, my = -(s2 - s1), sy
        elif k == 3:
            mx, my = sx, -(r1 - r0)
        elif k == 4:
            mx, my = sx, -0.5 * (r2 - r0)
        else:
            mx, my = sx, -(r2 - r1)
        mx, my = _normalise(mx, my)
        e = _block_misfit(b, mx, my)
        if e < best:
            best = e
            bx = mx
            by = my
    return bx, by


@njit(cache=True)
def normal_block(b, method):
    """Dispatch: 0 Youngs, 1 MYC, 2 ELVIRA."""
    if method == 0:
        return youngs_block(b)
    if method == 1:
        return myc_block(b)
    return elvira_block(b)


# ----------------------------------------------------------------------------
# numpy references over a whole field

def _blocks_ref(c):
    """All 3x3 blocks of ``c`` (3x3x3 in 3D; zero-padded), shape ``c.shape + (3,) * c.ndim``, indexed
    [.., dj + 1, di + 1] (3D: [.., dk + 1, dj + 1, di + 1])."""
    c = np.asarray(c, dtype=float)
    p = np.pad(c, 1)
    out = np.empty(c.shape + (3,) * c.ndim)
    for off in np.ndindex(*(3,) * c.ndim):
        out[(Ellipsis,) + off] = p[tuple(slice(o, o + n) for o, n in zip(off, c.shape))]
    return out


def _norm_ref(*m):
    """The components ``m`` scaled to ``|m|_1 = 1`` (0 where they all vanish)."""
    s = sum(np.abs(v) for v in m)
    safe = np.where(s > 0, s, 1.0)
    return tuple(np.where(s > 0, v / safe, 0.0) for v in m)


def youngs_ref(c):
    """numpy reference of the Youngs normal field, shape (2, ny, nx)."""
    b = _blocks_ref(c)
    mx = -((b[..., 2, 2] + 2 * b[..., 1, 2] + b[..., 0, 2]) - (b[..., 2, 0] + 2 * b[..., 1, 0] + b[..., 0, 0]))
    my = -((b[..., 2, 2] + 2 * b[..., 2, 1] + b[..., 2, 0]) - (b[..., 0, 2] + 2 * b[..., 0, 1] + b[..., 0, 0]))
    return np.stack(_norm_ref(mx, my))


def _cand_ref(b):
    """The six ELVIRA candidates (the CC ones are numbers 1 and 4), each (mx, my) arrays."""
    s = b.sum(axis=-2)            # column sums, [..., di]
    r = b.sum(axis=-1)            # row sums, [..., dj]
    sy = np.where(r[..., 0] >= r[..., 2], 1.0, -1.0)
    sx = np.where(s[..., 0] >= s[..., 2], 1.0, -1.0)
    cands = [(-(s[..., 1] - s[..., 0]), sy), (-0.5 * (s[..., 2] - s[..., 0]), sy), (-(s[..., 2] - s[..., 1]), sy),
             (sx, -(r[..., 1] - r[..., 0])), (sx, -0.5 * (r[..., 2] - r[..., 0])), (sx, -(r[..., 2] - r[..., 1]))]
    return [_norm_ref(mx, my) for mx, my in cands]


def myc_ref(c):
    """numpy reference of the MYC normal field."""
    b = _blocks_ref(c)
    cand = _cand_ref(b)
    (c1x, c1y), (c2x, c2y) = cand[1], cand[4]
    use1 = np.abs(c1y) >= np.abs(c2x)
    cx, cy = np.where(use1, c1x, c2x), np.where(use1, c1y, c2y)
    yx, yy = youngs_ref(c)
    take_y = np.maximum(np.abs(cx), np.abs(cy)) > np.maximum(np.abs(yx), np.abs(yy))
    return np.stack([np.where(take_y, yx, cx), np.where(take_y, yy, cy)])


def elvira_ref(c):
    """numpy reference of the ELVIRA normal field."""
    b = _blocks_ref(c)
    centre = b[..., 1, 1]
    best = np.full(centre.shape, np.inf)
    bx = np.zeros(centre.shape)
    by = np.zeros(centre.shape)
    for mx, my in _cand_ref(b):
        alpha = line_constant_ref(mx, my, centre)
        err = np.zeros(centre.shape)
        for q in range(3):
            for p in range(3):
                err += (cut_area_ref(mx, my, alpha - mx * (p - 1) - my * (q - 1)) - b[..., q, p]) ** 2
        better = err < best
        best = np.where(better, err, best)
        bx = np.where(better, mx, bx)
        by = np.where(better, my, by)
    return np.stack([bx, by])


def normal_ref(c, method):
    """numpy reference dispatch by name or code."""
    if isinstance(method, str):
        method = METHODS.index(method)
    return (youngs_ref, myc_ref, elvira_ref)[method](c)
