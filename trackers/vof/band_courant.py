"""Band-only evaluation of an undeclared velocity field: the face Courant numbers a sweep reads, no others.

A field that declares nothing about its time dependence (no ``time_dependent = False``, no
``field_key``, not separable; :class:`trackbench.flows.VelocityField`) is evaluated afresh at every
step. On the whole grid that is a numpy evaluation at every cell corner (or face), several times
the cost of an active-set VOF step at 256^2. The sweeps on the active set (trackers/vof/active.py)
read the face Courant numbers of the cells of one level only (the tracker's ``courant_level``:
1 for the donor-flux methods, 3 for FCT; with Strang splitting the levels start one dilation
further out, which the shifted ``lo``/``hi`` already hold), so only those faces are evaluated:

1. :func:`gather` lists the x and y faces of the cells of that level (each once) and either the
   cell corners they need (from a stream function) or their own midpoints (from ``velocity``),
   copying the coordinates into 1-D arrays;
2. the field is evaluated on those arrays in one vectorised call;
3. :func:`scatter_psi` / :func:`scatter_velocity` write the Courant numbers of the listed faces
   with the expressions of :meth:`trackbench.flows.VelocityField.face_velocities` followed by the
   driver's ``u * (dt / dx)``, operation for operation, so each value is bitwise the one of the
   whole-grid evaluation provided the field is pointwise (each output element depends on the same
   element of ``x`` and ``y`` alone, as numpy's elementwise functions are; tests/test_vof_active.py
   checks that on whole runs).

Guard: every face outside the current list holds NaN (the previous step's faces are reset
first), so a sweep that read a face beyond its declared level would put a NaN into ``C``, and
the run loop's finiteness check would stop the run instead of it going on with a stale value.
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
    """Sum over the runs of level ``lev`` of (cells + 1): bounds the x faces; twice it bounds the
    y faces and the corners."""
    total = 0
    for j in range(count.shape[1]):
        for k in range(count[lev, j]):
            total += hi[lev, j, k] - lo[lev, j, k] + 1
    return total


@njit(cache=True)
def gather(lo, hi, count, lev, ax, ay, hx, half, xlist, ylist, prev, psi, clist, corners, xf, yf, xc, yc, xs, ys,
           xs2, ys2):
    """List this step's faces and their evaluation points; returns (x faces, y faces, corners).

    ``ax`` (ny, nx + 1), ``ay`` (ny + 1, nx) and, if ``half``, ``hx`` (shaped like ``ax``) are the
    Courant arrays, NaN outside the previous call's faces (``prev[0]``, ``prev[1]`` of them, their
    flat numbers in ``xlist``, ``ylist``); those are reset to NaN first, so that a NaN marks a face
    not yet listed (a y face is shared by two rows of cells; the x faces of a row's runs are
    distinct, since runs are disjoint and never adjacent). ``psi`` is the flat (ny + 1) (nx + 1)
    corner buffer, NaN outside the previous call's corners (``prev[2]``, in ``clist``), reset the
    same way. With ``corners``, the points are the cell corners of the listed faces (``xs, ys`` =
    ``xf[i], yf[j]``); otherwise the x-face midpoints ``(xf[i], yc[j])`` in ``xs, ys`` and the
    y-face midpoints ``(xc[i], yf[j])`` in ``xs2, ys2``. Integer divisions are avoided: they cost
    more than the rest of the loop.
    """
    ny = ax.shape[0]
    nx = ay.shape[1]
    axf = ax.reshape(-1)
    ayf = ay.reshape(-1)
    hxf = hx.reshape(-1)
    for q in range(prev[0]):
        axf[xlist[q]] = np.nan
        if half:
            hxf[xlist[q]] = np.nan
    for q in range(prev[1]):
        ayf[ylist[q]] = np.nan
    for q in range(prev[2]):
        psi[clist[q]] = np.nan
    mx = 0
    my = 0
    m = 0
    for j in range(ny):
        for k in range(count[lev, j]):
            s = lo[lev, j, k]
            e = hi[lev, j, k]
            for i in range(s, e + 1):
                f = j * (nx + 1) + i
                axf[f] = 0.0
                xlist[mx] = f
                if not corners:
                    xs[mx] = xf[i]
                    ys[mx] = yc[j]
                mx += 1
            for r in range(j, j + 2):
                for i in range(s, e):
                    f = r * nx + i
                    if ayf[f] != ayf[f]:
                        ayf[f] = 0.0
                        ylist[my] = f
                        if not corners:
                            xs2[my] = xc[i]
                            ys2[my] = yf[r]
                        my += 1
            if corners:
                for r in range(j, j + 2):
                    for i in range(s, e + 1):
                        cn = r * (nx + 1) + i
                        if psi[cn] != psi[cn]:
                            psi[cn] = 0.0
                            clist[m] = cn
                            xs[m] = xf[i]
                            ys[m] = yf[r]
                            m += 1
    prev[0] = mx
    prev[1] = my
    prev[2] = m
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
        self.prev = np.zeros(3, dtype=np.int64)
        self._size = 0
        self._grow(1024)
        self.points = 0  # evaluation points of the last step (for the benchmark's record)

    def _grow(self, size):
        old = self._size
        xl = np.zeros(size, dtype=np.int64)
        yl = np.zeros(2 * size, dtype=np.int64)
        cl = np.zeros(2 * size, dtype=np.int64)
        if old:
            xl[:old] = self.xlist     # the previous call's faces and corners are still to be reset
            yl[:2 * old] = self.ylist
            cl[:2 * old] = self.clist
        self.xlist, self.ylist, self.clist = xl, yl, cl
        self.xs = np.zeros(2 * size)
        self.ys = np.zeros(2 * size)
        self.xs2 = np.zeros(2 * size)
        self.ys2 = np.zeros(2 * size)
        self._size = size

    def evaluate(self, flow, t, dt, act, level):
        """``(ax, ay, hx)`` at time ``t`` on the faces of the cells of ``act``'s level ``level``
        (``hx`` is None unless ``half``); NaN on every other face.

        Returns None, with the buffers left consistent, if the field's values cannot be used as
        they are (a stream function or velocity of another dtype than float64, whose whole-grid
        arithmetic would differ): the caller then evaluates on the whole grid.
        """
        g = self.grid
        need = capacity(act.lo, act.hi, act.count, level)
        if need > self._size:
            self._grow(max(need, 2 * self._size))
        corners = flow.has_stream_function
        args = (act.lo, act.hi, act.count, level, self.ax, self.ay, self.hx, self.half, self.xlist, self.ylist,
                self.prev, self.psi, self.clist)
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
