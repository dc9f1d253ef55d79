"""The SPH rate equations: continuity and momentum, one pass over neighbour pairs.

* Continuity, continuous-density form (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543,
  eq. 2.17; Li et al. 2011 eq. 3): drho_i/dt = sum_j m_j v_ij . grad_i W_ij.
* Momentum (Monaghan 1992 eq. 3.4 + 4.1; Li et al. 2011 eq. 4):
  dv_i/dt = - sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij + (viscous) + g + f_wall,
  with Pi_ij the Monaghan artificial viscosity and the physical viscous term of Morris et al. 1997
  eq. (8) (see :mod:`sph.viscosity`).  Surface-tension pressure increments dp (paper, eq. 6) enter
  the pressure term and are accounted separately in the energy budget.
* Options beyond the paper: delta-SPH density diffusion, either Molteni & Colagrossi 2009
  (Comput. Phys. Commun. 180:861, eq. 14; delta = 0.1 typical) or Antuono, Colagrossi, Marrone &
  Molteni 2010 (Comput. Phys. Commun. 181:532, "Free-surface flows solved by means of SPH
  schemes with numerical diffusive terms": the diffusive term D_i = delta h c0 sum_j psi_ij .
  grad_i W_ij V_j, psi_ij = 2 (rho_j - rho_i) (x_j - x_i) / |x_j - x_i|^2 - (<grad rho>^L_i +
  <grad rho>^L_j), with the renormalised density gradient <grad rho>^L; written here from that
  formula, the equation number in the paper was not checked), and the artificial stress
  tensile-instability correction (Monaghan 2000, J. Comput. Phys. 159:290, eq. 13-14, n = 4).
  Molteni & Colagrossi's term is a Laplacian only in a full kernel support: on a hydrostatic
  density gradient cut by the free surface it is not zero and drives a spurious flow; the
  Antuono correction vanishes identically for any linear density field (tests/test_sph.py).
* Repulsive wall particles: Monaghan 1994 eq. (4.1), see :mod:`sph.boundary`.

Particle kinds: 0 fluid, 1 image, 2 wall (Lennard-Jones), 3 dummy wall particle of Adami, Hu &
Adams 2012 (:mod:`sph.adami`): like an image in every sum, except that continuity and the
artificial viscosity see the wall's velocity (at rest) while the physical viscous term sees the
extrapolated no-slip velocity stored with the particle.  Non-fluid particles only act on fluid.
The kernel is serial numba.  It gathers the particle data in cell order into one interleaved
record per particle (x, y, u, v, rho, p, m, p/rho^2, dp/rho^2, m/rho, kind: 96 bytes) and
accumulates into one 64-byte record, in a work space the caller can keep between calls (numpy
backs it with transparent huge pages); the neighbour loop walks the cells in memory order
(row-major, half stencil).  See :meth:`sph.solver.Simulation.reorder` for the persistent cell
sort of the particle arrays.
"""
import math

import numpy as np
from numba import njit

from .kernels import w_cubic
from .neighbours import build_cells, stencil_block
from .viscosity import monaghan_pi

# columns of the interleaved particle records (S) and accumulators (A) of compute_rates
SX, SY, SU, SV, SR, SP, SM, SPRR, SDPRR, SVOL, SK = range(11)
NS = 12
AAX, AAY, ADR, ADD, ACS, AGX, AGY = range(7)
NA = 8

# indices into the ``power`` output (W, summed over fluid particles)
P_VISC, P_ST, P_IMAGE, P_TENSILE, P_DELTA, P_AV = 0, 1, 2, 3, 4, 5
N_POWER = 6


