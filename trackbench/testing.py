"""Conformance checks of the tracker contract (:mod:`trackbench.trackers.base`).

A plugin calls them from its own test suite::

    from trackbench.testing import check_tracker
    from mypkg.tracker import MyTracker

    def test_contract():
        check_tracker(MyTracker)

or parametrises over the individual checks, so that each failure is reported on its own::

    import pytest
    from trackbench.testing import CHECKS

    @pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__)
    def test_contract(check):
        check(MyTracker, case=None, n=32)   # None: the first preset; or a name, or a Case

trackbench's own registry suite (``tests/test_registry_suite.py``) runs the same functions on
every registered tracker, built in or plugin. Each check raises ``AssertionError`` with a
message that names the tracker, the case and what was expected. What they check:

``check_declaration``
    ``name``, ``family`` and ``description`` are strings (``family`` free-form, non-empty);
    ``volume_rtol`` is finite and >= 0; ``cfl_limit`` > 0; every entry of ``parameters`` is a
    :class:`~trackbench.trackers.Parameter` whose default survives its own ``coerce``.
``check_unknown_parameter_rejected``
    ``cls(grid, no_such_parameter=1)`` raises ``ValueError`` naming the parameter.
``check_initialize``
    After ``initialize``: ``volume_fraction()`` is a floating array of shape ``(ny, nx)``,
    finite, in [0, 1] (to 1e-9), within ``INIT_L1`` (Rudman's normalised L1) of the exact cell
    fractions; ``state()`` is finite; ``interface()`` is a list of (m, 2) arrays.
``check_advance``
    Two steps at the case's time step keep all of the above (except the L1 bound).
``check_run``
    :func:`~trackbench.compare.run_case` over the whole case: fractions stay finite and in
    [0, 1]; the relative volume change stays within the declared ``volume_rtol`` (volume a
    tracker reports as ``outflow_volume`` through the grid's edges is not counted as an
    error); the t = 0 L1 error is finite; ``tracker`` and ``tracker_family`` attributes match.
``check_netcdf_round_trip``
    The run's dataset written with :func:`trackbench.io.write_netcdf` and read back
    has the same variables and values (NaN where NaN) and the same attributes.
``check_cfl_limit``
    Where ``cfl_limit`` is finite: a Courant number 1 % beyond it is refused with
    :class:`~trackbench.trackers.UnstableTimeStep` (by ``check_time_step`` and by ``run_case``
    before any work), accepted with ``allow_unstable=True``, and the limit itself is accepted.
``check_polygon``
    :meth:`~trackbench.trackers.Tracker.polygon` is ``None`` or a shapely geometry whose area
    agrees with ``sum(C) dx dy`` to ``POLYGON_RTOL``, after initialisation and after two steps.
``check_warm_up``
    :meth:`~trackbench.trackers.Tracker.warm_up` runs on the case with the resolved parameters.
``check_accuracy``
    An accuracy floor: on a rigid rotation (:func:`accuracy_case`: a disk turned by 45 degrees, a
    short run), the tracker's final normalised L1 error is below ``ACCURACY_FRACTION`` times that of
    a frozen field (the initial fractions against the moved body). A tracker whose ``advance()``
    does nothing, or moves the body the wrong way, fails. (The ``case`` argument is not used: the
    floor needs a body that has moved far from where it started.)

A case is a preset name or a :class:`trackbench.flows.Case`; :func:`check_tracker` uses every
preset by default, a single check the first preset in sorted order.
"""
from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

__all__ = ["CHECKS", "INIT_L1", "POLYGON_RTOL", "ACCURACY_FRACTION", "check_tracker", "check_declaration",
           "check_unknown_parameter_rejected", "check_initialize", "check_advance", "check_run",
           "check_netcdf_round_trip", "check_cfl_limit", "check_polygon", "check_warm_up", "check_accuracy",
           "accuracy_case"]

#: Largest normalised L1 error of the initial fractions against the exact ones.
INIT_L1 = 0.05
#: Relative agreement of ``polygon().area`` with ``sum(C) dx dy``.
POLYGON_RTOL = 1e-3
#: Default cells per edge of the conformance runs.
N_DEFAULT = 32
#: Bound slack on [0, 1].
BOUNDS_TOL = 1e-9
#: The accuracy floor: a tracker's error on :func:`accuracy_case` must stay below this fraction of a
#: frozen field's (1.5 at n = 32). The built-ins reach 0.004-0.03 of it at n = 32.
ACCURACY_FRACTION = 0.5

_runs: dict = {}


def _case(case):
    from trackbench.flows import PRESETS, Case, get_case

    if case is None:  # no name is hard-coded: presets may be renamed
        case = sorted(PRESETS)[0]
    case = get_case(case) if isinstance(case, str) else case
    if not isinstance(case, Case):
        raise TypeError(f"case must be a preset name or a trackbench.flows.Case, got {case!r}")
    return case


