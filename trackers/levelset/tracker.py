"""The ``levelset`` tracker: the paper's fifth method (Li et al. 2011, section 2).

The level set ``phi`` (negative inside) lives at the cell centres of the VOF grid extended by
half a cell on every side: ``(nx + 1) x (ny + 1)`` values for ``nx x ny`` VOF cells, i.e. at the
VOF cell corners (Li et al. 2011, section 2.1: the domain [-0.005, 1.005]^2 with 101 x 101
cells for 100 x 100 VOF cells). Each VOF cell then has four level-set values at its corners, and
its volume fraction is the exact area of the cell cut by the marching-squares zero contour
(:mod:`.fractions`), so the two families are compared on one mesh.

Per step (:meth:`LevelSet.advance`):

1. Advection ``phi_t + div(u phi) = 0`` by WENO5 face reconstructions (Jiang & Shu 1996; Jiang &
   Peng 2000) and third-order TVD Runge-Kutta (Shu & Osher 1988, eq. 2.18), with exact face
   velocities of the extended grid's control volumes from the stream function
   (:meth:`flows.VelocityField.face_velocities`, through the flow's sampler,
   :class:`trackbench.flows.Sampler`), each stage with the field at its own time level (t,
   t + dt, t + dt/2); with the narrow band (the default form), a time-dependent field is
   evaluated on the band's nodes only. Options: the advective form ``u . grad phi`` (Jiang &
   Peng 2000), first-order upwind, forward Euler.
2. Every ``reinit_every`` steps, ``reinit_steps`` pseudo-steps of Sussman, Smereka & Osher 1994
   with the Russo & Smereka 2000 subcell fix (:mod:`.reinit`). With ``reinit_tol > 0`` a
   scheduled reinitialisation runs only if the median ``||grad phi| - 1|`` within 3 dx of the
   interface has grown by more than ``reinit_tol`` since the last one: a rigid motion keeps
   ``phi`` a distance function and is then rarely reinitialised, while a shearing flow is
   reinitialised at nearly every scheduled step.
3. Optionally a narrow band (Peng et al. 1999; :mod:`.band`): only the nodes within
   ``|phi| < band_width dx``, plus a ``band_halo`` of stencil nodes, are advanced and
   reinitialised; the band is rebuilt whenever the interface may have moved ``BAND_SLACK`` = 2 cells.

A level set is not conservative: the body's volume drifts (it is lost where the interface is
under-resolved). ``volume_rtol`` is declared accordingly and the drift is measured, not hidden.
An optional global mass correction (beyond the paper, off by default) shifts ``phi`` by a
constant after each reinitialisation so that the derived volume returns to its initial value.
"""
from __future__ import annotations

import math
import time
from typing import ClassVar

import numpy as np

from trackbench.flows import Grid, Region, step_end

from ..base import Parameter, Tracker
from ..registry import register
from . import band as _band
from . import fractions as _frac
from . import reinit as _reinit
from . import tracker3d as _three
from . import weno as _weno
from .weno import G

#: Relative WENO smoothness regulariser: ``eps = WENO_EPS * dx**2`` (the squared undivided
#: differences of a distance function are ``O(dx^2)``; Jiang & Peng 2000 scale it the same way).
WENO_EPS = 1e-6

#: The narrow band is rebuilt before the interface can have moved this many cells.
BAND_SLACK = 2.0

_RK3 = ((0.0, 1.0), (0.75, 0.25), (1.0 / 3.0, 2.0 / 3.0))  # Shu & Osher 1988, eq. (2.18)
_EULER = ((0.0, 1.0),)