@njit(cache=True, fastmath=True)
def renormalised_density_gradient(S, ncx, ncy, start, h, grx, gry):
    """Renormalised density gradient <grad rho>^L_i = B_i^{-1} sum_j (rho_j - rho_i) grad_i W_ij V_j,
    B_i = sum_j grad_i W_ij (x) (x_j - x_i) V_j (Randles & Libersky 1996; the correction used in
    the delta-SPH term of Antuono et al. 2010).  Exact for a linear density field wherever B_i is
    invertible, including truncated supports at a free surface.

    ``S`` holds the particle records of :func:`compute_rates` (columns SX, SY, SR, SVOL, SK)
    in the cell-sorted order of :func:`sph.neighbours.build_cells` (``start``); fluid
    and image particles (kind 0, 1) take part, wall particles (kind 2) do not.  Where
    det B_i < 1e-3 (an isolated particle or a few in a splash, whose support is nearly empty) the
    gradient is set to 0, which reduces the term to Molteni & Colagrossi's there.
    """
    n = S.shape[0]
    bxx = np.zeros(n)
    bxy = np.zeros(n)
    byy = np.zeros(n)
    sx = np.zeros(n)
    sy = np.zeros(n)
    r2cut = 4.0 * h * h
    hinv = 1.0 / h
    dwnorm = 10.0 / (7.0 * math.pi * h * h * h)
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            s1 = start[c + 1]
            for a in range(start[c], s1):
                if S[a, SK] == 2.0:
                    continue
                for s in range(5):
                    b0, b1 = stencil_block(s, a, cx, cy, ncx, ncy, start)
                    for b in range(b0, b1):
                        if S[b, SK] == 2.0:
                            continue
                        dx = S[a, SX] - S[b, SX]
                        dy = S[a, SY] - S[b, SY]
                        r2 = dx * dx + dy * dy
                        if r2 >= r2cut or r2 == 0.0:
                            continue
                        r = math.sqrt(r2)
                        q = r * hinv
                        if q < 1.0:
                            dwdr = dwnorm * (-3.0 * q + 2.25 * q * q)
                        else:
                            tq = 2.0 - q
                            dwdr = -dwnorm * 0.75 * tq * tq
                        f = dwdr / r           # grad_a W_ab = f (dx, dy); x_b - x_a = -(dx, dy)
                        # B: both particles get -V_other f (dx, dy) (x) (dx, dy)
                        txx = -f * dx * dx
                        txy = -f * dx * dy
                        tyy = -f * dy * dy
                        bxx[a] += S[b, SVOL] * txx
                        bxy[a] += S[b, SVOL] * txy
                        byy[a] += S[b, SVOL] * tyy
                        bxx[b] += S[a, SVOL] * txx
                        bxy[b] += S[a, SVOL] * txy
                        byy[b] += S[a, SVOL] * tyy
                        # sum (rho_b - rho_a) grad_a W_ab V_b, and the same sign for b
                        dr = (S[b, SR] - S[a, SR]) * f
                        sx[a] += S[b, SVOL] * dr * dx
                        sy[a] += S[b, SVOL] * dr * dy
                        sx[b] += S[a, SVOL] * dr * dx
                        sy[b] += S[a, SVOL] * dr * dy
    for a in range(n):
        det = bxx[a] * byy[a] - bxy[a] * bxy[a]
        if det > 1e-3:
            grx[a] = (byy[a] * sx[a] - bxy[a] * sy[a]) / det
            gry[a] = (bxx[a] * sy[a] - bxy[a] * sx[a]) / det
        else:
            grx[a] = 0.0
            gry[a] = 0.0


