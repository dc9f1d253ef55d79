"""Surface tension as a pairwise cohesive force (a force-based model with an exact energy).

Particles attract each other with the pair potential phi(r) = -s W(r, h) (W the cubic spline
kernel of :mod:`sph.kernels`), the inter-particle-force idea of Tartakovsky & Meakin 2005
(Phys. Rev. E 72:026301) with the kernel as the force shape.  Inside the liquid the attractions
cancel; at a free surface they leave a net inward force, and the potential energy of the pairs
grows by sigma per unit length of new surface.  Because the force is the gradient of a pair
potential, the model conserves momentum and its work is exactly minus the change of that
potential: the surface energy of the energy budget is the potential itself, with no curvature
estimate and no surface detection.

Calibration (our derivation, continuum limit): for particles of number density n = 1/dx^2 the
energy to create a unit length of each of two surfaces by splitting a half-plane is
sigma = -n^2 int_0^inf phi(r) r^2 dr (the pairs across a straight cut: a particle at depth z
sees the far half-plane on an arc 2 r arccos(z / r), and int_0^r arccos(z / r) dz = r).  For the
2D cubic spline int_0^2h W r^2 dr = 2.5 h / (7 pi), so s = 7 pi sigma dx^4 / (2.5 h).

Adhesion to an Adami wall (:mod:`sph.adami`): the same potential with the dummy particles,
scaled by ``adhesion``; the work of adhesion is then 2 sigma adhesion, so Young's law gives the
static contact angle cos(theta) = 2 adhesion - 1 (adhesion = 0.5: 90 degrees, neutral wetting).
"""
import math

import numpy as np
from numba import njit

from .kernels import dw_cubic_q, w_cubic_q
from .neighbours import build_cells, stencil_block


def cohesion_strength(sigma, dx, h):
    """Pair-potential amplitude s (J/m per unit kernel value) for surface tension ``sigma``."""
    return 7.0 * math.pi * sigma * dx ** 4 / (2.5 * h)


def contact_angle_deg(adhesion):
    """Static contact angle of Young's law for the adhesion factor (see module docstring)."""
    return math.degrees(math.acos(max(-1.0, min(1.0, 2.0 * adhesion - 1.0))))


@njit(cache=True)
def pair_potential(x, y, kind, h, strength, adhesion):
    """Potential energy of the pair model, sum over pairs of -s W (fluid-fluid) and
    -s adhesion W (fluid - Adami dummy, kind 3), for particle arrays as assembled for
    :func:`sph.rates.compute_rates`; the same value the rate kernel returns in ``stats[2]``.
    Used to book the energy that particle shifting moves into or out of the surface energy."""
    n = x.shape[0]
    x0, y0, ncx, ncy, start, order, cell = build_cells(x, y, 2.0 * h, 4 * n + 64)
    r2cut = 4.0 * h * h
    hinv = 1.0 / h
    wnorm = 10.0 / (7.0 * math.pi * h * h)
    e = 0.0
    for cy in range(ncy):
        for cx in range(ncx):
            for a in range(start[cy * ncx + cx], start[cy * ncx + cx + 1]):
                i = order[a]
                ki = kind[i]
                if ki != 0 and ki != 3:
                    continue
                for s in range(5):
                    b0, b1 = stencil_block(s, a, cx, cy, ncx, ncy, start)
                    for b in range(b0, b1):
                        j = order[b]
                        kj = kind[j]
                        if (kj != 0 and kj != 3) or (ki == 3 and kj == 3):
                            continue
                        dx = x[i] - x[j]
                        dy = y[i] - y[j]
                        r2 = dx * dx + dy * dy
                        if r2 >= r2cut or r2 == 0.0:
                            continue
                        q = math.sqrt(r2) * hinv
                        w = w_cubic_q(q, wnorm)
                        e -= (strength if ki == kj else strength * adhesion) * w
    return e


