"""The cells a split VOF step can change, kept as runs of each row; the whole grid is one run a row.

Pure cells. A fraction within ``SNAP`` of 0 or 1 counts as pure (empty or full) and fluxes as a
pure donor, ``a`` times 0 or 1 (:func:`pure_value`); its value is never changed to make it so.
The round-off residues that PLIC leaves beside the interface (1e-17, 1e-30, ...) then stay where
they are, instead of being carried on by donor-cell fluxes until every cell is active, and no
volume is lost to rounding them off: every face flux is taken from one cell and given to the
other, so ``sum C`` is conserved to round-off whatever the pure donors flux.

Why the set is exact. A cell whose 3x3 block is pure of one kind is left exactly as it is by a
split step (two sweeps at a face Courant number <= 1): every face flux around it is the pure
donor flux ``a k`` (``k`` = 0 or 1), so the update

    C + ((F[-] - F[+]) - cc (a[-] - a[+]))

adds an exact zero (``F = a`` and ``cc = 1`` around a full cell, ``F = 0`` and ``cc = 0`` around an
empty one). So with

* level 0, the *marked* cells: not pure, or pure with a 4-neighbour pure of the other kind (the
  outside of the grid is empty), so that no 3x3 block free of marked cells holds two kinds;
* level ``l``: level ``l - 1`` dilated by one cell in each direction (3x3),

every cell the step changes lies in level 1, and a method whose update of a cell reads quantities
of cells ``l - 1`` cells away computes them on level ``l``. Doing the same arithmetic as on the
whole grid on a superset of those cells gives bitwise the same field, which is why runs may be
merged across small gaps and why too many runs in a row simply swallow each other. The whole
grid (``mode=full``) is the set whose every level is one run per row.

After the step the new marked cells lie within two cells of the old ones, so the next level 0
comes from a scan of the old level 2 alone: the cost of a step grows with the interface's
length, not with the grid.

Storage: ``lo[l, r, k] <= i < hi[l, r, k]`` for ``k < count[l, r]`` (sorted, disjoint), at most
``RUNS`` runs per row and level; row ``r`` is the flat index of every array axis but the last
(2D: ``j``), ``i`` the last axis. A 3D grid has ``nz * ny`` rows (``r = k ny + j``); marking
then looks at the six face neighbours, and each level is the 3x3x3 dilation of the one below, taken
as two 3-row merges (:func:`grow_3d`): the rows ``j - 1, j, j + 1`` of a plane (runs widened by one
cell), then the planes ``k - 1, k, k + 1``. The argument above holds in 3D as it stands: each of a
step's sweeps carries a change one cell along its own axis, so three sweeps keep it in the 3x3x3
block.
"""
from __future__ import annotations

import numpy as np
from numba import njit

#: Fractions within this of 0 or 1 count as pure and flux as pure donors (module docstring); the
#: methods' own "pure" threshold.
SNAP = 1e-12
#: Runs kept per row and level; beyond it the last run grows to cover the new one (a superset is always safe).
RUNS = 48
#: Runs closer than this many cells are merged (fewer, longer loops; a superset is always safe).
GAP = 4


@njit(cache=True, inline="always")
def pure_value(v):
    """0 or 1 for a fraction within :data:`SNAP` of it, else ``v`` itself (NaN stays NaN).

    Selects, no branches, so that the loops around it vectorise.
    """
    w = 0.0 if (v >= -SNAP) & (v <= SNAP) else v
    return 1.0 if (v >= 1.0 - SNAP) & (v <= 1.0 + SNAP) else w


def pure_value_ref(c):
    """numpy version of :func:`pure_value` (for the numpy references of the sweeps)."""
    c = np.asarray(c, dtype=float)
    return np.where(np.abs(c) <= SNAP, 0.0, np.where(np.abs(c - 1.0) <= SNAP, 1.0, c))


@njit(cache=True, inline="always")
def run_bounds(lo, hi, level, r, k):
    """Cells ``[s, e)`` of run ``k`` of row ``r`` at ``level``, as 64-bit integers. They are stored as
    int32; a loop over an int32 index sign-extends it and recomputes an address every iteration (the
    x sweep's update loop: 13 instructions per 4 cells, 11 with int64; the youngs x and y sweeps at
    200^2 about 5% faster)."""
    return np.int64(lo[level, r, k]), np.int64(hi[level, r, k])


@njit(cache=True, inline="always")
def mixed(v):
    """Whether a donor is mixed (reconstructed by its method): ``SNAP < v < 1 - SNAP``."""
    return v > SNAP and v < 1.0 - SNAP


