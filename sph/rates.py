"""The one pair loop: each pass of an evaluation runs its terms (:mod:`sph.terms`) over the one
pair list (:mod:`sph.pairs`).

:func:`make_pair_loop` writes the loop once; each pass plugs in its stage's terms (the way
PySPH's equations are plugged into its one loop), and numba compiles each pass with its terms
inlined.  An evaluation of the rates makes up to four passes:

* :func:`cohesion_pass` (Adami walls with ``wall_cohesion=balance``): the pair cohesion of the
  fluid near a wall, for the dummies' force balance;
* :func:`extrapolation_pass` (Adami walls): the dummies' Shepard sums
  (:func:`sph.terms.wall_extrapolation`);
* :func:`gradient_pass` (Antuono et al. 2010's delta-SPH): the renormalised density gradient;
* :func:`rate_pass`: continuity, pressure with artificial viscosity, Morris viscosity,
  delta-SPH, the Lennard-Jones wall force, pair cohesion, the colour sum and gradient, and the
  powers of the energy budget;

and after particle shifting :func:`potential_pass` books the change of the pair cohesion's
potential.  (numba's cache is kept per file: after editing :mod:`sph.terms` or
:mod:`sph.kernels`, remove the ``__pycache__`` of :mod:`sph.rates` so that its passes compile
anew.)

Particle data live in records ``S`` (one row of :data:`NS` columns per layout point: fluid rows
first, then images, wall particles or dummies), whose kind column says how a boundary point
takes part: image (mirror of a fluid particle, same density and pressure), Lennard-Jones wall
particle (the repulsion only), Adami dummy (continuity and artificial viscosity see the wall at
rest, the viscous term the extrapolated no-slip velocity), or inactive.  Boundary points act on
fluid only.  :func:`rates_np` is the plain numpy reference of the rate pass.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from . import terms
from .boundary import set_record
from .kernels import cubic_spline, cubic_spline_np

# columns of the particle records: position, velocity, density, pressure, mass, p / rho^2, the
# surface-tension pressure increment / rho^2, volume m / rho, kind, 1 / rho
SX, SY, SU, SV, SR, SP, SM, SPRR, SDPRR, SVOL, SK, SIR = range(12)
NS = 12
FLUID, IMAGE, WALL, DUMMY, INACTIVE = 0.0, 1.0, 2.0, 3.0, 5.0
# segments of the pair list: fluid-fluid, fluid-boundary, boundary-boundary
FF, FB, BB = 0, 1, 2
# slots of the global sums: the powers of the energy budget (W), potentials (J/m), max |mu_ij|
P_VISC, P_ST, P_IMAGE, P_TENSILE, P_DELTA, P_AV, E_WALL, E_COH, MU_MAX = range(9)
NG = 9
# slots of the per-particle sums of the rate pass
AAX, AAY, ADR, ADD, ACS, AGX, AGY = range(7)
NA = 8
_Z7 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_Z9 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

#: The coefficients of the terms (see :func:`coefficients`); the flags choose the terms.
Coefficients = namedtuple("Coefficients", [
    "h", "c0", "alpha", "beta", "phi2", "eta2", "mu", "delta_h_c0", "eps", "w_dx", "wall_d", "wall_r0",
    "n1", "n2", "cohesion", "adhesion", "image_cohesion", "av", "st_dp", "delta", "antuono", "tensile",
    "same_phi"])


def coefficients(params, h, st_pair=0.0, adhesion=0.0, image_cohesion=False, st_dp=False):
    """The :class:`Coefficients` of a run's parameters (:class:`sph.params.SPHParams`)."""
    f, w = params.fluid, params.wall
    phi2 = (f.phi_factor * h) ** 2
    eta2 = 0.01 * h * h
    dd = params.density_diffusion
    delta = dd.delta if dd else 0.0
    ljd = getattr(w, "wall_d", 0.0)
    return Coefficients(
        h, f.c0, f.alpha, f.beta, phi2, eta2, f.mu, delta * h * f.c0, f.tensile_eps,
        cubic_spline(params.dx, h)[0], ljd, getattr(w, "wall_r0_factor", 1.0) * params.dx,
        int(getattr(w, "wall_n1", 12)), int(getattr(w, "wall_n2", 4)), float(st_pair), float(adhesion),
        bool(image_cohesion), f.alpha != 0.0 or f.beta != 0.0, bool(st_dp), delta > 0.0,
        delta > 0.0 and dd.delta_form == "antuono", f.tensile_eps > 0.0, phi2 == eta2)