@njit(cache=True)
def image_cohesion(x, y, m, xi, yi, h, strength, ax, ay):
    """Cohesion of the fluid with the mirror images of the fluid across the walls (90 degrees).

    For a contact angle of 90 degrees the wall is a symmetry plane of the liquid: the drop
    together with its mirror image is the free drop of twice the size, whose equilibrium meets
    the plane at a right angle.  With the pair potential of this module that holds exactly if
    each fluid particle i interacts with the images j' (positions ``xi``, ``yi``, from
    :func:`sph.boundary.make_images`, self-image included) at full strength: the energy
    E = -(s/2) sum_i sum_j' W(|x_i - x_j'|) is half the doubled drop's pair energy, and since
    |x_i - x_j'| = |x_j - x_i'| the force on i is F_i = -dE/dx_i = s sum_j' grad_i W(x_i - x_j')
    (images held fixed; our derivation).  A flat film then feels no net normal pull at the wall,
    as in the interior.  Adds F_i / m_i to ``ax``, ``ay``; returns E.
    """
    nf = x.shape[0]
    ni = xi.shape[0]
    if ni == 0 or nf == 0:
        return 0.0
    gx = np.zeros(nf)
    gy = np.zeros(nf)
    wsum = _kernel_pull(x, y, np.ones(nf, np.bool_), xi, yi, np.ones(ni), h, gx, gy)
    for i in range(nf):
        ax[i] += strength * gx[i] / m[i]
        ay[i] += strength * gy[i] / m[i]
    return -0.5 * strength * wsum


@njit(cache=True)
def _kernel_pull(xt, yt, active, xs, ys, ws, h, gx, gy):
    """For every target t with ``active[t]``: gx, gy[t] = sum_s ws[s] grad_t W(x_t - x_s) over the
    sources closer than 2h (a source at the target's own position is skipped); returns
    sum_t sum_s ws[s] W.  The one pair walk of the cohesion sums below (cell list of the sources)."""
    nt = xt.shape[0]
    ns = xs.shape[0]
    if ns == 0 or nt == 0:
        return 0.0
    x0, y0, ncx, ncy, start, order, cell = build_cells(xs, ys, 2.0 * h, 4 * ns + 64)
    r2cut = 4.0 * h * h
    hinv = 1.0 / h
    wnorm = 10.0 / (7.0 * math.pi * h * h)
    dwnorm = wnorm * hinv
    wsum = 0.0
    for i in range(nt):
        if not active[i]:
            continue
        fx = (xt[i] - x0) / cell
        fy = (yt[i] - y0) / cell
        if fx < -1.0 or fy < -1.0 or fx > ncx + 1.0 or fy > ncy + 1.0:
            continue
        cx = min(max(int(fx), 0), ncx - 1)
        cy = min(max(int(fy), 0), ncy - 1)
        sx = 0.0
        sy = 0.0
        for ny in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for nx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                c = ny * ncx + nx
                for a in range(start[c], start[c + 1]):
                    k = order[a]
                    dx = xt[i] - xs[k]
                    dy = yt[i] - ys[k]
                    r2 = dx * dx + dy * dy
                    if r2 >= r2cut or r2 == 0.0:
                        continue
                    r = math.sqrt(r2)
                    q = r * hinv
                    wsum += ws[k] * w_cubic_q(q, wnorm)
                    dwdr = ws[k] * dw_cubic_q(q, dwnorm)
                    sx += dwdr * dx / r
                    sy += dwdr * dy / r
        gx[i] = sx
        gy[i] = sy
    return wsum


@njit(cache=True)
def cohesion_accel(x, y, m, near, xd, yd, h, strength, adhesion, ax, ay):
    """Pair-cohesion acceleration of the fluid particles flagged ``near`` (others get 0), in place.

    The same force as the rate kernel's cohesion (:func:`sph.rates.compute_rates`,
    F_i = s sum_j grad_i W_ij, at ``adhesion`` s with the Adami dummies at ``xd``, ``yd``), summed
    on its own so that the wall extrapolation (:func:`sph.adami.wall_state_accel`) can put it in
    the dummies' force balance before the rate pass.  Only the fluid near a wall needs it.
    """
    nf = x.shape[0]
    nd = xd.shape[0]
    for i in range(nf):
        ax[i] = 0.0
        ay[i] = 0.0
    if nf == 0 or strength == 0.0:
        return
    X = np.empty(nf + nd)
    Y = np.empty(nf + nd)
    ws = np.empty(nf + nd)
    X[:nf] = x
    Y[:nf] = y
    X[nf:] = xd
    Y[nf:] = yd
    ws[:nf] = 1.0
    ws[nf:] = adhesion
    _kernel_pull(x, y, near, X, Y, ws, h, ax, ay)
    for i in range(nf):
        if near[i]:
            ax[i] *= strength / m[i]
            ay[i] *= strength / m[i]