class ActiveSet:
    """Levels 0..``levels`` of runs for cells of ``shape``; see the module docstring.

    ``lo``, ``hi`` and ``count`` are what the kernels read. With ``shift = 1`` they start one
    dilation further out: a step of three sweeps (Strang's x/2, y, x/2) carries a change two cells
    along x, so the cells it can change lie in the 5x5 dilation of the marked cells. ``whole``:
    every level is the whole grid, for good (``mode=full``).
    """

    def __init__(self, shape, levels, shift=0, whole=False):
        rows = int(np.prod(shape[:-1]))
        self.shape = tuple(shape)
        self.levels = levels
        self.shift = shift
        self.whole = whole
        depth = levels + shift + 1
        self._lo = np.zeros((depth, rows, 1 if whole else RUNS), dtype=np.int32)
        self._hi = np.zeros_like(self._lo)
        self._count = np.zeros((depth, rows), dtype=np.int32)
        # scratch rows of the 3D dilation (:func:`grow_3d`)
        tmp = (1,) + self._lo.shape[1:] if len(shape) == 3 else (1, 1, 1)
        self._tmp = (np.zeros(tmp, np.int32), np.zeros(tmp, np.int32), np.zeros(tmp[:2], np.int32))
        if whole:
            self._hi[...] = shape[-1]
            self._count[...] = 1
        self.lo = self._lo[shift:]
        self.hi = self._hi[shift:]
        self.count = self._count[shift:]

    def rebuild(self, c, cc, fraction):
        """Level 0 from a scan of the whole grid (at the start, or after ``c`` was changed from
        outside), and the next step's dilatation factor ``cc`` (:meth:`finish_step`)."""
        self._finish(c, cc, False, fraction, -1)

    def _finish(self, c, cc, clip, fraction, source):
        planar = c.ndim == 2
        if planar:
            c, cc = c[None], cc[None]
        return finish_step(c, cc, clip, fraction, self._lo, self._hi, self._count, self.shift, self.levels,
                           self.whole, source, planar, *self._tmp)

    def finish_step(self, c, cc, clip, fraction):
        """End of a step in one call: clip level 1 (if ``clip``), renew the levels, and write the next
        step's frozen dilatation factor on the new top level: ``cc = C > 1/2`` (Weymouth & Yue), or
        the fraction itself with pure cells at 0 or 1 (``fraction``). Returns (volume added, removed)
        by the clip, in cell units."""
        return self._finish(c, cc, clip, fraction, 2 + self.shift)

    def region(self, level):
        """Level ``level``'s runs as a :class:`trackbench.flows.Region` (the faces a sweep reads): views
        of the tables, so the one object serves every step."""
        regions = self.__dict__.setdefault("_regions", {})
        if level not in regions:
            from trackbench.flows import Region

            regions[level] = Region(self.lo[level], self.hi[level], self.count[level])
        return regions[level]

    def cells(self, level):
        """Number of cells in ``level`` (for the benchmarks' record)."""
        return int((self.hi[level] - self.lo[level])[np.arange(self.lo.shape[2])[None, :]
                                                     < self.count[level][:, None]].sum())


@njit(cache=True)
def mark_rows(c, lo, hi, count, source, planar):
    """Level 0 from the cells of level ``source`` (the whole grid if ``source < 0``) of an
    (nz, ny, nx) field (a 2D field as one plane, ``planar``).

    A cell is marked if it is not pure (NaN too), or if it is pure with a face neighbour pure of
    the other kind (four in 2D, six in 3D; the outside of the grid is empty): a mixed neighbour is
    marked itself, which is enough. Written without short-circuits so that it compiles to selects.
    """
    nz, ny, nx = c.shape
    nruns = lo.shape[2]
    zero = np.zeros(nx)
    flag = np.zeros(nx + 1, np.bool_)
    for k in range(nz):
        for j in range(ny):
            r = k * ny + j
            count[0, r] = 0
            nrun = 1 if source < 0 else count[source, r]
            if nrun == 0:
                continue
            q = 0
            last = 0
            row = c[k, j]
            south = c[k, j - 1] if j > 0 else zero
            north = c[k, j + 1] if j + 1 < ny else zero
            down = c[k - 1, j] if k > 0 else zero
            up = c[k + 1, j] if k + 1 < nz else zero
            for kk in range(nrun):
                s = 0 if source < 0 else lo[source, r, kk]
                e = nx if source < 0 else hi[source, r, kk]
                for i in range(s, e):
                    v = pure_value(row[i])
                    w = 1.0 - v
                    left = pure_value(row[i - 1]) if i > 0 else 0.0
                    right = pure_value(row[i + 1]) if i < nx - 1 else 0.0
                    f = (((v != 0.0) & (v != 1.0)) | (left == w) | (right == w)
                         | (pure_value(south[i]) == w) | (pure_value(north[i]) == w))
                    if not planar:
                        f = f | (pure_value(down[i]) == w) | (pure_value(up[i]) == w)
                    flag[i] = f
                flag[e] = False
                start = -1
                for i in range(s, e + 1):
                    if flag[i]:
                        if start < 0:
                            start = i
                    elif start >= 0:
                        # append [start, i), merged with the last run within GAP or when the row is full
                        if q > 0 and (start <= last + GAP or q == nruns):
                            last = i
                            hi[0, r, q - 1] = i
                        else:
                            lo[0, r, q] = start
                            hi[0, r, q] = i
                            last = i
                            q += 1
                        start = -1
            count[0, r] = q


