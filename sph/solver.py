"""The run loop: advance a scene, detect its free surface, record outputs as an xarray.Dataset.

Model (Li et al. 2011, sec. 1-3): the pair terms of :mod:`sph.terms` (continuity, pressure with
artificial viscosity, Morris viscosity, delta-SPH, the Lennard-Jones wall force, pair cohesion)
summed by the one pair loop of :mod:`sph.rates` over the pair list of :mod:`sph.pairs`; Tait EOS
(:mod:`sph.eos`); repulsive wall particles and images (:mod:`sph.boundary`) or the generalised
wall of Adami et al. 2012 (:mod:`sph.adami`); particle shifting (:mod:`sph.shifting`); free-surface
search and spline surface tension (:mod:`sph.surface`); leapfrog with fixed or adaptive dt
(:mod:`sph.integrate`).  The configuration's models (:mod:`sph.params`) choose the terms.
"""
import math
import sys
import time

import numpy as np

from trackbench.budget import BudgetExceeded, available_memory
from trackbench.nonfinite import NonFiniteState

from . import pairs, rates, surface as surf
from .adami import cohesive_pressure_coefficient, dummy_particles, dummy_state
from .boundary import (behind_walls, fill_images, potential_images, reach_ranges, reflect, wall_arrays,
                       wall_particles)
from .cohesion import cohesion_strength
from .energy import Budget, stored
from .eos import tait_b, tait_pressure
from .integrate import Leapfrog, step_bounds
from .params import CSF, AdamiWall, ImageWall, PairCohesion, SplineTension
from .rates import (DUMMY, IMAGE, NA, NG, NS, SK, SX, SY, E_COH, E_WALL, MU_MAX, P_AV, P_DELTA, P_IMAGE,
                    P_ST, P_TENSILE, P_VISC, WALL)
from .shifting import shift_particles

#: The SPH name of :class:`trackbench.nonfinite.NonFiniteState` (one error type for a blown-up run).
NonFiniteError = NonFiniteState
#: Largest |energy budget residual| (relative to the initial total energy) of a run that has not blown up:
#: a closure error of the whole initial energy means the integration no longer describes the physics.
ENERGY_BLOWUP = 1.0
#: Work budget of one run in fluid particle-steps: about an hour at the solver's 1e6 per second.
PARTICLE_STEP_BUDGET = 4e9
#: Bytes per fluid particle of the solver's arrays (records, sums, lists, the leapfrog's copies).
BYTES_PER_PARTICLE = 2000
#: Bytes per fluid particle and output frame (x, y, u, v as float32, rho and p as float64, a flag).
BYTES_PER_FRAME = 33


