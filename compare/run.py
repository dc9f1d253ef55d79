"""Run one tracker on one case, and measure it at every output time."""
from __future__ import annotations

import contextlib
import datetime as _dt
import math
import sys
import time as _time
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from trackbench.nonfinite import NonFiniteState, TrackerError, TrackerInputError
from trackbench.flows import Case, Case3D, PRESETS, PRESETS_3D, cell_fractions, get_case
from trackbench.flows.case import check_resolution
from trackbench.trackers import Tracker, get_tracker
from trackbench.trackers.registry import origin

from trackbench import budget

from . import metrics
from trackbench.io import netcdf_attrs
from .record import RunRecord
from trackbench.flows.case import ADAPTIVE_SPEED_SAMPLES, SPEED_SAMPLES, TIME_STEPS
from trackbench.flows.sampler import declaration
from trackbench.trackers.timestep import AdaptiveSteps
from trackbench.provenance import provenance

if TYPE_CHECKING:  # xarray (and pandas) cost 0.3-0.5 s to import; `trackbench run` writes without them
    import xarray as xr

#: Steps between checks for non-finite state (a check costs one reduction of the state).
CHECK_EVERY = 8


def find_case(name: str):
    """A preset by name: the 2D presets (:data:`flows.PRESETS`), then the 3D ones (:data:`flows.PRESETS_3D`)."""
    if name not in PRESETS and name in PRESETS_3D:
        return PRESETS_3D[name]
    try:
        return get_case(name)
    except KeyError as exc:
        raise KeyError(f"{exc.args[0][:-1]}; 3D: {', '.join(sorted(PRESETS_3D))})") from None


def _resolve(tracker, case):
    cls = get_tracker(tracker) if isinstance(tracker, str) else tracker
    if not (isinstance(cls, type) and issubclass(cls, Tracker)):
        raise TypeError(f"tracker must be a registered name or a Tracker subclass, got {tracker!r}")
    case = find_case(case) if isinstance(case, str) else case
    if not isinstance(case, (Case, Case3D)):
        raise TypeError(f"case must be a preset name, a flows.Case or a flows.Case3D, got {case!r}")
    cls.check_dims(case_dims(case))          # before any work: a 2D-only tracker on a 3D case is refused here
    return cls, case


def case_dims(case) -> int:
    """Space dimensions of a case (a 2D :class:`~trackbench.flows.Case` says nothing: 2)."""
    return int(getattr(case, "dims", 2))



def _cells(grid) -> int:
    """Cells of a 2D or 3D grid."""
    return int(np.prod(grid.shape))


@contextlib.contextmanager
def _blame(cls, method, step=None, t=None):
    """Turn an exception raised inside the tracker's ``method`` into a :class:`TrackerError` that names
    the tracker, its package and the method (the original chained as the cause)."""
    try:
        yield
    except (NonFiniteState, TrackerError):
        raise
    except Exception as exc:
        raise _tracker_error(cls, method, exc, step, t, bad_input=method == "__init__") from exc


#: The tracker contract's methods, as a traceback names them.
_CONTRACT = ("__init__", "initialize", "advance", "volume_fraction", "state", "interface", "diagnostics", "polygon",
             "warm_up", "check_time_step", "courant_rate", "courant_region")


def _innermost_method(cls, exc):
    """The innermost contract method of a ``cls`` instance (or of ``cls``) in ``exc``'s traceback, or None."""
    found, tb = None, exc.__traceback__
    while tb is not None:
        frame = tb.tb_frame
        owner = frame.f_locals.get("self", frame.f_locals.get("cls"))
        if frame.f_code.co_name in _CONTRACT and (isinstance(owner, cls) or owner is cls):
            found = frame.f_code.co_name
        tb = tb.tb_next
    return found


