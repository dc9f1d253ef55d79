"""Time integration: kick-drift-kick leapfrog (velocity Verlet) and time-step bounds.

Leapfrog for SPH: Monaghan 2005 (Rep. Prog. Phys. 68:1703) sec. 9.2.  One rate evaluation per
step; density is kicked like the velocity, and the rates are evaluated with velocity and density
predicted to the end of the step.

Time-step bounds (Monaghan 1992 sec. 10.3; Monaghan & Kos 1999, J. Waterw. Port Coastal Ocean
Eng. 125:145, eq. 2.9; Morris et al. 1997 eq. 11):
  acoustic/AV   dt_cv = h / (c0 + max_ij |h v_ij.r_ij / (r_ij^2 + phi^2)|)
  force         dt_f  = sqrt(h / max_i |a_i|)
  viscous       dt_nu = h^2 / nu
and dt = cfl * min(dt_cv, dt_f) with the viscous one scaled by 0.125 / 0.25 (Morris 1997), and
the capillary bound when sigma > 0.
"""
import math

import numpy as np
from numba import njit


def step_bounds(h, c0, mu_max, a_max, nu, cfl=0.25, sigma=0.0, rho0=1000.0):
    """Stable-step estimate and its parts: (dt_bound, dt_cv, dt_f, dt_nu, dt_st).

    dt_st = 0.25 sqrt(rho h^3 / (2 pi sigma)) is the capillary bound (Brackbill et al. 1992
    eq. 61; Morris 2000 eq. 29).
    """
    dt_cv = h / (c0 + mu_max)
    dt_f = math.sqrt(h / a_max) if a_max > 0 else math.inf
    dt_nu = h * h / nu if nu > 0 else math.inf
    dt_st = 0.25 * math.sqrt(rho0 * h**3 / (2 * math.pi * sigma)) if sigma > 0 else math.inf
    return min(cfl * dt_cv, cfl * dt_f, 0.125 * dt_nu, dt_st), dt_cv, dt_f, dt_nu, dt_st


@njit(cache=True)
def _kick_drift(x, y, u, v, rho, ax, ay, dr, dt, up, vp, rp):
    """First half kick and the drift, in place; predicted end-of-step u, v, rho into up, vp, rp."""
    hd = 0.5 * dt
    for i in range(x.shape[0]):
        u[i] += hd * ax[i]
        v[i] += hd * ay[i]
        rho[i] += hd * dr[i]
        x[i] += dt * u[i]
        y[i] += dt * v[i]
        up[i] = u[i] + hd * ax[i]
        vp[i] = v[i] + hd * ay[i]
        rp[i] = rho[i] + hd * dr[i]


@njit(cache=True)
def _kick(u, v, rho, ax, ay, dr, hd):
    for i in range(u.shape[0]):
        u[i] += hd * ax[i]
        v[i] += hd * ay[i]
        rho[i] += hd * dr[i]


class Leapfrog:
    """KDK leapfrog on arrays x, y, u, v, rho with a rate function.

    ``rates(x, y, u, v, rho)`` returns (ax, ay, drho) including all forces.  The updates are
    fused numba loops (one pass over the arrays instead of about twenty numpy passes).
    """

    def __init__(self, rates):
        self.rates = rates
        self.a = None
        self._buf = None

    def start(self, x, y, u, v, rho):
        self.a = self.rates(x, y, u, v, rho)

    def permute(self, perm):
        """Reorder the stored rates along with the particles (see ``Simulation.reorder``)."""
        if self.a is not None:
            self.a = tuple(np.ascontiguousarray(a[perm]) for a in self.a)

    def step(self, x, y, u, v, rho, dt):
        ax, ay, dr = self.a
        n = x.shape[0]
        if self._buf is None or self._buf[0].shape[0] != n:
            self._buf = (np.empty(n), np.empty(n), np.empty(n))
        up, vp, rp = self._buf
        _kick_drift(x, y, u, v, rho, ax, ay, dr, dt, up, vp, rp)
        # rates at the predicted end-of-step velocity and density
        self.a = self.rates(x, y, up, vp, rp)
        ax, ay, dr = self.a
        _kick(u, v, rho, ax, ay, dr, 0.5 * dt)