class Simulation:
    """State and physics of one scene; :meth:`rates` is the right-hand side the leapfrog calls."""

    def __init__(self, scene):
        self.scene = scene
        p = self.p = scene.params
        f = p.fluid
        self.b = tait_b(f.c0, f.rho0, f.gamma)
        self.h = p.h
        self.x, self.y, self.u, self.v, self.rho, self.m = (
            np.array(getattr(scene, k), float) for k in ("x", "y", "u", "v", "rho", "m"))
        self.nf = self.x.size
        self.walls = list(scene.walls)
        w, st = p.wall, p.surface_tension
        self.adami = isinstance(w, AdamiWall) and bool(self.walls)
        self.images = isinstance(w, ImageWall) and w.images and bool(self.walls)
        self.lj = isinstance(w, ImageWall) and w.wall_force and bool(self.walls)
        self.reflects = bool(self.walls) and w.reflects
        self.st_on = st is not None and st.sigma > 0
        self.st_detect = self.st_on and isinstance(st, (SplineTension, CSF))
        self.csf_on = self.st_on and isinstance(st, CSF)
        self.st_set = self.st_detect and isinstance(st, SplineTension) and st.st_pressure == "set"
        self._none = np.zeros(0)
        pair = self.st_on and isinstance(st, PairCohesion)
        self.st_pair = cohesion_strength(st.sigma, p.dx, self.h) if pair else 0.0
        cohesion = w.wall_cohesion if self.adami and pair else "none"
        self.balance = cohesion == "balance"
        self.m_dummy = f.rho0 * p.dx * p.dx
        self.p_coh = 0.0
        if cohesion == "pressure":
            if np.ptp(self.m) > 1e-9 * np.abs(self.m).max():
                raise ValueError("wall_cohesion=pressure needs fluid particles of one mass")
            self.p_coh = cohesive_pressure_coefficient(self.st_pair, st.st_adhesion, float(self.m[0]), self.m_dummy)
        dd = p.density_diffusion
        self.antuono = dd is not None and dd.delta_form == "antuono"
        self.coef = rates.coefficients(p, self.h, self.st_pair, st.st_adhesion if pair else 0.0,
                                       image_cohesion=pair and self.images, st_dp=self.st_on and isinstance(
                                           st, SplineTension))
        self.rate_variant = rates.rate_variant(self.coef)
        self.m_wall = float(self.m.mean())
        self.walls_np = wall_arrays(self.walls) if self.walls else (np.zeros(0),) * 5
        self.skin = p.neighbour_skin * self.h
        self.list = None                     # the pair list and its layout, see _layout
        self._walls_laid = None              # the wall points laid and the ranges they cover
        self.n_list_builds = 0
        self.dstate = np.zeros((0, 5))       # dummies' p, rho, u, v, Shepard sum (0: inactive)
        self.dummies = (np.zeros(0),) * 3    # x, y, volume of the dummies active at the last evaluation
        self.n_dummy_active = 0
        self.shift_max_dx = 0.0
        self.dp = np.zeros(self.nf)          # surface-tension pressure increment (paper model)
        self.csf = (np.zeros(self.nf), np.zeros(self.nf))   # surface force (CSF model)
        self.is_surface = np.zeros(self.nf, bool)
        self.surface_length = 0.0
        self.rho_sum = np.full(self.nf, f.rho0)
        self.gcx = np.zeros(self.nf)
        self.gcy = np.zeros(self.nf)
        self.G = np.zeros(NG)
        self.p_eos = np.zeros(self.nf)
        self.last = {}
        self.ids = np.arange(self.nf)        # original index of the particle now stored at k
        self.n_reorders = 0
        self.rows = np.arange(self.nf)

    # ------------------------------------------------------------------ layout and pair list
    def _layout(self, x, y):
        """The layout for positions (x, y) and its pair list: the fluid rows, then every image
        that can qualify before the next build and the Lennard-Jones wall particles near the
        fluid (paper walls), or the dummies near the fluid (Adami walls)."""
        p, nf, h = self.p, self.nf, self.h
        if self.adami:
            self.dummies = self._active_dummies()     # the last evaluation's, for the detection
        margin = 0.5 * self.skin * (1.0 + 1e-9) + 1e-12 * h
        src = wa = wb = np.zeros(0, np.int64)
        bx = by = np.zeros(0)
        if self.images:
            # a margin a little over skin / 2, so that round-off cannot drop an image
            src, wa, wb = potential_images(*self.walls_np, x, y, 2.0 * h, margin)
        if self.lj or self.adami:
            bx, by = self._wall_points(x, y)
        n = nf + src.size + bx.size
        S = np.empty((n, NS))
        # the wall particles (at rest; their state is the reference's) or the dummies (inactive
        # until their first extrapolation)
        m_b = self.m_dummy if self.adami else self.m_wall
        S[n - bx.size:] = (0.0, 0.0, 0.0, 0.0, p.rho0, 0.0, m_b, 0.0, 0.0, m_b / p.rho0,
                           5.0 if self.adami else 2.0, 1.0 / p.rho0)
        S[n - bx.size:, SX], S[n - bx.size:, SY] = bx, by
        S[:nf, SX], S[:nf, SY] = x, y
        if src.size:
            fill_images(S, nf, src, wa, wb, *self.walls_np, 2.0 * h, False, x, y, x, y, self.rho, self.rho,
                        self.rho, self.m)
        # boundary points that take part in sums among themselves: images and dummies, for Antuono
        among = np.zeros(n - nf, np.bool_)
        if self.antuono:
            among[:] = S[nf:, SK] != WALL
        lists = pairs.build(np.ascontiguousarray(S[:, SX]), np.ascontiguousarray(S[:, SY]), nf,
                            2.0 * h + self.skin * (1.0 + 1e-9), among)
        self.list = dict(S=S, n=n, n_wall=bx.size, stale=False, src=src, wa=wa, wb=wb, xb=x.copy(), yb=y.copy(),
                         raw=lists, work=np.empty((n, NA)), grx=np.zeros(n), gry=np.zeros(n), brows=np.arange(nf, n),
                         compact=tuple(np.empty_like(a) for a in lists[:4]),
                         dist=np.empty(lists[1].size))     # the fluid pairs' distances, see rates.rate_pass
        # the segments as (start, partners) pairs: fluid-fluid, fluid-boundary, boundary-boundary
        # (the last one never compacted, see sph.pairs.compact)
        self.list["raw_segments"] = tuple(lists[k:k + 2] for k in (0, 2, 4))
        self.list["segments"] = self.list["compact"][0:2], self.list["compact"][2:4], lists[4:6]
        if self.adami:
            self.dstate = np.zeros((n - nf, 5))
        self.n_list_builds += 1
        return self.list

    def _wall_points(self, x, y):
        """The Lennard-Jones wall particles or the dummies within reach of the fluid at (x, y),
        laid over a range eight reaches wider on each side and kept while the fluid stays in it."""
        p = self.p
        reach = 2.0 * self.h + self.skin + (getattr(p.wall, "wall_layers", 1) + 1) * p.dx
        need = reach_ranges(self.walls, x, y, reach)
        kept = self._walls_laid
        if kept is None or any(n is not None and (k is None or n[0] < k[0] or n[1] > k[1])
                               for n, k in zip(need, kept[0])):
            laid = [None if n is None else (n[0] - 8.0 * reach, n[1] + 8.0 * reach) for n in need]
            pts = (dummy_particles(self.walls, p.dx, p.wall.wall_layers, laid) if self.adami
                   else wall_particles(self.walls, p.wall.wall_spacing, laid))
            kept = self._walls_laid = (laid, pts)
        return kept[1]

    def _active_dummies(self):
        """x, y and volume of the dummies that took part in the last evaluation."""
        nl = self.list
        if nl is None or not nl.get("dummies_current"):
            return self.dummies
        act = self.dstate[:, 4] > 0.0
        S = nl["S"][self.nf:nl["n"]]
        return S[act, SX], S[act, SY], self.m_dummy / self.dstate[act, 1]

    def _pairs(self, x, y, u, v, rho, p_eos):
        """The layout's records at this state and the pair segments within 2h: the list is rebuilt
        when a fluid particle has moved more than skin / 2 since its build (always, with no skin)."""
        nl = self.list
        if (nl is None or self.skin == 0.0 or nl["stale"]
                or 4.0 * pairs.max_displacement2(x, y, nl["xb"], nl["yb"]) > self.skin * self.skin):
            nl = self._layout(x, y)
        S, nf = nl["S"], self.nf
        rates.fill_fluid(S, x, y, u, v, rho, p_eos, self.dp, self.m)
        if nl["src"].size:
            fill_images(S, nf, nl["src"], nl["wa"], nl["wb"], *self.walls_np, 2.0 * self.h,
                        self.p.wall.image_velocity == "mirror", x, y, u, v, rho, p_eos, self.dp, self.m)
        if self.skin == 0.0:
            return S, nl["raw_segments"]
        pairs.compact(S, nf, nl["raw"], 2.0 * self.h, nl["compact"])
        return S, nl["segments"]

    # ------------------------------------------------------------------ physics
    def rates(self, x, y, u, v, rho):
        """Accelerations and density rates ``(ax, ay, drho)`` of the fluid at this state (gravity
        and the CSF force included); fills the colour sums, the powers and potentials (``last``)."""
        p, nf = self.p, self.nf
        code = rates.state_check(x, y, rho)
        if code == 1:
            raise NonFiniteError("non-finite particle position or density")
        if code == 2:
            raise NonFiniteError("particles blew up (|x| > 1e6 m or rho <= 0)")
        f = p.fluid
        tait_pressure(rho, f.rho0, self.b, f.gamma, f.p_atm, self.p_eos)
        if self.st_set:
            # paper eq. 6 read as a boundary condition: the surface particles' pressure is
            # p0 + sigma kappa (their EOS pressure is replaced; the support still gets the increment)
            self.p_eos[self.is_surface] = f.p_atm
        S, (ff, fb, bb) = self._pairs(x, y, u, v, rho, self.p_eos)
        nl = self.list
        n, A, c = nl["n"], nl["work"], self.coef
        if self.adami:
            fx = fy = self._none
            if self.balance:
                fx, fy = self._wall_cohesion(S, ff, fb, x, y)
            rates.extrapolation_pass(S, nf, n, fb, self.rows, c, fx, fy, A)
            self.n_dummy_active = dummy_state(S, nf, n, A, 0.0, -f.g, f.rho0, self.b, f.gamma, f.p_atm,
                                              self.m_dummy, self.p_coh, self.dstate)
            nl["dummies_current"] = True
        grx, gry = nl["grx"], nl["gry"]
        if self.antuono:
            rates.gradient_pass(S, nf, n, ff, fb, bb, self.rows, nl["brows"], c, A, grx, gry, nl["dist"])
        G = self.G
        rates.rate_pass(S, nf, ff, fb, self.rows, c, grx, gry, A, G, nl["dist"], self.rate_variant)
        ax, ay, dr = np.empty(nf), np.empty(nf), np.empty(nf)
        rates.finish(A, S, nf, c, p.g, ax, ay, dr, self.rho_sum, self.gcx, self.gcy)
        p_csf = 0.0
        if self.csf_on:
            fx, fy = self.csf
            ax += fx
            ay += fy
            p_csf = float(np.sum(self.m * (u * fx + v * fy)))
        self.last = dict(dissipated=-G[P_VISC] - G[P_AV], av_dissipated=-G[P_AV], surface_work=G[P_ST],
                         image_work=G[P_IMAGE], tensile_work=G[P_TENSILE], delta_work=G[P_DELTA],
                         csf_work=p_csf, mu_max=G[MU_MAX], e_wall=G[E_WALL], e_coh=G[E_COH])
        return ax, ay, dr

    def _near_wall(self, x, y):
        """Masks of the fluid within 2h + dx of a wall line (``near``: the particles whose
        cohesion enters the dummy pressure) and within twice that (``pull``: those that can act
        on a near particle)."""
        reach = 2.0 * self.h + self.p.dx
        near = np.zeros(self.nf, bool)
        pull = np.zeros(self.nf, bool)
        for w in self.walls:
            d = np.abs(w.normal_coord(x, y) - w.pos)
            along = w.tangent_coord(x, y)
            inside = (along > w.lo - 2.0 * reach) & (along < w.hi + 2.0 * reach)
            near |= (d < reach) & inside
            pull |= (d < 2.0 * reach) & inside
        return near, pull

    def _wall_cohesion(self, S, ff, fb, x, y):
        """The pair-cohesion acceleration of the fluid near a wall (:meth:`_near_wall`), zero
        elsewhere (:func:`sph.rates.cohesion_pass`), for the dummies' force balance."""
        near, pull = self._near_wall(x, y)
        fx, fy = np.empty(self.nf), np.empty(self.nf)
        rates.cohesion_pass(S, self.nf, ff, fb, np.flatnonzero(pull), self.coef, near, self.list["work"], fx, fy)
        return fx, fy

    # per-particle arrays that follow the particles when they are reordered
    _PER_PARTICLE = ("x", "y", "u", "v", "rho", "m", "dp", "is_surface", "rho_sum", "gcx", "gcy",
                     "p_eos", "ids")

    def reorder(self, lf=None):
        """Sort the fluid particles by cell, in place (cache locality of the pair loop).

        The cells are those of the pair list over the layout (:func:`sph.pairs.cell_grid`, side
        2h), and x orders the particles inside a cell (:func:`sph.pairs.cell_x_order`).  Every
        per-particle array (and the leapfrog's stored rates ``lf``) is permuted alike; ``ids``
        records the original index, so outputs can be mapped back (:meth:`original_order`).
        Returns the permutation.
        """
        nl = self.list or self._layout(self.x, self.y)
        S = nl["S"][:nl["n"]]
        act = np.ones(S.shape[0], bool)
        act[self.nf:] = (S[self.nf:, SK] == IMAGE) | (S[self.nf:, SK] == WALL) | (S[self.nf:, SK] == DUMMY)
        X = np.concatenate([self.x, S[self.nf:, SX][act[self.nf:]]])
        Y = np.concatenate([self.y, S[self.nf:, SY][act[self.nf:]]])
        x0, y0, ncx, ncy, cell = pairs.cell_grid(X, Y, 2.0 * self.h, pairs.CELLS_PER_POINT * X.size + 64)
        perm = pairs.cell_x_order(self.x, self.y, x0, y0, cell, ncx, ncy)
        self.permute(perm, lf)
        self.n_reorders += 1
        return perm

    def permute(self, perm, lf=None):
        """Store particle ``perm[k]`` at position k in every per-particle array, in place."""
        perm = np.asarray(perm, np.int64)
        if (perm.shape != (self.nf,) or (self.nf and (perm.min() < 0 or perm.max() >= self.nf))
                or not (np.bincount(perm, minlength=self.nf) == 1).all()):
            raise ValueError(f"perm must be a permutation of range({self.nf})")
        for name in self._PER_PARTICLE:
            a = getattr(self, name)
            a[:] = a[perm]
        if self.list is not None:
            # the pair list is by storage index: rebuilt at the next evaluation; the boundary
            # rows stay valid (the images' fluid particles renumbered)
            inv = np.empty_like(perm)
            inv[perm] = np.arange(self.nf)
            self.list["src"] = inv[self.list["src"]]
            self.list["stale"] = True
        self.csf = (self.csf[0][perm], self.csf[1][perm])
        if lf is not None:
            lf.permute(perm)

    def original_order(self, a):
        """Per-particle array ``a`` (current storage order) in the original particle order."""
        out = np.empty_like(a)
        out[self.ids] = a
        return out

    def detect_surface(self, method=None):
        """Free-surface mask with the configured (or given) method; uses the last rate pass."""
        p = self.p
        method = method or p.surface_method
        if method == "column":
            return surf.column_method(self.x, self.y, self.rho_sum, p.rho0, p.dx)
        if method == "koshizuka":
            return surf.koshizuka_only(self.rho_sum, p.rho0)
        # marrone: with the images (at the current positions) or the active dummies, so that
        # walls are not taken for a free surface
        X, Y, vol = [self.x], [self.y], [self.m / self.rho]
        if self.adami:
            # the dummies that took part in the last evaluation, with their state then
            for a, b in zip((X, Y, vol), self._active_dummies()):
                a.append(b)
        elif self.images:
            nl = self.list or self._layout(self.x, self.y)
            S, nf, n = nl["S"], self.nf, nl["n"]
            fill_images(S, nf, nl["src"], nl["wa"], nl["wb"], *self.walls_np, 2.0 * self.h, False,
                        self.x, self.y, self.u, self.v, self.rho, self.p_eos, self.dp, self.m)
            act = S[nf:n, SK] == IMAGE
            for a, k in zip((X, Y, vol), (SX, SY, rates.SVOL)):
                a.append(S[nf:n, k][act])
        mask, _, _, _ = surf.marrone_method(np.concatenate(X), np.concatenate(Y), np.concatenate(vol),
                                            self.nf, self.h)
        return mask

    def update_surface_tension(self):
        p, st = self.p, self.p.surface_tension
        mask = self.detect_surface()
        self.is_surface = mask
        idx, kappa, length, nxi, nyi, ds = surf.surface_curvature(
            self.x, self.y, mask, self.gcx, self.gcy, p.dx, st.surface_order, st.spline_smoothing,
            st.kappa_clip, full=True)
        self.surface_length = length
        if isinstance(st, SplineTension):
            kf = surf.spread_to_support(self.x, self.y, idx, kappa, 2.0 * self.h, support=st.st_support)
            self.dp = st.sigma * kf
        else:
            self.csf = surf.surface_force(self.nf, idx, kappa, nxi, nyi, ds, st.sigma, self.m)

    def shift(self, dt):
        """Particle shifting (:mod:`sph.shifting`) after a step; returns the potential-energy
        change it caused (J/m: gravity and, for the pair surface-tension model, the pair
        potential), which the energy budget books as numerical work."""
        p, sh = self.p, self.p.shifting
        de, big = shift_particles(self.x, self.y, self.u, self.v, self.gcx, self.gcy, self.rho_sum, self.m,
                                  p.rho0, self.h, p.dx, dt, sh.shift, sh.shift_max, sh.shift_surface, p.g)
        self.shift_max_dx = max(self.shift_max_dx, big)
        if self.st_pair:
            # shifting moves particles without work: book the change of the pair potential (the
            # last rate evaluation was at the unshifted end-of-step positions)
            S, (ff, fb, _) = self._pairs(self.x, self.y, self.u, self.v, self.rho, self.p_eos)
            de += rates.potential_pass(S, ff, fb, self.rows, self.coef, self.adami) - self.last["e_coh"]
        return de

    def load_frame(self, ds, k):
        """Set the state to output frame ``k`` of a dataset of this scene and evaluate rates
        (so that rho_sum and the colour gradient are current)."""
        self.m[:] = self.m[np.argsort(self.ids)]     # back to the original order
        self.ids[:] = np.arange(self.nf)
        self.list = None
        for name in ("x", "y", "u", "v", "rho"):
            getattr(self, name)[:] = ds[name].values[k]
        self.rates(self.x, self.y, self.u, self.v, self.rho)
        return self

    # ------------------------------------------------------------------ diagnostics
    def footprint(self):
        """(base radius, wetted radius, height) of the drop on the wall (droplet scenes).

        Contact particles: within 3 dx of the wall and inside its extent.  base radius: half the
        distance between the 2.5 % and 97.5 % quantiles of their x (robust to a few particles
        ejected along the wall and to holes in a torn film), plus dx/2 for the particle size.
        wetted radius: half-width spanned by all x clusters (gaps > 4 dx) of >= 4 contact
        particles (includes the thin jets).
        """
        info = self.scene.info
        yw = info.get("wall_y", 0.0)
        half = info.get("wall_half", np.inf)
        dx = self.p.dx
        near = (self.y - yw < 3.0 * dx) & (self.y >= yw) & (np.abs(self.x) <= half)
        base = wet = 0.0
        if near.sum() >= 2:
            xs = np.sort(self.x[near])
            q0, q1 = np.quantile(xs, [0.025, 0.975])
            base = 0.5 * (q1 - q0) + 0.5 * dx
            cut = np.nonzero(np.diff(xs) > 4.0 * dx)[0]
            lo = np.concatenate([[0], cut + 1])
            hi = np.concatenate([cut, [xs.size - 1]])
            big = (hi - lo + 1) >= 4
            if big.any():
                wet = 0.5 * (xs[hi[big].max()] - xs[lo[big].min()]) + 0.5 * dx
        above = np.abs(self.x) <= half
        height = float(self.y[above].max() - yw + 0.5 * dx) if above.any() else 0.0
        return base, wet, height