def _tracker_error(cls, method, exc, step=None, t=None, bad_input=False):
    at = "" if step is None else " after initialize()" if step == 0 else f" at step {step} (t = {t:.6g})"
    inner = _innermost_method(cls, exc)
    where = f"{inner}() (during {method}())" if inner and inner != method else f"{method}()"
    msg = str(exc.args[0]) if len(exc.args) == 1 else str(exc)
    kind = TrackerInputError if bad_input and isinstance(exc, ValueError) else TrackerError
    return kind(f"tracker {cls.name!r} (from package {origin(cls)}) raised {type(exc).__name__}"
                + (f": {msg}" if msg else "") + f" in {where}{at}")


def _fractions(cls, case, trk, grid, step, t):
    """The tracker's volume fractions as a float array, checked: the grid's shape and finite."""
    with _blame(cls, "volume_fraction", step, t):
        c = np.array(trk.volume_fraction(), dtype=float)
    if c.shape != grid.shape:
        raise TrackerError(f"tracker {cls.name!r} (from package {origin(cls)}): volume_fraction() returned an array "
                           f"of shape {c.shape}; the grid is (ny, nx) = {grid.shape}")
    bad = int(c.size - np.count_nonzero(np.isfinite(c)))
    if bad:
        when = "after initialize()" if step == 0 else f"at step {step} (t = {t:.6g})"
        raise NonFiniteState(f"{cls.name} on {case.name}: volume_fraction() has {bad} non-finite values of {c.size} "
                             f"{when}" + ("" if step == 0 else ", while its state() is finite"), step, t)
    return c


def diagnostic_units(cls, name) -> str:
    """The units of the tracker diagnostic ``name``: the tracker's ``diagnostic_units`` entry if it
    declares one, else from the name: ``*_s`` seconds, a ``*volume*`` an area (m2: a 2D volume per
    unit depth), anything else a count or a ratio ("1")."""
    declared = getattr(cls, "diagnostic_units", None) or {}
    if name in declared:
        return str(declared[name])
    if name.endswith("_s"):
        return "s"
    return "m2" if "volume" in name else "1"


def _finite(state) -> bool:
    return math.isfinite(float(np.add.reduce(np.asarray(state, dtype=float), axis=None)))


def _pack_polylines(lines) -> np.ndarray:
    """Polylines joined into one (m, 2) array with NaN rows between them."""
    parts = []
    for line in lines:
        line = np.asarray(line, dtype=float).reshape(-1, 2)
        if len(line):
            parts += [line, np.full((1, 2), np.nan)]
    return np.concatenate(parts[:-1]) if parts else np.zeros((0, 2))


def _warmup(cls, case, params):
    """Run the tracker's warm-up hook (:meth:`Tracker.warm_up`); return the seconds it took."""
    t0 = _time.perf_counter()
    cls.warm_up(case, params)
    return _time.perf_counter() - t0


def resolve_time_step(case: Case, dt: float | None = None, time_step: str | None = None) -> str:
    """``"fixed"`` or ``"adaptive"``: ``time_step`` if given, fixed when ``dt`` is, else the case's default
    (:attr:`flows.Case.time_step`). An adaptive run is sized by a Courant number, so it refuses ``dt``."""
    if time_step is None:
        return "fixed" if dt is not None else getattr(case, "time_step", "fixed")
    if time_step not in TIME_STEPS:
        raise ValueError(f"time_step must be one of {', '.join(TIME_STEPS)}, got {time_step!r}")
    if time_step == "adaptive" and dt is not None:
        raise ValueError("adaptive time steps are sized by a Courant number: give cfl, not dt")
    return time_step


