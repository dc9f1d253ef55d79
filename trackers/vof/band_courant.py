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
Cost: O(band) per step, with one grid-sized corner buffer besides the two Courant arrays.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from trackbench.flows import VelocityField


def undeclared(flow) -> bool:
    """Whether ``flow`` is evaluated afresh at every step by :meth:`VelocityField.face_velocities` itself.

    True for a field that declares nothing (time-dependent, the base class's ``field_key``, not
    separable) and does not override ``face_velocities``: only then is the band evaluation the
    same computation as the whole-grid one. Any declared field keeps its own cached path.
    """
    cls = type(flow)
    return (bool(flow.time_dependent) and getattr(cls, "field_key", None) is VelocityField.field_key
            and getattr(cls, "face_velocities", None) is VelocityField.face_velocities and flow.separable() is None)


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
def gather(lo, hi, count, lev, ax, ay, hx, half, psi, runs, prev, clist, xlist, ylist, corners, xf, yf, xc, yc,
           xs, ys, xs2, ys2):
    """Reset the previous call's faces, record this call's runs and list its evaluation points;
    returns (x faces, y faces, corners) listed.

    ``ax`` (ny, nx + 1), ``ay`` (ny + 1, nx), ``hx`` (shaped like ``ax``; written only if ``half``)
    and the flat (ny + 1) (nx + 1) corner buffer ``psi`` hold NaN except on the faces and corners
    of the cells of the runs ``runs[:prev[0]]`` (rows ``(j, s, e)``, cells ``s <= i < e``) of the
    previous call; those are reset to NaN first, and this call's runs recorded in their place.
    With ``corners``: the cell corners of the runs, each once (a NaN marks one not yet listed; a
    row of corners is shared by two rows of cells), in ``clist`` (flat numbers) and ``xs, ys``
    (``xf[i], yf[j]``). Otherwise the faces: the x faces in ``xlist`` and their midpoints
    ``(xf[i], yc[j])`` in ``xs, ys`` (distinct: runs are disjoint and never adjacent), the y faces
    each once in ``ylist`` and ``(xc[i], yf[j])`` in ``xs2, ys2``.
    """
    ny = ax.shape[0]
    nx = ay.shape[1]
    w = nx + 1
    for q in range(prev[0]):
        j = runs[q, 0]
        s = runs[q, 1]
        e = runs[q, 2]
        for i in range(s, e + 1):
            ax[j, i] = np.nan
            psi[j * w + i] = np.nan
            psi[(j + 1) * w + i] = np.nan
        if half:
            for i in range(s, e + 1):
                hx[j, i] = np.nan
        for i in range(s, e):
            ay[j, i] = np.nan
            ay[j + 1, i] = np.nan
    nrun = 0
    mx = 0
    my = 0
    m = 0
    for j in range(ny):
        for k in range(count[lev, j]):
            s = lo[lev, j, k]
            e = hi[lev, j, k]
            runs[nrun, 0] = j
            runs[nrun, 1] = s
            runs[nrun, 2] = e
            nrun += 1
            if corners:
                for r in range(j, j + 2):
                    for i in range(s, e + 1):
                        cn = r * w + i
                        if psi[cn] != psi[cn]:
                            psi[cn] = 0.0
                            clist[m] = cn
                            xs[m] = xf[i]
                            ys[m] = yf[r]
                            m += 1
            else:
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
    prev[0] = nrun
    return mx, my, m


@njit(cache=True)
def scatter_psi(values, m, clist, psi, lo, hi, count, lev, ax, ay, hx, half, dx, dy, kx, ky):
    """Courant numbers on the faces of level ``lev`` from the stream function ``values`` at the listed corners.

    ``u = (psi[j + 1, i] - psi[j, i]) / dy``, ``v = -(psi[j, i + 1] - psi[j, i]) / dx``
    (:meth:`trackbench.flows.VelocityField.face_velocities`), then ``a = u kx`` with ``kx = dt / dx``
    (and ``v ky``), and ``hx = 0.5 a`` for Strang's half sweeps. Walks the runs, so that the rows
    are read and written in order (a y face shared by two rows is written twice, alike).
    """
    ny = ax.shape[0]
    nx = ay.shape[1]
    w = nx + 1
    for q in range(m):
        psi[clist[q]] = values[q]
    for j in range(ny):
        for k in range(count[lev, j]):
            s = lo[lev, j, k]
            e = hi[lev, j, k]
            for i in range(s, e + 1):
                u = (psi[(j + 1) * w + i] - psi[j * w + i]) / dy
                ax[j, i] = u * kx
            if half:
                for i in range(s, e + 1):
                    hx[j, i] = 0.5 * ax[j, i]
            for r in range(j, j + 2):
                for i in range(s, e):
                    v = -(psi[r * w + i + 1] - psi[r * w + i]) / dx
                    ay[r, i] = v * ky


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
        self.psi = np.full((ny + 1) * (nx + 1), np.nan)
        self.prev = np.zeros(1, dtype=np.int64)
        self.runs = np.zeros((0, 3), dtype=np.int64)
        self._size = 0
        self.points = 0  # evaluation points of the last step (for the benchmark's record)

    def _grow(self, nrun, size):
        if nrun > len(self.runs):
            runs = np.zeros((max(nrun, 2 * len(self.runs), 64), 3), dtype=np.int64)
            runs[:len(self.runs)] = self.runs     # the previous call's runs are still to be reset
            self.runs = runs
        if size > self._size:
            size = max(size, 2 * self._size, 1024)
            self.xlist = np.zeros(size, dtype=np.int64)
            self.ylist = np.zeros(2 * size, dtype=np.int64)
            self.clist = np.zeros(2 * size, dtype=np.int64)
            self.xs, self.ys, self.xs2, self.ys2 = (np.zeros(2 * size) for _ in range(4))
            self._size = size

    def evaluate(self, flow, t, dt, act, level):
        """``(ax, ay, hx)`` at time ``t`` on the faces of the cells of ``act``'s level ``level``
        (``hx`` is None unless ``half``); NaN on every other face.

        Returns None, with the buffers left consistent, if the stream function's values are not
        float64 (the whole grid takes their differences in their own dtype, which the band could
        not reproduce): the caller then evaluates on the whole grid.
        """
        g = self.grid
        nrun, need = capacity(act.lo, act.hi, act.count, level)
        if nrun > len(self.runs) or need > self._size:
            self._grow(nrun, need)
        corners = flow.has_stream_function
        args = (act.lo, act.hi, act.count, level, self.ax, self.ay, self.hx, self.half, self.psi, self.runs,
                self.prev, self.clist, self.xlist, self.ylist)
        grid = (g.x_faces, g.y_faces, g.x, g.y, self.xs, self.ys, self.xs2, self.ys2)
        mx, my, m = gather(*args, corners, *grid)
        kx, ky = dt / g.dx, dt / g.dy
        if corners:
            values = flow.stream_function(self.xs[:m], self.ys[:m], t)
            if values is not None:
                values = np.broadcast_to(values, (m,))
                if values.dtype != np.float64:
                    return None
                scatter_psi(values, m, self.clist, self.psi, act.lo, act.hi, act.count, level, self.ax, self.ay,
                            self.hx, self.half, g.dx, g.dy, kx, ky)
                self.points = m
                return self.ax, self.ay, (self.hx if self.half else None)
            # A stream function that answers None: face_velocities falls back to the velocity.
            mx, my, m = gather(*args, False, *grid)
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