@njit(cache=True, fastmath=True)
def compute_rates(x, y, u, v, rho, p, dp, m, kind, nf, h, c0, alpha, beta, phi_factor, mu,
                  wall_d, wall_r0, n1, n2, delta, eps_ts, dx0,
                  ax, ay, drho, rho_sum, gradc_x, gradc_y, power, stats, max_cells=0,
                  delta_form=0, work=None, st_pair=0.0, st_wall=0.0):
    """Accumulate accelerations and density rates of the ``nf`` fluid particles.

    Inputs hold all particles (fluid first, then images, then wall particles).  Outputs (length
    nf) are overwritten: ax, ay (without gravity), drho (continuity + delta-SPH), rho_sum
    (summation density sum_j m_j W_ij incl. self), gradc (grad of the colour sum_j V_j W_ij).
    ``power`` (N_POWER) gets the power of the physical viscous, surface-tension, image (or
    Adami wall), tensile, delta-SPH and artificial-viscosity terms; ``stats`` = [max |mu_ij|, wall potential energy].
    ``max_cells`` caps the number of cells (0: 4 n + 64); ``max_cells=1`` puts every particle in
    one cell, which turns the pair loop into the all-pairs O(N^2) search of the paper (the same
    pair code, used as the benchmark reference for the cell list).
    ``delta_form`` selects the delta-SPH density diffusion (when ``delta`` > 0): 0 = Molteni &
    Colagrossi 2009, D_i = 2 delta h c0 sum_j (rho_j - rho_i) (x_j - x_i).grad_i W_ij / r_ij^2 V_j;
    1 = Antuono et al. 2010, D_i = delta h c0 sum_j psi_ij . grad_i W_ij V_j with
    psi_ij = 2 (rho_j - rho_i) (x_j - x_i) / r_ij^2 - (<grad rho>^L_i + <grad rho>^L_j), the
    renormalised gradients of :func:`renormalised_density_gradient` (an extra pair pass);
    ``delta_form`` + 2 (2, 3) leaves the fluid - Adami dummy pairs out of the diffusion (the
    dummies' density is slaved to the fluid's pressure, so a flux with them is a mass source).
    ``st_pair`` > 0 adds the pairwise cohesion of :mod:`sph.cohesion`: pair potential
    phi(r) = -st_pair W(r) between fluid particles and -st_wall st_pair W(r) between a fluid
    and an Adami dummy particle (adhesion); its potential energy goes to ``stats[2]`` when
    ``stats`` has room for it.
    """
    n = x.shape[0]
    rcut = 2.0 * h
    x0, y0, ncx, ncy, start, order, cell = build_cells(x, y, rcut,
                                                       max_cells if max_cells > 0 else 4 * n + 64)
    # interleaved (array-of-structures) copies in cell order: a pair touches one or two cache
    # lines of each particle instead of one line in each of ~18 separate arrays, which keeps the
    # pair loop's working set (two rows of cells) small at large N
    if work is None:
        S = np.empty((n, NS))
        A = np.zeros((n, NA))
    else:
        S = work[:n, :NS]
        A = work[:n, NS:]
        A[:] = 0.0
    for a in range(n):
        k = order[a]
        rk = rho[k]
        S[a, SX] = x[k]
        S[a, SY] = y[k]
        S[a, SU] = u[k]
        S[a, SV] = v[k]
        S[a, SR] = rk
        S[a, SP] = p[k]
        S[a, SM] = m[k]
        S[a, SPRR] = p[k] / (rk * rk)
        S[a, SDPRR] = dp[k] / (rk * rk)
        S[a, SVOL] = m[k] / rk
        S[a, SK] = kind[k]
        S[a, 11] = 0.0
    power[:] = 0.0
    stats[:] = 0.0
    phi2 = (phi_factor * h) ** 2
    w_dx = w_cubic(dx0, h)
    antuono = delta > 0.0 and delta_form % 2 == 1
    delta_dummy = delta_form < 2       # diffuse density with the Adami dummies too (kind 3)
    grx = np.zeros(n if antuono else 0)
    gry = np.zeros(n if antuono else 0)
    if antuono:
        renormalised_density_gradient(S, ncx, ncy, start, h, grx, gry)
    dhc = delta * h * c0
    hinv = 1.0 / h
    wnorm = 10.0 / (7.0 * math.pi * h * h)
    dwnorm = wnorm * hinv
    eta2 = 0.01 * h * h
    two_mu = 2.0 * mu
    r2cut = rcut * rcut
    pw_visc = 0.0
    pw_av = 0.0
    pw_st = 0.0
    pw_img = 0.0
    pw_ts = 0.0
    pw_delta = 0.0
    mu_max = 0.0
    e_wall = 0.0
    e_coh = 0.0
    for cy in range(ncy):
        for cx in range(ncx):
            c = cy * ncx + cx
            s0 = start[c]
            s1 = start[c + 1]
            for a in range(s0, s1):
                acc_ax = 0.0
                acc_ay = 0.0
                acc_dr = 0.0
                acc_dd = 0.0
                acc_cs = 0.0
                acc_gx = 0.0
                acc_gy = 0.0
                for s in range(5):
                    b0, b1 = stencil_block(s, a, cx, cy, ncx, ncy, start)
                    for b in range(b0, b1):
                        i = a
                        j = b
                        ki = int(S[i, SK])
                        kj = int(S[j, SK])
                        if ki != 0 and kj != 0:
                            continue
                        dx = S[i, SX] - S[j, SX]
                        dy = S[i, SY] - S[j, SY]
                        r2 = dx * dx + dy * dy
                        if r2 >= r2cut or r2 == 0.0:
                            continue
                        r = math.sqrt(r2)
                        if ki == 2 or kj == 2:
                            # fluid - wall particle: Lennard-Jones repulsion (Monaghan 1994 eq. 4.1)
                            if r < wall_r0:
                                q = wall_r0 / r
                                q1 = q ** n1
                                q2 = q ** n2
                                f = wall_d * (q1 - q2) / r2
                                if ki == 0:
                                    acc_ax += f * dx
                                    acc_ay += f * dy
                                    e_wall += S[i, SM] * wall_d * (q1 / n1 - q2 / n2 - 1.0 / n1 + 1.0 / n2)
                                else:
                                    A[j, AAX] -= f * dx
                                    A[j, AAY] -= f * dy
                                    e_wall += S[j, SM] * wall_d * (q1 / n1 - q2 / n2 - 1.0 / n1 + 1.0 / n2)
                            continue
                        # cubic spline W and dW/dr (Monaghan & Lattanzio 1985), inlined
                        q = r * hinv
                        if q < 1.0:
                            wij = wnorm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
                            dwdr = dwnorm * (-3.0 * q + 2.25 * q * q)
                        else:
                            tq = 2.0 - q
                            wij = wnorm * 0.25 * tq * tq * tq
                            dwdr = -dwnorm * 0.75 * tq * tq
                        rinv = 1.0 / r
                        gx = dwdr * dx * rinv          # grad_i W_ij
                        gy = dwdr * dy * rinv
                        if st_pair > 0.0 and (ki == 0 or ki == 3) and (kj == 0 or kj == 3):
                            # cohesion (adhesion to the wall): force -grad phi = s grad_i W_ij on i
                            sp = st_pair if ki == kj else st_pair * st_wall
                            e_coh -= sp * wij
                            if ki == 0:
                                acc_ax += sp * gx / S[i, SM]
                                acc_ay += sp * gy / S[i, SM]
                            if kj == 0:
                                A[j, AAX] -= sp * gx / S[j, SM]
                                A[j, AAY] -= sp * gy / S[j, SM]
                        vx = S[i, SU] - S[j, SU]
                        vy = S[i, SV] - S[j, SV]
                        if ki == 3 or kj == 3:
                            # Adami wall: the wall itself is at rest for continuity and AV
                            if ki == 0:
                                wvx = S[i, SU]
                                wvy = S[i, SV]
                            else:
                                wvx = -S[j, SU]
                                wvy = -S[j, SV]
                            vr = wvx * dx + wvy * dy
                            vg = wvx * gx + wvy * gy
                        else:
                            vr = vx * dx + vy * dy
                            vg = vx * gx + vy * gy
                        rhoi = S[i, SR]
                        rhoj = S[j, SR]
                        mi = S[i, SM]
                        mj = S[j, SM]
                        pp = S[i, SPRR] + S[j, SPRR]
                        pst = S[i, SDPRR] + S[j, SDPRR]
                        pav, mu_ij = monaghan_pi(vr, r2, h, c0, 0.5 * (rhoi + rhoj), alpha, beta, phi2)
                        if -mu_ij > mu_max:
                            mu_max = -mu_ij
                        pts = 0.0
                        if eps_ts > 0.0:
                            ri = eps_ts * (-S[i, SP]) / (rhoi * rhoi) if S[i, SP] < 0.0 else 0.0
                            rj = eps_ts * (-S[j, SP]) / (rhoj * rhoj) if S[j, SP] < 0.0 else 0.0
                            fw = wij / w_dx
                            fw2 = fw * fw
                            pts = (ri + rj) * fw2 * fw2
                        fmor = two_mu * dwdr * r / (rhoi * rhoj * (r2 + eta2))   # Morris 1997 eq. 8
                        ddiff = 0.0
                        if delta > 0.0 and (delta_dummy or (ki != 3 and kj != 3)):
                            ddiff = -2.0 * dhc * (rhoj - rhoi) * dwdr * rinv   # times V_j for i, sign-flipped for j
                            if antuono:
                                ddiff -= dhc * ((grx[i] + grx[j]) * gx + (gry[i] + gry[j]) * gy)
                        if ki == 0:
                            acc_dr += mj * vg
                            acc_cs += mj * wij
                            acc_gx += S[j, SVOL] * gx
                            acc_gy += S[j, SVOL] * gy
                            if delta > 0.0:
                                acc_dd += ddiff * S[j, SVOL]
                            tot = pp + pst + pav + pts
                            axi = -mj * tot * gx + mj * fmor * vx
                            ayi = -mj * tot * gy + mj * fmor * vy
                            acc_ax += axi
                            acc_ay += ayi
                        if kj == 0:
                            A[j, ADR] += mi * vg
                            A[j, ACS] += mi * wij
                            A[j, AGX] -= S[i, SVOL] * gx
                            A[j, AGY] -= S[i, SVOL] * gy
                            if delta > 0.0:
                                A[j, ADD] -= ddiff * S[i, SVOL]
                            tot = pp + pst + pav + pts
                            A[j, AAX] += mi * tot * gx - mi * fmor * vx
                            A[j, AAY] += mi * tot * gy - mi * fmor * vy
                        # power of the non-conservative parts (energy budget)
                        if ki == 0 and kj == 0:
                            mm = mi * mj
                            pw_av += mm * (-pav * vg)
                            pw_visc += mm * fmor * (vx * vx + vy * vy)
                            pw_st += mm * (-pst * vg)
                            pw_ts += mm * (-pts * vg)
                            if delta > 0.0:
                                pw_delta += mi * S[i, SP] / (rhoi * rhoi) * ddiff * mj / rhoj \
                                    - mj * S[j, SP] / (rhoj * rhoj) * ddiff * mi / rhoi
                        else:
                            # fluid f with image g: forces from images are external (not pairwise balanced)
                            if ki == 0:
                                f = i
                                g = j
                                sg = 1.0
                            else:
                                f = j
                                g = i
                                sg = -1.0
                            mf = S[f, SM]
                            mg = S[g, SM]
                            uf = S[f, SU]
                            vf = S[f, SV]
                            gxf = sg * gx
                            gyf = sg * gy
                            vxf = sg * vx
                            vyf = sg * vy
                            pw_av += mf * mg * (-pav * (uf * gxf + vf * gyf))
                            pw_visc += mf * mg * fmor * (uf * vxf + vf * vyf)
                            pw_st += mf * mg * (-pst * (uf * gxf + vf * gyf))
                            pw_ts += mf * mg * (-pts * (uf * gxf + vf * gyf))
                            rf = S[f, SR]
                            pw_img += mf * mg * (-pp * (uf * gxf + vf * gyf) + S[f, SP] / (rf * rf) * vg)
                            if delta > 0.0:
                                pw_delta += mf * S[f, SP] / (rf * rf) * sg * ddiff * mg / S[g, SR]
                A[a, AAX] += acc_ax
                A[a, AAY] += acc_ay
                A[a, ADR] += acc_dr
                A[a, ADD] += acc_dd
                A[a, ACS] += acc_cs
                A[a, AGX] += acc_gx
                A[a, AGY] += acc_gy
    power[P_VISC] = pw_visc
    power[P_ST] = pw_st
    power[P_IMAGE] = pw_img
    power[P_TENSILE] = pw_ts
    power[P_DELTA] = pw_delta
    power[P_AV] = pw_av
    stats[0] = mu_max
    stats[1] = e_wall
    if stats.shape[0] > 2:
        stats[2] = e_coh
    w0 = w_cubic(0.0, h)
    for a in range(n):
        i = order[a]
        if i < nf:
            ax[i] = A[a, AAX]
            ay[i] = A[a, AAY]
            drho[i] = A[a, ADR] + A[a, ADD]
            rho_sum[i] = A[a, ACS] + S[a, SM] * w0
            gradc_x[i] = A[a, AGX]
            gradc_y[i] = A[a, AGY]
    return cell