def plan(tracker: str | type[Tracker], case: str | Case, *, n: int | None = None, dt: float | None = None,
         cfl: float | None = None, params: dict[str, Any] | None = None, max_steps: int | None = None,
         time_step: str | None = None) -> dict:
    """Check a run before anything is allocated or stepped; return its grid, schedule and Courant numbers.

    Refuses (see :mod:`trackbench.budget`) a run that needs more memory than is
    available or more cell-steps than the budget (unless ``max_steps`` allows
    them), a field whose declared time dependence is false, and a requested time
    step beyond the tracker's ``cfl_limit``. Returns ``{"n", "grid", "schedule",
    "steps", "courant", "courant_vector", "dt", "requested_courant", "time_step"}``: ``dt`` is
    the requested nominal step; a step longer than the interval between two
    outputs is cut to it, so ``courant`` (of the steps taken, per face component)
    can be smaller than ``requested_courant``. With ``time_step="adaptive"`` the
    schedule and ``steps`` are the fixed run's (an upper bound of the adaptive
    steps, which the budget is checked against) and ``requested_courant`` is the
    target of every step.
    """
    cls, case = _resolve(tracker, case)
    mode = resolve_time_step(case, dt, time_step)
    # An adaptive run's steps do not come from the run's peak speed: for a field evaluated afresh at every
    # time (whose peak costs a whole-grid evaluation per sampled time) a coarser sampling sizes the work.
    cheap = mode == "adaptive" and declaration(case.flow) in ("undeclared", "evaluated")
    samples = ADAPTIVE_SPEED_SAMPLES if cheap else SPEED_SAMPLES
    n = check_resolution(case.n if n is None else n)
    case.check_resolves(n)
    grid = case.grid(n)
    params = cls.resolve_params(dict(params or {}))
    budget.check_memory(cls, grid, params, case.shape)  # first: the Courant number itself needs grid arrays
    # A field whose declared time dependence (steady, field_key, separable) is false would be cached wrongly.
    case.flow.check_declarations(case.domain, case.t_end)
    # The work from the nominal step, before a schedule of that many steps is built.
    budget.check_work(case.t_end / case.resolve_dt(n, dt, cfl, samples), _cells(grid), max_steps)
    schedule = case.schedule(n, dt, cfl, samples)
    steps = sum(s.steps for s in schedule)
    budget.check_work(steps, _cells(grid), max_steps)
    courant = case.courant(n, dt, cfl, samples)
    nominal = case.resolve_dt(n, dt, cfl, samples)
    requested = case.peak_rates(n, samples)[0] * nominal
    cls.check_time_step_of(params, max(courant, requested))
    return {"n": n, "grid": grid, "schedule": schedule, "steps": steps, "courant": courant,
            "courant_vector": case.courant_vector(n, dt, cfl, samples), "dt": nominal, "requested_courant": requested,
            "time_step": mode}