@njit(cache=True)
def grow(lo, hi, count, nx):
    """Levels 1..L: each the 3x3 dilation of the one below (2D).

    Row ``j`` of level ``l`` merges the runs of rows ``j - 1``, ``j`` and ``j + 1`` of level
    ``l - 1`` (each sorted) by a three-way walk on their starts, every run widened by one cell.
    """
    nlev, ny, nruns = lo.shape
    for lev in range(1, nlev):
        src = lev - 1
        for j in range(ny):
            k = 0
            last = 0
            ja = j - 1 if j > 0 else j
            jc = j + 1 if j + 1 < ny else j
            na = count[src, ja] if ja != j else 0
            nb = count[src, j]
            nc = count[src, jc] if jc != j else 0
            pa = 0
            pb = 0
            pc = 0
            big = nx + 8
            while pa < na or pb < nb or pc < nc:
                sa = lo[src, ja, pa] if pa < na else big
                sb = lo[src, j, pb] if pb < nb else big
                sc = lo[src, jc, pc] if pc < nc else big
                if sa <= sb and sa <= sc:
                    s0 = sa
                    e0 = hi[src, ja, pa]
                    pa += 1
                elif sb <= sc:
                    s0 = sb
                    e0 = hi[src, j, pb]
                    pb += 1
                else:
                    s0 = sc
                    e0 = hi[src, jc, pc]
                    pc += 1
                a = s0 - 1 if s0 > 0 else 0
                b = e0 + 1 if e0 < nx else nx
                # Append [a, b), merged with the last run within GAP or when the row is full (a superset
                # is safe). Written out: an inline helper made this loop 7x slower (40 vs 6 us at 256^2).
                if k > 0 and (a <= last + GAP or k == nruns):
                    if b > last:
                        last = b
                        hi[lev, j, k - 1] = b
                else:
                    lo[lev, j, k] = a
                    hi[lev, j, k] = b
                    last = b
                    k += 1
            count[lev, j] = k


@njit(cache=True, inline="always")
def _union3(slo, shi, scount, sl, ra, rb, rc, dlo, dhi, dcount, dl, rd, widen, nx):
    """Row ``rd`` of level ``dl`` of (``dlo``, ``dhi``, ``dcount``) := the union of rows ``ra``, ``rb``,
    ``rc`` of level ``sl`` of the source runs (``ra`` or ``rc`` equal to ``rb``: left out), each run
    widened by ``widen`` cells: the three-way walk on their starts of :func:`grow`. (Whole tables and
    level numbers, not views of a level: a view per call made the 3D dilation 10x slower.)"""
    nruns = dlo.shape[2]
    k = 0
    last = 0
    na = scount[sl, ra] if ra != rb else 0
    nb = scount[sl, rb]
    nc = scount[sl, rc] if rc != rb else 0
    if na == 0 and nb == 0 and nc == 0:
        dcount[dl, rd] = 0
        return
    pa = 0
    pb = 0
    pc = 0
    big = nx + 8
    while pa < na or pb < nb or pc < nc:
        sa = slo[sl, ra, pa] if pa < na else big
        sb = slo[sl, rb, pb] if pb < nb else big
        sc = slo[sl, rc, pc] if pc < nc else big
        if sa <= sb and sa <= sc:
            s0 = sa
            e0 = shi[sl, ra, pa]
            pa += 1
        elif sb <= sc:
            s0 = sb
            e0 = shi[sl, rb, pb]
            pb += 1
        else:
            s0 = sc
            e0 = shi[sl, rc, pc]
            pc += 1
        a = max(s0 - widen, 0)
        b = min(e0 + widen, nx)
        if k > 0 and (a <= last + GAP or k == nruns):
            if b > last:
                last = b
                dhi[dl, rd, k - 1] = b
        else:
            dlo[dl, rd, k] = a
            dhi[dl, rd, k] = b
            last = b
            k += 1
    dcount[dl, rd] = k


