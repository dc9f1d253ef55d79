"""What a grid tracker reads of a flow: face velocities, face Courant numbers and node velocities.

:meth:`VelocityField.sampler` gives a :class:`Sampler` for one flow on one grid. It answers, for a
time ``t`` (a step's midpoint, a Runge-Kutta stage) and a region (the whole grid, or the cells of a
:class:`Region`: an active band, a narrow band), with every array in **axis order**: item ``a`` of
a returned tuple belongs to numpy axis ``a`` of the grid's arrays (in 2D: 0 is y, 1 is x), so a
sweep along axis ``a`` reads ``courant(...)[a]``, shaped like the cells with one more entry along
``a``, and a third axis is one more item.

- :meth:`Sampler.faces`: the face-normal velocities (:meth:`VelocityField.face_velocities`: from
  the stream function where there is one, so exactly solenoidal);
- :meth:`Sampler.courant`: ``u_f dt / h`` with ``h`` the cell size along the face's axis (``dt``
  may differ per axis: Strang's half sweeps);
- :meth:`Sampler.nodes`: velocities at the cell centres (the nodes of a node-centred scheme: the
  level set's grid has its cell centres on the VOF corners), the mean of the two faces or the
  flow's point values;
- :meth:`Sampler.max_speeds`, :meth:`Sampler.max_courant`: the largest face velocity (per face
  component, as the Courant number is defined) at ``t``: what an adaptive time step reads.

The time declarations of :class:`VelocityField` are honoured here, once (:func:`declaration`):

- ``steady`` (``time_dependent = False``) and ``piecewise`` (its own ``field_key``): evaluated once
  per piece on the whole grid and reused;
- ``separable`` (``a(t) u_s``, with the default ``field_key``): the steady part's values computed
  once, then scaled by ``a(t)`` (only on the region's faces or nodes, when one is given); a
  piecewise field that is also separable is cached per piece, scaled from its steady part;
- ``undeclared``: evaluated afresh at every time; with a region, only at the points the region's
  faces need (:class:`_Band`), with the whole grid's expressions, operation for operation;
- ``evaluated``: a field with its own ``face_velocities``: evaluated on the whole grid each time.

Values outside a region are NaN (faces) or NaN/stale (nodes): a kernel that reads beyond the
region it declared gets a NaN, which the run loop's finiteness check stops. Arrays returned for
a region, and arrays scaled from a separable field, live in buffers the sampler reuses: those of
the last ``KEEP`` calls stay intact (the three stages of a Runge-Kutta step, say), older ones do not.

3D: a field of :class:`~flows.velocity3d.VelocityField3D` supplies ``face_velocities`` (from its
vector potential) on a :class:`~flows.grid3d.Grid3D`; the whole-grid paths, the caches and the
separable scaling are written over axes and take it as it is (``flow.sampler(grid3d).courant(t,
dt)`` gives the z, y and x faces' Courant numbers); the band evaluation is a 2D construction
(corners of a stream function, or face midpoints), and a 3D sampler evaluates on the whole grid.
"""
from __future__ import annotations

import collections
import dis
import types

import numpy as np
from numba import njit

U = np.uint64          # unsigned indices in the region kernels: no negative-index test per access

#: Results in reused buffers that stay intact (the oldest of ``KEEP + 1`` is overwritten).
KEEP = 4
#: Times whose band values (an undeclared field's, at the listed points) are kept for reuse.
VALUES_KEEP = 3


def declaration(flow) -> str:
    """How ``flow`` declares its time dependence: steady, piecewise, separable, undeclared or evaluated
    (module docstring)."""
    from .velocity import VelocityField

    cls = type(flow)
    if not flow.time_dependent:
        return "steady"
    if cls.field_key is not VelocityField.field_key:
        return "piecewise"
    if flow.separable() is not None:
        return "separable"
    if cls.face_velocities is VelocityField.face_velocities:
        return "undeclared"
    return "evaluated"


def step_end(flow, t, dt) -> float:
    """The end of the step ``[t, t + dt]``: ``t + dt``, or just before a breakpoint in ``(t, t + dt]``, so
    that a field that jumps there (:class:`ReversingShear` at its reversal) is sampled on the piece the
    step belongs to. Away from breakpoints it is the next step's start itself, so that the sample
    serves both (an undeclared field is evaluated once for the two; :class:`_Band`)."""
    t_end = t + dt
    for b in flow.breakpoints(t + 2.0 * dt):
        if t < b <= t + dt * (1.0 + 1e-9):
            t_end = min(t_end, float(np.nextafter(b, t)))
    return t_end