@njit(cache=True, inline="always")
def _record(S, i):
    """Row i of the records as a tuple (the pair terms take values, not arrays)."""
    return (S[i, SX], S[i, SY], S[i, SU], S[i, SV], S[i, SR], S[i, SP], S[i, SM], S[i, SPRR], S[i, SDPRR],
            S[i, SVOL], S[i, SK], S[i, SIR])


def make_rate_terms(av=None, st_dp=None, tensile=None, delta=None, cohesion=None):
    """The rate terms of a pair, with the choice of terms fixed (True / False) or read from the
    coefficients at run time (None): a configuration's own variant has no branch for a term it
    never uses (:data:`RATE_VARIANTS`)."""
    @njit(inline="always")
    def rate_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, near_i, near_j, fa):
        """The rate terms of pair (i, j) (records ``a``, ``b``; renormalised density gradients ``ga``,
        ``gb``): contributions to i, to j (fluid j only) and to the global sums."""
        return _rate_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, c.av if av is None else av,
                           c.st_dp if st_dp is None else st_dp, c.tensile if tensile is None else tensile,
                           c.delta if delta is None else delta,
                           (c.cohesion > 0.0) if cohesion is None else cohesion)
    return rate_terms


@njit(cache=True, inline="always")
def _rate_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, av, st_dp, tensile, delta, cohesion):
    mi = a[SM]
    if seg == FB and kj == WALL:
        f, pot = terms.lennard_jones(r, r2, c.wall_d, c.wall_r0, c.n1, c.n2)
        return (f * dx, f * dy, 0.0, 0.0, 0.0, 0.0, 0.0), _Z7, (
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mi * pot, 0.0, 0.0)
    mj = b[SM]
    rhoi = a[SR]
    rhoj = b[SR]
    iri = a[SIR]
    irj = b[SIR]
    # one division for 1 / r, 1 / (r^2 + 0.01 h^2) and 2 / (rho_i + rho_j)
    se = r2 + c.eta2
    rs = rhoi + rhoj
    inv = 1.0 / (r * se * rs)
    rinv = inv * se * rs
    inv_e = inv * r * rs
    gx = dw * dx * rinv
    gy = dw * dy * rinv
    vx = a[SU] - b[SU]
    vy = a[SV] - b[SV]
    # the Adami wall is at rest for continuity and the artificial viscosity
    dummy = seg == FB and kj == DUMMY
    cvx = a[SU] if dummy else vx
    cvy = a[SV] if dummy else vy
    vg = cvx * gx + cvy * gy
    # mu_ij also bounds the time step (sph.integrate.step_bounds), with or without the viscosity
    pav, mu_ij = terms.artificial_viscosity(cvx * dx + cvy * dy, inv_e if c.same_phi else 1.0 / (r2 + c.phi2),
                                            c.h, c.c0, c.alpha, c.beta, 2.0 * inv * r * se)
    if not av:
        pav = 0.0
    pst = a[SDPRR] + b[SDPRR] if st_dp else 0.0
    pts = terms.tensile_correction(a[SP], b[SP], iri, irj, w, c.w_dx, c.eps) if tensile else 0.0
    tot = terms.pressure(a[SPRR], b[SPRR], pav, pst + pts)
    fmor = terms.morris_viscosity(c.mu, dw, r, iri, irj, inv_e)
    tx = fmor * vx - tot * gx          # dv_i/dt = m_j tx, dv_j/dt = -m_i tx
    ty = fmor * vy - tot * gy
    dd = 0.0
    if delta:
        dd = terms.density_diffusion(c.delta_h_c0, rhoi, rhoj, dw, rinv, ga[0], ga[1], gb[0], gb[1], gx, gy)
    axi = mj * tx
    ayi = mj * ty
    axj = -mi * tx
    ayj = -mi * ty
    e_coh = 0.0
    if cohesion:
        s = c.cohesion
        if seg == FB:
            s = c.cohesion * c.adhesion if dummy else (c.cohesion if c.image_cohesion else 0.0)
        sx, sy, e_coh = terms.cohesion(s, gx, gy, w)
        if seg == FB and not dummy:
            e_coh *= 0.5          # the mirrored drop: each pair with an image is met twice
        axi += sx / mi
        ayi += sy / mi
        axj -= sx / mj
        ayj -= sy / mj
    vi = a[SVOL]
    vj = b[SVOL]
    mm = mi * mj
    ci = (axi, ayi, terms.continuity(mj, vg), dd * vj, mj * w, vj * gx, vj * gy)
    if seg == FF:
        cj = (axj, ayj, terms.continuity(mi, vg), -dd * vi, mi * w, -vi * gx, -vi * gy)
        cg = (mm * fmor * (vx * vx + vy * vy), -mm * pst * vg, 0.0, -mm * pts * vg,
              mm * dd * (a[SPRR] * irj - b[SPRR] * iri), -mm * pav * vg, 0.0, e_coh, -mu_ij)
    else:
        # the boundary's forces are external: their power on the fluid particle i
        ug = a[SU] * gx + a[SV] * gy
        cj = _Z7
        cg = (mm * fmor * (a[SU] * vx + a[SV] * vy), -mm * pst * ug, mm * (-(a[SPRR] + b[SPRR]) * ug
              + a[SPRR] * vg), -mm * pts * ug, mm * a[SPRR] * dd * irj, -mm * pav * ug, 0.0, e_coh, -mu_ij)
    return ci, cj, cg