def _outputs(t_end, every, t_start=0.0):
    n = int(np.floor(t_end / every + 1e-9))
    t = np.arange(n + 1) * every
    t = t[t > t_start + 1e-12]
    return np.concatenate([[t_start], t])


def plan(params, n_fluid, max_steps=None):
    """The run's size, checked before any work: ``(steps, frames)``, with ``steps`` the planned time
    steps (for an adaptive step, from its smallest bound at rest: the acoustic, viscous and
    capillary ones of :func:`sph.integrate.step_bounds`; an output interval shorter than the step
    shortens it).  Raises :class:`trackbench.budget.BudgetExceeded` in one line when the run
    would take more than :data:`PARTICLE_STEP_BUDGET` fluid particle-steps (unless ``max_steps``
    allows it) or more memory than is available."""
    p, run = params, params.t_end - params.t_start
    frames = float(np.floor(run / p.output_every + 1e-9)) + 1.0
    dt = p.dt
    if dt == 0.0:
        st = p.surface_tension
        dt = step_bounds(p.h, p.c0, 0.0, 0.0, p.mu / p.rho0, p.cfl, st.sigma if st else 0.0, p.rho0)[0]
    steps = max(run / dt, frames) if dt > 0 else math.inf
    need = float(n_fluid) * (BYTES_PER_PARTICLE + BYTES_PER_FRAME * frames)
    have = available_memory()
    if have is not None and need > have:
        raise BudgetExceeded(f"the run needs about {need / 1e9:.3g} GB of memory ({n_fluid:.4g} particles, "
                             f"{frames:.4g} output frames); {have / 1e9:.3g} GB is available")
    if max_steps is not None:
        if steps > max_steps:
            raise BudgetExceeded(f"the run plans {steps:.4g} time steps, more than --max-steps {max_steps:g}")
    elif steps * n_fluid > PARTICLE_STEP_BUDGET:
        raise BudgetExceeded(
            f"the run plans {steps:.4g} time steps of {n_fluid:.4g} particles = {steps * n_fluid:.3g} "
            f"particle-steps, over the budget of {PARTICLE_STEP_BUDGET:.0e} (about an hour); "
            + (f"pass --max-steps {math.ceil(steps)} to run it anyway" if steps < 1e15
               else "use a longer time step or output interval"))
    return steps, frames