def run_case(tracker: str | type[Tracker], case: str | Case, *, n: int | None = None, dt: float | None = None,
             cfl: float | None = None, progress: bool = False, warmup: bool = True,
             params: dict[str, Any] | None = None, max_steps: int | None = None, time_step: str | None = None,
             **legacy_params: Any) -> xr.Dataset:
    """Run ``tracker`` on ``case`` and measure it at t = 0 and every output time.

    Parameters
    ----------
    tracker : str or Tracker subclass
    case : str or trackbench.flows.Case
    n : int, optional
        Cells per edge (default: the case's).
    dt, cfl : float, optional
        Nominal time step, or Courant number per face component ``max |u_f| dt / h``
        over the run (:meth:`flows.Case.resolve_dt`; default: the case's).
    progress : bool
        Show a tqdm progress bar on stderr.
    warmup : bool
        First call the tracker's :meth:`~trackbench.trackers.Tracker.warm_up` hook (by
        default two steps on a 16^2 grid) so that numba compiles (or loads its cache)
        outside the timed run; its time is ``compile_s``.
    params : dict, optional
        The tracker's parameters; unknown ones are rejected. They never clash with the
        run options above, whatever their names.
    **legacy_params
        Deprecated: tracker parameters passed as keywords. They are merged into
        ``params`` with a ``DeprecationWarning``.
    max_steps : int, optional
        Allow up to this many time steps; by default a run over
        :data:`trackbench.budget.CELL_STEP_BUDGET` cell-steps is refused.
    time_step : {"fixed", "adaptive"}, optional
        Fixed steps (equal steps between stops, from the run's peak speed: the given ``dt``, or
        ``cfl`` over the run's sampled times) or adaptive ones (each step sized from the field's
        current Courant number at the tracker's :attr:`~trackbench.trackers.Tracker.stage_times`,
        target ``cfl`` or the case's; :mod:`trackbench.trackers.timestep`). Default: fixed when
        ``dt`` is given, else the case's :attr:`~trackbench.flows.Case.time_step`. Either way
        no step crosses an output time or a breakpoint of the field, and the last lands on it.

    Returns
    -------
    xarray.Dataset
        ``volume_fraction(time, y, x)``, ``l1_error(time)`` (Rudman's normalised
        L1; NaN where no exact shape is known), ``l1_error_abs(time)``,
        ``volume_error(time)``, boundedness and diagnostics, and attributes with
        the configuration (``courant``: per face component, the definition used;
        ``courant_vector``: ``max |u| dt / min(dx, dy)``), ``runtime_s`` (advance calls only), ``compile_s`` and
        provenance.

    Raises
    ------
    trackbench.budget.BudgetExceeded
        Before any allocation, when the run needs more memory than is available or
        more work than the budget (see :mod:`trackbench.budget`).
    trackers.UnstableTimeStep
        When the requested time step is beyond the tracker's ``cfl_limit``.
    NonFiniteState
        When the state goes non-finite; ``.dataset`` holds what was measured before.
    """
    try:
        return run_record(tracker, case, n=n, dt=dt, cfl=cfl, progress=progress, warmup=warmup, params=params,
                          max_steps=max_steps, time_step=time_step, _legacy=legacy_params).to_xarray()
    except NonFiniteState as exc:
        if isinstance(exc.dataset, RunRecord):
            exc.dataset = exc.dataset.to_xarray()
        raise


