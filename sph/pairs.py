"""The pair list: every pass over particle pairs of the solver walks this one list.

Cell-linked list (Hockney & Eastwood 1988, *Computer Simulation Using Particles*, sec. 8-4;
Monaghan 2005, Rep. Prog. Phys. 68:1703, sec. 9): points are binned into square cells of side >=
the list radius by a counting sort, and each cell meets itself and its four "forward" neighbours
(half stencil), so each pair is found once.  Li et al. 2011 searched all pairs (O(N^2));
:func:`pairs_all_np` keeps that as the test reference.  Cell indices are clamped to the grid,
which keeps every pair within one cell of each other, so stray particles cost no memory.

Verlet list (Verlet 1967, Phys. Rev. 159:98; Allen & Tildesley 1987, *Computer Simulation of
Liquids*, sec. 5.3): the pairs closer than ``r_list = 2h + skin`` are listed once and stay a
complete list for the interaction radius 2h while no point has moved more than ``skin / 2``
since the build; before each evaluation :func:`compact` keeps the pairs within 2h now, without a
branch on the distance test (a quarter of a list with a skin of 0.5 h fails it, in no
predictable pattern).  A skin of 0 is the plain cell list, rebuilt at every evaluation.

The points are a *layout*: rows ``0 .. nf-1`` the fluid, then the boundary points (images, wall
particles or dummies; see :mod:`sph.solver`).  The list is kept in three segments, each in CSR
form by row: fluid-fluid pairs (each once, under the point met first in cell order),
fluid-boundary pairs (under the fluid row), and, when asked, pairs of boundary points that
take part in sums among themselves (the renormalised density gradient).
"""
import numpy as np
from numba import njit

#: at most this many cells per point (the cell side grows when stray points stretch the box)
CELLS_PER_POINT = 4


@njit(cache=True)
def cell_grid(x, y, cell, max_cells):
    """Origin, shape and side ``(x0, y0, ncx, ncy, cell)`` of the grid of square cells of side
    ``cell`` over the points' box, the side grown by 1.5x until at most ``max_cells`` cells."""
    x0 = x.min()
    y0 = y.min()
    while True:
        ncx = int((x.max() - x0) / cell) + 1
        ncy = int((y.max() - y0) / cell) + 1
        if ncx * ncy <= max_cells:
            return x0, y0, ncx, ncy, cell
        cell *= 1.5


@njit(cache=True)
def sort_by_cell(x, y, x0, y0, cell, ncx, ncy):
    """Counting sort of the points by cell (row-major ``cy * ncx + cx``, points outside clamped
    to the edge cells), stable.  Returns ``(start, order)``: the points of cell ``c`` are
    ``order[start[c]:start[c + 1]]``."""
    n = x.shape[0]
    cid = np.empty(n, np.int64)
    start = np.zeros(ncx * ncy + 1, np.int64)
    for i in range(n):
        cx = min(max(int((x[i] - x0) / cell), 0), ncx - 1)
        cy = min(max(int((y[i] - y0) / cell), 0), ncy - 1)
        cid[i] = cy * ncx + cx
        start[cid[i] + 1] += 1
    for c in range(ncx * ncy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[cid[i]]] = i
        fill[cid[i]] += 1
    return start, order


@njit(cache=True)
def cell_x_order(x, y, x0, y0, cell, ncx, ncy):
    """Permutation that sorts points by cell (as :func:`sort_by_cell`) and, inside each cell, by x
    (insertion sort; ties keep their order; cells of more than 64 points keep their order).

    Inside a cell, x order was the fastest of the orders tried for the pair loop on a developed
    dam-break state (stable cell order only, y, rows of dx then x, a 3 x 3 sub-cell grid):
    consecutive particles then see their partners in a similar pattern, so the distance test's
    branches are better predicted.
    """
    count, perm = sort_by_cell(x, y, x0, y0, cell, ncx, ncy)
    for c in range(ncx * ncy):
        if count[c + 1] - count[c] > 64:
            continue
        for a in range(count[c] + 1, count[c + 1]):
            k = perm[a]
            xk = x[k]
            b = a - 1
            while b >= count[c] and x[perm[b]] > xk:
                perm[b + 1] = perm[b]
                b -= 1
            perm[b + 1] = k
    return perm