def run_scene(scene, progress=False, max_wall_s=None, detect_every_output=True, max_steps=None):
    """Run a scene to ``params.t_end`` and return an xarray.Dataset (CF DSG style, see cli).

    The run's size is checked first (:func:`plan`; ``max_steps`` raises its work budget)."""
    import xarray as xr
    plan(scene.params, scene.x.size, max_steps)
    sim = Simulation(scene)
    p = sim.p
    lf = Leapfrog(sim.rates)
    t_out = _outputs(p.t_end, p.output_every, p.t_start)
    frames, series = {}, {}
    budget = Budget()
    shift_energy = 0.0
    n_reflected = 0
    t0_wall = time.perf_counter()
    tc = time.perf_counter()
    lf.start(sim.x, sim.y, sim.u, sim.v, sim.rho)      # first call compiles (or loads cache)
    compile_s = time.perf_counter() - tc
    if sim.st_detect:
        sim.update_surface_tension()
        lf.start(sim.x, sim.y, sim.u, sim.v, sim.rho)
    budget.add(sim.last, 0.0)
    yref = scene.info.get("wall_y", 0.0)
    e0 = stored(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.m, p, sim.b, yref, sim.last["e_wall"],
                sim.last["e_coh"])
    surf0 = None
    surfc0 = 0.0
    scale = None
    t = p.t_start
    steps = 0
    k_out = 0
    status = "ok"
    dt_bounds = []
    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=p.t_end, unit="s", bar_format="{l_bar}{bar}| {n:.4f}/{total:.4f} s [{elapsed}<{remaining}]")
    t_run = time.perf_counter()
    c_run = time.process_time()

    def record():
        nonlocal surf0, scale, surfc0
        if detect_every_output and not sim.st_detect:
            sim.is_surface = sim.detect_surface()
        # outputs in the original particle order (stable identity across reorders)
        for k, a in (("x", sim.x), ("y", sim.y), ("u", sim.u), ("v", sim.v), ("rho", sim.rho),
                     ("p", sim.p_eos + sim.dp), ("is_surface", sim.is_surface.astype(np.int8))):
            a = sim.original_order(a)
            frames.setdefault(k, []).append(a.astype(np.float32) if k in "xyuv" else a)
        base, wet, height = sim.footprint()
        e = stored(sim.x, sim.y, sim.u, sim.v, sim.rho, sim.m, p, sim.b, yref, sim.last["e_wall"],
                   sim.last["e_coh"])
        es = p.sigma * sim.surface_length
        if sim.st_pair:
            # the pair model's surface energy is its pair potential (relative to the start)
            es = e["cohesion"] - e0["cohesion"] + (surfc0 if surf0 is not None else 0.0)
        # sigma L from the colour iso-line: the surface energy of the physical balance
        ec = 0.0
        if sim.st_on:
            ec = p.sigma * surf.free_surface_length(sim.x, sim.y, sim.m / sim.rho, sim.h,
                                                    yref if scene.walls else None)
        if surf0 is None:
            surfc0 = ec
            surf0 = ec if sim.st_pair else es
            es = surf0
            scale = max(abs(sum(e0.values()) - e0["cohesion"]) + abs(es), 1e-30)
        w = budget.w
        row = dict(time=t, base_radius=base, wetted_radius=wet, height=height,
                   max_speed=float(np.sqrt((sim.u**2 + sim.v**2).max())), rho_min=float(sim.rho.min()),
                   rho_max=float(sim.rho.max()), n_below_wall=int(behind_walls(scene.walls, sim.x, sim.y).sum()),
                   n_surface=int(sim.is_surface.sum()), dt_bound=min(dt_bounds) if dt_bounds else np.nan,
                   energy_kinetic=e["kinetic"], energy_gravity=e["gravity"], energy_elastic=e["elastic"],
                   energy_wall=e["wall"], energy_surface=es, energy_dissipated=w["dissipated"],
                   energy_surface_work=w["surface_work"] + w["csf_work"], energy_image_work=w["image_work"],
                   energy_residual=budget.residual(e, e0, scale, shift_energy),
                   energy_surface_mismatch=(w["surface_work"] + w["csf_work"] + (es - surf0)) / scale,
                   energy_dissipated_av=w["av_dissipated"], energy_delta_work=w["delta_work"],
                   energy_shift=shift_energy,
                   # the physical balance alone: K + P + I + S + D, no numerical works credited
                   energy_residual_physical=(sum(e.values()) + w["dissipated"] - sum(e0.values())
                                             + (0.0 if sim.st_pair else ec - surfc0)) / scale,
                   n_dummy_active=sim.n_dummy_active, energy_surface_contour=ec)
        for k, v in row.items():
            series.setdefault(k, []).append(v)
        dt_bounds.clear()

    record()
    k_out = 1
    nu = p.mu / p.rho0
    a_max = rates.largest_acceleration(lf.a[0], lf.a[1], sim.rho, sim.x)
    # the settings the loop reads at every step, read once (each read through the models costs
    # a Python lookup)
    c0, cfl, rho0, dt_fixed = p.c0, p.cfl, p.rho0, p.dt
    sigma = p.sigma if sim.st_on else 0.0
    reorder_every, shifting = p.reorder_every, p.shifting
    surface_every = p.surface_every if sim.st_detect else 0
    outs = t_out.tolist()
    try:
        while k_out < len(outs):
            bound, *_ = step_bounds(sim.h, c0, sim.last["mu_max"], a_max, nu, cfl, sigma, rho0)
            dt_bounds.append(bound)
            dt = dt_fixed if dt_fixed > 0 else bound
            dt = min(dt, outs[k_out] - t) if outs[k_out] - t > 1e-12 else dt
            if dt <= 0 or not math.isfinite(dt):
                raise NonFiniteError(f"time step became {dt} at t = {t:.6g} s")
            if reorder_every > 0 and steps % reorder_every == 0:
                sim.reorder(lf)
            if sim.st_detect and steps % surface_every == 0 and steps > 0:
                sim.update_surface_tension()
            lf.step(sim.x, sim.y, sim.u, sim.v, sim.rho, dt)
            if shifting:
                shift_energy += sim.shift(dt)
            if sim.reflects:
                k, de = reflect(*sim.walls_np, sim.x, sim.y, sim.u, sim.v, sim.m, p.g)
                n_reflected += k
                shift_energy += de
            t += dt
            steps += 1
            a_max = rates.largest_acceleration(lf.a[0], lf.a[1], sim.rho, sim.x)
            if not math.isfinite(a_max):
                raise NonFiniteError(f"non-finite state at step {steps}, t = {t:.6g} s")
            budget.add(sim.last, dt)
            if bar is not None:
                bar.update(dt)
            if t >= outs[k_out] - 1e-12:
                record()
                k_out += 1
            if max_wall_s is not None and time.perf_counter() - t_run > max_wall_s:
                status = f"stopped: wall-time limit {max_wall_s} s at t = {t:.6g} s"
                break
    except NonFiniteError as exc:
        status = f"stopped: {exc} in step {steps + 1} (t = {t:.6g} s); output kept up to the last frame"
    finally:
        if bar is not None:
            bar.close()
    if status == "ok":
        # the run reached its end: it must also end healthy, not only have passed the per-step checks
        code = rates.state_check(sim.x, sim.y, sim.rho)
        resid = np.abs(np.asarray(series["energy_residual"], dtype=float))
        worst = float(np.nanmax(resid)) if np.isfinite(resid).any() else np.nan
        if code:
            status = f"blew up: {'non-finite' if code == 1 else 'unbounded'} state at the end (t = {t:.6g} s)"
        elif not np.isfinite(resid).all():
            status = "blew up: non-finite energy budget"
        elif worst > ENERGY_BLOWUP:
            status = (f"blew up: energy budget residual {worst:.3g} of the initial energy "
                      f"(healthy runs stay below {ENERGY_BLOWUP:g})")
        elif steps == 0:
            status = "no steps taken"
    runtime = time.perf_counter() - t_run
    cpu = time.process_time() - c_run
    s = series
    tt = np.array(s.pop("time"))
    ds = xr.Dataset(
        {k: (("time", "particle"), np.array(frames[k])) for k in frames},
        coords=dict(time=("time", tt, dict(units="s", standard_name="time", axis="T")),
                    particle=("particle", np.arange(sim.nf), dict(cf_role="trajectory_id"))))
    for k, a in s.items():
        ds[k] = ("time", np.array(a))
    ds["wall_x"] = ("wall_particle", scene.wall_x)
    ds["wall_y"] = ("wall_particle", scene.wall_y)
    ds["mass"] = ("particle", sim.original_order(sim.m))
    if "radius" in scene.info:
        ds["spread_factor"] = ds["base_radius"] / (2.0 * scene.info["radius"])
    _annotate(ds)
    attrs = dict(p.to_attrs())
    attrs.update(scene=scene.name, featureType="trajectory", Conventions="CF-1.8",
                 title=f"trackbench SPH scene {scene.name}",
                 source="trackbench sph (Li et al. 2011, J. Hydrodynamics 23(4):447-456, sec. 3)",
                 h=sim.h, b_tait=sim.b, n_fluid=sim.nf,
                 n_wall=int(sim.list["n_wall"] if sim.list else 0),
                 runtime_s=runtime, cpu_s=cpu, compile_s=compile_s, steps=steps, status=status,
                 n_reorders=sim.n_reorders, n_list_builds=sim.n_list_builds,
                 t_reached=t, particle_steps_per_s=sim.nf * steps / max(runtime, 1e-12),
                 total_s=time.perf_counter() - t0_wall)
    for k, v in scene.info.items():
        if isinstance(v, (int, float, str, np.floating, np.integer)):
            attrs[f"scene_{k}"] = v
    if steps:
        b = np.nanmin(ds["dt_bound"].values) if np.isfinite(ds["dt_bound"].values).any() else np.nan
        attrs["dt_bound_min"] = float(b)
        if p.dt > 0:
            # the smallest stable-step estimate over the fixed step: < 1 means dt exceeds it
            attrs["dt_bound_over_dt"] = float(b / p.dt)
    br = ds["base_radius"].values
    if scene.info.get("kind") == "droplet" and br.max() > 0:
        k = int(np.argmax(br))
        attrs["time_of_max_spread_s"] = float(tt[k])
        attrs["max_base_radius_m"] = float(br.max())
        # at the last output the drop may still be spreading: then no maximum has been seen
        attrs["max_spread_reached"] = int(k < br.size - 1)
    attrs["mass_total"] = float(sim.m.sum())
    attrs["n_below_wall_max"] = int(ds["n_below_wall"].max())
    attrs["energy_residual_max"] = float(np.nanmax(np.abs(ds["energy_residual"].values)))
    attrs["energy_residual_physical_max"] = float(
        np.nanmax(np.abs(ds["energy_residual_physical"].values)))
    attrs["shift_max_dx"] = float(sim.shift_max_dx)
    attrs["n_wall_reflections"] = int(n_reflected)
    ds.attrs.update(attrs)
    from .verify import add_metrics
    add_metrics(ds, scene)
    return ds