@njit(cache=True, inline="always")
def _gradient_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, near_i, near_j, fa):
    f = dw / r
    ci = terms.renormalised_gradient(b[SVOL], a[SR], b[SR], dx, dy, f)
    cj = terms.renormalised_gradient(a[SVOL], a[SR], b[SR], dx, dy, f)
    return ci + (0.0, 0.0), cj + (0.0, 0.0), _Z9


@njit(cache=True, inline="always")
def _extrapolation_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, near_i, near_j, fa):
    return _Z7, terms.wall_extrapolation(w, a[SP], a[SR], a[SU], a[SV], -dx, -dy, fa[0], fa[1]), _Z9


@njit(cache=True, inline="always")
def _cohesion_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, near_i, near_j, fa):
    f = dw / r * (c.adhesion if seg == FB else 1.0)
    p = 1.0 if near_i else 0.0
    q = 1.0 if (seg == FF and near_j) else 0.0
    return (p * f * dx, p * f * dy, 0.0, 0.0, 0.0, 0.0, 0.0), (-q * f * dx, -q * f * dy, 0.0, 0.0, 0.0, 0.0, 0.0), _Z9


@njit(cache=True, inline="always")
def _potential_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, near_i, near_j, fa):
    # with images each pair is met twice (the mirrored drop)
    s = c.cohesion
    if seg == FB:
        s = 0.5 * c.cohesion * c.image_cohesion if kj == IMAGE else c.cohesion * c.adhesion
    return _Z7, _Z7, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -s * w, 0.0)


