"""The split VOF sweep, written once: any axis, any number of dimensions, over runs of cells.

A sweep along array axis ``axis`` moves fluid across the faces normal to it. With ``a = u_f dt / h``
the face Courant numbers (:meth:`trackbench.flows.Sampler.courant`), ``F`` a method's face fluxes
(in cell volumes, signed along the axis) and ``cc`` the dilatation factor frozen at the start of the
step, every cell of the sweep's level 1 (trackers/vof/active.py) is updated by Weymouth & Yue 2010
(J. Comput. Phys. 229:2853, eq. 13):

    C <- C + (F[-] - F[+]) - cc (a[-] - a[+])

``[-]`` and ``[+]`` the cell's lower and upper face along ``axis``. Every face first takes the
donor-cell flux ``a C_donor``, with the donor's ``C`` at 0 or 1 if it is pure
(:func:`trackers.vof.active.pure_value`); the outgoing faces of a mixed donor then take what its
method reconstructs, ``(O-, O+) = outflows(c, r, i, a[-], a[+], axis, prm, work)``, the volumes
it gives through its lower face (if ``a[-] < 0``) and its upper face (if ``a[+] > 0``): an
``@njit`` function of the method (Youngs' PLIC, Hirt-Nichols' donor-acceptor flux, FLAIR, a
plugin's), ``c`` the field with its own shape, ``r`` the row, ``i`` the column. Outside the grid is
empty, so nothing flows in there, and what flows out is counted.

Where it is computed. The field is flat (``c.reshape(-1)``, C order) and walked row by row (a row:
all array axes but the last fixed); the neighbour of cell ``p`` along ``axis`` is ``p +- cs``,
``cs`` the axis's stride, so every inner loop is a unit-stride loop over a run ``[s, e)`` of a row,
whatever the axis: the y sweep streams memory like the x sweep (the x kernel on a transposed view
reads columns: bit-identical, but 8x slower at 256^2 and 22x at 1024^2 for youngs, 2.6x and 8.4x
for fct; docs/notes/2026-12-24-grid-sweeps-and-sampling.md). At row step ``r`` the fluxes of the
upper faces of row ``r``'s level-1 cells and of the lower faces of row ``r + roff``'s go into a
ring of face rows and row ``r``'s mixed donors overwrite theirs; row ``r - lag`` (its level-1 runs) is
then updated: its faces are final, and no reconstruction still to come reads it (a method's
stencil reaches ``reach`` rows: 1 in 2D, ``ny + 1`` in 3D). So the field is updated in place with
no copy. The whole grid is one run a row at every level; a third axis is one more value of ``axis``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .active import SNAP, mixed, pure_value, run_bounds

#: Array indices in the hot loops are cast to unsigned: numba then emits no negative-index
#: wraparound test per access, and the loops vectorise (a sweep at 256^2: 0.62 against 0.075 ms).
U = np.uint64


def ring_size(shape, quantities=6):
    """Floats of work space a sweep on a grid of ``shape`` needs, along any axis, for ``quantities``
    per cell (2 for a face-flux method, 6 for FCT): rings of at most ``3 R + 5`` rows, ``R`` the rows
    of a plane (1 in 2D), each row with a pad cell either side."""
    rows_per_plane = int(np.prod(shape[1:-1])) if len(shape) > 2 else 1
    return quantities * (3 * rows_per_plane + 5) * (shape[-1] + 2)


@njit(cache=True, inline="always")
def sweep_geometry(field, courant, dilatation, axis):
    """The flat views ``(c, a, cc)`` of a sweep along ``axis`` and its numbers ``(nx, rows, cs, fup,
    roff, na, reach, last)`` for a C-ordered ``field``: ``cs`` the cell stride along ``axis``; ``fup``
    from a cell's lower face to its upper one in the face array (the field's shape with one more along
    ``axis``); ``roff`` rows from a cell to its upper neighbour (0 along the last axis); ``na`` cells
    along ``axis``; ``reach`` rows a 3^d stencil spans; ``last`` whether ``axis`` is the last one."""
    shape = field.shape
    nd = len(shape)
    nx = shape[nd - 1]
    rows = 1
    for k in range(nd - 1):
        rows *= shape[k]
    cs = 1
    for k in range(axis + 1, nd):
        cs *= shape[k]
    last = axis == nd - 1
    reach = 0
    stride = 1
    for k in range(nd - 2, -1, -1):
        reach += stride
        stride *= shape[k]
    return (field.reshape(-1), courant.reshape(-1), dilatation.reshape(-1), nx, rows, cs, 1 if last else cs,
            0 if last else cs // nx, shape[axis], reach, last)


@njit(cache=True, inline="always")
def face_base(r, nx, last, roff, na):
    """Index in the face array (along the sweep's axis) of the lower face of cell 0 of row ``r``."""
    if last:
        return r * (nx + 1)
    return (r + (r // (na * roff)) * roff) * nx


@njit(cache=True, inline="always")
def along(r, roff, na):
    """Position of row ``r`` along a sweep axis other than the last (``roff`` rows per cell along it)."""
    return (r // roff) % na


@njit(cache=True, inline="always")
def _upper_faces(c, a, flux, cb, fu, upper, cs, s, e):
    """Donor-cell fluxes of the upper faces of cells ``s..e-1`` of a row (``cb`` its first cell, ``fu``
    its first upper face) along a sweep whose upper neighbour is ``cs`` cells on; returns the number of
    mixed cells among them."""
    nmixed = 0
    for i in range(s, e):
        f = a[U(fu + i)]
        v = c[U(cb + i)]
        w = c[U(cb + cs + i)]           # both loaded: the donor is a select, not a branch
        flux[U(upper + i)] = f * pure_value(v if f > 0.0 else w)
        nmixed += 1 if (v > SNAP) & (v < 1.0 - SNAP) else 0
    return nmixed


@njit(inline="always")
def face_flux_sweep(field, courant, dilatation, axis, lo, hi, count, ring, prm, work, outflows):
    """One sweep of a face-flux method in place (module docstring); returns the volume (cell units)
    that left through the grid's edges.

    ``field`` the fractions (C-contiguous, any number of axes), ``courant`` the face Courant numbers
    of ``axis`` (shaped like it with one more along ``axis``), ``dilatation`` the frozen ``cc``;
    ``lo``, ``hi``, ``count`` the active set's levels (level 1 swept); ``ring`` at least
    :func:`ring_size` floats; ``prm``, ``work`` the method's parameters and scratch.
    ``outflows(field, r, i, a[-], a[+], axis, prm, work)`` gives a mixed cell's ``(O-, O+)``.
    """
    c, a, cc, nx, rows, cs, fup, roff, na, reach, last = sweep_geometry(field, courant, dilatation, axis)
    lag = max(roff, reach)
    depth = lag + 2 * roff + 2              # face rows alive at once
    w = nx + 2
    flux = ring[:depth * w]                 # face fluxes, by face row (x faces 0..nx of a row at 0..nx)
    edge = 0.0
    for step in range(rows + lag):
        r = step
        if r < rows:
            cb = r * nx
            fb = face_base(r, nx, last, roff, na)       # the lower faces of row r ...
            m = 0 if last else along(r, roff, na)
            lower = ((fb // nx) % depth) * w + 1 if not last else (r % depth) * w + 1
            upper = lower if last else (((fb // nx) + roff) % depth) * w + 1   # ... and the upper ones
            top = not last and m == na - 1
            # Donor-cell fluxes a C_donor (pure cells at 0 or 1) of the faces the updates read: the
            # upper faces of row r's level-1 cells, and the lower ones of row r + roff's; with a count
            # of the mixed donors (most runs away from the interface have none).
            nmixed = 0
            if last:
                for k in range(count[1, r]):
                    s, e = run_bounds(lo, hi, 1, r, k)
                    for i in range(max(s, 1), min(e + 1, nx)):
                        f = a[U(fb + i)]
                        v = c[U(cb + i - 1)]
                        vr = c[U(cb + i)]
                        # The donor's value, then its pure value: one rounding a face (24% of the
                        # x sweep at 256^2 with a rounding of both cells). Both cells are loaded
                        # first, so that choosing the donor is a select, not a branch on the sign
                        # of the flow (at 200^2 the flux and update passes alone were 20% slower with a
                        # load under that branch).
                        flux[U(lower + i)] = f * pure_value(v if f > 0.0 else vr)
                        nmixed += 1 if (v > SNAP) & (v < 1.0 - SNAP) else 0
                    if s == 0:               # the grid's edges: the outside is empty
                        flux[lower] = min(a[fb], 0.0) * pure_value(c[cb])
                    if e == nx:
                        flux[lower + nx] = max(a[fb + nx], 0.0) * pure_value(c[cb + nx - 1])
                        nmixed += 1 if mixed(c[cb + nx - 1]) else 0
            else:
                for k in range(count[1, r]):
                    s, e = run_bounds(lo, hi, 1, r, k)
                    if m == 0:
                        for i in range(s, e):
                            flux[U(lower + i)] = min(a[U(fb + i)], 0.0) * pure_value(c[U(cb + i)])
                    if top:
                        for i in range(s, e):
                            v = c[U(cb + i)]
                            flux[U(upper + i)] = max(a[U(fb + fup + i)], 0.0) * pure_value(v)
                            nmixed += 1 if (v > SNAP) & (v < 1.0 - SNAP) else 0
                    else:
                        nmixed += _upper_faces(c, a, flux, cb, fb + fup, upper, cs, s, e)
                if not top:
                    # The lower faces of row r + roff's level-1 cells that row r's runs left out.
                    r2 = r + roff
                    k1 = 0
                    n1 = count[1, r]
                    for k in range(count[1, r2]):
                        i0, e = run_bounds(lo, hi, 1, r2, k)
                        while i0 < e:
                            while k1 < n1 and hi[1, r, k1] <= i0:
                                k1 += 1
                            if k1 < n1 and lo[1, r, k1] <= i0:
                                i0 = hi[1, r, k1]
                                continue
                            i1 = e if k1 >= n1 else min(e, lo[1, r, k1])
                            _upper_faces(c, a, flux, cb, fb + fup, upper, cs, i0, i1)
                            i0 = i1
            # The mixed donors' own outflows (they lie in level 0).
            for k in range(count[1, r] if nmixed > 0 else 0):
                s, e = run_bounds(lo, hi, 1, r, k)
                for i in range(s, e):
                    if mixed(c[U(cb + i)]):
                        alo = a[fb + i]
                        ahi = a[fb + fup + i]
                        dn, up = outflows(field, r, i, alo, ahi, axis, prm, work)
                        if alo <= 0.0:
                            flux[lower + i] = -dn
                        if ahi > 0.0:
                            flux[upper + i + (1 if last else 0)] = up
        r = step - lag
        if r >= 0:
            # Update row r: its faces are final, and no reconstruction still to come reads it.
            cb = r * nx
            fb = face_base(r, nx, last, roff, na)
            m = 0 if last else along(r, roff, na)
            lower = ((fb // nx) % depth) * w + 1 if not last else (r % depth) * w + 1
            upper = lower + 1 if last else (((fb // nx) + roff) % depth) * w + 1
            out = 0.0
            for k in range(count[1, r]):
                s, e = run_bounds(lo, hi, 1, r, k)
                for i in range(s, e):
                    c[U(cb + i)] += (flux[U(lower + i)] - flux[U(upper + i)]
                                     - cc[U(cb + i)] * (a[U(fb + i)] - a[U(fb + fup + i)]))
                # What crosses the grid's edges leaves for good: counted.
                if (m == 0 and not last) or (last and s == 0):
                    for i in range(s, s + 1 if last else e):
                        out -= flux[lower + i]
                if (m == na - 1 and not last) or (last and e == nx):
                    for i in range(e - 1 if last else s, e):
                        out += flux[upper + i]
            edge += out
    return edge

def apply_fluxes_ref(c, flux, a, cc, axis):
    """numpy form of the update above: ``C + (F[-] - F[+]) - cc (a[-] - a[+])`` along ``axis``, for the
    numpy references of the methods (``flux`` and ``a`` shaped like ``c`` with one more along ``axis``)."""
    lo = [slice(None)] * c.ndim
    hi = [slice(None)] * c.ndim
    lo[axis], hi[axis] = slice(None, -1), slice(1, None)
    lo, hi = tuple(lo), tuple(hi)
    return c + flux[lo] - flux[hi] - cc * (a[lo] - a[hi])