@register
class LevelSet(Tracker):
    """Level-set tracker on the VOF grid's corners: WENO5/TVD-RK3, Sussman-Russo-Smereka
    reinitialisation, optional narrow band, exact marching-squares volume fractions."""

    name = "levelset"
    family = "levelset"
    description = "level set: WENO5 + TVD-RK3, Sussman/Russo-Smereka reinit, narrow band, exact cut fractions"
    #: 3D: phi at the cell centres, the stencils of :mod:`.strided`, tangent-plane cut fractions
    #: (:mod:`.tracker3d`, :mod:`.fractions3d`).
    dims = (2, 3)
    #: Not conservative, and it promises nothing: measured |volume error| 0.2% (zalesak, 200^2),
    #: 6.8% (rudman-shear, 100^2), 3.4% (paper-translation: rounded corners); at 32^2 (the registry
    #: suite) 37% on rudman-shear and the whole body on single-vortex (its filament at t = 4 is
    #: thinner than a cell; 35% is lost at 64^2). Hence 1.
    volume_rtol = 1.0
    #: WENO5 + TVD-RK3, unsplit 2D, Courant number per face component (max |u_f| dt / h):
    #: `trackbench stress` on zalesak at n = 64 ran stably up to 1.0 and blew up at 1.25; on
    #: rudman-shear it stayed finite up to 1.5 (docs/notes/2026-12-24-stability.md).
    cfl_limit = 1.0
    parameters = {
        "scheme": Parameter("weno5", "spatial scheme: weno5 (Jiang & Shu/Peng) or upwind1 (first-order donor cell)",
                            str, ("weno5", "upwind1")),
        "form": Parameter("advective", "advective: u . grad phi with HJ-WENO5 derivatives (Jiang & Peng 2000); "
                          "conservative: face fluxes u_f phi_f (the paper's finite-volume form; with "
                          "reinitialisation it gains volume in thin filaments, see "
                          "docs/notes/2026-12-24-levelset.md)", str,
                          ("advective", "conservative")),
        "node_velocity": Parameter("faces", "advective form: node velocity as the mean of the two face "
                                   "velocities (faces) or the flow's point value (exact)", str, ("faces", "exact")),
        "integrator": Parameter("rk3", "time integrator: rk3 (TVD, Shu & Osher) or euler (only with upwind1)",
                                str, ("rk3", "euler")),
        "reinit_every": Parameter(5, "reinitialise (or, with reinit_tol > 0, consider it) every this many steps "
                                  "(0: never)", int),
        "reinit_tol": Parameter(0.0, "reinitialise at a scheduled step only if the median ||grad phi| - 1| "
                                "within 3 dx of the interface exceeds its value after the last "
                                "reinitialisation by this (0: at every scheduled step)", float),
        "reinit_steps": Parameter(2, "pseudo-time steps per reinitialisation", int),
        "reinit_cfl": Parameter(0.5, "pseudo-time step dtau / dx of the reinitialisation", float),
        "reinit_order": Parameter(2, "reinitialisation differences: 2 (ENO2, Russo & Smereka) or 5 (HJ-WENO5, "
                                  "Jiang & Peng)", int, (2, 5)),
        "subcell": Parameter("russo-smereka", "interface nodes in reinit: russo-smereka (relax to D = dx phi0 / "
                             "dphi0, their eq. 13), frozen (keep phi0: the contour cannot move) or subcell "
                             "(du Chene, Min & Gibou 2008: Godunov update with one-sided differences ending at "
                             "the ENO-quadratic grid-line crossings of phi0)", str,
                             ("russo-smereka", "frozen", "subcell")),
        "narrow_band": Parameter(True, "advance and reinitialise only a narrow band (Peng et al. 1999; the "
                                 "default: 7.35x faster than the full grid at 256^2 on rudman-zalesak, l1 within "
                                 "0.1%, docs/notes/2026-12-24-levelset.md); false: the full grid", bool),
        "band_width": Parameter(6.0, "band half-width k: nodes with |phi| < k dx", float),
        "band_halo": Parameter(3, "stencil nodes advanced around the band (>= 3 for WENO5)", int),
        "mass_correction": Parameter(False, "BEYOND THE PAPER: shift phi after each reinit to restore the "
                                     "initial volume (global, off by default)", bool),
    }

    def __init__(self, grid, **params):
        super().__init__(grid, **params)
        p = self.params
        self.three = None
        if getattr(grid, "dims", 2) == 3:
            if not p["band_width"] >= 2.0:
                raise ValueError(f"levelset: band_width must be >= 2 cells, got {p['band_width']}")
            if p["band_halo"] < 3:
                raise ValueError("levelset: band_halo must be >= 3 for scheme weno5")
            if not 0.0 < p["reinit_cfl"] <= 0.5:
                raise ValueError(f"levelset: reinit_cfl must be in (0, 0.5] in 3D, got {p['reinit_cfl']}")
            self.three = _three.LevelSetState3D(grid, p, WENO_EPS * grid.dx ** 2, BAND_SLACK, _RK3)
            self.dx = grid.dx
            self.phi = None
            return
        if not math.isclose(grid.dx, grid.dy, rel_tol=1e-9):
            raise ValueError(f"levelset needs square cells, got dx={grid.dx:g}, dy={grid.dy:g}")
        if p["scheme"] == "weno5" and p["integrator"] == "euler":
            raise ValueError("levelset: weno5 with forward Euler is linearly unstable; use integrator=rk3")
        if p["reinit_every"] < 0 or p["reinit_steps"] < 0:
            raise ValueError("levelset: reinit_every and reinit_steps must be >= 0")
        if not 0.0 < p["reinit_cfl"] <= 0.7:
            raise ValueError(f"levelset: reinit_cfl must be in (0, 0.7] (2D Godunov stability), got {p['reinit_cfl']}")
        if not p["band_width"] >= 2.0:
            raise ValueError(f"levelset: band_width must be >= 2 cells, got {p['band_width']}")
        need = 3 if p["scheme"] == "weno5" else 1
        if p["band_halo"] < need:
            raise ValueError(f"levelset: band_halo must be >= {need} for scheme {p['scheme']}")
        self.order = 5 if p["scheme"] == "weno5" else 1
        self.subcell = {"russo-smereka": 0, "frozen": 1, "subcell": 2}[p["subcell"]]
        self.formcode = 0 if p["form"] == "conservative" else 1
        self.stages = _RK3 if p["integrator"] == "rk3" else _EULER
        # An instance-level limit: upwind1 + Euler, unsplit, is stable for (|u| + |v|) dt/dx <= 1,
        # that is for a Courant number per face component of at most 1/2.
        if p["scheme"] == "upwind1" and p["integrator"] == "euler":
            self.cfl_limit = 0.5
        self.dx = grid.dx
        self.eps = WENO_EPS * grid.dx ** 2
        x0, x1, y0, y1 = grid.domain
        h, k = 0.5 * grid.dx, 0.5 * grid.dy
        #: The level-set grid: the VOF grid extended by half a cell; its cell centres are the VOF corners.
        self.ls_grid = Grid(grid.nx + 1, grid.ny + 1, (x0 - h, x1 + h, y0 - k, y1 + k))
        self.NY, self.NX = grid.ny + 1, grid.nx + 1
        self.phi = None

    # ------------------------------------------------------------------ setup
    #: Whether :meth:`warm_up` has compiled every kernel variant in this process.
    _compiled_variants: ClassVar[bool] = False

    @classmethod
    def warm_up(cls, case, params):
        """The default warm-up of ``params`` on ``case``, plus, once per process, every kernel
        variant the parameters can select (narrow band, ENO2/WENO5 reinitialisation, the three
        subcell treatments, both forms), so that no later run compiles inside its timing."""
        super().warm_up(case, params)
        if cls._compiled_variants:
            return
        cls._compiled_variants = True
        from trackbench.flows import Circle, Rotation

        g = Grid.square(8)
        for kw in ({}, {"narrow_band": True}, {"reinit_order": 5}, {"form": "advective", "scheme": "upwind1"},
                   {"form": "conservative"}, {"subcell": "subcell"}):
            t = cls(g, **kw, reinit_every=1, reinit_steps=1)
            t.initialize(Circle((0.5, 0.5), 0.25))
            t.advance(Rotation(), 0.0, 0.01)
            t.volume_fraction()

    def initialize(self, shape):
        self.shape = shape
        if self.three is not None:
            self.three.initialize(shape)
            self.phi = self.three.phi
            return
        NY, NX = self.NY, self.NX
        shp = (NY + 2 * G, NX + 2 * G)
        self.phi = np.zeros(shp)
        X, Y = self.grid.corners()
        self.phi[G:G + NY, G:G + NX] = np.asarray(shape.signed_distance(X, Y), dtype=float)
        _weno.fill_ghosts(self.phi)
        self.w1 = self.phi.copy()
        self.w2 = self.phi.copy()
        self.fy = np.zeros((NY + 1, NX))
        self.fx = np.zeros(NX + 1)
        self.s0 = np.zeros(shp)
        self.phi0 = np.zeros(shp)
        self.near = np.zeros(shp, dtype=np.bool_)
        self.dist = np.zeros(shp)
        self._inodes = np.zeros((NY * NX, 2), dtype=np.int64)  # subcell=subcell: interface nodes
        self._ifrac = np.zeros((NY * NX, 4))  # and their grid-line crossing fractions
        self.mask = np.zeros((NY, NX), dtype=np.uint8)
        self._box = None
        self._distbuf = np.zeros((NY, NX), dtype=np.int32)
        self._devbuf = np.zeros(NY * NX)
        self.rows, self.yrows = _band.full_runs(NY, NX)
        self.region = None
        self._vel_last = (None, None)   # (sampler, field key) and the velocities of a steady or piecewise field
        self.steps = 0
        self._moved = 0.0  # Courant distance moved since the last band rebuild
        self.v0 = self.volume()
        self.stats = {"reinits": 0, "reinits_skipped": 0, "drift_max_dx": 0.0, "drift_ss": 0.0, "drift_n": 0,
                      "reinit_volume_change": 0.0, "band_rebuilds": 0, "band_nodes_sum": 0.0,
                      "band_samples": 0, "mass_shift": 0.0, "t_advect": 0.0, "t_reinit": 0.0, "t_band": 0.0}
        if self.params["narrow_band"]:
            self.rebuild_band()
        self._dev_ref = self.gradient_deviation()

    #: Evaluate an undeclared field, and scale a separable one, on the narrow band's nodes only (the
    #: default form only; :class:`trackbench.flows.Sampler`). False on an instance: the whole grid, as
    #: the cross-check of tests/test_levelset.py takes it.
    band_velocity = True

    @property
    def stage_times(self):
        """TVD-RK3 samples the field at t, t + dt and t + dt/2; Euler at t."""
        if self.three is not None:
            return (0.0, 1.0, 0.5)
        return (0.0, 1.0, 0.5) if len(self.stages) == 3 else (0.0,)

    def courant_region(self):
        """The narrow band's nodes in the default form (:meth:`_band_form`), else the whole grid (always in 3D)."""
        if self.three is not None:
            return None
        return self.region if self._band_form() else None

    def courant_rate(self, flow, t):
        """:meth:`Tracker.courant_rate` on the case's grid, as the run's Courant number is defined; an
        undeclared field's in the default form on the band's nodes (of the level-set grid, where the
        stages sample it: the same values)."""
        if self.three is not None:        # 3D: the stages sample the case's grid itself, the whole of it
            return self.sampler(flow).max_courant(t, 1.0)
        region = self.courant_region()
        s = self.sampler(flow, self.ls_grid)
        if region is not None and s.kind == "undeclared":
            return s.max_courant(t, 1.0, region)
        return self.sampler(flow).max_courant(t, 1.0)

    # ------------------------------------------------------------------ helpers
    def _band_form(self):
        """Whether the stage kernel reads node velocities of the band's nodes only (the default:
        narrow band, HJ-WENO5 advective form, node velocity from the faces)."""
        p = self.params
        return p["narrow_band"] and self.formcode == 1 and self.order == 5 and p["node_velocity"] == "faces"

    def _velocities(self, s, t, band_form, exact):
        """``(u, v, speed, un, vn)`` at ``t`` from the sampler ``s``: the face velocities (flux and upwind
        forms) or the node velocities (the HJ-WENO5 advective form) the stage kernel reads, and the
        largest of them.

        In the default form the region is the band's nodes: an undeclared field is evaluated and
        a separable one scaled there only, and an undeclared field's speed is the band's. A steady or
        piecewise field gives the same arrays for the same piece: the last answer is kept for it (the
        three stages of most steps ask for one piece).
        """
        pieced = s.kind in ("steady", "piecewise")
        if pieced:
            key = (s, s.flow.field_key(t))
            if self._vel_last[0] == key:
                return self._vel_last[1]
        region = self.region if band_form else None
        speed = s.max_speed(t, region)
        u = v = un = vn = None
        if self.formcode == 1 and self.order == 5:
            vn, un = s.nodes(t, region, exact)
        else:
            v, u = s.faces(t)
        if exact:
            vn, un = s.nodes(t, exact=True)
            speed = max(speed, float(np.abs(un).max(initial=0.0)), float(np.abs(vn).max(initial=0.0)))
        if pieced:
            self._vel_last = (key, (u, v, speed, un, vn))
        return (u, v, speed, un, vn)

    def _stage_velocities(self, flow, t, dt):
        """The velocities of each Runge-Kutta stage, at the stage's time level.

        TVD-RK3 (Shu & Osher 1988) evaluates its stages at t, t + dt and t + dt/2; Euler at t. The
        end of the step is taken just inside it (:func:`trackbench.flows.step_end`), so that a
        field that jumps at a step boundary is used with the piece the step belongs to.
        """
        times = (t, step_end(flow, t, dt), t + 0.5 * dt) if len(self.stages) == 3 else (t,)
        s = self.sampler(flow, self.ls_grid)
        band_form, exact = self._band_form(), self.params["node_velocity"] == "exact"
        return [self._velocities(s, ts, band_form, exact) for ts in times]

    def rebuild_band(self):
        """Rebuild the narrow band around the current zero contour (Peng et al. 1999, section 3).

        The work is confined to the bounding box of the previous active set grown by two nodes
        (the interface moves less than ``BAND_SLACK`` cells between rebuilds, see :meth:`advance`).
        """
        tick = time.perf_counter()
        p = self.params
        NY, NX = self.NY, self.NX
        if self._box is None:
            j0, j1, i0, i1 = 0, NY, 0, NX
        else:
            m = int(math.ceil(BAND_SLACK)) + 1
            j0, j1, i0, i1 = self._box
            j0, j1, i0, i1 = max(0, j0 - m), min(NY, j1 + m), max(0, i0 - m), min(NX, i1 + m)
        nb = _band.band_mask_box(self.phi, p["band_width"] * self.dx, p["band_halo"], self.mask, self._distbuf,
                                 j0, j1, i0, i1)
        self.rows = _band.mask_runs_box(self.mask, j0, j1, i0, i1)
        if self.formcode == 0:  # only the flux form needs the y-face intervals
            self.yrows = _band.face_runs(self.mask)
        gamma = (p["band_width"] + p["band_halo"] + 1) * self.dx
        # Nodes that differ between the buffers are in the old active set, inside the box.
        _band.sync_box(self.phi, self.w1, self.w2, self.mask, gamma, j0, j1, i0, i1)
        _weno.fill_ghosts(self.phi)
        _weno.fill_ghosts(self.w1)
        _weno.fill_ghosts(self.w2)
        if len(self.rows):
            self._box = (int(self.rows[:, 0].min()), int(self.rows[:, 0].max()) + 1,
                         int(self.rows[:, 1].min()), int(self.rows[:, 2].max()))
        else:
            self._box = (0, 0, 0, 0)
        self.region = Region.from_rows(self.rows, NY)
        self._moved = 0.0
        self.stats["band_rebuilds"] += 1
        self.stats["band_nodes_sum"] += float((self.rows[:, 2] - self.rows[:, 1]).sum())
        self.stats["band_samples"] += 1
        self.stats["band_core_nodes"] = nb
        self.stats["t_band"] += time.perf_counter() - tick

    def volume(self) -> float:
        """Area of the derived body ``sum(C) dx dy`` (its volume ``sum(C) dx dy dz`` in 3D)."""
        if self.three is not None:
            return self.three.volume()
        return _frac.area_and_length(self.phi, self.grid.ny, self.grid.nx, self.grid.dx, self.grid.dy)[0]

    # ------------------------------------------------------------------ stepping
    def advance(self, flow, t, dt):
        if self.phi is None:
            raise ValueError("levelset: call initialize(shape) before advance()")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"levelset: dt must be finite and > 0, got {dt!r}")
        if self.three is not None:
            self.three.advance(self.sampler(flow), flow, t, dt)
            self.phi = self.three.phi
            return
        p = self.params
        stage_vel = self._stage_velocities(flow, t, dt)
        umax = max(sv[2] for sv in stage_vel)
        if p["narrow_band"] and self._moved + umax * dt / self.dx > BAND_SLACK:
            self.rebuild_band()
            if self._band_form() and self.sampler(flow, self.ls_grid).on_region():
                # the stages read the new band's nodes (umax stays the old band's)
                stage_vel = self._stage_velocities(flow, t, dt)
        tick = time.perf_counter()
        cx, cy = dt / self.grid.dx, dt / self.grid.dy
        phi, w1, w2 = self.phi, self.w1, self.w2
        # Stage outputs never alias the arrays a stage reads (so the kernels vectorise): RK3 goes
        # phi -> w1 -> w2 -> w1, Euler phi -> w1, and the result is swapped into phi. Frozen
        # (inactive) nodes are equal in all three buffers, so the swap keeps them consistent.
        outs = (w1, w2, w1) if len(self.stages) == 3 else (w1,)
        cur = phi
        for s, (a, b) in enumerate(self.stages):
            out = outs[s]
            u, v, _, un, vn = stage_vel[s]
            if s > 0:
                _weno.fill_ghosts(cur)
            if self.formcode == 1 and self.order == 5:
                _weno.advect_stage_hj(cur, phi, out, un, vn, self.rows, a, b, cx, cy, self.eps)
            else:
                _weno.advect_stage(cur, phi, out, u, v, self.fy, self.fx, self.rows, self.yrows, a, b, cx, cy,
                                   self.order, self.formcode, self.eps)
            cur = out
        self.phi, self.w1 = w1, phi
        phi = self.phi
        _weno.fill_ghosts(phi)
        self._moved += umax * dt / self.dx
        self.steps += 1
        self.stats["t_advect"] += time.perf_counter() - tick
        k = p["reinit_every"]
        if k > 0 and p["reinit_steps"] > 0 and self.steps % k == 0:
            tol = p["reinit_tol"]
            if tol <= 0.0 or self.gradient_deviation() > self._dev_ref + tol:
                self.reinitialize(p["reinit_steps"])
            else:
                self.stats["reinits_skipped"] += 1

    def gradient_deviation(self) -> float:
        """Median ``||grad phi| - 1|`` over the nodes within 3 dx of the interface.

        Even an exact distance function has a floor here (central differences on a curved
        interface, ``O((dx / R)^2)``), so the trigger compares with the value measured after
        initialisation and after every reinitialisation (``_dev_ref``)."""
        return _reinit.grad_deviation(self.phi, self.rows, self.dx, 3.0 * self.dx, self._devbuf)

    def reinitialize(self, steps, measure_volume=False):
        """``steps`` pseudo-steps of Sussman-Smereka-Osher with the Russo-Smereka fix; records the drift."""
        tick = time.perf_counter()
        p = self.params
        phi, w1 = self.phi, self.w1
        if measure_volume:
            vol0 = self.volume()
        _band.copy_rows(phi, self.phi0, self.rows)
        if self.subcell == 2:
            ni = _reinit.reinit_prepare_subcell(phi, self.rows, self.s0, self.near, self.dist, self._inodes,
                                                self._ifrac)
        else:
            _reinit.reinit_prepare(phi, self.rows, self.s0, self.near, self.dist, self.dx, self.subcell)
        dtau = p["reinit_cfl"] * self.dx
        for _ in range(steps):
            phi, w1, w2 = self.phi, self.w1, self.w2
            for cur, out, a, b in ((phi, w1, 0.0, 1.0), (w1, w2, 0.5, 0.5)):  # TVD-RK2
                if p["reinit_order"] == 2:
                    _reinit.reinit_stage_eno2(cur, phi, out, self.s0, self.near, self.dist, self.rows, a, b, dtau,
                                              self.dx)
                else:
                    _reinit.reinit_stage_weno5(cur, phi, out, self.s0, self.near, self.dist, self.rows, a, b, dtau,
                                               self.dx, self.eps)
                if self.subcell == 2:
                    _reinit.reinit_subcell_nodes(cur, phi, out, self.s0, self._inodes, self._ifrac, ni, a, b, dtau,
                                                 self.dx)
                _weno.fill_ghosts(out)
            self.phi, self.w2 = w2, phi
        phi = self.phi
        mx, ss, n = _reinit.reinit_drift(phi, self.phi0, self.rows, self.near, self.dx)
        if p["reinit_tol"] > 0.0:
            self._dev_ref = self.gradient_deviation()
        st = self.stats
        st["reinits"] += 1
        st["drift_max_dx"] = max(st["drift_max_dx"], mx)
        st["drift_ss"] += ss
        st["drift_n"] += n
        if measure_volume:
            st["reinit_volume_change"] += self.volume() - vol0
        if p["mass_correction"]:
            self._correct_mass()
        # w1 must equal phi on frozen nodes: reinit only wrote active ones, so nothing to do.
        st["t_reinit"] += time.perf_counter() - tick

    def _correct_mass(self):
        """Beyond the paper: shift phi by a constant so the derived volume equals the initial one.

        ``dV/dc = -L`` (contour length) for ``phi -> phi + c``; two Newton steps.
        """
        g = self.grid
        for _ in range(2):
            vol, length = _frac.area_and_length(self.phi, g.ny, g.nx, g.dx, g.dy)
            if not length > 0:
                return
            c = (vol - self.v0) / length
            self.phi += c
            self.stats["mass_shift"] += c
        self.w1[...] = self.phi
        self.w2[...] = self.phi

    # ------------------------------------------------------------------ outputs
    def node_values(self) -> np.ndarray:
        """The level set at the VOF cell corners, shape (ny + 1, nx + 1)."""
        return self.phi[G:G + self.NY, G:G + self.NX].copy()

    def volume_fraction(self):
        if self.phi is None:
            raise ValueError("levelset: call initialize(shape) first")
        if self.three is not None:
            return self.three.volume_fraction()
        out = np.empty(self.grid.shape)
        _frac.fractions_from_nodes(self.phi, self.grid.ny, self.grid.nx, out)
        return out

    def interface(self):
        """The zero contour as polylines (contourpy on the node grid; the same marching-squares
        segments the fractions are cut by)."""
        import contourpy

        g = self.grid
        gen = contourpy.contour_generator(g.x_faces, g.y_faces, self.node_values())
        return [np.asarray(line) for line in gen.lines(0.0)]

    def state(self):
        if self.three is not None:
            return self.three.state()
        return self.phi[G:G + self.NY, G:G + self.NX]

    def diagnostics(self):
        if self.three is not None:
            return self.three.diagnostics()
        st = self.stats
        out = {
            "reinits": st["reinits"],
            "reinits_skipped": st["reinits_skipped"],
            "reinit_drift_max_dx": st["drift_max_dx"],
            "reinit_drift_rms_dx": math.sqrt(st["drift_ss"] / st["drift_n"]) if st["drift_n"] else 0.0,
            "t_advect_s": st["t_advect"],
            "t_reinit_s": st["t_reinit"],
        }
        if self.params["narrow_band"]:
            out["band_rebuilds"] = st["band_rebuilds"]
            out["band_mean_active_fraction"] = (st["band_nodes_sum"] / st["band_samples"] / (self.NX * self.NY)
                                                if st["band_samples"] else 1.0)
            out["t_band_s"] = st["t_band"]
        if self.params["mass_correction"]:
            out["mass_shift_total"] = st["mass_shift"]
        return out