class Region:
    """Cells as runs of each row: ``lo[r, k] <= i < hi[r, k]`` for ``k < count[r]`` (sorted, disjoint),
    row ``r`` the flat index of all but the last array axis (2D: ``j``), ``i`` the last."""

    __slots__ = ("lo", "hi", "count")

    def __init__(self, lo, hi, count):
        self.lo, self.hi, self.count = lo, hi, count

    @classmethod
    def from_rows(cls, rows, nrows):
        """From a table of rows ``(j, i0, i1)`` (sorted by ``j``, then ``i0``)."""
        return cls(*_runs_table(np.asarray(rows, dtype=np.int64), nrows))


@njit(cache=True)
def _runs_table(rows, nrows):
    count = np.zeros(nrows, dtype=np.int64)
    for k in range(rows.shape[0]):
        count[rows[k, 0]] += 1
    width = max(1, count.max()) if nrows else 1
    lo = np.zeros((nrows, width), dtype=np.int64)
    hi = np.zeros((nrows, width), dtype=np.int64)
    fill = np.zeros(nrows, dtype=np.int64)
    for k in range(rows.shape[0]):
        j = rows[k, 0]
        lo[j, fill[j]] = rows[k, 1]
        hi[j, fill[j]] = rows[k, 2]
        fill[j] += 1
    return lo, hi, count


def _axis_order(pair):
    """``face_velocities`` / ``velocity`` give components as (x, y[, z]); the sampler lists them by axis."""
    return tuple(reversed(tuple(pair)))


