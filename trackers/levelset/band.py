"""Narrow band (Peng, Merriman, Osher, Zhao & Kang 1999, J. Comput. Phys. 155:410, section 3).

The band is the set of nodes with ``|phi| < k dx``. The nodes that are advanced and reinitialised
(the *active* nodes) are the band dilated by ``halo`` nodes in each direction (a square
structuring element), so that every WENO5 stencil that reaches the band reads advanced values:
the band's edge never feeds stale values into an upwind stencil that touches the interface.
Nodes outside the active set are frozen; when the band is rebuilt they are clamped to
``sign(phi) min(|phi|, gamma)`` (Peng et al. 1999 set ``phi = +-gamma`` outside their tube).

The active set is stored as row intervals ``(j, i0, i1)`` (nodes ``i0 <= i < i1`` of row ``j``),
so the kernels run contiguous inner loops; the full grid is one interval per row.
"""
from __future__ import annotations

import numpy as np
from numba import njit
from scipy import ndimage

from .weno import G


@njit(cache=True, error_model="numpy")
def band_mask(p, thresh, halo, mask, dist):
    """``mask[j, i] = 1`` where some node within ``halo`` (Chebyshev) has ``|phi| < thresh``.

    ``p`` is padded by ``G``; ``mask`` (uint8) and ``dist`` (int32) have the node shape (NY, NX).
    Two passes per direction (distance to the nearest band node along the row, then along the
    column), so the cost is independent of ``halo``. Returns the number of band nodes.
    """
    ny, nx = mask.shape
    return band_mask_box(p, thresh, halo, mask, dist, 0, ny, 0, nx)


@njit(cache=True, error_model="numpy")
def band_mask_box(p, thresh, halo, mask, dist, j0, j1, i0, i1):
    """:func:`band_mask` restricted to the box ``j0 <= j < j1``, ``i0 <= i < i1``; the caller
    guarantees that no band node, nor any node within ``halo`` of one, lies outside the box,
    and that ``mask`` is already zero outside it."""
    big = (i1 - i0) + (j1 - j0) + 10
    count = 0
    for j in range(j0, j1):
        last = -big
        for i in range(i0, i1):
            if abs(p[j + G, i + G]) < thresh:
                last = i
                count += 1
            dist[j, i] = i - last
        last = 2 * big
        for i in range(i1 - 1, i0 - 1, -1):
            if dist[j, i] == 0:
                last = i
            d = last - i
            if d < dist[j, i]:
                dist[j, i] = d
            mask[j, i] = 1 if dist[j, i] <= halo else 0
    # Columns: distance (in rows) to the nearest row-dilated node.
    lastrow = np.full(i1, -big, dtype=np.int64)
    for j in range(j0, j1):
        for i in range(i0, i1):
            if mask[j, i]:
                lastrow[i] = j
            dist[j, i] = j - lastrow[i]
    lastrow[:] = 2 * big
    for j in range(j1 - 1, j0 - 1, -1):
        for i in range(i0, i1):
            if dist[j, i] == 0:
                lastrow[i] = j
            d = lastrow[i] - j
            if d < dist[j, i]:
                dist[j, i] = d
    for j in range(j0, j1):
        for i in range(i0, i1):
            mask[j, i] = 1 if dist[j, i] <= halo else 0
    return count


@njit(cache=True, error_model="numpy")
def sync_box(p, w1, w2, mask, gamma, j0, j1, i0, i1):
    """In the box: clamp the inactive nodes (``mask == 0``) of ``p`` to ``sign(phi) min(|phi|, gamma)``
    and copy ``p`` into the stage buffers ``w1``, ``w2``, so frozen nodes agree everywhere."""
    for j in range(j0, j1):
        r = j + G
        for i in range(i0, i1):
            c = i + G
            x = p[r, c]
            if not mask[j, i]:
                x = min(max(x, -gamma), gamma)
                p[r, c] = x
            w1[r, c] = x
            w2[r, c] = x


@njit(cache=True, error_model="numpy")
def mask_runs(mask):
    """Row intervals ``(j, i0, i1)`` of the nonzero entries of ``mask`` (NY, NX)."""
    ny, nx = mask.shape
    return mask_runs_box(mask, 0, ny, 0, nx)


@njit(cache=True, error_model="numpy")
def mask_runs_box(mask, j0, j1, i0, i1):
    """:func:`mask_runs` for a mask that is zero outside the box ``[j0, j1) x [i0, i1)``."""
    m = 0
    for j in range(j0, j1):
        prev = 0
        for i in range(i0, i1):
            cur = mask[j, i]
            if cur and not prev:
                m += 1
            prev = cur
    out = np.empty((m, 3), dtype=np.int64)
    k = 0
    nx = i1
    for j in range(j0, j1):
        i = i0
        while i < nx:
            if mask[j, i]:
                start = i
                while i < nx and mask[j, i]:
                    i += 1
                out[k, 0] = j
                out[k, 1] = start
                out[k, 2] = i
                k += 1
            else:
                i += 1
    return out


@njit(cache=True, error_model="numpy")
def face_runs(mask):
    """Y-face intervals ``(jf, i0, i1)``: faces ``jf`` (between node rows ``jf - 1`` and ``jf``)
    that bound an active node, for ``jf`` in ``0 .. NY``."""
    ny, nx = mask.shape
    fm = np.zeros((ny + 1, nx), dtype=np.uint8)
    for jf in range(ny + 1):
        for i in range(nx):
            below = mask[jf - 1, i] if jf > 0 else 0
            above = mask[jf, i] if jf < ny else 0
            fm[jf, i] = 1 if (below or above) else 0
    return mask_runs(fm)


def full_runs(ny, nx):
    """The whole node grid as intervals, and all y faces."""
    rows = np.column_stack([np.arange(ny), np.zeros(ny, int), np.full(ny, nx)]).astype(np.int64)
    yrows = np.column_stack([np.arange(ny + 1), np.zeros(ny + 1, int), np.full(ny + 1, nx)]).astype(np.int64)
    return rows, yrows


def band_mask_reference(phi, thresh, halo):
    """Plain numpy/scipy version of :func:`band_mask` on an unpadded node array (for tests): the nodes
    with ``|phi| < thresh`` dilated by the ``(2 halo + 1)``-square, nothing beyond the grid's edges."""
    core = np.abs(phi) < thresh
    return ndimage.binary_dilation(core, structure=np.ones((2 * halo + 1,) * 2, dtype=bool))


@njit(cache=True, error_model="numpy")
def copy_rows(src, dst, rows):
    """``dst = src`` on the nodes of ``rows`` (padded arrays)."""
    for k in range(rows.shape[0]):
        r = rows[k, 0] + G
        for i in range(rows[k, 1] + G, rows[k, 2] + G):
            dst[r, i] = src[r, i]
