"""A test case: a flow, a body, output times, a domain and default resolution."""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from .grid import Grid
from .shapes import Shape, positive_finite
from .velocity import VelocityField

#: Uniform times over a run at which a time-dependent flow is sampled for its peak speed.
SPEED_SAMPLES = 129
#: The same for an adaptive run of a field evaluated afresh at every time, whose steps do not come from
#: the peak: it sizes only the work estimate and the first step.
ADAPTIVE_SPEED_SAMPLES = 9
#: Fewest cells across the body (its bounding box's smaller side) that a run accepts: below it the body
#: is one or two mixed cells (Zalesak's disk at n = 4 is 1.2 cells across; the level set finds no node
#: inside it, the marked particles keep 0.6 of its area).
MIN_CELLS_ACROSS = 1.5
#: The ways a run steps in time (:attr:`Case.time_step`).
TIME_STEPS = ("fixed", "adaptive")
#: Most time steps a run can be planned with: beyond 2^53 a step count is no longer exact in a float.
MAX_PLANNED_STEPS = 2.0 ** 53


def check_resolution(n):
    """Validate a cell count (an int > 0, or a number equal to one; not a bool)."""
    try:
        ok = not isinstance(n, bool) and (isinstance(n, (int, np.integer)) or float(n) == int(n)) and int(n) > 0
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    return int(n)


@dataclass(frozen=True)
class Segment:
    """``steps`` equal time steps from ``t0`` to ``t1``."""

    t0: float
    t1: float
    steps: int

    @property
    def dt(self):
        return (self.t1 - self.t0) / self.steps