class Sampler:
    """Face velocities, Courant numbers and node velocities of ``flow`` on ``grid`` (module docstring).

    ``band``: evaluate an undeclared field, and scale a separable one, on a region's faces or nodes
    only (the default); False takes every value from the whole grid (the same numbers on the
    region: the cross-check of the tests).
    """

    band = True
    #: Evaluate an undeclared field's function compiled by numba where it compiles and gives the same
    #: values bit for bit (:class:`_Compiled`); False calls it as it is.
    compile = True

    def __init__(self, flow, grid):
        self.flow = flow
        self.grid = grid
        self.kind = declaration(flow)
        self.spacing = tuple(reversed(grid.spacing))   # cell sizes in axis order: (dy, dx), (dz, dy, dx)
        self._sep = flow.separable()      # (steady part, amplitude) or None
        self._cache = {}                  # what -> {field key: values}
        self._turn = {}                   # what -> (position, KEEP + 1 buffer tuples)
        self._band = None
        self._refused = False             # a band evaluation met values of another dtype than float64
        self._last = (None, None)         # (key, values) of the last Courant numbers of a cached kind
        self._speed_of = (None, None)     # (faces, each axis's largest |value|) of the last faces asked about
        self._pieces = {}                 # (what, field key) -> _whole's answer, for the cached kinds
        self._pieced = self.kind in ("steady", "piecewise")
        self._bandable = self.kind in ("undeclared", "separable") and len(self.spacing) == 2

    # ------------------------------------------------------------------ public
    def faces(self, t, region=None):
        """Face-normal velocities at ``t`` (axis order)."""
        return self._faces(t, None, region)

    def courant(self, t, dt, region=None):
        """Face Courant numbers ``u_f dt / h`` at ``t`` (axis order); ``dt`` a number or one per axis."""
        dts = tuple(dt) if isinstance(dt, (tuple, list)) else (dt,) * len(self.spacing)
        if self._pieced:
            # The same piece and step as the last call (most steps of a run): its arrays, at once.
            key = (self.flow.field_key(t), dts)
            if key == self._last[0]:
                return self._last[1]
            out = self._faces(t, tuple(d / h for d, h in zip(dts, self.spacing)), None)
            self._last = (key, out)
            return out
        return self._faces(t, tuple(d / h for d, h in zip(dts, self.spacing)), region)

    def nodes(self, t, region=None, exact=False):
        """Velocities at the cell centres at ``t`` (axis order): the mean of the two faces along each
        axis (the whole grid's order of operations), or the flow's point values (``exact``)."""
        if exact or region is None or not self._on_band():
            return self._whole("nodes-exact" if exact else "nodes", t)
        out = self._rotating("band-nodes", [self.grid.shape] * len(self.spacing), np.nan)
        if self.kind == "separable":
            sv, su = self._steady("nodes")
            _scale_cells(sv, su, float(self._sep[1](t)), region.lo, region.hi, region.count, out[0], out[1])
            return out
        faces = self._band_faces(t, None, region)
        if faces is None:
            return self._whole("nodes", t)
        _mean_cells(faces[0], faces[1], region.lo, region.hi, region.count, out[0], out[1])
        return out

    def max_speeds(self, t, region=None) -> tuple:
        """The largest ``|u_f|`` on each axis's faces at ``t`` (axis order): over the region's faces for
        an undeclared 2D field (whose whole-grid maximum would cost a whole evaluation), else over the
        whole grid (cached; for a separable field ``|a(t)|`` times its steady part's)."""
        if region is not None and self.kind == "undeclared" and len(self.spacing) == 2:
            if self._on_band():
                self._band_now().compile = self.compile
                top = self._band.max_speeds(self.flow, t, region)
                if top is not None:
                    return top
                self._refused = True     # values of another dtype: the whole grid from now on
            faces = self._whole("faces", t)
            return tuple(_face_max(f, region.lo, region.hi, region.count, a, len(faces)) for a, f in enumerate(faces))
        if self._sep is not None:          # |a(t)| times the steady part's: nothing scaled
            amp = abs(float(self._sep[1](t)))
            return tuple(v * amp for v in self._speeds(self._steady("faces")))
        return self._speeds(self._whole("faces", t))

    def max_speed(self, t, region=None) -> float:
        """The largest face velocity at ``t`` (:meth:`max_speeds`, over every axis)."""
        return max(self.max_speeds(t, region))

    def max_courant(self, t, dt, region=None) -> float:
        """The largest face Courant number ``|u_f| dt / h`` at ``t`` (per face component, each axis with its
        own ``h``; the region as in :meth:`max_speeds`): what an adaptive time step is sized from."""
        return max(v * dt / h for v, h in zip(self.max_speeds(t, region), self.spacing))

    def on_region(self) -> bool:
        """Whether values asked for on a region are given there only (an undeclared field evaluated
        there, a separable one scaled there): then a tracker whose region changes asks again."""
        return self._on_band()

    # ------------------------------------------------------------------ the whole grid
    def _speeds(self, faces):
        """Each axis's largest ``|u_f|`` of the whole grid's ``faces``, computed when first asked for
        (a step that only reads the Courant numbers never needs it) and kept for the same arrays."""
        if self._speed_of[0] is not faces:
            self._speed_of = (faces, tuple(float(np.abs(f).max(initial=0.0)) for f in faces))
        return self._speed_of[1]

    def _whole(self, what, t):
        """The values of ``what`` ("faces", "nodes", "nodes-exact" or ("courant", factors)) on the whole grid
        at ``t`` (axis order), through the declared kind's cache."""
        if self._pieced:                              # one dictionary look-up per call, most steps
            key = (what, self.flow.field_key(t))
            hit = self._pieces.get(key)
            if hit is None:
                if len(self._pieces) > 32:
                    self._pieces.clear()
                hit = self._pieces[key] = self._cached(what, t)
            return hit
        return self._cached(what, t)

    def _cached(self, what, t):
        if self._sep is not None:
            values = self._steady(what)
            a = float(self._sep[1](t))
            if self.kind == "separable":   # a new amplitude at every time: scaled into reused buffers
                out = self._rotating(what, [v.shape for v in values])
                for o, v in zip(out, values):
                    np.multiply(v, a, out=o)
                return out
            return self._memo(what, t, lambda: tuple(v * a for v in values))
        return self._memo(what, t, lambda: self._compute(what, self.flow, t))

    def _steady(self, what):
        """A separable field's steady part's ``what``, computed once; its Courant numbers for the last
        ``KEEP`` time steps only (adaptive steps bring a new one at every step)."""
        hit = self._cache.get(("steady", what))
        if hit is None:
            if what[0] == "courant":
                kept = self.__dict__.setdefault("_steady_courant", [])
                kept.append(("steady", what))
                while len(kept) > KEEP:
                    self._cache.pop(kept.pop(0), None)
            hit = self._cache[("steady", what)] = self._compute(what, self._sep[0], 0.0)
        return hit

    def _memo(self, what, t, compute):
        """``compute()`` cached by the field's key: per piece of a steady or piecewise field, the last
        time only of any other (whose key is the time itself)."""
        key = self.flow.field_key(t)
        slot = self._cache.get(what)
        if slot is None:
            slot = self._cache[what] = {}
            if what[0] == "courant":         # one per time step length: adaptive steps bring a new one each step
                kept = self.__dict__.setdefault("_courant_whats", [])
                kept.append(what)
                while len(kept) > KEEP:
                    self._cache.pop(kept.pop(0), None)
        if key not in slot:
            if self.kind not in ("steady", "piecewise") or len(slot) > 8:
                slot.clear()
            slot[key] = compute()
        return slot[key]

    def _compute(self, what, field, t):
        if what == "faces":
            return tuple(np.ascontiguousarray(f, dtype=float) for f in _axis_order(field.face_velocities(self.grid, t)))
        faces = self._whole("faces", t) if field is self.flow else self._steady("faces")
        if what == "nodes":
            return _mean_nodes(faces)
        if what == "nodes-exact":
            pts = self.grid.centres()
            return tuple(np.ascontiguousarray(np.broadcast_to(v, pts[0].shape), dtype=float)
                         for v in _axis_order(field.velocity(*pts, t)))
        return tuple(f * k for f, k in zip(faces, what[1]))

    def _rotating(self, what, shapes, fill=0.0):
        """The next of ``KEEP + 1`` reused buffer tuples for ``what`` (of ``shapes``, fixed for ``what``)."""
        turn = self._turn.get(what)
        if turn is None:
            turn = self._turn[what] = [0, [tuple(np.full(s, fill) for s in shapes) for _ in range(KEEP + 1)]]
        turn[0] = (turn[0] + 1) % (KEEP + 1)
        return turn[1][turn[0]]

    # ------------------------------------------------------------------ regions
    def _on_band(self):
        return self.band and self._bandable and not self._refused

    def _faces(self, t, factors, region):
        if region is not None and self._on_band():
            if self.kind == "separable":
                band = self._band_now()
                band.scale_steady(self._steady("faces"), float(self._sep[1](t)), region, factors)
                return band.faces
            faces = self._band_faces(t, factors, region)
            if faces is not None:
                return faces
        if region is not None and self.band and self.kind == "separable" and len(self.spacing) == 3:
            # 3D: a separable field scaled on the region's faces only (flows/band3d.py)
            if self._band is None:
                from .band3d import Band3D

                self._band = Band3D(self.grid)
            what = "faces" if factors is None else ("courant", factors)
            return self._band.scale_steady(self._steady(what), float(self._sep[1](t)), region)
        return self._whole("faces" if factors is None else ("courant", factors), t)

    def _band_now(self):
        if self._band is None:
            self._band = _Band(self.grid)
        return self._band

    def _band_faces(self, t, factors, region):
        """An undeclared field's faces (times ``factors``) on the region's faces, or None: the whole grid."""
        if self.kind != "undeclared":
            return None
        self._band_now().compile = self.compile
        if not self._band.evaluate(self.flow, t, factors or (1.0, 1.0), region):
            self._refused = True       # values of another dtype: the whole grid from now on
            return None
        return self._band.faces