def run_record(tracker: str | type[Tracker], case: str | Case, *, n: int | None = None, dt: float | None = None,
               cfl: float | None = None, progress: bool = False, warmup: bool = True,
               params: dict[str, Any] | None = None, max_steps: int | None = None, time_step: str | None = None,
               _legacy: dict[str, Any] | None = None) -> RunRecord:
    """:func:`run_case`, returning the plain :class:`~trackbench.compare.record.RunRecord` (no xarray import).

    On :class:`NonFiniteState` the exception's ``.dataset`` is the record measured so far.
    """
    legacy_params = _legacy or {}
    cls, case = _resolve(tracker, case)
    params = dict(params or {})
    if legacy_params:
        warnings.warn(f"run_case(..., {', '.join(sorted(legacy_params))}=...): pass tracker parameters as "
                      f"params={{...}}; keyword tracker parameters are deprecated", DeprecationWarning, stacklevel=3)
        both = sorted(set(legacy_params) & set(params))
        if both:
            raise TypeError(f"tracker parameter(s) {', '.join(both)} given both as keywords and in params")
        params.update(legacy_params)
    p = plan(cls, case, n=n, dt=dt, cfl=cfl, params=params, max_steps=max_steps, time_step=time_step)
    n, grid, schedule = p["n"], p["grid"], p["schedule"]
    courant = (p["courant"], p["courant_vector"], p["requested_courant"])
    adaptive = p["time_step"] == "adaptive"
    with _blame(cls, "__init__"):
        trk = cls(grid, **params)
    trk.check_time_step(max(courant[0], p["requested_courant"]))  # an instance may lower its limit (its options)

    with _blame(cls, "warm_up"):
        compile_s = _warmup(cls, case, trk.params) if warmup else 0.0

    t0 = _time.perf_counter()
    with _blame(cls, "initialize"):
        trk.initialize(case.shape)
    init_s = _time.perf_counter() - t0

    three = case_dims(case) == 3

    def exact_fractions(shape):
        return shape.cell_fractions(grid) if three else cell_fractions(shape.polygon(), grid)

    exact0 = exact_fractions(case.shape)
    c_start = _fractions(cls, case, trk, grid, 0, 0.0)
    if not c_start.sum() > 0:
        raise ValueError(f"n = {n} cannot resolve the shape of case {case.name!r} for tracker {cls.name!r}: its "
                         f"initial volume fractions hold no volume (the body is {case.cells_across(n):.2g} cells "
                         "across); use a finer grid")
    records = []

    def measure(t, step):
        c = _fractions(cls, case, trk, grid, step, t)
        exact_shape = case.exact_shape(t)
        with _blame(cls, "diagnostics", step, t):
            diag = dict(trk.diagnostics())
        iface = np.zeros((0, 2))
        if not three:      # polylines and polygons are 2D; a 3D run records the mid-plane slice instead
            with _blame(cls, "interface", step, t):
                iface = _pack_polylines(trk.interface())
        rec = {"time": t, "step": step, "c": c, "diag": diag, "interface": iface}
        if exact_shape is not None:
            ce = exact0 if t == 0.0 else exact_fractions(exact_shape)
            rec["l1"] = metrics.l1_error(c, ce, exact0)
            # sum |C - C_exact| dx dy (dz): an area in 2D, a volume in 3D
            rec["l1_abs"] = metrics.l1_error_abs(c, ce, grid.dx, grid.dy * grid.dz if three else grid.dy)
            poly = None
            if not three:
                with _blame(cls, "polygon", step, t):
                    poly = trk.polygon()
            rec["sym"] = metrics.symmetric_difference_area(poly, exact_shape.polygon()) if poly is not None else np.nan
        else:
            rec["l1"] = rec["l1_abs"] = rec["sym"] = np.nan
        rec["volume_error"] = metrics.volume_error(c, c_start)
        rec["bounds"] = metrics.boundedness(c, grid.cell_volume if three else grid.cell_area)
        records.append(rec)

    measure(0.0, 0)
    total = sum(s.steps for s in schedule)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, desc=f"{cls.name} {case.name} n={n}", unit="step", file=sys.stderr,
                   mininterval=0.5, leave=False)
    step = 0
    runtime = 0.0
    output_times = set(case.times)
    t = 0.0
    stepper = AdaptiveSteps(trk, case.flow, p["requested_courant"], first=p["dt"]) if adaptive else None
    calling = "courant_rate"  # the tracker method being called in the loop (for the message if it raises)
    try:
        for stop, steps in _intervals(case, schedule, stepper):
            tick = _time.perf_counter()
            for t, h in steps:
                calling = "advance"
                trk.advance(case.flow, t, h)
                step += 1
                calling = "state"
                if step % CHECK_EVERY == 0 and not _finite(trk.state()):
                    runtime += _time.perf_counter() - tick
                    raise NonFiniteState(
                        f"{cls.name} on {case.name}: non-finite state at step {step} (t = {t + h:.6g}); "
                        f"it was finite at step {step - CHECK_EVERY}", step, t + h)
                calling = "courant_rate"
                if bar is not None and step % 64 == 0:
                    bar.update(64)
            runtime += _time.perf_counter() - tick
            if not _finite(trk.state()):
                raise NonFiniteState(f"{cls.name} on {case.name}: non-finite state by step {step} (t = {stop:.6g})",
                                     step, stop)
            calling = None
            if stop in output_times:
                measure(stop, step)
            calling = "courant_rate"
    except NonFiniteState as exc:
        exc.dataset = _record(records, grid, cls, case, trk, _history(schedule, stepper), courant, step, runtime,
                              compile_s, init_s)
        exc.dataset.attrs["failure"] = str(exc)
        raise
    except Exception as exc:
        if calling is None or isinstance(exc, TrackerError):
            raise
        raise _tracker_error(cls, calling, exc, step + (calling == "advance"), t) from exc
    finally:
        if bar is not None:
            bar.close()
    return _record(records, grid, cls, case, trk, _history(schedule, stepper), courant, step, runtime, compile_s,
                   init_s)


