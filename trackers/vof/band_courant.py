"""Band-only evaluation of an undeclared velocity field: the face Courant numbers a sweep reads, no others.

A field that declares nothing about its time dependence (no ``time_dependent = False``, no
``field_key``, not separable; :class:`trackbench.flows.VelocityField`) is evaluated afresh at every
step. On the whole grid that is a numpy evaluation at every cell corner (or face), several times
the cost of an active-set VOF step at 256^2. The sweeps on the active set (trackers/vof/active.py)
read the face Courant numbers of the cells of one level only (the tracker's ``courant_level``:
1 for the donor-flux methods, 3 for FCT; with Strang splitting the levels start one dilation
further out, which the shifted ``lo``/``hi`` already hold), so only those faces are evaluated:

1. :func:`gather` takes the runs of that level and lists, each once, either the cell corners of
   their cells (from a stream function) or the midpoints of their x and y faces (from
   ``velocity`` alone), copying the coordinates into 1-D arrays;
2. the field is evaluated on those arrays in one vectorised call, at the time the driver asks
   for (``t + dt/2``);
3. :func:`scatter_psi` / :func:`scatter_velocity` write the Courant numbers of those faces with
   the expressions of :meth:`trackbench.flows.VelocityField.face_velocities` followed by the
   driver's ``u * (dt / dx)``, operation for operation, so each value is bitwise the one of the
   whole-grid evaluation provided the field is pointwise: each output element depends on the same
   element of ``x`` and ``y`` alone, as numpy's elementwise functions do (tests/test_vof_active.py
   checks that property of numpy, and the fields over whole runs, on every VOF tracker). A field
   that is not pointwise (one that looks at the shape of its input, say) needs
   ``tracker.band_velocity = False``.

Guard: every face outside this step's runs holds NaN (the previous step's faces are reset
first), so a sweep that read a face beyond its declared level would put a NaN into ``C``, and
the run loop's finiteness check would stop the run instead of it going on with a stale value.
Cost: O(band) per step; no grid-sized array besides the two Courant arrays (and Strang's half).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from trackbench.flows import VelocityField


def band_kind(flow):
    """How a band may take ``flow``'s velocities: ``("undeclared", None)``, ``("separable", (steady,
    amplitude))`` or ``(None, None)`` (the whole grid's cached path).

    Both band forms need a field that changes at every time (``time_dependent`` and the base
    class's ``field_key``: a piecewise-steady field keeps its whole-grid faces, reused across
    band rebuilds). ``separable``: ``a(t) u_s``, whose steady part is scaled on the band.
    ``undeclared``: a field that declares nothing else and does not override
    ``face_velocities``, so that evaluating it on the band is the whole-grid computation.
    """
    cls = type(flow)
    if not flow.time_dependent or getattr(cls, "field_key", None) is not VelocityField.field_key:
        return None, None
    sep = flow.separable()
    if sep is not None:
        return "separable", sep
    if getattr(cls, "face_velocities", None) is VelocityField.face_velocities:
        return "undeclared", None
    return None, None


@njit(cache=True)
def capacity(lo, hi, count, lev):
    """(runs, sum over them of cells + 1) of level ``lev``: the second bounds the x faces, and twice
    it the y faces and the corners."""
    runs = 0
    total = 0
    for j in range(count.shape[1]):
        runs += count[lev, j]
        for k in range(count[lev, j]):
            total += hi[lev, j, k] - lo[lev, j, k] + 1
    return runs, total


@njit(cache=True)
def reset_and_record(lo, hi, count, lev, ax, ay, hx, half, runs, prev):
    """Set the faces of the previous call's runs ``runs[:prev[0]]`` back to NaN and record level
    ``lev``'s runs in their place (``(j, s, e)``: row ``j``, cells ``s <= i < e``); returns their number."""
    for q in range(prev[0]):
        j = runs[q, 0]
        s = runs[q, 1]
        e = runs[q, 2]
        for i in range(s, e + 1):
            ax[j, i] = np.nan
        if half:
            for i in range(s, e + 1):
                hx[j, i] = np.nan
        for i in range(s, e):
            ay[j, i] = np.nan
            ay[j + 1, i] = np.nan
    nrun = 0
    for j in range(ax.shape[0]):
        for k in range(count[lev, j]):
            runs[nrun, 0] = j
            runs[nrun, 1] = lo[lev, j, k]
            runs[nrun, 2] = hi[lev, j, k]
            nrun += 1
    prev[0] = nrun
    return nrun


@njit(cache=True)
def unchanged(lo, hi, count, lev, runs, prev):
    """Whether level ``lev``'s runs are the recorded ones ``runs[:prev[0]]`` (then the faces, the
    corners and the points listed for them are too, and :func:`gather` can be skipped)."""
    q = 0
    nrun = prev[0]
    for j in range(count.shape[1]):
        for k in range(count[lev, j]):
            if q >= nrun or runs[q, 0] != j or runs[q, 1] != lo[lev, j, k] or runs[q, 2] != hi[lev, j, k]:
                return False
            q += 1
    return q == nrun


@njit(cache=True)
def scale_steady(lo, hi, count, lev, ax, ay, hx, half, runs, prev, su, sv, a):
    """A separable field's Courant numbers ``a su``, ``a sv`` (``hx = 0.5 a su``) on the faces of
    level ``lev``'s runs only, after resetting the previous call's (:func:`reset_and_record`):
    elementwise the products of the whole grid's ``np.multiply(su, a)``."""
    nrun = reset_and_record(lo, hi, count, lev, ax, ay, hx, half, runs, prev)
    for q in range(nrun):
        j = runs[q, 0]
        s = runs[q, 1]
        e = runs[q, 2]
        for i in range(s, e + 1):
            ax[j, i] = su[j, i] * a
        if half:
            for i in range(s, e + 1):
                hx[j, i] = 0.5 * ax[j, i]
        for i in range(s, e):
            ay[j, i] = sv[j, i] * a
            ay[j + 1, i] = sv[j + 1, i] * a


@njit(cache=True)
def gather(lo, hi, count, lev, ax, ay, hx, half, runs, prev, offs, xlist, ylist, corners, xf, yf, xc, yc,
           xs, ys, xs2, ys2):
    """Reset the previous call's faces, record this call's runs and list its evaluation points;
    returns (x faces, y faces, corners) listed.

    ``ax`` (ny, nx + 1), ``ay`` (ny + 1, nx) and ``hx`` (shaped like ``ax``; used only if ``half``)
    hold NaN except on the faces of the cells of the previous call's runs ``runs[:prev[0]]``
    (``(j, s, e)``: row ``j``, cells ``s <= i < e``); those are reset to NaN first, and this
    call's runs recorded in their place.

    With ``corners``: the cell corners of the runs, each once, in ``xs, ys`` (``xf[i], yf[r]``).
    Corner row ``r`` is shared by the runs of cell rows ``r - 1`` (their top corners) and ``r``
    (their bottom ones); both lists are sorted, so one merge walk gives their union as contiguous
    ranges, and ``offs[q] = (bottom, top)`` is where corner ``s`` of run ``q``'s bottom and top
    rows was put: corners ``s..e`` of each follow it in order.

    Otherwise the faces: the x faces in ``xlist`` (flat numbers) and their midpoints
    ``(xf[i], yc[j])`` in ``xs, ys`` (distinct: runs are disjoint and never adjacent), the y faces
    each once (a NaN marks one not yet listed) in ``ylist`` and ``(xc[i], yf[r])`` in ``xs2, ys2``.
    """
    ny = ax.shape[0]
    nx = ay.shape[1]
    w = nx + 1
    nrun = reset_and_record(lo, hi, count, lev, ax, ay, hx, half, runs, prev)
    mx = 0
    my = 0
    m = 0
    if corners:
        a0 = 0                      # the runs of cell row r - 1 are runs[a0:a1]
        a1 = 0
        b0 = 0                      # those of cell row r, runs[b0:b1]
        for r in range(ny + 1):
            b1 = b0
            while b1 < nrun and runs[b1, 0] == r:
                b1 += 1
            pa = a0
            pb = b0
            us = -2                 # the range being emitted: corners us..ue, corner us at offset uoff
            ue = -2
            uoff = 0
            while pa < a1 or pb < b1:
                # the run that starts first: from the row below (its top corners) or this row
                below = pb >= b1 or (pa < a1 and runs[pa, 1] <= runs[pb, 1])
                q = pa if below else pb
                s = runs[q, 1]
                e = runs[q, 2]
                if s > ue:          # a new range
                    us = s
                    ue = s - 1
                    uoff = m
                for i in range(ue + 1, e + 1):
                    xs[m] = xf[i]
                    ys[m] = yf[r]
                    m += 1
                if e > ue:
                    ue = e
                if below:
                    offs[q, 1] = uoff + (s - us)
                    pa += 1
                else:
                    offs[q, 0] = uoff + (s - us)
                    pb += 1
            a0 = b0
            a1 = b1
            b0 = b1
    else:
        for q in range(nrun):
            j = runs[q, 0]
            s = runs[q, 1]
            e = runs[q, 2]
            for i in range(s, e + 1):
                xlist[mx] = j * w + i
                xs[mx] = xf[i]
                ys[mx] = yc[j]
                mx += 1
            for r in range(j, j + 2):
                for i in range(s, e):
                    if ay[r, i] != ay[r, i]:
                        ay[r, i] = 0.0
                        ylist[my] = r * nx + i
                        xs2[my] = xc[i]
                        ys2[my] = yf[r]
                        my += 1
    return mx, my, m


@njit(cache=True)
def scatter_psi(values, runs, nrun, offs, ax, ay, hx, half, dx, dy, kx, ky):
    """Courant numbers on the faces of the runs from the stream function ``values`` at their corners.

    ``u = (psi[j + 1, i] - psi[j, i]) / dy``, ``v = -(psi[j, i + 1] - psi[j, i]) / dx``
    (:meth:`trackbench.flows.VelocityField.face_velocities`), then ``a = u kx`` with ``kx = dt / dx``
    (and ``v ky``), and ``hx = 0.5 a`` for Strang's half sweeps; the corners of run ``q`` are
    ``values[offs[q, 0]:]`` (bottom row) and ``values[offs[q, 1]:]`` (top row), from ``s`` on (:func:`gather`).
    A y face shared by two rows of cells is written twice, alike.
    """
    for q in range(nrun):
        j = runs[q, 0]
        s = runs[q, 1]
        e = runs[q, 2]
        ob = offs[q, 0] - s
        ot = offs[q, 1] - s
        for i in range(s, e + 1):
            u = (values[ot + i] - values[ob + i]) / dy
            ax[j, i] = u * kx
        if half:
            for i in range(s, e + 1):
                hx[j, i] = 0.5 * ax[j, i]
        for i in range(s, e):
            v = -(values[ob + i + 1] - values[ob + i]) / dx
            ay[j, i] = v * ky
        for i in range(s, e):
            v = -(values[ot + i + 1] - values[ot + i]) / dx
            ay[j + 1, i] = v * ky


@njit(cache=True)
def scatter_velocity(u, v, xlist, mx, ylist, my, ax, ay, hx, half, kx, ky):
    """Courant numbers of the listed faces from ``u`` at the x-face midpoints (the first ``mx``
    points) and ``v`` at the y-face midpoints (the next ``my``): ``a = u kx``, ``v ky``, ``hx = 0.5 a``."""
    axf = ax.reshape(-1)
    ayf = ay.reshape(-1)
    hxf = hx.reshape(-1)
    for q in range(mx):
        axf[xlist[q]] = u[q] * kx
        if half:
            hxf[xlist[q]] = 0.5 * axf[xlist[q]]
    for q in range(my):
        ayf[ylist[q]] = v[mx + q] * ky


class BandCourant:
    """Face Courant numbers of an undeclared field on the faces of one active level (module docstring).

    Parameters
    ----------
    grid : trackbench.flows.Grid
    half : bool
        Also write ``hx = 0.5 ax`` (Strang's half x sweeps) on the listed x faces.
    """

    def __init__(self, grid, half=False):
        ny, nx = grid.ny, grid.nx
        self.grid = grid
        self.half = half
        self.ax = np.full((ny, nx + 1), np.nan)
        self.ay = np.full((ny + 1, nx), np.nan)
        self.hx = np.full((ny, nx + 1), np.nan) if half else self.ax
        self.prev = np.zeros(1, dtype=np.int64)
        self.runs = np.zeros((0, 3), dtype=np.int64)
        self.offs = np.zeros((0, 2), dtype=np.int64)
        self._size = 0
        self._gathered = None   # (corners, mx, my, m) of the last gather, whose runs are runs[:prev[0]]
        self.points = 0  # evaluation points of the last step (for the benchmark's record)

    def _grow(self, nrun, size):
        if nrun > len(self.runs):
            rows = max(nrun, 2 * len(self.runs), 64)
            runs = np.zeros((rows, 3), dtype=np.int64)
            runs[:len(self.runs)] = self.runs     # the previous call's runs are still to be reset
            self.runs = runs
            self.offs = np.zeros((rows, 2), dtype=np.int64)
        if size > self._size:
            size = max(size, 2 * self._size, 1024)
            self.xlist = np.zeros(size, dtype=np.int64)
            self.ylist = np.zeros(2 * size, dtype=np.int64)
            self.xs, self.ys, self.xs2, self.ys2 = (np.zeros(2 * size) for _ in range(4))
            self._size = size

    def scale(self, su, sv, a, act, level):
        """``(ax, ay, hx)`` of a separable field ``a(t) u_s``: the steady Courant numbers ``su``,
        ``sv`` (whole grid, computed once) times ``a`` on the faces of ``act``'s level ``level``
        only; NaN on every other face (the same guard as :meth:`evaluate`)."""
        nrun, _ = capacity(act.lo, act.hi, act.count, level)
        if nrun > len(self.runs):
            self._grow(nrun, 0)
        scale_steady(act.lo, act.hi, act.count, level, self.ax, self.ay, self.hx, self.half, self.runs, self.prev,
                     su, sv, a)
        self._gathered = None
        self.points = 0
        return self.ax, self.ay, (self.hx if self.half else None)

    def evaluate(self, flow, t, dt, act, level, factors=None):
        """``(ax, ay, hx)`` at time ``t`` on the faces of the cells of ``act``'s level ``level``
        (``hx`` is None unless ``half``); NaN on every other face.

        ``factors = (kx, ky)`` replaces ``(dt / dx, dt / dy)``: ``(1.0, 1.0)`` gives the face
        velocities themselves (``u * 1.0`` is ``u``), as the level set's band takes them.

        Returns None, with the buffers left consistent, if the stream function's values are not
        float64 (the whole grid takes their differences in their own dtype, which the band could
        not reproduce): the caller then evaluates on the whole grid.
        """
        g = self.grid
        corners = flow.has_stream_function
        last = self._gathered
        # The same runs as the last call (most steps: the interface crosses few cell edges per step):
        # the same points, listed in the same order, so no gather; the faces are overwritten below.
        reuse = last is not None and last[0] == corners and unchanged(act.lo, act.hi, act.count, level,
                                                                      self.runs, self.prev)
        if reuse:
            mx, my, m = last[1:]
            nrun = int(self.prev[0])
        else:
            nrun, need = capacity(act.lo, act.hi, act.count, level)
            if nrun > len(self.runs) or need > self._size:
                self._grow(nrun, need)
        # after any growth: the buffers may be new
        args = (act.lo, act.hi, act.count, level, self.ax, self.ay, self.hx, self.half, self.runs, self.prev,
                self.offs, self.xlist, self.ylist)
        grid = (g.x_faces, g.y_faces, g.x, g.y, self.xs, self.ys, self.xs2, self.ys2)
        if not reuse:
            mx, my, m = gather(*args, corners, *grid)
            self._gathered = (corners, mx, my, m)
        kx, ky = (dt / g.dx, dt / g.dy) if factors is None else factors
        if corners:
            values = flow.stream_function(self.xs[:m], self.ys[:m], t)
            if values is not None:
                if not (type(values) is np.ndarray and values.shape == (m,)):
                    values = np.broadcast_to(values, (m,))
                if values.dtype != np.float64:
                    return None
                scatter_psi(values, self.runs, nrun, self.offs, self.ax, self.ay, self.hx, self.half, g.dx, g.dy,
                            kx, ky)
                self.points = m
                return self.ax, self.ay, (self.hx if self.half else None)
            # A stream function that answers None: face_velocities falls back to the velocity.
            mx, my, m = gather(*args, False, *grid)
            self._gathered = (False, mx, my, m)
        xs = np.concatenate((self.xs[:mx], self.xs2[:my]))
        ys = np.concatenate((self.ys[:mx], self.ys2[:my]))
        m = mx + my
        uv = flow.velocity(xs, ys, t)
        # face_velocities converts each component to float (np.ascontiguousarray(..., dtype=float)).
        u = np.asarray(np.broadcast_to(uv[0], (m,)), dtype=float)
        v = np.asarray(np.broadcast_to(uv[1], (m,)), dtype=float)
        scatter_velocity(u, v, self.xlist, mx, self.ylist, my, self.ax, self.ay, self.hx, self.half, kx, ky)
        self.points = m
        return self.ax, self.ay, (self.hx if self.half else None)