class CaseRules:
    """What a 2D and a 3D case share: validation, the run's peak rates, its time steps and stops.

    A subclass is a dataclass with ``name``, ``flow``, ``shape``, ``times``, ``domain``, ``n`` and
    ``cfl``, and says which flow, shape and grid classes it takes (``_FLOW``, ``_SHAPE``, ``_GRID``).
    The Courant number is per face component: the largest over the faces of ``|u_f| dt / h`` along
    each axis, ``h`` the cell size along it.
    """

    def _check_common(self):
        """Check the flow, the body, the times, ``n``, ``dt`` and ``cfl``; store them normalised."""
        kind = type(self).__name__
        if not isinstance(self.flow, self._FLOW):
            raise TypeError(f"{kind}.flow must be a {self._FLOW.__name__}")
        if not isinstance(self.shape, self._SHAPE):
            raise TypeError(f"{kind}.shape must be a {self._SHAPE.__name__}")
        times = tuple(sorted(positive_finite("output time", t) for t in self.times))
        if not times:
            raise ValueError(f"a {kind} needs at least one output time")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "n", check_resolution(self.n))
        if getattr(self, "dt", None) is not None:     # a 3D case has no default dt: its steps come from cfl
            object.__setattr__(self, "dt", positive_finite("dt", self.dt))
        if self.cfl is not None:
            object.__setattr__(self, "cfl", positive_finite("cfl", self.cfl))

    @property
    def t_end(self) -> float:
        return self.times[-1]

    def grid(self, n: int | None = None):
        """The grid of ``n`` cells per edge (default: the case's) on the case's domain."""
        k = check_resolution(n if n is not None else self.n)
        return self._GRID(*[k] * self._GRID.dims, self.domain)

    def exact_shape(self, t: float):
        """The exact body at ``t``, or None where no exact solution is known."""
        motion = self.flow.exact_motion(t)
        return None if motion is None else self.shape.moved(motion)

    def sample_times(self, samples=SPEED_SAMPLES) -> list:
        """Times at which the flow is sampled for its peak speed over the run.

        ``samples`` uniform times over ``[0, t_end]``, the output times, and
        each breakpoint and the last float before it (a field may jump there).
        """
        t_end = self.t_end
        stops = [b for b in self.flow.breakpoints(t_end) if 0.0 < b < t_end]
        ts = set(np.linspace(0.0, t_end, samples).tolist()) | set(self.times) | set(stops)
        ts |= {float(np.nextafter(b, 0.0)) for b in stops}
        return sorted(ts)

    def peak_rates(self, n=None, samples=SPEED_SAMPLES) -> tuple:
        """``(face, vector)``: the run's largest Courant number per unit time step.

        ``face`` is the largest ``|u_f| / h`` over the grid's face sets (``u_f``
        the face-normal velocity a grid tracker fluxes with,
        :meth:`VelocityField.face_velocities`, ``h`` the cell size along it) and
        ``vector`` the largest ``|u| / min(dx, dy[, dz])`` over cell corners and
        centres, both over :meth:`sample_times`. A separable field is sampled
        once and scaled by the largest ``|a(t)|``; a piecewise-steady one once
        per piece.
        """
        grid = self.grid(n)
        key = (id(self.flow), grid.nx, self.times, self.domain, samples)
        cache = self.__dict__.setdefault("_rates", {})
        hit = cache.get(key)
        if hit is not None and hit[0] is self.flow:  # the flow itself, not a later one at the same id
            return hit[1]
        h = min(grid.spacing)

        def rates(field, t):
            faces = [np.asarray(f, dtype=float) for f in field.face_velocities(grid, t)]
            self._check_finite(grid, t, faces)
            face = max(float(np.abs(f).max(initial=0.0)) / d for f, d in zip(faces, grid.spacing))
            speed = float(field.max_speed(grid, t))
            if not math.isfinite(speed):
                raise ValueError(f"case {self.name!r}: the flow's velocity is not finite at t = {t:g} "
                                 "(its max_speed over the cell corners and centres is not finite)")
            return face, speed / h

        flow = self.flow
        times = self.sample_times(samples)
        sep = flow.separable()
        if sep is not None:
            steady, amplitude = sep
            amax = max(abs(float(amplitude(t))) for t in times)
            face, vector = rates(steady, 0.0)
            out = (face * amax, vector * amax)
        else:
            face = vector = 0.0
            seen = set()
            for t in times:
                k = flow.field_key(t)
                if k in seen:
                    continue
                seen.add(k)
                f, v = rates(flow, t)
                face, vector = max(face, f), max(vector, v)
            out = (face, vector)
        if not all(math.isfinite(r) for r in out):
            raise ValueError(f"case {self.name!r}: the flow's velocity is not finite")
        cache[key] = (flow, out)
        return out

    def _check_finite(self, grid, t, faces):
        """A ValueError naming where the face velocities (one array per axis, ``grid``'s face layouts) are not
        finite."""
        bad = [~np.isfinite(f) for f in faces]
        count = int(sum(b.sum() for b in bad))
        if not count:
            return
        axis = next(a for a, b in enumerate(bad) if b.any())
        index = np.unravel_index(int(np.argmax(bad[axis])), faces[axis].shape)[::-1]    # (i, j[, k])
        point = [(grid._faces if a == axis else grid._centres)(a)[i] for a, i in enumerate(index)]
        names = "xyz"[:grid.dims]
        raise ValueError(f"case {self.name!r}: the flow's velocity is not finite at t = {t:g} on {count} of "
                         f"{sum(f.size for f in faces)} grid faces (n = {grid.nx}), e.g. {'uvw'[axis]} at "
                         f"({', '.join(names)}) = ({', '.join(f'{c:.4g}' for c in point)})")

    def cells_across(self, n) -> float:
        """Cells across the body at ``n``: the smallest side of its bounding box over the cell size."""
        d = self.domain
        return check_resolution(n) * min((hi - lo) / (d[2 * a + 1] - d[2 * a])
                                         for a, (lo, hi) in enumerate(self._body_extent()))

    def check_resolves(self, n) -> None:
        """Refuse a grid too coarse for the body: fewer than :data:`MIN_CELLS_ACROSS` cells across it.

        Across is along the smallest side of the body's bounding box. On a coarser grid the initial
        fractions of a tracker are one or two mixed cells (a level set may have no node inside the
        body at all), so an error measured there describes the grid, not the method.
        """
        n = check_resolution(n)
        across = self.cells_across(n)
        if across < MIN_CELLS_ACROSS:
            need = math.ceil(MIN_CELLS_ACROSS / (across / n) - 1e-9)
            raise ValueError(f"n = {n} cannot resolve the shape of case {self.name!r}: the body is {across:.2g} "
                             f"cells across; use n >= {need} (at least {MIN_CELLS_ACROSS:g} cells across)")

    def max_speed(self, grid) -> float:
        """Largest speed ``|u|`` over the run (cell corners and centres, :meth:`sample_times`)."""
        return self.peak_rates(grid.nx)[1] * min(grid.spacing)

    def resolve_dt(self, n=None, dt=None, cfl=None, samples=SPEED_SAMPLES) -> float:
        """The nominal time step: explicit ``dt``, else explicit ``cfl``, else the case default.

        ``cfl`` is the per-face-component Courant number ``max |u_f| dt / h``
        over the whole run (:meth:`peak_rates`), as split VOF codes count it
        (Rudman 1997's step counts; Basilisk's ``timestep()``).
        """
        grid = self.grid(n)
        if dt is not None and cfl is not None:
            raise ValueError("give dt or cfl, not both")
        if dt is not None:
            return positive_finite("dt", dt)
        if cfl is None and getattr(self, "dt", None) is not None:
            return self.dt * grid.dx / self.grid().dx
        c = positive_finite("cfl", cfl if cfl is not None else self.cfl)
        rate = self.peak_rates(grid.nx, samples)[0]
        if not rate > 0:
            raise ValueError(f"case {self.name!r} has no motion over [0, {self.t_end:g}]; give dt explicitly")
        return c / rate

    def schedule(self, n=None, dt=None, cfl=None, samples=SPEED_SAMPLES) -> list:
        """Time segments that land exactly on every output time and flow breakpoint.

        Each interval between consecutive stops gets ``ceil(interval / dt)`` equal
        steps, so no step is longer than the nominal ``dt``.
        """
        dt = self.resolve_dt(n, dt, cfl, samples)
        total = self.t_end / dt
        if not total <= MAX_PLANNED_STEPS:
            raise ValueError(f"case {self.name!r}: a time step of {dt:.3g} s needs {total:.3g} steps to reach "
                             f"t = {self.t_end:g}, more than a run can take ({MAX_PLANNED_STEPS:.3g}); use a larger "
                             "--dt or --cfl")
        stops = [0.0, *self.stops()]
        segs = []
        for t0, t1 in zip(stops[:-1], stops[1:]):
            steps = max(1, math.ceil((t1 - t0) / dt * (1 - 1e-12)))
            segs.append(Segment(t0, t1, steps))
        return segs

    def courant(self, n=None, dt=None, cfl=None, samples=SPEED_SAMPLES) -> float:
        """The run's Courant number per face component, ``max |u_f| dt / h`` (each axis its own h)."""
        dtmax = max(seg.dt for seg in self.schedule(n, dt, cfl, samples))
        return self.peak_rates(n, samples)[0] * dtmax

    def stops(self) -> list:
        """The times no step crosses: the breakpoints of the field and the output times, in order."""
        return sorted(set([*self.times, *self.flow.breakpoints(self.t_end)]))

    def courant_vector(self, n=None, dt=None, cfl=None, samples=SPEED_SAMPLES) -> float:
        """The run's Courant number by the speed, ``max |u| dt / min(dx, dy[, dz])`` (up to sqrt 2 x
        :meth:`courant` in 2D, sqrt 3 x in 3D)."""
        dtmax = max(seg.dt for seg in self.schedule(n, dt, cfl, samples))
        return self.peak_rates(n, samples)[1] * dtmax