def _intervals(case, schedule, stepper):
    """``(stop, steps)`` for each interval between stops, ``steps`` yielding each step's ``(t, dt)``: the fixed
    schedule's equal steps, or those of ``stepper`` (:class:`~trackbench.trackers.timestep.AdaptiveSteps`),
    the last of which lands on the stop."""
    def fixed(seg):
        h = seg.dt
        for k in range(seg.steps):
            yield seg.t0 + k * h, h

    if stepper is None:
        return [(seg.t1, fixed(seg)) for seg in schedule]

    def adaptive(t0, stop):
        t = t0
        while t != stop:
            dt, t_next = stepper.step(t, stop)
            yield t, dt
            t = t_next

    stops = case.stops()
    return [(stop, adaptive(t0, stop)) for t0, stop in zip([0.0, *stops[:-1]], stops)]


def _history(schedule, stepper):
    """The step history: ``time_step``, ``steps``, ``dt_min``, ``dt_median``, ``dt_max`` (s) and, for
    adaptive steps, the largest Courant number a step was accepted at."""
    if stepper is not None:
        return {"time_step": "adaptive", **stepper.history()}
    dts = np.repeat([s.dt for s in schedule], [s.steps for s in schedule])
    return {"time_step": "fixed", "steps": int(len(dts)), "dt_min": float(dts.min()),
            "dt_median": float(np.median(dts)), "dt_max": float(dts.max()), "courant": None}