@njit(cache=True, inline="always")
def _copy_fluid(x, y, u, v, rho, p, dp, m, X, Y, U, V, R, P, DP, M, K):
    """The fluid particles at the head of the all-particle arrays (kind 0)."""
    for i in range(x.shape[0]):
        X[i] = x[i]
        Y[i] = y[i]
        U[i] = u[i]
        V[i] = v[i]
        R[i] = rho[i]
        P[i] = p[i]
        DP[i] = dp[i]
        M[i] = m[i]
        K[i] = 0


@njit(cache=True)
def assemble(x, y, u, v, rho, p, dp, m, src, xi, yi, ui, vi, wx, wy, m_wall, rho_wall,
             X, Y, U, V, R, P, DP, M, K):
    """Fill the all-particle arrays (fluid, then images of fluid particles ``src``, then wall
    particles at rest) in one pass: replaces nine ``np.concatenate`` calls per rate evaluation."""
    nf = x.shape[0]
    ni = src.shape[0]
    nw = wx.shape[0]
    _copy_fluid(x, y, u, v, rho, p, dp, m, X, Y, U, V, R, P, DP, M, K)
    for k in range(ni):
        i = nf + k
        s = src[k]
        X[i] = xi[k]
        Y[i] = yi[k]
        U[i] = ui[k]
        V[i] = vi[k]
        R[i] = rho[s]
        P[i] = p[s]
        DP[i] = dp[s]
        M[i] = m[s]
        K[i] = 1
    for k in range(nw):
        i = nf + ni + k
        X[i] = wx[k]
        Y[i] = wy[k]
        U[i] = 0.0
        V[i] = 0.0
        R[i] = rho_wall
        P[i] = 0.0
        DP[i] = 0.0
        M[i] = m_wall
        K[i] = 2