@dataclass
class Case(CaseRules):
    """A prescribed-velocity advection test.

    Parameters
    ----------
    name : str
    flow : VelocityField
    shape : Shape
        The body at t = 0.
    times : sequence of float
        Output times (> 0), measured at exactly.
    domain : tuple
        ``(x0, x1, y0, y1)``.
    n : int
        Default cells per edge.
    dt : float, optional
        Default time step at the default ``n``; it scales with ``dx`` at other ``n``
        (a fixed Courant number).
    cfl : float, optional
        Default Courant number per face component, ``max |u_f| dt / h`` over the
        run (:meth:`resolve_dt`), used when ``dt`` is not given.
    description : str
        One line, with the source of the case.
    time_step : {"fixed", "adaptive"}, optional
        How a run steps by default: equal steps between stops, sized from the run's peak speed
        (:meth:`schedule`), or each step sized from the field's current Courant number
        (:mod:`trackbench.trackers.timestep`). Default: fixed when ``dt`` is given (a published step),
        else adaptive.
    """

    name: str
    flow: VelocityField
    shape: Shape
    times: tuple
    domain: tuple = (0.0, 1.0, 0.0, 1.0)
    n: int = 100
    dt: float | None = None
    cfl: float | None = None
    description: str = ""
    time_step: str | None = None

    _FLOW, _SHAPE, _GRID = VelocityField, Shape, Grid

    def __post_init__(self):
        self._check_common()
        if self.dt is None and self.cfl is None:
            self.cfl = 0.25
        if self.time_step is None:
            self.time_step = "fixed" if self.dt is not None else "adaptive"
        if self.time_step not in TIME_STEPS:
            raise ValueError(f"time_step must be one of {', '.join(TIME_STEPS)}, got {self.time_step!r}")

    def _body_extent(self):
        x0, y0, x1, y1 = self.shape.polygon().bounds
        return (x0, x1), (y0, y1)