@njit(cache=True)
def grow_3d(lo, hi, count, nz, ny, nx, tlo, thi, tcount):
    """Levels 1..L on a 3D field: each the 3x3x3 dilation of the one below, as the union of the rows
    ``j - 1, j, j + 1`` of each plane (runs widened by one cell along x) into the scratch rows
    ``tlo, thi, tcount``, then the union of the planes ``k - 1, k, k + 1`` of those."""
    nlev = lo.shape[0]
    for lev in range(1, nlev):
        src = lev - 1
        for k in range(nz):
            for j in range(ny):
                r = k * ny + j
                _union3(lo, hi, count, src, r - 1 if j > 0 else r, r, r + 1 if j + 1 < ny else r,
                        tlo, thi, tcount, 0, r, 1, nx)
        for k in range(nz):
            for j in range(ny):
                r = k * ny + j
                _union3(tlo, thi, tcount, 0, r - ny if k > 0 else r, r, r + ny if k + 1 < nz else r,
                        lo, hi, count, lev, r, 0, nx)


@njit(cache=True)
def finish_step(c, cc, clip, fraction, lo, hi, count, shift, levels, whole, source, planar, tlo, thi, tcount):
    """:meth:`ActiveSet.finish_step` in one numba call on an (nz, ny, nx) field (2D: one plane, ``planar``): the
    clip on level 1, then (unless ``whole``) the new level 0 from a scan of level ``source`` (the whole
    grid if ``source < 0``) and its dilations, then the dilatation factor on the top level."""
    added = 0.0
    removed = 0.0
    if clip:
        added, removed = clip_on(c.reshape(-1), c.shape[-1], lo[shift:], hi[shift:], count[shift:], 1)
    if not whole:
        nz, ny, nx = c.shape
        mark_rows(c, lo, hi, count, source, planar)
        if planar:
            grow(lo, hi, count, nx)
        else:
            grow_3d(lo, hi, count, nz, ny, nx, tlo, thi, tcount)
    indicator_on(c, cc, fraction, lo[shift:], hi[shift:], count[shift:], levels)
    return added, removed


@njit(cache=True)
def indicator_on(c, out, fraction, lo, hi, count, lev):
    """``out = (c > 1/2)`` (or ``out = pure_value(c)`` if ``fraction``) on the cells of level ``lev``."""
    nx = c.shape[-1]
    cf = c.reshape(-1)
    of = out.reshape(-1)
    for r in range(count.shape[1]):
        for k in range(count[lev, r]):
            for p in range(r * nx + lo[lev, r, k], r * nx + hi[lev, r, k]):
                v = cf[np.uint64(p)]
                of[np.uint64(p)] = pure_value(v) if fraction else (1.0 if v > 0.5 else 0.0)


@njit(cache=True, inline="always")
def clip_cell(v):
    """(clipped value, volume added, volume removed) of one cell: [0, 1], the change counted. Only what
    lies outside [0, 1] moves (round-off of 1e-17 or so in the default form): fractions within
    :data:`SNAP` of 0 or 1 inside it keep their value. Selects and one exit, so that the loops around
    it vectorise; a NaN fails every comparison and stays NaN."""
    w = 0.0 if v < 0.0 else v
    w = 1.0 if v > 1.0 else w
    d = w - v                          # > 0: volume added, < 0: removed (0 for a NaN: w = v)
    d = 0.0 if d != d else d
    added = d if d > 0.0 else 0.0
    removed = -d if d < 0.0 else 0.0
    return w, added, removed


@njit(cache=True, fastmath={"reassoc", "nsz", "contract"})
def clip_on(c, nx, lo, hi, count, lev):
    """:func:`clip_cell` on the cells of level ``lev`` of the flat field ``c`` (outside it, C is pure)."""
    added = 0.0
    removed = 0.0
    for r in range(count.shape[1]):
        for k in range(count[lev, r]):
            for p in range(r * nx + lo[lev, r, k], r * nx + hi[lev, r, k]):
                w, a, d = clip_cell(c[np.uint64(p)])
                c[np.uint64(p)] = w
                added += a
                removed += d
    return added, removed