@njit(cache=True)
def assemble_dummies(x, y, u, v, rho, p, dp, m, xw, yw, uw, vw, rw, pw, sw, m_dummy,
                     X, Y, U, V, R, P, DP, M, K):
    """Fill the all-particle arrays with the fluid, then the Adami dummy particles that have a
    fluid neighbour (``sw > 0``, :func:`sph.adami.wall_state`) as kind 3; returns the count."""
    nf = x.shape[0]
    _copy_fluid(x, y, u, v, rho, p, dp, m, X, Y, U, V, R, P, DP, M, K)
    n = nf
    for k in range(xw.shape[0]):
        if sw[k] > 0.0:
            X[n] = xw[k]
            Y[n] = yw[k]
            U[n] = uw[k]
            V[n] = vw[k]
            R[n] = rw[k]
            P[n] = pw[k]
            DP[n] = 0.0
            M[n] = m_dummy
            K[n] = 3
            n += 1
    return n


@njit(cache=True)
def state_check(x, y, rho):
    """0 if every position and density is finite, |x|, |y| <= 1e6 m and rho > 0; 1 if some value
    is not finite; 2 if the particles blew up."""
    bad = 0
    for i in range(x.shape[0]):
        a = x[i]
        b = y[i]
        r = rho[i]
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(r)):
            return 1
        if abs(a) > 1e6 or abs(b) > 1e6 or r <= 0.0:
            bad = 2
    return bad