def _record(records, grid, cls, case, trk, history, courant, steps, runtime, compile_s, init_s):
    times = np.array([r["time"] for r in records])
    nvert = max([len(r["interface"]) for r in records] + [1])
    iface = np.full((len(records), nvert, 2), np.nan)
    for k, r in enumerate(records):
        iface[k, : len(r["interface"])] = r["interface"]
    three = case_dims(case) == 3
    space = ("z", "y", "x") if three else ("y", "x")
    volume_units = "m3" if three else "m2"
    data = {
        "volume_fraction": (("time",) + space, np.stack([r["c"] for r in records]),
                            {"units": "1", "long_name": "volume fraction of the tracked body in each cell"}),
        "l1_error": ("time", np.array([r["l1"] for r in records]),
                     {"units": "1", "long_name": "Rudman normalised L1 shape error sum|C - C_exact| / sum C_exact(t=0)",
                      "comment": "NaN where no exact shape is known at that time. At t = 0 it is the tracker's "
                                 "own initialisation error: for the marked particles the chord error of the "
                                 "marker polygon (straight segments between boundary markers one spacing apart)"}),
        "l1_error_abs": ("time", np.array([r["l1_abs"] for r in records]),
                         {"units": volume_units,
                          "long_name": "absolute L1 shape error sum|C - C_exact| dx dy dz (the 3D form of Rider & "
                                       "Kothe's; Xie & Xiao 2017, Table 12)" if three else
                                       "absolute L1 shape error sum|C - C_exact| dx dy (Rider & Kothe)"}),
        "volume_error": ("time", np.array([r["volume_error"] for r in records]),
                         {"units": "1", "long_name": "relative volume change (sum C - sum C(t=0)) / sum C(t=0)"}),
        "fraction_min": ("time", np.array([r["bounds"]["min"] for r in records]),
                         {"units": "1", "long_name": "smallest volume fraction"}),
        "fraction_max": ("time", np.array([r["bounds"]["max"] for r in records]),
                         {"units": "1", "long_name": "largest volume fraction"}),
        "step": ("time", np.array([r["step"] for r in records], dtype=np.int64),
                 {"units": "1", "long_name": "time steps taken"}),
    }
    if three:
        k = grid.nz // 2
        mid = {"units": "1", "long_name": f"volume fraction on the mid-plane z = {grid.z[k]:.6g} (cell layer {k}): "
                                          "a slice of volume_fraction for quick looks"}
        data["volume_fraction_mid_z"] = (("time", "y", "x"), np.stack([r["c"][k] for r in records]), mid)
    else:
        data.update({
            "interface_error_area": ("time", np.array([r["sym"] for r in records]),
                                     {"units": "m2", "long_name": "area of the symmetric difference of the tracker's "
                                      "interface polygon and the exact shape (NaN: no polygon or no exact shape)"}),
            "interface_x": (("time", "vertex"), iface[:, :, 0],
                            {"units": "m", "long_name": "interface polylines, x (NaN separates polylines)"}),
            "interface_y": (("time", "vertex"), iface[:, :, 1],
                            {"units": "m", "long_name": "interface polylines, y (NaN separates polylines)"}),
        })
    keys = sorted({k for r in records for k in r["diag"]})
    for k in keys:
        vals = np.array([float(r["diag"].get(k, np.nan)) for r in records])
        units = diagnostic_units(cls, k)
        data[f"diagnostic_{k}"] = ("time", vals, {"units": "m3" if three and units == "m2" else units,
                                                  "long_name": f"tracker diagnostic {k!r}"})
    coords = {
        "time": ("time", times, {"units": "s", "long_name": "time", "standard_name": "time"}),
        "x": ("x", grid.x, {"units": "m", "long_name": "cell-centre x"}),
        "y": ("y", grid.y, {"units": "m", "long_name": "cell-centre y"}),
    }
    if three:
        coords["z"] = ("z", grid.z, {"units": "m", "long_name": "cell-centre z"})
        for name in ("x", "y", "z"):
            coords[name][2]["axis"] = name.upper()
    attrs = {
        "title": f"trackbench: {cls.name} on {case.name}",
        "Conventions": "CF-1.8",
        "tracker": cls.name,
        "tracker_family": cls.family,
        "case": case.name,
        "case_description": case.description,
        "flow": repr(case.flow),
        "shape": repr(case.shape),
        "n": grid.nx,
        "dx": grid.dx,
        "time_step": history["time_step"],
        "time_step_comment": ("fixed: equal steps between stops, sized from the run's peak speed"
                              if history["time_step"] == "fixed" else
                              "adaptive: each step sized from the field's Courant number at the times the tracker "
                              "samples it, at most the target courant_target"),
        "dt": history["dt_max"],
        "dt_min": history["dt_min"],
        "dt_median": history["dt_median"],
        "dt_max": history["dt_max"],
        "dt_units": "s",
        "courant": courant[0] if history["courant"] is None else history["courant"],
        "courant_target": courant[0] if history["courant"] is None else courant[2],
        "courant_definition": "per face component: max over faces and the run's sampled times of |u_f| dt / h, "
                              "u_f the face-normal velocity, h the cell size along it",
        # adaptive: the accepted Courant number times the planned ratio of the vector rate to the face rate
        "courant_vector": (courant[1] if history["courant"] is None else
                           history["courant"] * courant[1] / courant[0] if courant[0] > 0 else float("nan")),
        "steps": int(steps),
        "runtime_s": float(runtime),
        "compile_s": float(compile_s),
        "init_s": float(init_s),
        "cell_steps_per_s": float(_cells(grid) * steps / runtime) if runtime > 0 else float("nan"),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "tracker_params": ", ".join(f"{k}={v}" for k, v in sorted(trk.params.items())),
    }
    if three:
        attrs.update({"dims": 3, "dy": grid.dy, "dz": grid.dz})
    for k, v in trk.params.items():
        attrs[f"param_{k}"] = v
    attrs.update(provenance())
    # Plain ``ds.to_netcdf(path)`` must work: bools as 0/1, no None.
    return RunRecord(data, coords, netcdf_attrs(attrs))