# --------------------------------------------------------------------------------------------
# Whole-grid and region helpers (axis order; 2D node kernels)

def _mean_nodes(faces):
    """``0.5 (f[upper] + f[lower])`` along each face array's own axis: the cells' (nodes') velocities."""
    out = []
    for a, f in enumerate(faces):
        hi = [slice(None)] * f.ndim
        lo = [slice(None)] * f.ndim
        hi[a], lo[a] = slice(1, None), slice(None, -1)
        out.append(0.5 * (f[tuple(hi)] + f[tuple(lo)]))
    return tuple(out)


@njit(cache=True)
def _mean_cells(v, u, lo, hi, count, vn, un):
    """:func:`_mean_nodes` on the region's cells only (2D): ``vn = 0.5 (v[j + 1, i] + v[j, i])``, ``un`` likewise."""
    for j in range(count.shape[0]):
        for k in range(count[j]):
            for i in range(lo[j, k], hi[j, k]):
                un[j, i] = 0.5 * (u[j, i + 1] + u[j, i])
                vn[j, i] = 0.5 * (v[j + 1, i] + v[j, i])


@njit(cache=True)
def _scale_cells(sv, su, a, lo, hi, count, vn, un):
    """``vn = a sv``, ``un = a su`` on the region's cells (2D)."""
    for j in range(count.shape[0]):
        for k in range(count[j]):
            for i in range(lo[j, k], hi[j, k]):
                vn[j, i] = sv[j, i] * a
                un[j, i] = su[j, i] * a


@njit(cache=True)
def _face_max(f, lo, hi, count, axis, ndim):
    """The largest ``|f|`` over the faces (along ``axis``) of the region's cells (2D)."""
    top = 0.0
    for j in range(count.shape[0]):
        for k in range(count[j]):
            s = lo[j, k]
            e = hi[j, k]
            if axis == ndim - 1:
                for i in range(s, e + 1):
                    top = max(top, abs(f[j, i]))
            else:
                for i in range(s, e):
                    top = max(top, abs(f[j, i]), abs(f[j + 1, i]))
    return top