def make_pair_loop(pair_terms, to_i=True, to_j=(True, False, True), sums=False, gradients=False,
                   flags=False, force=False, walls=False, keep_distances=False, reuse_distances=False):
    """The one pair loop, with the terms of one stage compiled in: ``pair_terms(seg, a, b, kind_j,
    dx, dy, r2, r, W, dW/dr, c, grad_i, grad_j, near_i, near_j, f_i)`` gives a pair's
    contributions to i, to j and to the global sums (a 7-, 7- and 9-tuple).

    The loop: for each row i of ``rows`` and each partner j in the segment ``seg`` (FF, FB, BB)
    closer than 2h, the separation, the kernel (:func:`sph.kernels.cubic_spline`, once per pair)
    and the terms; i's sums are kept in registers and added to ``A[i]``, j's scattered into
    ``A[j]`` (``to_j`` per segment), the global sums (``sums``) added to ``G`` (slot
    :data:`MU_MAX` takes the maximum).  ``gradients``, ``flags``, ``force``: the terms read the
    renormalised density gradients (with Antuono's delta-SPH), the near-wall flags, the body force of i; ``walls``: the
    Lennard-Jones wall particles take part.  ``row0`` is the layout row of segment row 0 (0 for
    the fluid segments, nf for BB); ``every_boundary``: boundary points marked inactive take part.
    ``keep_distances``: the fluid-fluid pairs' distances r are written to ``dist`` (by position in
    the segment); ``reuse_distances``: with Antuono's delta-SPH, whose gradient pass ran over the
    same segment just before, they are read from it instead of taking a square root again (the
    square root is about a third of a pair's cost in the gradient pass).
    """
    @njit(inline="always")
    def pair_loop(seg, S, start, nbr, rows, row0, c, grx, gry, near, fx, fy, A, G, every_boundary, dist):
        r2cut = 4.0 * c.h * c.h
        scatter = to_j[seg]
        g0 = g1 = g2 = g3 = g4 = g5 = g6 = g7 = 0.0
        g8 = G[MU_MAX]
        for k in range(rows.shape[0]):
            i = rows[k]
            e0 = start[i - row0]
            e1 = start[i - row0 + 1]
            if e0 == e1:
                continue        # no partner in this segment (most rows of the fluid-boundary one)
            a = _record(S, i)
            if seg == BB and (a[SK] == WALL or a[SK] == INACTIVE):
                continue
            ga = (grx[i], gry[i]) if (gradients and c.antuono) else (0.0, 0.0)
            near_i = near[i] if flags else False
            fa = (fx[i], fy[i]) if (force and fx.shape[0] > 0) else (0.0, 0.0)
            a0 = a1 = a2 = a3 = a4 = a5 = a6 = 0.0
            # unsigned pair and partner indices: numba then indexes without the wraparound of a
            # negative index (a sign test and an add per array and pair)
            for e in range(np.uint64(e0), np.uint64(e1)):
                j = np.uint64(nbr[e])
                b = _record(S, j)
                kj = b[SK]
                if seg != FF and ((kj == WALL and not walls) or (kj == INACTIVE and not every_boundary)):
                    continue
                dx = a[SX] - b[SX]
                dy = a[SY] - b[SY]
                r2 = dx * dx + dy * dy
                if r2 >= r2cut or r2 == 0.0:
                    continue
                if reuse_distances and seg == FF and c.antuono:
                    r = dist[e]
                else:
                    r = math.sqrt(r2)
                if keep_distances and seg == FF:
                    dist[e] = r
                w, dw = cubic_spline(r, c.h)
                gb = (grx[j], gry[j]) if (gradients and c.antuono) else (0.0, 0.0)
                near_j = near[j] if (flags and seg == FF) else False
                ci, cj, cg = pair_terms(seg, a, b, kj, dx, dy, r2, r, w, dw, c, ga, gb, near_i, near_j, fa)
                if to_i:
                    a0 += ci[0]
                    a1 += ci[1]
                    a2 += ci[2]
                    a3 += ci[3]
                    a4 += ci[4]
                    a5 += ci[5]
                    a6 += ci[6]
                if scatter:
                    for q in range(7):
                        A[j, q] += cj[q]
                if sums:
                    g0 += cg[0]
                    g1 += cg[1]
                    g2 += cg[2]
                    g3 += cg[3]
                    g4 += cg[4]
                    g5 += cg[5]
                    g6 += cg[6]
                    g7 += cg[7]
                    g8 = max(g8, cg[8])
            if to_i:
                acc = (a0, a1, a2, a3, a4, a5, a6)
                for q in range(7):
                    A[i, q] += acc[q]
        if sums:
            acc = (g0, g1, g2, g3, g4, g5, g6, g7)
            for q in range(8):
                G[q] += acc[q]
            G[MU_MAX] = g8
    return pair_loop


# the stages' loops; j's sums go to fluid partners in the rate and cohesion stages, to every
# partner in the gradient, to the dummies in the extrapolation
_gradient_loop = make_pair_loop(_gradient_terms, to_j=(True, True, True), keep_distances=True)
_extrapolation_loop = make_pair_loop(_extrapolation_terms, to_i=False, to_j=(False, True, False), force=True)
_cohesion_loop = make_pair_loop(_cohesion_terms, to_j=(True, False, False), flags=True)
_potential_loop = make_pair_loop(_potential_terms, to_i=False, to_j=(False, False, False), sums=True)


_NO = np.zeros(0)
_NO_B = np.zeros(0, np.bool_)


def _rate_loop(**fixed):
    return make_pair_loop(make_rate_terms(**fixed), to_j=(True, False, False), sums=True, gradients=True, walls=True,
                          reuse_distances=fixed.get("delta") is not False)


