"""Reinitialisation to a signed distance (Sussman, Smereka & Osher 1994, J. Comput. Phys. 114:146)
with the subcell fix of Russo & Smereka 2000 (J. Comput. Phys. 163:51).

Solve in pseudo time ``tau``

    phi_tau + S(phi0) (|grad phi| - 1) = 0,      phi(tau = 0) = phi0,

with ``S`` the sign of ``phi0`` (Sussman et al. 1994, eq. 4.1). ``|grad phi|`` is Godunov's
Hamiltonian (Rouy & Tourin 1992; Russo & Smereka 2000, eq. 5) of one-sided differences that are
second-order ENO (``order = 2``, Russo & Smereka's choice) or Hamilton-Jacobi WENO5
(``order = 5``, Jiang & Peng 2000). Time stepping is second-order TVD Runge-Kutta
(Shu & Osher 1988).

Subcell fix (Russo & Smereka 2000, eqs. 13-16): on the nodes next to the interface (a 4-neighbour
of the other sign), the upwind stencil would cross the interface and move it. There the update is
instead

    phi_tau = -(S(phi0) |phi| - D) / dx,    D = dx phi0 / dphi0,

with ``dphi0`` the largest of the central gradient norm and the four one-sided differences of
``phi0`` (eq. 13): ``D`` is the node's distance to the interface estimated from ``phi0`` alone, so
the zero contour stays where ``phi0`` put it.

Kernels operate on padded node arrays (``G`` ghost layers, see :mod:`.weno`) over row
intervals (see :mod:`.band`). Square cells (``dx == dy``) are assumed.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .weno import G, weno5


@njit(cache=True, inline="always", error_model="numpy")
def _minmod(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@njit(cache=True, inline="always", error_model="numpy")
def _dphi(p, r, c, tiny):
    """``dphi0`` of Russo & Smereka 2000, eq. (13), in undivided form: the largest of the central
    gradient norm and the four one-sided differences."""
    a = p[r, c + 1] - p[r, c]
    b = p[r, c] - p[r, c - 1]
    e = p[r + 1, c] - p[r, c]
    f = p[r, c] - p[r - 1, c]
    gx = 0.5 * (a + b)
    gy = 0.5 * (e + f)
    m = math.sqrt(gx * gx + gy * gy)
    return max(m, abs(a), abs(b), abs(e), abs(f), tiny)


@njit(cache=True, inline="always")
def _is_interface_node(p, r, c):
    """Whether node (r, c) is an interface node: zero, or a 4-neighbour of the other sign."""
    x = p[r, c]
    return (x * p[r, c + 1] < 0.0 or x * p[r, c - 1] < 0.0
            or x * p[r + 1, c] < 0.0 or x * p[r - 1, c] < 0.0 or x == 0.0)


@njit(cache=True, error_model="numpy")
def reinit_prepare(p, rows, s0, near, dist, dx, variant, nodes=None, frac=None):
    """From ``phi0 = p`` (ghosts filled): sign ``s0``, interface flag ``near`` and subcell distance
    ``dist = D`` on the nodes of ``rows``. Returns the number of interface nodes.

    ``variant = 0``: Russo & Smereka's ``D = dx phi0 / dphi0`` (eq. 13). ``variant = 1``
    ("frozen"): ``D = phi0``, the interface nodes keep their values and the rest of the band is
    reinitialised from them (no zero-contour motion at all; ``|grad phi|`` is not corrected on
    the interface nodes themselves). With ``nodes`` and ``frac``, also the list of interface nodes
    and their crossing fractions (:func:`reinit_prepare_subcell`)."""
    tiny = 1e-12 * dx
    count = 0
    for k in range(rows.shape[0]):
        r = rows[k, 0] + G
        for i in range(rows[k, 1], rows[k, 2]):
            c = i + G
            x = p[r, c]
            s0[r, c] = 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)
            nb = _is_interface_node(p, r, c)
            near[r, c] = nb
            if nb:
                if variant == 1:
                    dist[r, c] = x
                else:
                    dist[r, c] = dx * x / _dphi(p, r, c, tiny)
                if nodes is not None:
                    nodes[count, 0] = r
                    nodes[count, 1] = c
                    frac[count, 0] = crossing_fraction(p[r, c + 1], x, p[r, c - 1], p[r, c - 2]) \
                        if x * p[r, c - 1] < 0.0 else 0.0
                    frac[count, 1] = crossing_fraction(p[r, c - 1], x, p[r, c + 1], p[r, c + 2]) \
                        if x * p[r, c + 1] < 0.0 else 0.0
                    frac[count, 2] = crossing_fraction(p[r + 1, c], x, p[r - 1, c], p[r - 2, c]) \
                        if x * p[r - 1, c] < 0.0 else 0.0
                    frac[count, 3] = crossing_fraction(p[r - 1, c], x, p[r + 1, c], p[r + 2, c]) \
                        if x * p[r + 1, c] < 0.0 else 0.0
                count += 1
    return count


@njit(cache=True, inline="always", error_model="numpy")
def _godunov(s, a, b, c, d):
    """Godunov's ``|grad phi|`` (Rouy & Tourin 1992; Russo & Smereka 2000, eq. 5) from the
    one-sided derivatives ``a = D-x, b = D+x, c = D-y, d = D+y``, upwinded by the sign ``s``.
    Written with selects, so the row kernels that inline it stay branch-free and vectorise."""
    pos = s > 0.0
    ax = max(a, 0.0) if pos else min(a, 0.0)
    bx = min(b, 0.0) if pos else max(b, 0.0)
    cy = max(c, 0.0) if pos else min(c, 0.0)
    dy = min(d, 0.0) if pos else max(d, 0.0)
    return math.sqrt(max(ax * ax, bx * bx) + max(cy * cy, dy * dy))


@njit(cache=True, inline="always", error_model="numpy")
def _hj_weno5_pair(v0, v1, v2, v3, v4, v5, v6, eps):
    """Backward and forward Hamilton-Jacobi WENO5 differences (undivided) at the node ``v3`` of
    the seven values ``v0..v6`` along one grid line (Jiang & Peng 2000, eqs. 2.2-2.7); the same
    function serves the x and the y line."""
    d0 = v1 - v0
    d1 = v2 - v1
    d2 = v3 - v2
    d3 = v4 - v3
    d4 = v5 - v4
    d5 = v6 - v5
    return weno5(d0, d1, d2, d3, d4, eps), weno5(d5, d4, d3, d2, d1, eps)


@njit(cache=True, inline="always", error_model="numpy")
def _eno2_pair(vm2, vm1, v, vp1, vp2):
    """Backward and forward second-order ENO differences (undivided) at the node ``v`` along one
    grid line (Russo & Smereka 2000, section 3): the one-sided difference corrected by the
    smaller second difference. Branch-free (selects); the same function serves x and y."""
    dm = vm2 - 2.0 * vm1 + v
    d0 = vm1 - 2.0 * v + vp1
    dp = v - 2.0 * vp1 + vp2
    m1 = (dm if abs(dm) < abs(d0) else d0) if dm * d0 > 0.0 else 0.0
    m2 = (d0 if abs(d0) < abs(dp) else dp) if d0 * dp > 0.0 else 0.0
    return v - vm1 + 0.5 * m1, vp1 - v - 0.5 * m2


@njit(cache=True, error_model="numpy")
def reinit_stage(cur, base, out, s0, near, dist, rows, a, b, dtau, dx, order, eps):
    """One RK stage ``out = a base + b (cur + dtau R(cur))`` of the reinitialisation equation.

    ``R = -S (|grad phi| - 1)`` away from the interface, ``R = -(S |phi| - D) / dx`` on it
    (Russo & Smereka 2000, eq. 16). ``cur`` must have its ghosts filled. The readable form of
    :func:`reinit_stage_eno2` and :func:`reinit_stage_weno5` (node by node, 2D indexing), which
    the tests compare them with; ``S = 0`` only occurs on interface nodes.
    """
    # Test reference only: through the shared pieces it runs 1.7-3.4x slower (order 2), 2.1x faster
    # (order 5) than its hand-written predecessor (A/B at n = 256); no run calls it.
    inv = 1.0 / dx
    for k in range(rows.shape[0]):
        r = rows[k, 0] + G
        for i in range(rows[k, 1], rows[k, 2]):
            c = i + G
            x = cur[r, c]
            if order == 5:
                am, bp = _hj_weno5_pair(cur[r, c - 3], cur[r, c - 2], cur[r, c - 1], x, cur[r, c + 1],
                                        cur[r, c + 2], cur[r, c + 3], eps)
                cm, dp = _hj_weno5_pair(cur[r - 3, c], cur[r - 2, c], cur[r - 1, c], x, cur[r + 1, c],
                                        cur[r + 2, c], cur[r + 3, c], eps)
            else:
                am, bp = _eno2_pair(cur[r, c - 2], cur[r, c - 1], x, cur[r, c + 1], cur[r, c + 2])
                cm, dp = _eno2_pair(cur[r - 2, c], cur[r - 1, c], x, cur[r + 1, c], cur[r + 2, c])
            out[r, c] = _pseudo_step(x, s0[r, c], am * inv, bp * inv, cm * inv, dp * inv, near[r, c], dist[r, c],
                                     base[r, c], a, b, dtau, inv)


@njit(cache=True, error_model="numpy")
def reinit_drift(p, p0, rows, near, dx):
    """Zero-contour drift caused by a reinitialisation, on the interface nodes.

    Compares each interface node's distance to the interface estimated as in Russo & Smereka
    (``dx phi / dphi``, eq. 13) after reinitialisation (``p``) and before (``p0``), both with
    ghosts filled. Returns ``(max |change|, sum of squares, count)`` in units of ``dx``.
    """
    tiny = 1e-12 * dx
    mx = 0.0
    ss = 0.0
    n = 0
    for k in range(rows.shape[0]):
        r = rows[k, 0] + G
        for i in range(rows[k, 1], rows[k, 2]):
            c = i + G
            if near[r, c]:
                d = abs(p[r, c] / _dphi(p, r, c, tiny) - p0[r, c] / _dphi(p0, r, c, tiny))
                mx = max(mx, d)
                ss += d * d
                n += 1
    return mx, ss, n


@njit(cache=True, inline="always", error_model="numpy")
def _pseudo_step(x, s, am, bp, cm, dp, near, dist, base, a, b, dtau, inv):
    """One TVD-RK stage of Sussman's ``phi_tau = S (1 - |grad phi|)`` at a node, branch-free so the
    row kernels vectorise: Godunov's upwind ``|grad phi|`` (:func:`_godunov`) from ``am = D-x,
    bp = D+x, cm = D-y, dp = D+y``, and Russo & Smereka's subcell update ``-(S |phi| - D) / dx``
    on interface nodes (``near``). The one Godunov update of every reinitialisation kernel."""
    h = _godunov(s, am, bp, cm, dp)
    rhs = -(s * abs(x) - dist) * inv if near else -s * (h - 1.0)
    return a * base + b * (x + dtau * rhs)


@njit(cache=True, error_model="numpy", inline="always")
def _row(out, base, pm3, pm2, pm1, p0, pp1, pp2, pp3, s0, near, dist, a, b, dtau, inv, eps, m, weno):
    """One row of :func:`reinit_stage_eno2` (``weno`` False) or :func:`reinit_stage_weno5` on
    contiguous 1D slices (node ``q`` is ``p0[q + 3]``; ``s0``, ``near``, ``dist``, ``out``, ``base``
    are aligned on node ``q``). Branch-free (``weno`` is a constant of each caller), so that it
    vectorises."""
    for q in range(m):
        c = q + 3
        x = p0[c]
        if weno:
            am, bp = _hj_weno5_pair(p0[c - 3], p0[c - 2], p0[c - 1], x, p0[c + 1], p0[c + 2], p0[c + 3], eps)
            cm, dp = _hj_weno5_pair(pm3[c], pm2[c], pm1[c], x, pp1[c], pp2[c], pp3[c], eps)
        else:
            am, bp = _eno2_pair(p0[c - 2], p0[c - 1], x, p0[c + 1], p0[c + 2])
            cm, dp = _eno2_pair(pm2[c], pm1[c], x, pp1[c], pp2[c])
        am *= inv
        bp *= inv
        cm *= inv
        dp *= inv
        out[q] = _pseudo_step(x, s0[q], am, bp, cm, dp, near[q], dist[q], base[q], a, b, dtau, inv)


@njit(cache=True, error_model="numpy", inline="always")
def _rows(cur, base, out, s0, near, dist, rows, a, b, dtau, dx, eps, weno):
    """:func:`_row` over the row intervals ``rows`` (the seven grid rows around each as slices)."""
    inv = 1.0 / dx
    for k in range(rows.shape[0]):
        r = rows[k, 0] + G
        c0 = rows[k, 1] + G
        c1 = rows[k, 2] + G
        _row(out[r, c0:c1], base[r, c0:c1], cur[r - 3, c0 - 3:c1 + 3], cur[r - 2, c0 - 3:c1 + 3],
             cur[r - 1, c0 - 3:c1 + 3], cur[r, c0 - 3:c1 + 3], cur[r + 1, c0 - 3:c1 + 3],
             cur[r + 2, c0 - 3:c1 + 3], cur[r + 3, c0 - 3:c1 + 3],
             s0[r, c0:c1], near[r, c0:c1], dist[r, c0:c1], a, b, dtau, inv, eps, c1 - c0, weno)


@njit(cache=True, error_model="numpy")
def reinit_stage_eno2(cur, base, out, s0, near, dist, rows, a, b, dtau, dx):
    """:func:`reinit_stage` with ``order = 2``, row by row through :func:`_row` (same
    arithmetic; ``s0 = 0`` only occurs on interface nodes, where the subcell update applies)."""
    _rows(cur, base, out, s0, near, dist, rows, a, b, dtau, dx, 0.0, False)


@njit(cache=True, error_model="numpy")
def reinit_stage_weno5(cur, base, out, s0, near, dist, rows, a, b, dtau, dx, eps):
    """:func:`reinit_stage` with ``order = 5``, row by row through :func:`_row`."""
    _rows(cur, base, out, s0, near, dist, rows, a, b, dtau, dx, eps, True)


@njit(cache=True, error_model="numpy")
def grad_deviation(p, rows, dx, width, buf):
    """Median of ``||grad phi| - 1|`` (central differences) over the nodes of ``rows`` with
    ``|phi| < width`` (ghosts filled); ``buf`` is a work array with room for every node.
    The median ignores the few nodes on kinks (medial axis, corners), where ``|grad phi|`` is
    not 1 even for an exact distance function. Returns 0 when no node qualifies."""
    n = 0
    inv = 0.5 / dx
    for k in range(rows.shape[0]):
        r = rows[k, 0] + G
        for i in range(rows[k, 1], rows[k, 2]):
            c = i + G
            if abs(p[r, c]) < width:
                gx = (p[r, c + 1] - p[r, c - 1]) * inv
                gy = (p[r + 1, c] - p[r - 1, c]) * inv
                buf[n] = abs(math.sqrt(gx * gx + gy * gy) - 1.0)
                n += 1
    if n == 0:
        return 0.0
    return np.median(buf[:n])


# ---------------------------------------------------------------------------------------------
# Subcell fix after du Chene, Min & Gibou 2008 (J. Sci. Comput. 35:114; also Min & Gibou 2007,
# J. Comput. Phys. 225:300): the interface nodes are updated by the same Godunov scheme as the rest
# of the band, but a one-sided difference whose stencil would cross the interface uses the
# interface itself as its end point, phi = 0 at the crossing found along the grid line from phi0.

#: Crossing fractions below this are clipped (a node on the interface to round-off).
S_MIN = 1e-6


@njit(cache=True, inline="always", error_model="numpy")
def crossing_fraction(pm1, p0, p1, p2):
    """Fraction ``t`` in (0, 1] of the way from node ``0`` to node ``1`` at which the ENO quadratic
    of ``phi0`` vanishes (du Chene, Min & Gibou 2008, section 3; Min & Gibou 2007).

    ``p0 p1 < 0`` is assumed; ``pm1, p2`` are the next values outward. The quadratic through
    ``(0, p0), (1, p1)`` takes the second difference of smaller modulus (minmod) of those at the
    two nodes, and is linear when they differ in sign (a kink or an extremum between them)."""
    c = _minmod(pm1 - 2.0 * p0 + p1, p0 - 2.0 * p1 + p2)
    lin = p0 / (p0 - p1)
    t = lin
    if abs(c) > 1e-10 * (abs(p0) + abs(p1)):
        qa = 0.5 * c
        qb = p1 - p0 - 0.5 * c
        disc = qb * qb - 4.0 * qa * p0
        if disc >= 0.0:
            q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
            r1 = q / qa
            r2 = p0 / q if q != 0.0 else -1.0
            if 0.0 <= r1 <= 1.0:
                t = r1
            elif 0.0 <= r2 <= 1.0:
                t = r2
    return min(max(t, S_MIN), 1.0)


def crossing_fraction_reference(pm1, p0, p1, p2):
    """Plain numpy version of :func:`crossing_fraction` (arrays), for tests."""
    pm1, p0, p1, p2 = (np.asarray(v, dtype=float) for v in (pm1, p0, p1, p2))
    d0 = pm1 - 2.0 * p0 + p1
    d1 = p0 - 2.0 * p1 + p2
    c = np.where(d0 * d1 > 0.0, np.where(np.abs(d0) < np.abs(d1), d0, d1), 0.0)
    lin = p0 / (p0 - p1)
    qa, qb = 0.5 * c, p1 - p0 - 0.5 * c
    disc = np.maximum(qb * qb - 4.0 * qa * p0, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        # the root of qa t^2 + qb t + p0 in [0, 1], written without cancellation
        roots = np.stack([(-qb + np.sqrt(disc)) / (2.0 * qa), (-qb - np.sqrt(disc)) / (2.0 * qa)])
        ok = (roots >= -1e-12) & (roots <= 1.0 + 1e-12)
        quad = np.where(ok[0], roots[0], roots[1])
    use = (np.abs(c) > 1e-10 * (np.abs(p0) + np.abs(p1))) & ok.any(axis=0)
    return np.clip(np.where(use, quad, lin), S_MIN, 1.0)


@njit(cache=True, error_model="numpy")
def reinit_prepare_subcell(p, rows, s0, near, dist, nodes, frac):
    """From ``phi0 = p`` (ghosts filled): sign ``s0`` and interface flag ``near`` as in
    :func:`reinit_prepare`, plus the list of interface nodes ``nodes[k] = (r, c)`` (padded indices)
    and their crossing fractions ``frac[k] = (t-x, t+x, t-y, t+y)`` along the four grid lines
    (:func:`crossing_fraction`; 0 where there is no sign change). ``dist = phi0`` there, so that the
    row kernels leave the interface nodes unchanged until :func:`reinit_subcell_nodes` overwrites
    them. Returns the number of interface nodes."""
    return reinit_prepare(p, rows, s0, near, dist, 1.0, 1, nodes, frac)


@njit(cache=True, inline="always", error_model="numpy")
def _one_sided_pair(xm2, xm1, x, xp1, xp2, tm, tp, inv):
    """Backward and forward second-order differences at a node (undivided values times ``inv``).

    Without a crossing (``t = 0``) they are Russo & Smereka's ENO2 differences. Towards a crossing
    at ``t dx`` the end point is the interface, ``phi = 0`` there (du Chene, Min & Gibou 2008):
    ``D+ = -phi / (t dx) - (t dx / 2) phi_xx`` and ``D- = phi / (t dx) + (t dx / 2) phi_xx``, with
    ``phi_xx`` the minmod of the second differences at the node and at its neighbour on that side
    (a second-order one-sided difference on the non-uniform stencil node / interface)."""
    dxx_m = xm2 - 2.0 * xm1 + x
    dxx_0 = xm1 - 2.0 * x + xp1
    dxx_p = x - 2.0 * xp1 + xp2
    if tm > 0.0:
        am = (x / tm + 0.5 * tm * _minmod(dxx_0, dxx_m)) * inv
    else:
        am = (x - xm1 + 0.5 * _minmod(dxx_m, dxx_0)) * inv
    if tp > 0.0:
        bp = (-x / tp - 0.5 * tp * _minmod(dxx_0, dxx_p)) * inv
    else:
        bp = (xp1 - x - 0.5 * _minmod(dxx_0, dxx_p)) * inv
    return am, bp


@njit(cache=True, error_model="numpy")
def reinit_subcell_nodes(cur, base, out, s0, nodes, frac, count, a, b, dtau, dx):
    """Overwrite the interface nodes of one RK stage ``out = a base + b (cur + dtau_i R(cur))`` with
    the du Chene-Min-Gibou update: Godunov's Hamiltonian of :func:`_one_sided_pair`.

    The pseudo-time step is local, ``dtau_i = dtau min(1, t_min)`` with ``t_min`` the nearest
    crossing's fraction: the one-sided difference spans ``t dx`` instead of ``dx``, and the
    explicit step keeps the same Courant number on that shorter stencil (the steady state does not
    depend on it). Nodes exactly on the interface (``S = 0``) keep their value."""
    inv = 1.0 / dx
    for k in range(count):
        r = nodes[k, 0]
        c = nodes[k, 1]
        x = cur[r, c]
        s = s0[r, c]
        if s == 0.0:
            out[r, c] = a * base[r, c] + b * x
            continue
        tmin = 1.0
        for q in range(4):
            if frac[k, q] > 0.0:
                tmin = min(tmin, frac[k, q])
        am, bp = _one_sided_pair(cur[r, c - 2], cur[r, c - 1], x, cur[r, c + 1], cur[r, c + 2],
                                 frac[k, 0], frac[k, 1], inv)
        cm, dp = _one_sided_pair(cur[r - 2, c], cur[r - 1, c], x, cur[r + 1, c], cur[r + 2, c],
                                 frac[k, 2], frac[k, 3], inv)
        out[r, c] = _pseudo_step(x, s, am, bp, cm, dp, False, 0.0, base[r, c], a, b, dtau * tmin, inv)