# --------------------------------------------------------------------------------------------
# Band evaluation of an undeclared field (2D): the points the region's faces need, and no others.
#
# The field is evaluated in one vectorised call at the region's cell corners (from a stream function;
# each corner once) or at the midpoints of their faces (from the velocity alone), and the faces are
# written with the expressions of VelocityField.face_velocities followed by the Courant scaling
# ``u * (dt / dx)``, operation for operation: each value is bitwise the whole grid's provided the
# field is pointwise (each output element depends on the same element of x and y alone, as numpy's
# elementwise functions do; tests/test_vof_active.py checks that property of numpy). A field that is
# not pointwise needs its tracker's ``band_velocity = False``. Every face outside the current runs
# holds NaN (the previous call's faces are reset first). When a call has the runs of the last one
# (most steps), the listing of the points is kept.


class _Band:
    def __init__(self, grid):
        ny, nx = grid.ny, grid.nx
        self.grid = grid
        self.faces = (np.full((ny + 1, nx), np.nan), np.full((ny, nx + 1), np.nan))
        self.slot = np.full((ny + 1) * (nx + 1), -1, dtype=np.int64)   # corner (or y face) -> its point
        self.runs = np.zeros((64, 3), dtype=np.int64)
        self.nrun = np.zeros(1, dtype=np.int64)
        self.xs = self.ys = np.zeros(0)
        self._listed = None     # (corners, points) of the listing held, for the recorded runs
        self._last = None       # (t, factors) of the faces held now, if evaluated (not scaled)
        self._values = {}       # t -> the field's values at the listed points (the last VALUES_KEEP times)
        self._compiled = {}     # "stream_function" / "velocity" -> _Compiled, or None: the flow's own
        self.compile = True
        self.points = 0         # points of the last call's listing (for the benchmarks' record)
        self.evaluations = 0    # calls of the field's function so far

    def _record(self, region):
        """Reset the last runs' faces to NaN and record the region's; False if they are the same runs."""
        ay, ax = self.faces
        changed = _record_runs(region.lo, region.hi, region.count, ax, ay, self.runs, self.nrun, self.slot)
        if changed < 0:                      # more runs than the table holds: a larger one, and again
            runs = np.zeros((max(-changed, 2 * len(self.runs)), 3), dtype=np.int64)
            runs[:len(self.runs)] = self.runs
            self.runs = runs
            changed = _record_runs(region.lo, region.hi, region.count, ax, ay, self.runs, self.nrun, self.slot)
        return changed > 0

    def scale_steady(self, steady, a, region, factors=None):
        """``a`` times a separable field's steady faces ``steady`` (whole grid, axis order) on the region's
        faces, or its Courant numbers ``(steady k) a`` with ``factors`` ``k`` (axis order), as the whole grid
        computes them."""
        self._use(region)
        ay, ax = self.faces
        ky, kx = factors if factors is not None else (1.0, 1.0)
        _scale_runs(self.runs, self.nrun[0], ax, ay, steady[1], steady[0], a, factors is not None, kx, ky)
        self._last = None
        self.points = 0

    def evaluate(self, flow, t, factors, region):
        """Write ``flow``'s faces at ``t`` times ``factors`` (axis order) on the region's faces; False if the
        stream function's values are not float64 (the whole grid takes their differences in their dtype).

        The field's values at the listed points are kept for the last ``VALUES_KEEP`` times (while the
        runs stay the same): asking again at one of them (the speed an adaptive step is sized from,
        then the Courant numbers at the same time; the end of one Runge-Kutta step, then the start of
        the next) only scatters them again, bitwise as the first time."""
        if not self._use(region) and self._last == (t, factors):
            return True          # these very faces (the speed of the values just sampled, say)
        got = self._values_at(flow, t)
        if got is None:
            return False
        corners, values = got
        g = self.grid
        ky, kx = factors
        ay, ax = self.faces
        if corners:
            _scatter_psi(values, self.runs, self.nrun[0], self.slot, ax, ay, g.dx, g.dy, kx, ky)
        else:
            _scatter_velocity(values[0], values[1], self.runs, self.nrun[0], self.slot, ax, ay, kx, ky)
        self._last = (t, factors)
        return True

    def max_speeds(self, flow, t, region):
        """The largest ``|u_f|`` over the region's faces at ``t`` (axis order), from the field's values at the
        listed points, without writing the faces (the same numbers as :meth:`evaluate` writes); None
        where :meth:`evaluate` would refuse."""
        self._use(region)
        got = self._values_at(flow, t)
        if got is None:
            return None
        corners, values = got
        g = self.grid
        if corners:
            return _psi_face_max(values, self.runs, self.nrun[0], self.slot, g.dx, g.dy, g.nx)
        return _velocity_face_max(values[0], values[1], self.runs, self.nrun[0], self.slot, g.nx)

    def _use(self, region):
        """Record the region's runs; True (and the listing and the values dropped) if they changed."""
        if self._record(region):
            self._listed = None
            self._values.clear()
            self._last = None
            return True
        return False

    def _values_at(self, flow, t):
        """``(corners, values)``: the field at ``t`` at the recorded runs' listed points (kept, or evaluated
        and kept), or None: a stream function whose values are not float64."""
        g = self.grid
        corners = flow.has_stream_function
        for attempt in range(2):
            if self._listed is None or self._listed[0] != corners:
                size = _capacity(self.runs, self.nrun[0])
                if len(self.xs) < size:
                    self.xs, self.ys = np.zeros(2 * size), np.zeros(2 * size)
                m = _list_points(self.runs, self.nrun[0], corners, g.x_faces, g.y_faces, g.x, g.y, self.slot,
                                 self.xs, self.ys)
                self._listed = (corners, m)
                self._values.clear()
            m = self._listed[1]
            values = self._values.pop(t, None)
            if values is None:
                values = self._sample(flow, t, corners, m)
                self.evaluations += 1
            if values is None:                   # face_velocities then falls back to the velocity
                corners = False
                continue
            if corners and values.dtype != np.float64:
                return None
            self._values[t] = values                 # the most recent last
            while len(self._values) > VALUES_KEEP:
                del self._values[next(iter(self._values))]
            self.points = m
            return corners, values
        return None

    def _sample(self, flow, t, corners, m):
        """The field at the ``m`` listed points: the stream function's values, or ``(u, v)`` as floats;
        None when the flow's stream function gives None. The flow's own function is called, or its
        numba compilation (:class:`_Compiled`) once that has given the same values bit for bit."""
        name = "stream_function" if corners else "velocity"
        fast = self._compiled.get(name, False) if self.compile else None
        if fast is False:
            fast = self._compiled[name] = _Compiled.of(flow, name)
        if fast is not None:
            out = fast(self.xs[:m], self.ys[:m], t, lambda v: self._shape(v, corners, m),
                       lambda: self._numpy(flow, t, corners, m))
            if out is not None:
                return out
            self._compiled[name] = None
        return self._numpy(flow, t, corners, m)

    def _numpy(self, flow, t, corners, m):
        if corners:
            return self._shape(flow.stream_function(self.xs[:m], self.ys[:m], t), corners, m)
        return self._shape(flow.velocity(self.xs[:m], self.ys[:m], t), corners, m)

    @staticmethod
    def _shape(values, corners, m):
        if corners:
            if values is None:
                return None
            if not (type(values) is np.ndarray and values.shape == (m,)):
                values = np.broadcast_to(values, (m,))
            return values
        uv = values
        # face_velocities converts each component to float (np.ascontiguousarray(..., dtype=float)).
        return (np.asarray(np.broadcast_to(uv[0], (m,)), dtype=float),
                np.asarray(np.broadcast_to(uv[1], (m,)), dtype=float))