@njit(cache=True, inline="always")
def _append(xs, ys, js, xi, yi, b0, b1, r2l, nbr, cnt):
    """Candidates ``b0 .. b1 - 1`` (cell order) within ``r_list`` of (xi, yi), appended to ``nbr``
    without a branch: each is written, the count advances only for a pair."""
    for b in range(b0, b1):
        dx = xi - xs[b]
        dy = yi - ys[b]
        nbr[cnt] = js[b]
        cnt += np.int64(dx * dx + dy * dy < r2l)
    return cnt


@njit(cache=True)
def _half(xs, ys, js, rows, start, ncx, ncy, r2l, n_rows):
    """Half list (each pair once) of the points of one cell sort (``xs, ys, js``: the points in
    cell order, their layout rows in ``js``), in CSR form by ``rows[layout row]``."""
    cap = 16 * xs.shape[0] + 1024
    nbr = np.empty(cap, np.int32)
    pos = np.zeros(n_rows, np.int64)
    lens = np.zeros(n_rows, np.int64)
    cnt = 0
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            # the rest of the own cell and (+1, 0), then the row above (-1..+1, +1): contiguous
            e1 = start[c + 2] if cx + 1 < ncx else start[c + 1]
            u0 = u1 = 0
            if cy + 1 < ncy:
                u0 = start[c + ncx - 1 if cx > 0 else c + ncx]
                u1 = start[c + ncx + 2 if cx + 1 < ncx else c + ncx + 1]
            for a in range(start[c], start[c + 1]):
                need = e1 - a - 1 + u1 - u0
                if cnt + need > cap:
                    cap = 2 * cap + need
                    grown = np.empty(cap, np.int32)
                    grown[:cnt] = nbr[:cnt]
                    nbr = grown
                c0 = cnt
                cnt = _append(xs, ys, js, xs[a], ys[a], a + 1, e1, r2l, nbr, cnt)
                cnt = _append(xs, ys, js, xs[a], ys[a], u0, u1, r2l, nbr, cnt)
                k = rows[js[a]]
                pos[k] = c0
                lens[k] = cnt - c0
    return _csr(nbr, pos, lens)


@njit(cache=True)
def _csr(nbr, pos, lens):
    n = lens.shape[0]
    start = np.zeros(n + 1, np.int64)
    for i in range(n):
        start[i + 1] = start[i] + lens[i]
    out = np.empty(start[n], np.int32)
    for i in range(n):
        out[start[i]:start[i + 1]] = nbr[pos[i]:pos[i] + lens[i]]
    return start, out


@njit(cache=True)
def _cross(xf, yf, jf, xb, yb, jb, startb, x0, y0, cell, ncx, ncy, r2l, nf):
    """Every pair of a fluid point and a boundary point within ``r_list``, under the fluid row:
    the nine cells around each fluid point, in three contiguous runs of the boundary sort."""
    cap = 4 * xf.shape[0] + 1024
    nbr = np.empty(cap, np.int32)
    pos = np.zeros(nf, np.int64)
    lens = np.zeros(nf, np.int64)
    cnt = 0
    for a in range(xf.shape[0]):
        cx = min(max(int((xf[a] - x0) / cell), 0), ncx - 1)
        cy = min(max(int((yf[a] - y0) / cell), 0), ncy - 1)
        c0 = cnt
        for ny in range(max(cy - 1, 0), min(cy + 2, ncy)):
            b0 = startb[ny * ncx + max(cx - 1, 0)]
            b1 = startb[ny * ncx + min(cx + 1, ncx - 1) + 1]
            if cnt + b1 - b0 > cap:
                cap = 2 * cap + b1 - b0
                grown = np.empty(cap, np.int32)
                grown[:cnt] = nbr[:cnt]
                nbr = grown
            cnt = _append(xb, yb, jb, xf[a], yf[a], b0, b1, r2l, nbr, cnt)
        pos[jf[a]] = c0
        lens[jf[a]] = cnt - c0
    return _csr(nbr, pos, lens)


