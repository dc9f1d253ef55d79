"""Node velocities of a time-dependent field on the narrow band only.

The default level set (HJ-WENO5, advective form, node velocity the mean of the two face
velocities; :mod:`.weno`, :func:`.weno.advect_stage_hj`) reads the node velocities ``un``,
``vn`` of the band's nodes and of no others. A field that declares nothing about its time
dependence (:func:`trackbench.trackers.vof.band_courant.band_kind`) is evaluated afresh at each
of the three Runge-Kutta stages; on the whole extended grid that is a numpy evaluation at every
corner, about 20 times the cost of the band's step at 256^2. Here it is evaluated only at the
corners of the band's rows (or the midpoints of their faces), with the VOF trackers' band
evaluation (:class:`trackbench.trackers.vof.band_courant.BandCourant` on the level-set grid, with
unit factors so that it returns the face velocities themselves), and the node velocities follow
with the whole grid's expressions, ``un = 0.5 (u[:, 1:] + u[:, :-1])``,
``vn = 0.5 (v[1:, :] + v[:-1, :])``, node by node: bitwise the whole grid's values there.

A separable field ``a(t) u_s`` has its steady node velocities computed once (whole grid); each
stage scales them on the band's nodes only.

The band's speed (:func:`band_speed`: the largest face or node velocity of the band's rows)
bounds how far the interface moves in a step (it lies inside the band), and decides, for these
fields, when the band is rebuilt; the whole-grid evaluation of the same field takes the same
speed from its arrays, so the two paths give the same run.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from trackbench.trackers.vof.band_courant import BandCourant


@njit(cache=True)
def runs_table(rows, ny):
    """The band's rows ``(j, i0, i1)`` (row-major, maximal runs) as the active set's tables
    ``lo``, ``hi`` (1, ny, k) and ``count`` (1, ny) of level 0 (trackers/vof/active.py)."""
    count = np.zeros((1, ny), dtype=np.int64)
    for k in range(rows.shape[0]):
        count[0, rows[k, 0]] += 1
    width = 1
    for j in range(ny):
        width = max(width, count[0, j])
    lo = np.zeros((1, ny, width), dtype=np.int64)
    hi = np.zeros((1, ny, width), dtype=np.int64)
    fill = np.zeros(ny, dtype=np.int64)
    for k in range(rows.shape[0]):
        j = rows[k, 0]
        lo[0, j, fill[j]] = rows[k, 1]
        hi[0, j, fill[j]] = rows[k, 2]
        fill[j] += 1
    return lo, hi, count


@njit(cache=True)
def node_velocities(u, v, rows, un, vn):
    """``un``, ``vn`` at the nodes of ``rows`` from the face velocities ``u`` (ny, nx + 1) and
    ``v`` (ny + 1, nx): the means of the two faces, in the whole grid's order of operations.
    Returns :func:`band_speed` of the result (the same function the whole-grid path measures with)."""
    for k in range(rows.shape[0]):
        j = rows[k, 0]
        for i in range(rows[k, 1], rows[k, 2]):
            un[j, i] = 0.5 * (u[j, i + 1] + u[j, i])
            vn[j, i] = 0.5 * (v[j + 1, i] + v[j, i])
    return band_speed(u, v, un, vn, rows)


@njit(cache=True)
def scale_nodes(uns, vns, a, rows, un, vn):
    """``un = a uns``, ``vn = a vns`` at the nodes of ``rows`` (a separable field's stage)."""
    for k in range(rows.shape[0]):
        j = rows[k, 0]
        for i in range(rows[k, 1], rows[k, 2]):
            un[j, i] = uns[j, i] * a
            vn[j, i] = vns[j, i] * a


@njit(cache=True)
def band_speed(u, v, un, vn, rows):
    """The largest ``|u|``, ``|v|`` over the faces and ``|un|``, ``|vn|`` over the nodes of ``rows``."""
    top = 0.0
    for k in range(rows.shape[0]):
        j = rows[k, 0]
        i0 = rows[k, 1]
        i1 = rows[k, 2]
        for i in range(i0, i1 + 1):
            top = max(top, abs(u[j, i]))
        for i in range(i0, i1):
            top = max(top, abs(v[j, i]), abs(v[j + 1, i]), abs(un[j, i]), abs(vn[j, i]))
    return top


class BandNodeVelocity:
    """Stage node velocities of an undeclared field on the level set's band (module docstring).

    Keeps ``stages + 1`` pairs of node arrays in turn, so that the stages of one step never
    share one (the oldest pair is reused first). The tables of the band's rows are made again
    when the band is rebuilt (:meth:`set_rows`).
    """

    def __init__(self, ls_grid, stages):
        self.grid = ls_grid
        self.band = BandCourant(ls_grid)
        shape = (ls_grid.ny, ls_grid.nx)
        self.pairs = [(np.full(shape, np.nan), np.full(shape, np.nan)) for _ in range(stages + 1)]
        self.turn = 0
        self.rows = None
        self.table = None

    def set_rows(self, rows):
        self.rows = rows
        lo, hi, count = runs_table(rows, self.grid.ny)
        self.table = _Table(lo, hi, count)

    def _next_pair(self):
        self.turn = (self.turn + 1) % len(self.pairs)
        return self.pairs[self.turn]

    def evaluate(self, flow, t):
        """``(umax, un, vn)`` of ``flow`` at ``t`` on the band's nodes, or None if the field's
        values are not float64 (the caller then evaluates on the whole grid)."""
        out = self.band.evaluate(flow, t, None, self.table, 0, factors=(1.0, 1.0))
        if out is None:
            return None
        u, v, _ = out
        un, vn = self._next_pair()
        return node_velocities(u, v, self.rows, un, vn), un, vn

    def scale(self, uns, vns, a):
        """``(un, vn)``: a separable field's steady node velocities times ``a`` on the band's nodes."""
        un, vn = self._next_pair()
        scale_nodes(uns, vns, a, self.rows, un, vn)
        return un, vn


class _Table:
    """The attributes :class:`BandCourant` reads of an active set: ``lo``, ``hi``, ``count``."""

    __slots__ = ("lo", "hi", "count")

    def __init__(self, lo, hi, count):
        self.lo, self.hi, self.count = lo, hi, count