@njit(cache=True)
def _record_runs(lo, hi, count, ax, ay, runs, nrun, slot):
    """If the region's runs differ from the recorded ``runs[:nrun[0]]`` (``(j, s, e)``: row ``j``, cells
    ``s <= i < e``): set the recorded runs' faces back to NaN, record the region's, return 1; 0 if they
    are the same; minus their number if the table is too small for them (nothing changed)."""
    q = 0
    same = True
    for j in range(count.shape[0]):
        for k in range(count[j]):
            if q >= nrun[0] or runs[q, 0] != j or runs[q, 1] != lo[j, k] or runs[q, 2] != hi[j, k]:
                same = False
            q += 1
    if same and q == nrun[0]:
        return 0
    if q > runs.shape[0]:
        return -q
    for q in range(nrun[0]):
        j = runs[q, 0]
        for i in range(runs[q, 1], runs[q, 2] + 1):
            ax[j, i] = np.nan
        for i in range(runs[q, 1], runs[q, 2]):
            ay[j, i] = np.nan
            ay[j + 1, i] = np.nan
    _unlist(runs, nrun[0], slot, ay.shape[1])
    q = 0
    for j in range(count.shape[0]):
        for k in range(count[j]):
            runs[q, 0] = j
            runs[q, 1] = lo[j, k]
            runs[q, 2] = hi[j, k]
            q += 1
    nrun[0] = q
    return 1