def _label(cls, case=None) -> str:
    name = getattr(cls, "name", "") or getattr(cls, "__name__", repr(cls))
    return f"tracker {name!r}" + (f" on {case.name!r}" if case is not None else "")


def _check_fractions(c, grid, where: str) -> None:
    assert isinstance(c, np.ndarray), f"{where}: volume_fraction() returned {type(c).__name__}, not an ndarray"
    assert c.shape == grid.shape, f"{where}: volume_fraction() has shape {c.shape}, expected (ny, nx) = {grid.shape}"
    assert np.issubdtype(c.dtype, np.floating), f"{where}: volume_fraction() has dtype {c.dtype}, expected floating"
    assert np.isfinite(c).all(), f"{where}: volume_fraction() has {int((~np.isfinite(c)).sum())} non-finite values"
    lo, hi = float(c.min()), float(c.max())
    assert lo >= -BOUNDS_TOL and hi <= 1 + BOUNDS_TOL, f"{where}: volume fractions outside [0, 1]: min {lo}, max {hi}"


def _check_outputs(trk, where: str) -> None:
    _check_fractions(trk.volume_fraction(), trk.grid, where)
    state = np.asarray(trk.state(), dtype=float)
    assert np.isfinite(state).all(), f"{where}: state() is not finite"
    lines = trk.interface()
    assert isinstance(lines, list), f"{where}: interface() returned {type(lines).__name__}, expected a list"
    for line in lines:
        arr = np.asarray(line)
        assert arr.ndim == 2 and arr.shape[1] == 2, f"{where}: interface() polyline of shape {arr.shape}, not (m, 2)"
    diag = trk.diagnostics()
    assert isinstance(diag, dict), f"{where}: diagnostics() returned {type(diag).__name__}, expected a dict"


def _initialised(cls, case, n, params):
    """``(case, tracker, t0, dt)``: a tracker initialised on ``case`` at ``n`` and its first time step."""
    case = _case(case)
    trk = cls(case.grid(n), **dict(params or {}))
    trk.initialize(case.shape)
    seg = case.schedule(n)[0]
    return case, trk, seg.t0, seg.dt


def _run(cls, case, n, params):
    from trackbench.compare import run_case

    key = (cls, id(case), case.name, n, tuple(sorted((params or {}).items())))
    if key not in _runs:
        if len(_runs) > 32:
            _runs.clear()
        _runs[key] = run_case(cls, case, n=n, warmup=False, params=dict(params or {}))
    return _runs[key]


def _run_dataset(cls, case, n, params, dataset):
    """``(case, dataset, who)``: the case, its whole run (``dataset``, or the cached run) and the label."""
    case = _case(case)
    return case, (_run(cls, case, n, params) if dataset is None else dataset), f"{_label(cls, case)}, n = {n}"