_META = dict(
    x=("m", "particle x position"), y=("m", "particle y position (wall at y = 0)"),
    u=("m s-1", "x velocity"), v=("m s-1", "y velocity"), rho=("kg m-3", "density"),
    p=("Pa", "pressure incl. surface-tension increment"),
    is_surface=("1", "free-surface flag of the configured detection method"),
    wall_x=("m", "boundary particle x"), wall_y=("m", "boundary particle y"),
    mass=("kg m-1", "particle mass per unit depth"),
    base_radius=("m", "half-width of the wetted footprint: central 95 % of wall-contact particles "
                      "(see Simulation.footprint)"),
    wetted_radius=("m", "half-width spanned by all wall-contact clusters of >= 4 particles"),
    height=("m", "drop height above the wall"), max_speed=("m s-1", "max particle speed"),
    spread_factor=("1", "2 base_radius / D0"),
    energy_kinetic=("J m-1", "kinetic energy"), energy_gravity=("J m-1", "potential energy above wall"),
    energy_elastic=("J m-1", "Tait elastic energy"), energy_wall=("J m-1", "wall repulsion potential"),
    energy_surface=("J m-1", "sigma * surface length"),
    energy_dissipated=("J m-1", "viscous + artificial dissipation (time integral)"),
    energy_surface_work=("J m-1", "work of the surface-tension model"),
    energy_image_work=("J m-1", "work of image particles on the fluid"),
    energy_residual=("1", "closure error of the energy budget / initial total"),
    energy_dissipated_av=("J m-1", "part of energy_dissipated due to the artificial viscosity"),
    energy_delta_work=("J m-1", "work of the delta-SPH density diffusion (elastic energy it adds)"),
    energy_shift=("J m-1", "potential energy added by particle shifting and wall reflections"),
    energy_residual_physical=("1", "(K + P + I + sigma L + D)(t) - (...)(0), / initial total: "
                                   "no numerical work credited"),
    n_dummy_active=("1", "Adami dummy particles with a fluid neighbour"),
    energy_surface_contour=("J m-1", "sigma * length of the colour-function iso-line 0.5 without the wetted base"),
    energy_surface_mismatch=("1", "(surface work + change of sigma L) / initial total"),
    dt_bound=("s", "smallest stable-step estimate since the previous output"),
    rho_min=("kg m-3", "smallest particle density"), rho_max=("kg m-3", "largest particle density"),
    n_below_wall=("1", "fluid particles below a wall surface"), n_surface=("1", "free-surface particles"),
    time=("s", "time"), particle=("1", "fluid particle index (in the initial order)"),
)


def _annotate(ds):
    for k, (units, long) in _META.items():
        if k in ds:
            ds[k].attrs.update(units=units, long_name=long)