@njit(cache=True)
def _list_points(runs, nrun, corners, xf, yf, xc, yc, slot, xs, ys):
    """List, each once, the points the faces of the runs need, and return their number: the cells'
    corners ``(xf[i], yf[r])`` (``slot[r (nx + 1) + i]`` is each one's point), or the x-face midpoints
    ``(xf[i], yc[j])`` in the runs' order, then the y-face midpoints ``(xc[i], yf[r])`` (``slot[r nx + i]``)."""
    nx = xc.shape[0]
    _unlist(runs, nrun, slot, nx)
    m = 0
    if not corners:
        for q in range(nrun):
            for i in range(runs[q, 1], runs[q, 2] + 1):
                xs[m] = xf[i]
                ys[m] = yc[runs[q, 0]]
                m += 1
    width = nx + 1 if corners else nx
    for q in range(nrun):
        for r in range(runs[q, 0], runs[q, 0] + 2):
            for i in range(runs[q, 1], runs[q, 2] + (1 if corners else 0)):
                if slot[r * width + i] < 0:
                    slot[r * width + i] = m
                    xs[m] = xf[i] if corners else xc[i]
                    ys[m] = yf[r]
                    m += 1
    return m


@njit(cache=True)
def _unlist(runs, nrun, slot, nx):
    """Clear the slots the runs' points may hold (as corners or as y faces), so that they list afresh."""
    for q in range(nrun):
        for r in range(runs[q, 0], runs[q, 0] + 2):
            for i in range(runs[q, 1], runs[q, 2] + 1):
                slot[r * (nx + 1) + i] = -1
                slot[r * nx + i] = -1


@njit(cache=True)
def _capacity(runs, nrun):
    """At most as many points as the runs' faces need: 3 per cell and run end."""
    total = 8
    for q in range(nrun):
        total += 3 * (runs[q, 2] - runs[q, 1] + 1)
    return total


@njit(cache=True)
def _scatter_psi(values, runs, nrun, slot, ax, ay, dx, dy, kx, ky):
    """Faces of the runs from the stream function ``values`` at their corners: ``u = (psi[j + 1, i] -
    psi[j, i]) / dy``, ``v = -(psi[j, i + 1] - psi[j, i]) / dx`` (:meth:`VelocityField.face_velocities`),
    times ``kx``, ``ky``. A y face shared by two rows of cells is written twice, alike. (Indices
    unsigned: no wraparound test per access.)"""
    w = ay.shape[1] + 1
    for q in range(nrun):
        j = runs[q, 0]
        bottom = j * w
        top = bottom + w
        for i in range(runs[q, 1], runs[q, 2] + 1):
            ax[j, i] = ((values[U(slot[U(top + i)])] - values[U(slot[U(bottom + i)])]) / dy) * kx
        for r in range(j, j + 2):
            row = r * w
            for i in range(runs[q, 1], runs[q, 2]):
                ay[r, i] = (-(values[U(slot[U(row + i + 1)])] - values[U(slot[U(row + i)])]) / dx) * ky


@njit(cache=True)
def _psi_face_max(values, runs, nrun, slot, dx, dy, nx):
    """The largest ``|v|`` and ``|u|`` over the runs' faces from the stream function ``values`` at their
    corners, as :func:`_scatter_psi` computes them (times 1)."""
    w = nx + 1
    top_u = 0.0
    top_v = 0.0
    for q in range(nrun):
        j = runs[q, 0]
        bottom = j * w
        top = bottom + w
        for i in range(runs[q, 1], runs[q, 2] + 1):
            top_u = max(top_u, abs((values[U(slot[U(top + i)])] - values[U(slot[U(bottom + i)])]) / dy))
        for r in range(j, j + 2):
            row = r * w
            for i in range(runs[q, 1], runs[q, 2]):
                top_v = max(top_v, abs(-(values[U(slot[U(row + i + 1)])] - values[U(slot[U(row + i)])]) / dx))
    return top_v, top_u


@njit(cache=True)
def _velocity_face_max(u, v, runs, nrun, slot, nx):
    """The largest ``|v|`` and ``|u|`` over the runs' faces from the face-midpoint values
    (:func:`_scatter_velocity`)."""
    m = 0
    top_u = 0.0
    top_v = 0.0
    for q in range(nrun):
        j = runs[q, 0]
        for i in range(runs[q, 1], runs[q, 2] + 1):
            top_u = max(top_u, abs(u[m]))
            m += 1
        for r in range(j, j + 2):
            for i in range(runs[q, 1], runs[q, 2]):
                top_v = max(top_v, abs(v[U(slot[U(r * nx + i)])]))
    return top_v, top_u


@njit(cache=True)
def _scatter_velocity(u, v, runs, nrun, slot, ax, ay, kx, ky):
    """Faces of the runs from ``u`` at their x-face midpoints (listed first, in the runs' order) and
    ``v`` at their y-face midpoints, times ``kx``, ``ky``."""
    nx = ay.shape[1]
    m = 0
    for q in range(nrun):
        j = runs[q, 0]
        for i in range(runs[q, 1], runs[q, 2] + 1):
            ax[j, i] = u[m] * kx
            m += 1
        for r in range(j, j + 2):
            for i in range(runs[q, 1], runs[q, 2]):
                ay[r, i] = v[U(slot[U(r * nx + i)])] * ky


