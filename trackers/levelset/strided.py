"""The level set's stencils written once for any number of dimensions: along an axis by its stride.

A padded node array of any rank (``G`` ghost layers on every side, :mod:`.weno`) is read through
its flat C-order view ``p``; the neighbour of node ``q`` along an axis is ``p[q + s]`` with ``s``
the axis's stride in elements. A grid line is then the same seven values whatever the axis, so
one kernel advances a 2D or a 3D level set: the third axis is one more turn of the axis loop.

The active nodes are runs ``(q0, v0, m)``: ``m`` consecutive nodes along the last axis, the first
at flat index ``q0`` of the padded array and ``v0`` of the unpadded velocity and work arrays.
The full grid is one run per line of the last axis; a narrow band is its intervals.

Axes are visited last first (x, then y, then z), so that on a 2D grid the sums are formed in the
order of the 2D row kernels (:func:`.weno.advect_stage_hj`, :func:`.reinit.reinit_stage_eno2`)
and the results are bitwise theirs (tests/test_levelset_3d.py); those row kernels stay the 2D
path, since their contiguous slices vectorise where a stride loop does not.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .reinit import _eno2_pair
from .weno import G, weno5_upwind


def fill_ghosts(P):
    """Zero-gradient ghost layers of a padded array of any rank: copy the outermost nodes outwards,
    axis by axis (edges and corners included, as :func:`.weno.fill_ghosts` does in 2D)."""
    for a in range(P.ndim):
        n = P.shape[a]
        lo = [slice(None)] * P.ndim
        hi = [slice(None)] * P.ndim
        lo_src = [slice(None)] * P.ndim
        hi_src = [slice(None)] * P.ndim
        lo[a], lo_src[a] = slice(0, G), slice(G, G + 1)
        hi[a], hi_src[a] = slice(n - G, n), slice(n - G - 1, n - G)
        P[tuple(lo)] = P[tuple(lo_src)]
        P[tuple(hi)] = P[tuple(hi_src)]


def mask_runs(mask):
    """The runs ``(q0, v0, m)`` of the nodes where the unpadded ``mask`` is true."""
    shape = mask.shape
    padded = tuple(n + 2 * G for n in shape)
    flat = mask.reshape(-1, shape[-1]).astype(np.int8)
    edge = np.diff(np.pad(flat, ((0, 0), (1, 1))), axis=1)
    line_s, start = np.nonzero(edge == 1)
    line_e, stop = np.nonzero(edge == -1)          # same order: row-major, one stop per start
    assert np.array_equal(line_s, line_e)
    lines = np.array(np.unravel_index(line_s, shape[:-1])).T.reshape(len(line_s), len(shape) - 1)
    q0 = np.ravel_multi_index(tuple((lines + G).T) + (start + G,), padded)
    v0 = np.ravel_multi_index(tuple(lines.T) + (start,), shape)
    return np.stack([q0, v0, stop - start], axis=1).astype(np.int64).reshape(-1, 3)


def full_runs(shape):
    """The runs ``(q0, v0, m)`` of every node of an unpadded ``shape`` (one per line of the last axis)."""
    return mask_runs(np.ones(shape, dtype=bool))


def strides(P):
    """Element strides of a C-contiguous padded array, in axis order."""
    return np.array([s // P.itemsize for s in P.strides], dtype=np.int64)


@njit(cache=True, inline="always", error_model="numpy")
def hj_derivative(p, q, s, pos, eps):
    """Hamilton-Jacobi WENO5 one-sided derivative (undivided) at node ``q`` along the axis of stride
    ``s`` (Jiang & Peng 2000, eqs. 2.2-2.7): the left-biased one where ``pos``, else the right."""
    return weno5_upwind(p[q - 2 * s] - p[q - 3 * s], p[q - s] - p[q - 2 * s], p[q] - p[q - s],
                        p[q + s] - p[q], p[q + 2 * s] - p[q + s], p[q + 3 * s] - p[q + 2 * s], pos, eps)


@njit(cache=True, error_model="numpy")
def advect_stage(cur, base, out, vel, runs, st, courant, a, b, eps):
    """One TVD-RK stage ``out = a base + b (cur - dt u . grad cur)`` on the nodes of ``runs``.

    The advective form with HJ-WENO5 derivatives upwinded by the node velocity (Jiang & Peng 2000;
    Shu & Osher 1988, eq. 2.18 for the stage coefficients ``a, b``).

    Parameters
    ----------
    cur, base, out : ndarray (flat)
        Flat views of the padded node arrays; ``cur`` has its ghosts filled.
    vel : ndarray (ndim, N)
        Node velocities in axis order, flattened over the unpadded nodes.
    runs : int64 (m, 3)
        ``(q0, v0, count)`` (module docstring).
    st : int64 (ndim,)
        Strides of the padded array in axis order.
    courant : float64 (ndim,)
        ``dt / h`` per axis, in axis order.
    """
    nd = st.shape[0]
    for k in range(runs.shape[0]):
        q0 = runs[k, 0]
        v0 = runs[k, 1]
        for m in range(runs[k, 2]):
            q = q0 + m
            v = v0 + m
            acc = 0.0
            for ax in range(nd - 1, -1, -1):
                u = vel[ax, v]
                acc += courant[ax] * u * hj_derivative(cur, q, st[ax], u >= 0.0, eps)
            out[q] = a * base[q] + b * (cur[q] - acc)


@njit(cache=True, error_model="numpy")
def reinit_prepare(p, runs, st, s0, near, dist, dx):
    """From ``phi0 = p`` (ghosts filled): sign ``s0``, interface flag ``near`` (zero, or an axis
    neighbour of the other sign) and Russo & Smereka's subcell distance ``dist = dx phi0 / dphi0``
    (their eq. 13; ``dphi0`` the largest of the central gradient norm and the one-sided
    differences) on the nodes of ``runs``. Arrays are flat padded views; returns the interface nodes."""
    nd = st.shape[0]
    tiny = 1e-12 * dx
    count = 0
    for k in range(runs.shape[0]):
        for m in range(runs[k, 2]):
            q = runs[k, 0] + m
            x = p[q]
            s0[q] = 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)
            nb = x == 0.0
            gg = 0.0
            big = tiny
            for ax in range(nd - 1, -1, -1):
                s = st[ax]
                fwd = p[q + s] - x
                bwd = x - p[q - s]
                nb = nb or x * p[q + s] < 0.0 or x * p[q - s] < 0.0
                g = 0.5 * (fwd + bwd)
                gg += g * g
                big = max(big, abs(fwd), abs(bwd))
            near[q] = nb
            if nb:
                dist[q] = dx * x / max(math.sqrt(gg), big)
                count += 1
    return count


@njit(cache=True, error_model="numpy")
def reinit_stage(cur, base, out, s0, near, dist, runs, st, a, b, dtau, dx):
    """One TVD-RK2 stage of Sussman, Smereka & Osher 1994's ``phi_tau = S(phi0) (1 - |grad phi|)``:
    Godunov's ``|grad phi|`` (Rouy & Tourin 1992) of second-order ENO one-sided differences, summed
    over the axes, and Russo & Smereka 2000's subcell update ``-(S |phi| - D) / dx`` on interface
    nodes (their eq. 16). Flat padded arrays; ``cur`` has its ghosts filled."""
    nd = st.shape[0]
    inv = 1.0 / dx
    for k in range(runs.shape[0]):
        for m in range(runs[k, 2]):
            q = runs[k, 0] + m
            x = cur[q]
            sg = s0[q]
            pos = sg > 0.0
            hh = 0.0
            for ax in range(nd - 1, -1, -1):
                s = st[ax]
                am, bp = _eno2_pair(cur[q - 2 * s], cur[q - s], x, cur[q + s], cur[q + 2 * s])
                am *= inv
                bp *= inv
                lo = max(am, 0.0) if pos else min(am, 0.0)
                hi = min(bp, 0.0) if pos else max(bp, 0.0)
                hh += max(lo * lo, hi * hi)
            rhs = -(sg * abs(x) - dist[q]) * inv if near[q] else -sg * (math.sqrt(hh) - 1.0)
            out[q] = a * base[q] + b * (x + dtau * rhs)


@njit(cache=True, error_model="numpy")
def grad_norm_deviation_max(p, runs, st, dx, width):
    """Largest ``||grad phi| - 1|`` (central differences) over the nodes of ``runs`` with ``|phi| < width``."""
    nd = st.shape[0]
    inv = 0.5 / dx
    worst = 0.0
    for k in range(runs.shape[0]):
        for m in range(runs[k, 2]):
            q = runs[k, 0] + m
            if abs(p[q]) < width:
                gg = 0.0
                for ax in range(nd - 1, -1, -1):
                    g = (p[q + st[ax]] - p[q - st[ax]]) * inv
                    gg += g * g
                worst = max(worst, abs(math.sqrt(gg) - 1.0))
    return worst