@njit(cache=True)
def build(x, y, nf, r_list, pairs_among_boundary):
    """The pair list of the layout ``x, y`` (fluid rows ``< nf``) for the radius ``r_list``.

    Returns ``(ff_start, ff_nbr, fb_start, fb_nbr, bb_start, bb_nbr)``: the fluid partners of
    fluid row i are ``ff_nbr[ff_start[i]:ff_start[i + 1]]`` (each fluid pair once), its boundary
    partners (layout rows >= nf) ``fb_nbr[fb_start[i]:fb_start[i + 1]]``, and for boundary row
    nf + k with ``pairs_among_boundary[k]`` its partners of the same kind of flag
    ``bb_nbr[bb_start[k]:bb_start[k + 1]]`` (empty when no boundary point is flagged).
    """
    n = x.shape[0]
    nb = n - nf
    x0, y0, ncx, ncy, cell = cell_grid(x, y, r_list, CELLS_PER_POINT * n + 64)
    r2l = r_list * r_list
    rows = np.arange(n)
    sf, of = sort_by_cell(x[:nf], y[:nf], x0, y0, cell, ncx, ncy)
    xf, yf = x[:nf][of], y[:nf][of]
    ff_start, ff_nbr = _half(xf, yf, of, rows, sf, ncx, ncy, r2l, nf)
    sb, ob = sort_by_cell(x[nf:], y[nf:], x0, y0, cell, ncx, ncy)
    xb, yb = x[nf:][ob], y[nf:][ob]
    fb_start, fb_nbr = _cross(xf, yf, of, xb, yb, ob + nf, sb, x0, y0, cell, ncx, ncy, r2l, nf)
    keep = np.nonzero(pairs_among_boundary)[0]
    if keep.size == 0:
        return ff_start, ff_nbr, fb_start, fb_nbr, np.zeros(nb + 1, np.int64), np.zeros(0, np.int32)
    sk, ok = sort_by_cell(x[nf:][keep], y[nf:][keep], x0, y0, cell, ncx, ncy)
    brow = np.full(n, -1, np.int64)
    for k in range(nb):
        brow[nf + k] = k
    bb_start, bb_nbr = _half(x[nf:][keep][ok], y[nf:][keep][ok], keep[ok] + nf, brow, sk, ncx, ncy,
                             r2l, nb)
    return ff_start, ff_nbr, fb_start, fb_nbr, bb_start, bb_nbr


@njit(cache=True, inline="always")
def _compact(S, row0, start, nbr, r2c, start_out, nbr_out):
    # unsigned indices: no wraparound of a negative index per access (see sph.rates.make_pair_loop)
    cnt = np.uint64(0)
    start_out[0] = 0
    for k in range(start.shape[0] - 1):
        xi = S[row0 + k, 0]
        yi = S[row0 + k, 1]
        for e in range(np.uint64(start[k]), np.uint64(start[k + 1])):
            j = np.uint64(nbr[e])
            dx = xi - S[j, 0]
            dy = yi - S[j, 1]
            nbr_out[cnt] = j
            cnt += np.uint64(dx * dx + dy * dy < r2c)
        start_out[k + 1] = cnt


@njit(cache=True)
def compact(S, nf, lists, r_cut, out):
    """The pairs of the fluid segments of ``lists`` (:func:`build`; fluid-fluid and
    fluid-boundary) closer than ``r_cut`` at the positions of the records ``S`` (columns x, y),
    into ``out[:4]`` (the same form), without a branch on the distance test.  The
    boundary-boundary segment is left as it is: the one pass that walks it (the renormalised
    gradient) tests the distance itself, and most of its points are dummies away from the fluid."""
    r2c = r_cut * r_cut
    _compact(S, 0, lists[0], lists[1], r2c, out[0], out[1])
    _compact(S, 0, lists[2], lists[3], r2c, out[2], out[3])


@njit(cache=True)
def max_displacement2(x, y, xb, yb):
    """Largest squared displacement of the points since (xb, yb)."""
    m = 0.0
    for i in range(x.shape[0]):
        d = (x[i] - xb[i]) ** 2 + (y[i] - yb[i]) ** 2
        if d > m:
            m = d
    return m


def pairs_within(x, y, r):
    """All pairs ``(i, j)`` of the points closer than ``r``, each once (two index arrays)."""
    x = np.ascontiguousarray(x, float)
    y = np.ascontiguousarray(y, float)
    start, nbr = build(x, y, x.size, r, np.zeros(0, np.bool_))[:2]
    return np.repeat(np.arange(x.size), np.diff(start)), nbr.astype(np.int64)


def pairs_all_np(x, y, r):
    """All-pairs O(N^2) reference (numpy): pairs (i, j), i < j, closer than ``r``."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    d2 = (x[:, None] - x[None, :]) ** 2 + (y[:, None] - y[None, :]) ** 2
    return np.nonzero(np.triu(d2 < r * r, k=1))