@njit(cache=True)
def _scale_runs(runs, nrun, ax, ay, su, sv, a, scaled, kx, ky):
    """``ax = su a``, ``ay = sv a`` on the faces of the recorded runs (the products of ``np.multiply(su, a)``),
    or with ``scaled`` ``ax = (su kx) a``, ``ay = (sv ky) a`` (the whole grid's steady Courant numbers times a)."""
    for q in range(nrun):
        j = runs[q, 0]
        if scaled:
            for i in range(runs[q, 1], runs[q, 2] + 1):
                ax[j, i] = (su[j, i] * kx) * a
            for i in range(runs[q, 1], runs[q, 2]):
                ay[j, i] = (sv[j, i] * ky) * a
                ay[j + 1, i] = (sv[j + 1, i] * ky) * a
        else:
            for i in range(runs[q, 1], runs[q, 2] + 1):
                ax[j, i] = su[j, i] * a
            for i in range(runs[q, 1], runs[q, 2]):
                ay[j, i] = sv[j, i] * a
                ay[j + 1, i] = sv[j + 1, i] * a


# --------------------------------------------------------------------------------------------
# A user's field compiled by numba
#
# An undeclared field's band evaluation calls the user's numpy expression on a few thousand points
# per step; numpy then makes a temporary array per operation. The same function compiled by numba
# fuses them into one loop. It is used only once it has given bitwise the values of the function
# itself (on the first call and again on every call whose count is a power of two), so that the
# band still holds the whole grid's values; a function numba cannot compile (one that calls other
# methods, or reads attributes that are not numbers), or one whose values differ, is called as it
# is, without a word.


class _Compiled:
    """``flow.<name>`` compiled by numba, with the flow's numeric attributes it reads passed in a tuple."""

    _jitted = {}          # (function, attribute names) -> numba dispatcher, or None (does not compile)

    def __init__(self, jit, shim):
        self.jit, self.shim, self.calls = jit, shim, 0

    @classmethod
    def of(cls, flow, name):
        """The compiled ``flow.<name>``, or None where it cannot be (not a plain function, reads
        ``self`` other than for numeric attributes)."""
        func = getattr(type(flow), name, None)
        if not isinstance(func, types.FunctionType):
            return None
        attrs = _self_attributes(func)
        if attrs is None:
            return None
        values = []
        for a in attrs:
            v = getattr(flow, a, None)
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                return None
            values.append(float(v) if isinstance(v, (float, np.floating)) else int(v))
        key = (func, attrs)
        if key not in cls._jitted:
            try:
                cls._jitted[key] = njit(error_model="numpy")(func)
            except Exception:
                cls._jitted[key] = None
        jit = cls._jitted[key]
        if jit is None:
            return None
        shim = collections.namedtuple("FlowAttributes", attrs)(*values) if attrs else ()
        return cls(jit, shim)

    def __call__(self, x, y, t, shape, reference):
        """``shape`` of the compiled function's values at ``(x, y, t)``, or None (then the caller's for
        good): on the checked calls ``reference()`` (the function itself) must give them bit for bit."""
        self.calls += 1
        try:
            out = shape(self.jit(self.shim, x, y, float(t)))
        except Exception:
            return None
        if self.calls & (self.calls - 1) == 0:
            want = reference()
            if not _same(out, want):
                return None
        return out


def _same(a, b):
    """Bitwise the same arrays (or tuples of them)."""
    if a is None or b is None:
        return a is b
    if isinstance(a, tuple) or isinstance(b, tuple):
        return isinstance(a, tuple) and isinstance(b, tuple) and len(a) == len(b) and all(
            _same(x, y) for x, y in zip(a, b))
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def _self_attributes(func):
    """The names of the attributes ``func`` reads of its first argument, or None where it uses that
    argument otherwise (passes it on, calls a method of it, stores into it)."""
    code = func.__code__
    if code.co_argcount < 1:
        return None
    me = code.co_varnames[0]
    names = []
    ins = list(dis.get_instructions(func))
    for k, i in enumerate(ins):
        if i.opname.startswith("LOAD_FAST") and i.argval == me:
            nxt = ins[k + 1] if k + 1 < len(ins) else None
            if nxt is None or nxt.opname != "LOAD_ATTR":
                return None
            if nxt.argval not in names:
                names.append(nxt.argval)
        elif i.opname in ("STORE_FAST", "DELETE_FAST") and i.argval == me:
            return None
    return tuple(names)