# Every pass is compiled with error_model="numpy": a division is then the bare instruction, without
# Python's zero-divisor check and its branch (each pair divides once or twice, always by a positive
# number: r > 0, r^2 + eta^2, rho_i + rho_j, the masses); the check cost 3-6 % of a pass.
# the rate pass's compiled variants (each a module-level function, so that numba's cache keeps it):
# the paper's configuration (artificial viscosity, no delta-SPH, no cohesion), the physical one
# (delta-SPH of Antuono et al., no artificial viscosity) without and with the pair cohesion (the
# tanks', the droplets') and any other (every choice read at run time)
_PAPER = dict(av=True, st_dp=False, tensile=False, delta=False, cohesion=False)
_PHYSICAL = dict(av=False, st_dp=False, tensile=False, delta=True, cohesion=False)
_COHESIVE = dict(_PHYSICAL, cohesion=True)
_paper_loop, _physical_loop, _cohesive_loop, _any_loop = (_rate_loop(**_PAPER), _rate_loop(**_PHYSICAL),
                                                          _rate_loop(**_COHESIVE), _rate_loop())


@njit(cache=True, fastmath=True, error_model="numpy")
def _paper_pass(S, ff, fb, rows, c, grx, gry, A, G, dist):
    _paper_loop(FF, S, ff[0], ff[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)
    _paper_loop(FB, S, fb[0], fb[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)


@njit(cache=True, fastmath=True, error_model="numpy")
def _physical_pass(S, ff, fb, rows, c, grx, gry, A, G, dist):
    _physical_loop(FF, S, ff[0], ff[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)
    _physical_loop(FB, S, fb[0], fb[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)


@njit(cache=True, fastmath=True, error_model="numpy")
def _cohesive_pass(S, ff, fb, rows, c, grx, gry, A, G, dist):
    _cohesive_loop(FF, S, ff[0], ff[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)
    _cohesive_loop(FB, S, fb[0], fb[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)


@njit(cache=True, fastmath=True, error_model="numpy")
def _any_pass(S, ff, fb, rows, c, grx, gry, A, G, dist):
    _any_loop(FF, S, ff[0], ff[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)
    _any_loop(FB, S, fb[0], fb[1], rows, 0, c, grx, gry, _NO_B, _NO, _NO, A, G, False, dist)


#: variant name -> (the choices it fixes, its pass)
RATE_VARIANTS = {"paper": (_PAPER, _paper_pass), "physical": (_PHYSICAL, _physical_pass),
                 "cohesive": (_COHESIVE, _cohesive_pass), "any": ({}, _any_pass)}


def rate_variant(c):
    """The pass of :data:`RATE_VARIANTS` that fits the coefficients ``c``."""
    flags = dict(av=c.av, st_dp=c.st_dp, tensile=c.tensile, delta=c.delta, cohesion=c.cohesion > 0.0)
    return next(run for fixed, run in RATE_VARIANTS.values() if all(flags[k] == v for k, v in fixed.items()))


def rate_pass(S, nf, ff, fb, rows, c, grx, gry, A, G, dist, variant=None):
    """The rate terms over the fluid-fluid and fluid-boundary pairs: sums into ``A[:nf]`` (columns
    :data:`AAX` ...), global sums into ``G`` (:data:`P_VISC` ...), in ``variant`` (default: the
    one of :func:`rate_variant`).  With Antuono's delta-SPH the fluid-fluid pairs' distances are
    read from ``dist``, where :func:`gradient_pass` left them."""
    A[:nf] = 0.0
    G[:] = 0.0
    (variant or rate_variant(c))(S, ff, fb, rows, c, grx, gry, A, G, dist)


@njit(cache=True, fastmath=True, error_model="numpy")
def gradient_pass(S, nf, n, ff, fb, bb, rows, brows, c, A, grx, gry, dist):
    """The renormalised density gradient <grad rho>^L of every fluid, image and dummy row
    (:func:`sph.terms.renormalised_gradient`) into ``grx, gry``, and the fluid-fluid pairs'
    distances into ``dist`` (for :func:`rate_pass`, at least as long as ``ff[1]``); where det B < 1e-3 (an
    isolated particle or a few in a splash) it is 0, which reduces the term to Molteni &
    Colagrossi's there."""
    A[:n] = 0.0
    G = np.zeros(NG)
    _gradient_loop(FF, S, ff[0], ff[1], rows, 0, c, _NO, _NO, _NO_B, _NO, _NO, A, G, False, dist)
    _gradient_loop(FB, S, fb[0], fb[1], rows, 0, c, _NO, _NO, _NO_B, _NO, _NO, A, G, False, dist)
    _gradient_loop(BB, S, bb[0], bb[1], brows, nf, c, _NO, _NO, _NO_B, _NO, _NO, A, G, False, dist)
    for a in range(n):
        det = A[a, 0] * A[a, 2] - A[a, 1] * A[a, 1]
        if det > 1e-3:
            grx[a] = (A[a, 2] * A[a, 3] - A[a, 1] * A[a, 4]) / det
            gry[a] = (A[a, 0] * A[a, 4] - A[a, 1] * A[a, 3]) / det
        else:
            grx[a] = 0.0
            gry[a] = 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def extrapolation_pass(S, nf, n, fb, rows, c, fx, fy, A):
    """The Adami dummies' Shepard sums (:func:`sph.terms.wall_extrapolation`) into ``A[nf:n]``."""
    A[nf:n] = 0.0
    G = np.zeros(NG)
    _extrapolation_loop(FB, S, fb[0], fb[1], rows, 0, c, _NO, _NO, _NO_B, fx, fy, A, G, True, _NO)


@njit(cache=True, fastmath=True, error_model="numpy")
def cohesion_pass(S, nf, ff, fb, rows, c, near, A, fx, fy):
    """The pair-cohesion acceleration of the fluid rows flagged ``near`` (the others get 0), with
    fluid at full strength and dummies at the adhesion: the rate pass's cohesion, summed on its
    own for the dummies' force balance (``wall_cohesion=balance``).  ``rows``: the fluid rows
    whose pairs can include a near one."""
    A[:nf] = 0.0
    G = np.zeros(NG)
    _cohesion_loop(FF, S, ff[0], ff[1], rows, 0, c, _NO, _NO, near, _NO, _NO, A, G, True, _NO)
    _cohesion_loop(FB, S, fb[0], fb[1], rows, 0, c, _NO, _NO, near, _NO, _NO, A, G, True, _NO)
    for i in range(nf):
        f = c.cohesion / S[i, SM] if near[i] else 0.0
        fx[i] = A[i, 0] * f
        fy[i] = A[i, 1] * f


@njit(cache=True, fastmath=True, error_model="numpy")
def potential_pass(S, ff, fb, rows, c, every_boundary):
    """The pair cohesion's potential energy sum over pairs of -s W (:func:`sph.terms.cohesion`)
    at the records' positions (the lists need not be compacted)."""
    A = np.zeros((0, NA))
    G = np.zeros(NG)
    _potential_loop(FF, S, ff[0], ff[1], rows, 0, c, _NO, _NO, _NO_B, _NO, _NO, A, G, every_boundary, _NO)
    _potential_loop(FB, S, fb[0], fb[1], rows, 0, c, _NO, _NO, _NO_B, _NO, _NO, A, G, every_boundary, _NO)
    return G[E_COH]


def rates_np(S, nf, c, grx=None, gry=None):
    """All-pairs numpy reference of :func:`rate_pass` (no tensile term): ``(ax, ay, drho,
    rho_sum, gcx, gcy)`` of the fluid rows, from the records ``S`` (fluid rows < nf; boundary
    rows of any kind) and, for Antuono's delta-SPH, the renormalised density gradients of every
    row.  O(N^2): tests only."""
    S = np.asarray(S, float)
    x, y, u, v, rho, p, m = (S[:, k] for k in (SX, SY, SU, SV, SR, SP, SM))
    kind = S[:, SK]
    f = np.arange(nf)
    dx = x[f, None] - x[None, :]
    dy = y[f, None] - y[None, :]
    r2 = dx * dx + dy * dy
    r = np.sqrt(r2)
    other = (r > 0) & (r < 2 * c.h) & (kind[None, :] != INACTIVE)
    sph = other & (kind[None, :] != WALL)
    rs = np.where(other, r, 1.0)
    w, dw = cubic_spline_np(rs, c.h)
    w, dw = np.where(sph, w, 0.0), np.where(sph, dw, 0.0)
    gx, gy = dw * dx / rs, dw * dy / rs
    vx = u[f, None] - u[None, :]
    vy = v[f, None] - v[None, :]
    dummy = kind[None, :] == DUMMY
    cvx = np.where(dummy, u[f, None], vx)          # the Adami wall is at rest for continuity and AV
    cvy = np.where(dummy, v[f, None], vy)
    drho = np.sum(m[None, :] * (cvx * gx + cvy * gy), axis=1)
    vr = cvx * dx + cvy * dy
    muij = np.where(vr < 0, c.h * vr / (r2 + c.phi2), 0.0)
    pav = (-c.alpha * c.c0 * muij + c.beta * muij**2) / (0.5 * (rho[f, None] + rho[None, :]))
    prr = p / rho**2 + (S[:, SDPRR] if c.st_dp else 0.0)
    fm = 2 * c.mu * dw * rs / (rho[f, None] * rho[None, :] * (r2 + c.eta2))
    ax = np.sum(m[None, :] * (-(prr[f, None] + prr[None, :] + pav) * gx + fm * vx), axis=1)
    ay = np.sum(m[None, :] * (-(prr[f, None] + prr[None, :] + pav) * gy + fm * vy), axis=1)
    # cohesion: fluid at full strength, dummies at the adhesion, images with the mirror model
    s = np.where(kind[None, :] == FLUID, 1.0, np.where(dummy, c.adhesion, float(c.image_cohesion) * (
        kind[None, :] == IMAGE))) * c.cohesion
    ax += np.sum(s * gx, axis=1) / m[f]
    ay += np.sum(s * gy, axis=1) / m[f]
    vol = m / rho
    dd = -2.0 * c.delta_h_c0 * (rho[None, :] - rho[f, None]) * dw / rs
    if c.antuono:
        dd -= c.delta_h_c0 * ((grx[f, None] + grx[None, :]) * gx + (gry[f, None] + gry[None, :]) * gy)
    drho += np.sum(dd * vol[None, :], axis=1) if c.delta else 0.0
    rho_sum = np.sum(m[None, :] * w, axis=1) + m[f] * cubic_spline_np(0.0, c.h)[0]
    wall = other & (kind[None, :] == WALL) & (r < c.wall_r0)
    q = c.wall_r0 / np.where(wall, r, 1.0)
    fl = np.where(wall, c.wall_d * (q ** c.n1 - q ** c.n2) / np.where(wall, r2, 1.0), 0.0)
    ax += np.sum(fl * dx, axis=1)
    ay += np.sum(fl * dy, axis=1)
    return ax, ay, drho, rho_sum, np.sum(vol[None, :] * gx, axis=1), np.sum(vol[None, :] * gy, axis=1)


@njit(cache=True)
def finish(A, S, nf, c, g, ax, ay, drho, rho_sum, gcx, gcy):
    """The rate pass's sums as the fluid's rates: accelerations (gravity ``g`` along -y included),
    density rates (continuity and delta-SPH), summation density sum_j m_j W_ij (self included) and
    colour gradient."""
    w0 = cubic_spline(0.0, c.h)[0]
    for i in range(nf):
        ax[i] = A[i, AAX]
        ay[i] = A[i, AAY] - g
        drho[i] = A[i, ADR] + A[i, ADD]
        rho_sum[i] = A[i, ACS] + S[i, SM] * w0
        gcx[i] = A[i, AGX]
        gcy[i] = A[i, AGY]


@njit(cache=True)
def largest_acceleration(ax, ay, rho, x):
    """max |a| of the fluid, or nan where an acceleration, a density or a position is not finite."""
    a2 = 0.0
    for i in range(ax.shape[0]):
        if not (math.isfinite(ax[i]) and math.isfinite(ay[i]) and math.isfinite(rho[i]) and math.isfinite(x[i])):
            return math.nan
        a2 = max(a2, ax[i] * ax[i] + ay[i] * ay[i])
    return math.sqrt(a2)


@njit(cache=True)
def fill_fluid(S, x, y, u, v, rho, p, dp, m):
    """The records of the fluid particles (the head of the layout)."""
    for i in range(x.shape[0]):
        set_record(S, i, x[i], y[i], u[i], v[i], rho[i], p[i], dp[i], m[i], FLUID)


@njit(cache=True)
def state_check(x, y, rho):
    """0 if every position and density is finite, |x|, |y| <= 1e6 m and rho > 0; 1 if some value
    is not finite; 2 if the particles blew up."""
    bad = 0
    for i in range(x.shape[0]):
        if not (math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(rho[i])):
            return 1
        if abs(x[i]) > 1e6 or abs(y[i]) > 1e6 or rho[i] <= 0.0:
            bad = 2
    return bad