def compute_rates_np(x, y, u, v, rho, p, dp, m, kind, nf, h, c0, alpha, beta, phi_factor, mu,
                     wall_d, wall_r0, n1=12, n2=4):
    """All-pairs numpy reference of :func:`compute_rates` (no delta-SPH, no tensile term).

    Returns (ax, ay, drho, rho_sum) for the fluid particles.  O(N^2): tests only.
    """
    from .kernels import w_cubic_np, dw_cubic_np
    x, y, u, v = (np.asarray(a, float) for a in (x, y, u, v))
    f = np.arange(nf)
    dx = x[f, None] - x[None, :]
    dy = y[f, None] - y[None, :]
    r2 = dx * dx + dy * dy
    r = np.sqrt(r2)
    sph = (kind[None, :] != 2) & (r > 0) & (r < 2 * h)
    rs = np.where(sph, r, 1.0)
    dw = np.where(sph, dw_cubic_np(rs, h), 0.0)
    gx = dw * dx / rs
    gy = dw * dy / rs
    vx = u[f, None] - u[None, :]
    vy = v[f, None] - v[None, :]
    vr = vx * dx + vy * dy
    drho = np.sum(m[None, :] * (vx * gx + vy * gy), axis=1)
    rho_sum = np.sum(np.where(sph, m[None, :] * w_cubic_np(rs, h), 0.0), axis=1) + m[f] * w_cubic_np(0.0, h)
    pt = (p + dp)[f, None] / rho[f, None] ** 2 + (p + dp)[None, :] / rho[None, :] ** 2
    phi2 = (phi_factor * h) ** 2
    muij = np.where(vr < 0, h * vr / (r2 + phi2), 0.0)
    pav = (-alpha * c0 * muij + beta * muij**2) / (0.5 * (rho[f, None] + rho[None, :]))
    fm = 2 * mu * dw * rs / (rho[f, None] * rho[None, :] * (r2 + 0.01 * h * h))
    ax = np.sum(m[None, :] * (-(pt + pav) * gx + fm * vx), axis=1)
    ay = np.sum(m[None, :] * (-(pt + pav) * gy + fm * vy), axis=1)
    wall = (kind[None, :] == 2) & (r < wall_r0) & (r > 0)
    rw = np.where(wall, r, 1.0)
    fl = np.where(wall, wall_d * ((wall_r0 / rw) ** n1 - (wall_r0 / rw) ** n2) / rw**2, 0.0)
    ax += np.sum(fl * dx, axis=1)
    ay += np.sum(fl * dy, axis=1)
    return ax, ay, drho, rho_sum