def check_declaration(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """The class attributes of the contract are present and sensible (``case`` and ``n`` unused)."""
    from trackbench.trackers import Parameter, Tracker

    assert isinstance(cls, type) and issubclass(cls, Tracker), f"{cls!r} is not a Tracker subclass"
    who = _label(cls)
    assert isinstance(cls.name, str) and cls.name, f"{who}: 'name' must be a non-empty string"
    assert isinstance(cls.family, str) and cls.family.strip(), f"{who}: 'family' must be a non-empty string"
    assert isinstance(cls.description, str), f"{who}: 'description' must be a string"
    rtol = cls.volume_rtol
    assert isinstance(rtol, (int, float)) and math.isfinite(rtol) and rtol >= 0, \
        f"{who}: volume_rtol must be a finite number >= 0, got {rtol!r}"
    assert isinstance(cls.cfl_limit, (int, float)) and cls.cfl_limit > 0, \
        f"{who}: cfl_limit must be > 0 (inf if none), got {cls.cfl_limit!r}"
    for key, p in cls.all_parameters().items():
        assert isinstance(p, Parameter), f"{who}: parameter {key!r} is {type(p).__name__}, not a Parameter"
        try:
            same = p.coerce(key, p.default) == p.default
        except ValueError as exc:
            raise AssertionError(f"{who}: parameter {key!r}: its own coerce() refuses its default: {exc}") from None
        assert same, f"{who}: parameter {key!r}: default {p.default!r} does not survive its own coerce()"


def check_unknown_parameter_rejected(cls: type, case: Any = None, n: int = N_DEFAULT,
                                     params: dict | None = None) -> None:
    """An unknown parameter is refused with a ``ValueError`` that names it."""
    from trackbench.flows import Grid

    bad = "no_such_parameter_xyz"
    try:
        cls(Grid.square(8), **dict(params or {}), **{bad: 1})
    except ValueError as exc:
        assert bad in str(exc), f"{_label(cls)}: the error for an unknown parameter does not name it: {exc}"
    else:
        raise AssertionError(f"{_label(cls)}: accepted the unknown parameter {bad!r}")


def check_initialize(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """Initial fractions: shape, dtype, finite, bounded and close to the exact ones."""
    from trackbench.flows import cell_fractions

    case, trk, _, _ = _initialised(cls, case, n, params)
    grid = trk.grid
    where = f"{_label(cls, case)}, n = {n}, after initialize()"
    _check_outputs(trk, where)
    exact = cell_fractions(case.shape.polygon(), grid)
    l1 = float(np.abs(np.asarray(trk.volume_fraction(), dtype=float) - exact).sum() / exact.sum())
    assert l1 <= INIT_L1, f"{where}: initial L1 error {l1:.3e} against the exact fractions beyond {INIT_L1}"


def check_advance(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """Two steps keep the fractions well-formed and bounded."""
    case, trk, t, dt = _initialised(cls, case, n, params)
    for k in range(2):
        trk.advance(case.flow, t + k * dt, dt)
        _check_outputs(trk, f"{_label(cls, case)}, n = {n}, after advance() #{k + 1} (dt = {dt:.3g})")


def check_run(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None,
              dataset=None) -> None:
    """A whole run: bounded fractions and volume conserved to the declared ``volume_rtol``."""
    case, ds, who = _run_dataset(cls, case, n, params, dataset)
    c = ds.volume_fraction.values
    assert np.isfinite(c).all(), f"{who}: non-finite volume fractions in the run"
    lo, hi = float(c.min()), float(c.max())
    assert lo >= -BOUNDS_TOL and hi <= 1 + BOUNDS_TOL, f"{who}: fractions outside [0, 1] during the run: {lo}, {hi}"
    err = ds.volume_error.values
    if "diagnostic_outflow_volume" in ds:
        # Volume the tracker reports as having left through the open grid edges is not an error.
        v0 = float(c[0].sum()) * ds.attrs["dx"] ** 2
        err = err + ds.diagnostic_outflow_volume.values / v0
    vol = float(np.abs(err).max())
    rtol = cls.volume_rtol
    assert vol <= rtol, f"{who}: relative volume change {vol:.3e} beyond the declared volume_rtol {rtol:.1e}"
    assert np.isfinite(ds.l1_error.values[0]), f"{who}: no finite L1 error at t = 0"
    assert ds.attrs["tracker"] == cls.name and ds.attrs["tracker_family"] == cls.family, \
        f"{who}: dataset attributes tracker/tracker_family do not match the class"


def check_netcdf_round_trip(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None,
                            dataset=None) -> None:
    """The run's dataset survives ``write_netcdf`` / ``read_netcdf`` unchanged."""
    from trackbench.io import read_netcdf, write_netcdf

    case, ds, who = _run_dataset(cls, case, n, params, dataset)
    with tempfile.TemporaryDirectory(prefix="trackbench-check-") as tmp:
        path = os.path.join(tmp, "run.nc")
        try:
            write_netcdf(ds, path)
        except Exception as exc:  # an attribute netCDF cannot hold, say
            raise AssertionError(f"{who}: the run's dataset cannot be written as netCDF: {exc}") from exc
        back = read_netcdf(path)
        back.load()
        missing = set(ds.data_vars) ^ set(back.data_vars)
        assert not missing, f"{who}: variables lost or gained in the netCDF round trip: {sorted(missing)}"
        for name in ds.data_vars:
            a, b = ds[name].values, back[name].values
            assert a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), \
                f"{who}: variable {name!r} changed in the netCDF round trip"
        for key, value in ds.attrs.items():
            assert key in back.attrs, f"{who}: attribute {key!r} lost in the netCDF round trip"
            got = back.attrs[key]
            want = int(value) if isinstance(value, (bool, np.bool_)) else value
            same = (got == want) if not isinstance(want, float) else (got == want or (math.isnan(want) and
                                                                                      math.isnan(got)))
            assert same, f"{who}: attribute {key!r} changed in the netCDF round trip: {value!r} -> {got!r}"
        back.close()


def check_cfl_limit(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """A finite ``cfl_limit`` is enforced, and ``allow_unstable`` lifts it."""
    from trackbench.compare import run_case
    from trackbench.trackers import UnstableTimeStep

    case = _case(case)
    params = dict(params or {})
    trk = cls(case.grid(n), **params)
    limit = trk.cfl_limit
    if not math.isfinite(limit):
        return
    who = f"{_label(cls)} (cfl_limit {limit:g})"
    trk.check_time_step(limit)
    try:
        trk.check_time_step(1.01 * limit)
    except UnstableTimeStep:
        pass
    else:
        raise AssertionError(f"{who}: check_time_step accepted a Courant number 1% beyond the limit")
    cls(case.grid(n), **{**params, "allow_unstable": True}).check_time_step(1.01 * limit)
    if type(trk).cfl_limit == limit:  # an instance may lower its own limit; run_case then refuses it too
        try:
            run_case(cls, case, n=n, cfl=1.5 * limit, warmup=False, params=params)
        except UnstableTimeStep:
            pass
        else:
            raise AssertionError(f"{who}: run_case ran {case.name!r} at cfl = {1.5 * limit:g}")


def check_polygon(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """``polygon()`` is ``None`` or consistent with the fractions."""
    case, trk, t, dt = _initialised(cls, case, n, params)
    for k in range(3):
        if k:
            trk.advance(case.flow, t + (k - 1) * dt, dt)
        poly = trk.polygon()
        if poly is None:
            return
        who = f"{_label(cls, case)}, n = {n}, after {k} steps"
        area = getattr(poly, "area", None)
        assert isinstance(area, float), f"{who}: polygon() returned {type(poly).__name__}, not a shapely geometry"
        vol = float(np.asarray(trk.volume_fraction(), dtype=float).sum()) * trk.grid.cell_area
        assert abs(area - vol) <= POLYGON_RTOL * max(vol, area), \
            f"{who}: polygon() area {area:.6g} disagrees with sum(C) dx dy = {vol:.6g} (rtol {POLYGON_RTOL})"


def check_warm_up(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """The warm-up hook runs with the resolved parameters."""
    case = _case(case)
    cls.warm_up(case, cls.resolve_params(dict(params or {})))


def accuracy_case():
    """The case of :func:`check_accuracy`: a disk of radius 0.15 at (0.5, 0.75) turned by 45 degrees
    about the centre of the unit square (a rigid rotation, omega = pi, to t = 0.25), CFL 0.25."""
    from trackbench.flows import Case, Circle, Rotation

    return Case("accuracy-floor", Rotation(math.pi, (0.5, 0.5)), Circle((0.5, 0.75), 0.15), times=(0.25,),
                n=N_DEFAULT, cfl=0.25, description="a disk turned by 45 degrees (trackbench.testing's accuracy floor)")


def check_accuracy(cls: type, case: Any = None, n: int = N_DEFAULT, params: dict | None = None) -> None:
    """After a short rigid rotation, the error is below ``ACCURACY_FRACTION`` x a frozen field's."""
    from trackbench.flows import cell_fractions

    floor_case = accuracy_case()
    grid = floor_case.grid(n)
    ds = _run(cls, floor_case, n, params)
    exact0 = cell_fractions(floor_case.shape.polygon(), grid)
    moved = cell_fractions(floor_case.exact_shape(floor_case.t_end).polygon(), grid)
    frozen = float(np.abs(exact0 - moved).sum() / exact0.sum())
    got = float(ds.l1_error.values[-1])
    who = f"{_label(cls, floor_case)}, n = {n}"
    assert np.isfinite(got), f"{who}: no finite L1 error at t = {floor_case.t_end:g}"
    assert got < ACCURACY_FRACTION * frozen, (
        f"{who}: L1 error {got:.3g} after a 45-degree rigid rotation, not below {ACCURACY_FRACTION:g} x the "
        f"{frozen:.3g} of a frozen field (a body that never moves): does advance() move the body with the flow?")


#: Every check, in the order :func:`check_tracker` runs them. Each takes ``(cls, case, n, params)``.
CHECKS: tuple[Callable[..., None], ...] = (check_declaration, check_unknown_parameter_rejected, check_initialize,
                                           check_advance, check_polygon, check_cfl_limit, check_warm_up, check_run,
                                           check_netcdf_round_trip, check_accuracy)


def check_tracker(cls: type, *, cases: Iterable[Any] | None = None, n: int = N_DEFAULT,
                  params: dict[str, Any] | None = None, checks: Sequence[Callable[..., None]] = CHECKS) -> None:
    """Run a :class:`~trackbench.trackers.Tracker` subclass through every contract check.

    Parameters
    ----------
    cls : Tracker subclass
    cases : iterable of str or trackbench.flows.Case, optional
        Cases to run on (default: every preset).
    n : int
        Cells per edge of the runs.
    params : dict, optional
        Tracker parameters to check with (default: the defaults).
    checks : sequence of callables
        The checks (default :data:`CHECKS`).

    Raises
    ------
    AssertionError
        At the first failed check, with a message naming the tracker, case and expectation.
    """
    from trackbench.flows import PRESETS

    cases = [_case(c) for c in (sorted(PRESETS) if cases is None else cases)]
    assert cases, "check_tracker needs at least one case"
    for check in checks:
        for case in cases:
            check(cls, case, n, params)
            if check in (check_declaration, check_unknown_parameter_rejected, check_accuracy):
                break  # the same for every case
