"""Stability stress: ``trackbench stress --tracker T|all --case C [--n N] [--cycles K] [--cfl LIST] --out DIR``.

Sweeps the Courant number upward (default 0.05 to 2) and runs long: ``--cycles``
periods of the case's flow (a full revolution for a rotation, a whole
stretch-and-return for the reversing shear; default 2 so that a run finishes in
minutes; the classic test is 10). Trackers refuse a Courant number beyond their
``cfl_limit`` unless ``allow_unstable=true``, which stress passes to every
tracker that has the parameter.

For each Courant number it records, at every period: the l1 error, the volume
drift, the smallest and largest fraction (boundedness violations) and the
tracker's own ``diagnostic_*`` variables (clipped volume and the like); and
whether the run blew up, and when (the step and time of the first non-finite
state, caught from :class:`compare.run.NonFiniteState` and kept as data).

A run is *stable* when it stayed finite, kept the fractions within
``[-bound_tol, 1 + bound_tol]``, kept ``|volume drift| <= volume_tol`` (default
the largest of ``10 volume_rtol`` (the tracker's declared conservation, with a
margin for the longer run), ``1e-4``, and ten times the drift at the smallest
Courant number) and ended with an l1 error below 1 (an empty grid's) and at
most ``l1_factor`` (default 3) times the best final l1 over the tested Courant
numbers. The largest stable CFL is the top of the lowest run of stable values
(a tracker may be inaccurate at small CFL, as the level set is with many
reinitialisations per revolution; that does not hide the stable range above).

Writes ``DIR/stress__TRACKER__CASE__nN.nc`` (dims ``cfl``, ``output``) for each
tracker, and ``DIR/stability.png`` and ``DIR/stability.md`` (the table of largest
stable CFLs and why the next value failed) from every stress file in ``DIR`` for
that case and resolution.
"""
from __future__ import annotations

import glob
import math
import os
import sys

import numpy as np

from trackbench.flows import Case, VelocityField
from trackbench.flows.velocity import RigidMotion, Rotation

DEFAULT_CFLS = (0.05, 0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0)
DEFAULT_CASE = "zalesak"
DEFAULT_N = 64
DEFAULT_CYCLES = 2
BOUND_TOL = 1e-6
L1_FACTOR = 3.0
#: Volume drift below this never marks a run unstable by default: an instability of a clipped split
#: scheme shows as drift of 1e-2 and more (measured), while a stable one may drift 1e-6 over many
#: revolutions for reasons that do not grow with CFL.
VOLUME_FLOOR = 1e-4
#: An l1 error of 1 is that of an empty grid: a run at or beyond it has lost the body.
L1_MAX = 1.0


class RepeatedFlow(VelocityField):
    """A time-dependent field repeated with period ``period``: ``u(x, t) = u_base(x, t mod period)``.

    The exact solution is known at whole periods when the base flow returns the
    body to where it started after one period (Rudman's reversing vortex).
    """

    def __init__(self, base: VelocityField, period: float):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be finite and > 0, got {period!r}")
        self.base, self.period = base, float(period)
        self.time_dependent = base.time_dependent
        self.description = f"{base.description or type(base).__name__}, repeated every {period:g}"

    def _local(self, t):
        k = math.floor(t / self.period)
        r = t - k * self.period
        return 0.0 if r >= self.period else r

    def velocity(self, x, y, t=0.0):
        return self.base.velocity(x, y, self._local(t))

    def stream_function(self, x, y, t=0.0):
        return self.base.stream_function(x, y, self._local(t))

    @property
    def has_stream_function(self):
        return self.base.has_stream_function

    def field_key(self, t):
        return self.base.field_key(self._local(t))

    def breakpoints(self, t_end):
        out = []
        inner = [b for b in self.base.breakpoints(self.period) if 0 < b < self.period] + [self.period]
        for k in range(int(math.ceil(t_end / self.period)) + 1):
            out += [k * self.period + b for b in inner]
        return sorted(t for t in set(out) if 0 < t < t_end)

    def max_speed(self, grid, t=0.0):
        return self.base.max_speed(grid, self._local(t))

    def separable(self):
        sep = self.base.separable()
        if sep is None:
            return None
        steady, amplitude = sep
        return steady, lambda t: amplitude(self._local(t))

    def exact_motion(self, t):
        k = round(t / self.period)
        if abs(t - k * self.period) > 1e-9 * max(1.0, abs(t)):
            return None
        one = self.base.exact_motion(self.period)
        return RigidMotion() if (one is not None and one.is_identity) else None

    def __repr__(self):
        return f"RepeatedFlow({self.base!r}, period={self.period!r})"


def long_case(case: Case, cycles: int) -> Case:
    """``case`` run for ``cycles`` periods, with an output at each period (a case of its own class, 2D or 3D).

    A rotation's period is one revolution; a time-dependent flow's is the case's
    end time (the reversing shear returns the body there). A flow with neither
    (translation carries the body out of the domain) is refused. A 3D
    time-dependent flow is run for one period only (:class:`RepeatedFlow`
    repeats a 2D field's stream function; a 3D field has a vector potential).
    """
    import dataclasses

    cycles = int(cycles)
    if cycles < 1:
        raise ValueError(f"--cycles must be >= 1, got {cycles}")
    flow = case.flow
    three = int(getattr(case, "dims", 2)) == 3
    omega = getattr(flow, "omega", None)
    if isinstance(flow, Rotation) or (three and omega is not None and not flow.time_dependent):
        period = 2 * math.pi / abs(omega)
        new_flow = flow
    elif flow.time_dependent and (m := flow.exact_motion(case.t_end)) is not None and m.is_identity:
        period = case.t_end
        if three and cycles > 1:
            raise ValueError(f"case {case.name!r} is a 3D time-dependent flow: stress runs it for one period "
                             f"(--cycles 1), got --cycles {cycles}")
        new_flow = flow if three else RepeatedFlow(flow, period)
    else:
        raise ValueError(f"case {case.name!r} has no period after which the body returns "
                         "(stress needs a rotation or a reversing flow, e.g. zalesak, rudman-zalesak, "
                         "rudman-shear, single-vortex, leveque-deformation)")
    own_step = {"dt": None} if hasattr(case, "dt") else {}  # the long run steps by its Courant number
    return dataclasses.replace(case, name=f"{case.name}-x{cycles}", flow=new_flow, **own_step,
                               times=tuple(period * (k + 1) for k in range(cycles)), cfl=0.25,
                               description=f"{case.name} for {cycles} periods of {period:g}: {case.description}")


def check_budget(case: Case, n, cfls, cycles, trackers=(), params=None):
    """Refuse, before building the long case, a stress run over the work or memory budget.

    The memory first (the Courant numbers of the work estimate need grid arrays):
    each tracker's arrays (:func:`trackbench.budget.check_memory`, for the
    classes in ``trackers`` with ``params``) and one volume-fraction frame per
    period. The work is every CFL's run (the smallest CFL takes the most steps)
    for each tracker.
    """
    from trackbench.budget import BudgetExceeded, available_memory, check_memory, check_work
    from trackbench.flows.case import check_resolution

    n = check_resolution(n)
    case.check_resolves(n)
    one = long_case(case, 1)
    grid = one.grid(n)
    for cls in trackers:
        check_memory(cls, grid, cls.resolve_params(dict(params or {})), case.shape)
    advice = "use fewer --cycles, fewer cells, fewer trackers or larger CFL values"
    # The work from the nominal steps first: a schedule is a list with an entry per flow breakpoint.
    rough = sum(one.t_end / one.resolve_dt(n, cfl=c) for c in cfls) * float(cycles) * max(1, len(trackers))
    cells = int(np.prod(grid.shape))
    check_work(rough, cells, advice=advice)
    steps = sum(sum(s.steps for s in one.schedule(n, cfl=c)) for c in cfls) * float(cycles)
    check_work(steps * max(1, len(trackers)), cells, advice=advice)
    frames = (float(cycles) + 1) * cells * 8 * 2
    have = available_memory()
    if have is not None and frames > have:
        raise BudgetExceeded(f"--cycles {cycles} keeps {cycles + 1} frames of {grid.nx} x {grid.ny} cells, about "
                             f"{frames / 1e9:.3g} GB; {have / 1e9:.3g} GB is available")


def stress_tracker(tracker, case=DEFAULT_CASE, n=DEFAULT_N, cfls=DEFAULT_CFLS, cycles=DEFAULT_CYCLES,
                   bound_tol=BOUND_TOL, volume_tol=None, l1_factor=L1_FACTOR, log=None, **params):
    """Run ``tracker`` on the long version of ``case`` at each Courant number; return an xarray.Dataset."""
    import xarray as xr

    from trackbench.trackers import get_tracker
    from trackbench.provenance import provenance
    from .run import NonFiniteState, case_dims, diagnostic_units, find_case as get_case, run_case

    cls = get_tracker(tracker) if isinstance(tracker, str) else tracker
    base = get_case(case) if isinstance(case, str) else case
    cls.check_dims(case_dims(base))
    cfls = sorted(float(c) for c in cfls)
    if not cfls or not all(math.isfinite(c) and c > 0 for c in cfls):
        raise ValueError("CFL values must be finite and > 0")
    params = stress_params(cls, params)
    check_budget(base, n, cfls, cycles, [cls], params)
    lc = long_case(base, cycles)
    log = log or (lambda m: None)
    n_out = 1 + len(lc.times)
    times = np.array((0.0,) + lc.times)
    per_out = {k: np.full((len(cfls), n_out), np.nan)
               for k in ("l1_error", "volume_error", "fraction_min", "fraction_max")}
    diags = {}
    scalars = {k: np.full(len(cfls), np.nan) for k in ("courant", "steps", "runtime_s", "blowup_step", "blowup_time")}
    blew = np.zeros(len(cfls), dtype=np.int8)
    errors = [""] * len(cfls)
    for i, cfl in enumerate(cfls):
        ds = None
        try:
            ds = run_case(cls, lc, n=n, cfl=cfl, warmup=(i == 0), params=params)
        except NonFiniteState as exc:
            blew[i] = 1
            scalars["blowup_step"][i], scalars["blowup_time"][i] = exc.step, exc.time
            errors[i] = str(exc)
            ds = exc.dataset
        except Exception as exc:  # a failure is data, never a crash of the stress run
            errors[i] = f"{type(exc).__name__}: {exc}"
        try:
            scalars["courant"][i] = lc.courant(n, None, cfl)
        except ValueError:
            pass
        if ds is not None:
            for k, t in enumerate(ds.time.values):
                j = int(np.argmin(np.abs(times - t)))
                for v in per_out:
                    per_out[v][i, j] = float(ds[v].values[k])
                for v in ds.data_vars:
                    if str(v).startswith("diagnostic_"):
                        diags.setdefault(str(v), np.full((len(cfls), n_out), np.nan))[i, j] = float(ds[v].values[k])
            scalars["steps"][i] = float(ds.attrs.get("steps", np.nan))
            scalars["runtime_s"][i] = float(ds.attrs.get("runtime_s", np.nan))
        if blew[i]:
            state = f"BLEW UP at step {int(scalars['blowup_step'][i])} (t = {scalars['blowup_time'][i]:.4g})"
        else:
            state = f"failed: {errors[i]}" if errors[i] else "ran"
        log(f"stress: {cls.name} CFL {cfl:g}: {state}, final l1 {per_out['l1_error'][i, -1]:.3e}")

    finite_l1 = per_out["l1_error"][:, -1]
    bound_violation = np.nanmax(np.stack([np.clip(-per_out["fraction_min"], 0, None),
                                          np.clip(per_out["fraction_max"] - 1, 0, None)]), axis=(0, 2))
    volume_drift = np.nanmax(np.abs(per_out["volume_error"]), axis=1)
    completed = (blew == 0) & np.array([e == "" for e in errors]) & np.isfinite(finite_l1)
    # The l1 reference is the best final l1 over the completed runs: a tracker that is inaccurate at
    # small CFL (the level set reinitialises more often per revolution there) is not flattered by it.
    ref = float(np.min(finite_l1[completed])) if completed.any() else float("nan")
    # Default volume tolerance: the tracker's declared conservation with a margin, or ten times the
    # drift of the smallest Courant number, whichever is larger (a tracker that loses volume at every
    # CFL is judged on its change with CFL, not on its accuracy).
    if volume_tol is not None:
        vtol = float(volume_tol)
    else:
        vtol = max(10 * cls.volume_rtol, VOLUME_FLOOR, 10 * volume_drift[0] if np.isfinite(volume_drift[0]) else 0.0)
    first = per_out["l1_error"][:, 1]
    growth = finite_l1 / first
    with np.errstate(invalid="ignore"):
        stable = (completed & (bound_violation <= bound_tol) & (volume_drift <= vtol)
                  & (finite_l1 < L1_MAX) & (finite_l1 <= l1_factor * ref))
    # The top of the lowest run of stable CFLs.
    max_stable = float("nan")
    for c, s_ in zip(cfls, stable):
        if s_:
            max_stable = c
        elif np.isfinite(max_stable):
            break
    any_stable = max([c for c, s in zip(cfls, stable) if s], default=float("nan"))

    clip_vars = [v for v in diags if "clip" in v]
    clipped = (np.nansum([np.nanmax(np.abs(diags[v]), axis=1) for v in clip_vars], axis=0)
               if clip_vars else np.full(len(cfls), np.nan))
    dims = ("cfl", "output")
    meta = {"l1_error": ("1", "Rudman normalised L1 shape error sum|C - C_exact| / sum C_exact(t=0) after each "
                              "period (NaN: the run stopped before)"),
            "volume_error": ("1", "relative volume change (sum C - sum C(t=0)) / sum C(t=0) after each period"),
            "fraction_min": ("1", "smallest volume fraction after each period"),
            "fraction_max": ("1", "largest volume fraction after each period")}
    data = {v: (dims, per_out[v], {"units": meta[v][0], "long_name": meta[v][1]}) for v in per_out}
    data.update({v: (dims, a, {"units": diagnostic_units(cls, v[len("diagnostic_"):]),
                               "long_name": f"tracker diagnostic {v[len('diagnostic_'):]!r}"})
                 for v, a in diags.items()})
    data.update({
        "courant": ("cfl", scalars["courant"],
                    {"units": "1", "long_name": "realised Courant number per face component, max over faces of "
                                                "|u_f| dt / h"}),
        "steps": ("cfl", scalars["steps"], {"units": "1", "long_name": "time steps taken"}),
        "runtime_s": ("cfl", scalars["runtime_s"], {"units": "s", "long_name": "time in advance calls"}),
        "blew_up": ("cfl", blew, {"units": "1", "long_name": "1: the state went non-finite"}),
        "blowup_step": ("cfl", scalars["blowup_step"],
                        {"units": "1", "long_name": "step at which a non-finite state was found"}),
        "blowup_time": ("cfl", scalars["blowup_time"],
                        {"units": "s", "long_name": "time at which a non-finite state was found"}),
        "error": ("cfl", np.array(errors, dtype=object).astype(str),
                  {"long_name": "failure message ('' when it ran)"}),
        "boundedness_violation": ("cfl", bound_violation,
                                  {"units": "1", "long_name": "max over outputs of max(-min C, max C - 1, 0)"}),
        "volume_drift": ("cfl", volume_drift, {"units": "1", "long_name": "max over outputs of |volume_error|"}),
        "clipped_volume": ("cfl", clipped, {"units": "m2",
                                            "long_name": "sum over the tracker's diagnostic_*clip* variables of "
                                            "their largest magnitude (NaN: the tracker reports none)",
                                            "comment": ", ".join(clip_vars)}),
        "l1_growth": ("cfl", growth, {"units": "1", "long_name": "l1 at the last period / l1 after the first"}),
        "stable": ("cfl", stable.astype(np.int8),
                   {"units": "1", "long_name": "1: finite, bounded, volume kept, l1 not grown"}),
    })
    coords = {"cfl": ("cfl", np.array(cfls), {"units": "1", "long_name": "requested Courant number per face "
                                                                          "component, max over faces of |u_f| dt / h"}),
              "output": ("output", np.arange(n_out), {"units": "1", "long_name": "0: t = 0; k: after k periods"}),
              "time": ("output", times, {"units": "s", "long_name": "time of each output"})}
    body_ratio = _body_speed_ratio(lc, lc.grid(n))
    attrs = {"title": f"trackbench stress: {cls.name} on {lc.name}",
             "body_speed_ratio": body_ratio, "tracker": cls.name, "tracker_family": cls.family,
             "case": base.name, "long_case": lc.name, "n": int(n), "cycles": int(cycles),
             "cfl_limit": cls.cfl_limit if math.isfinite(cls.cfl_limit) else "none",
             "max_stable_cfl": max_stable, "largest_stable_cfl": any_stable,
             "criterion": f"finite; bounds within {bound_tol:g}; |volume drift| <= {vtol:g}; "
                          f"final l1 < {L1_MAX:g} and <= {l1_factor:g} x the best final l1 ({ref:.4g})",
             "l1_reference": ref,
             "tracker_params": ", ".join(f"{k}={v}" for k, v in sorted(params.items()))}
    attrs.update(provenance())
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _body_speed_ratio(lc, grid) -> float:
    """The fastest speed on the body's boundary over the fastest on the grid at t = 0; NaN for a shape
    without boundary markers (the 3D bodies)."""
    if not hasattr(lc.shape, "boundary_markers"):
        return float("nan")
    pts = np.asarray(lc.shape.boundary_markers(grid.dx))
    u, v = lc.flow.velocity(pts[:, 0], pts[:, 1], 0.0)
    return float(np.max(np.hypot(np.broadcast_to(u, len(pts)), np.broadcast_to(v, len(pts))))
                 / lc.max_speed(grid))


def stress_params(cls, params) -> dict:
    """``params`` resolved for ``cls`` (a one-line ValueError naming the tracker for a key it does not
    declare), with ``allow_unstable=True`` where the tracker has that parameter."""
    params = dict(params or {})
    if "allow_unstable" in cls.all_parameters():
        params.setdefault("allow_unstable", True)
    try:
        cls.resolve_params(params)
    except ValueError as exc:
        raise ValueError(f"tracker {cls.name!r}: {exc.args[0]}") from None
    return params


def stress_filename(tracker, case, n):
    return f"stress__{tracker}__{case}__n{n}.nc"


def load_stress(folder, case, n, cycles):
    """The stress files of every tracker on ``case`` at ``n`` in ``folder`` that ran ``cycles`` periods."""
    from trackbench.io import read_netcdf

    files = sorted(glob.glob(os.path.join(glob.escape(folder), stress_filename("*", case, n))))
    return [d for d in map(read_netcdf, files) if int(d.attrs.get("cycles", -1)) == cycles]


#: The Courant number as every stress output names it (one definition: trackbench.flows.Case.courant).
COURANT_LABEL = "Courant number per face component, max |u_f| dt / h (dimensionless)"


def draw_stability(datasets):
    """The stability map: final E, volume drift and clipped volume against the Courant number, per tracker.

    Returns the matplotlib Figure (:func:`stability_figure` saves it). Each panel's title
    names only what it draws: the dashed boundedness curve (fractions outside [0, 1]) is
    drawn, on its own axis, only where some run left [0, 1]; else the panel says none did.
    """
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullFormatter

    from .figures import _COLORS, _figure

    fig = _figure(15, 4.6)
    axes = fig.subplots(1, 3)
    a0 = datasets[0].attrs
    twin = None
    for k, ds in enumerate(datasets):
        col = _COLORS[k % len(_COLORS)]
        tr = ds.attrs["tracker"]
        cfl = ds.cfl.values
        ms = float(ds.attrs.get("max_stable_cfl", np.nan))
        lab = f"{tr} (stable to {ms:g})" if np.isfinite(ms) else f"{tr} (none stable)"
        l1 = ds.l1_error.values[:, -1]
        axes[0].plot(cfl, l1, "o-", color=col, ms=4, lw=1, label=lab)
        bad = ds.stable.values == 0
        axes[0].plot(cfl[bad], np.where(np.isfinite(l1[bad]), l1[bad], 1.0), "x", color=col, ms=9, mew=2)
        ran = ds.blew_up.values == 0  # a blown-up run's partial record says nothing of its drift
        drift = ds.volume_drift.values
        pos = ran & np.isfinite(drift) & (drift > 0)
        axes[1].plot(cfl[pos], drift[pos], "o-", color=col, ms=4, lw=1)
        clip = ds.clipped_volume.values
        pos = np.isfinite(clip) & (clip > 0) & ran
        if pos.any():
            axes[2].plot(cfl[pos], clip[pos], "o-", color=col, ms=4, lw=1)
        bv = ds.boundedness_violation.values
        pos = np.isfinite(bv) & (bv > 0)
        if pos.any():
            twin = twin or axes[2].twinx()
            twin.plot(cfl[pos], bv[pos], "s--", color=col, ms=4, lw=1)
        if np.isfinite(ms):
            for ax in axes:
                ax.axvline(ms, color=col, ls=":", lw=0.8)
    axes[0].set_title(f"E after {a0['cycles']} period(s); x: not stable (at 1 if it blew up)", fontsize=8)
    axes[0].set_ylabel("E at the last period (dimensionless)", fontsize=8)
    axes[1].set_title("largest |volume drift| over the run (runs that blew up are not drawn)", fontsize=8)
    axes[1].set_ylabel("|sum C - sum C(t = 0)| / sum C(t = 0) (dimensionless)", fontsize=8)
    axes[2].set_ylabel("volume clipped to keep 0 <= C <= 1 [m^2]", fontsize=8)
    title = "clipped volume (solid; zero not drawn)"
    if twin is not None:
        twin.set_yscale("log")
        twin.set_ylabel("largest distance of C outside [0, 1] (dimensionless)", fontsize=8)
        twin.tick_params(labelsize=7)
        title += "; dashed, right axis: fractions outside [0, 1]"
    else:
        axes[2].text(0.03, 0.97, "no run left C outside [0, 1]", transform=axes[2].transAxes, fontsize=7, va="top")
    if not axes[2].lines:
        axes[2].text(0.5, 0.5, "no tracker clipped any volume", transform=axes[2].transAxes, ha="center", fontsize=8)
    axes[2].set_title(title, fontsize=8)
    ticks = sorted(set(float(c) for ds in datasets for c in ds.cfl.values))
    for ax in axes:
        ax.set_xscale("log")
        if any(line.get_linestyle() != ":" for line in ax.lines):
            ax.set_yscale("log")
        ax.set_xticks(ticks)
        ax.set_xticklabels([f"{c:g}" for c in ticks], rotation=45)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(COURANT_LABEL, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", alpha=0.2)
    handles = axes[0].get_legend_handles_labels()[0]
    handles += [Line2D([], [], color="0.3", ls="none", marker="x", mew=2, label="not stable"),
                Line2D([], [], color="0.3", ls=":", lw=0.8, label="largest stable Courant number")]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4), fontsize=7, frameon=False)
    fig.suptitle(f"stability: {a0['case']}, {a0['cycles']} period(s), n = {a0['n']}", fontsize=10)
    return fig


def stability_figure(datasets, path):
    """stability.png: :func:`draw_stability`, saved to ``path``."""
    from .figures import _save

    return _save(draw_stability(datasets), path)


def reason(ds, i) -> str:
    """Why the run at CFL index ``i`` is not stable ('' if it is)."""
    if int(ds.stable.values[i]):
        return ""
    if int(ds.blew_up.values[i]):
        return f"blew up at step {int(ds.blowup_step.values[i])}, t = {float(ds.blowup_time.values[i]):.4g}"
    if str(ds.error.values[i]):
        return f"failed: {ds.error.values[i]}"
    crit = ds.attrs.get("criterion", "")
    out = []
    if ds.boundedness_violation.values[i] > BOUND_TOL:
        out.append(f"fractions outside [0, 1] by {ds.boundedness_violation.values[i]:.2e}")
    try:
        vtol = float(crit.split("|volume drift| <= ")[1].split(";")[0])
    except (IndexError, ValueError):
        vtol = np.inf
    if ds.volume_drift.values[i] > vtol:
        out.append(f"volume drift {ds.volume_drift.values[i]:.2e}")
    ref = float(ds.attrs.get("l1_reference", np.nan))
    l1 = ds.l1_error.values[i, -1]
    if not l1 < L1_MAX:
        out.append(f"l1 {l1:.3g} (body lost)")
    elif np.isfinite(ref) and not l1 <= L1_FACTOR * ref:
        out.append(f"l1 {l1:.3e} > {L1_FACTOR:g} x best {ref:.3e}")
    return "; ".join(out) or "criterion not met"


def stability_table(datasets):
    """``(header, rows, intro)``: the largest stable Courant number per tracker and why the next one failed."""
    a0 = datasets[0].attrs
    cycles = int(a0["cycles"])
    intro = (f"`trackbench stress` on {a0['case']} for {cycles} period{'s' if cycles != 1 else ''} at n = {a0['n']}, "
             f"Courant numbers {', '.join(f'{c:g}' for c in datasets[0].cfl.values)} (per face component, "
             "max over faces of |u_f| dt / h; the fastest point of the body's boundary at t = 0 moves at "
             f"{float(a0.get('body_speed_ratio', np.nan)):.2f} of the domain's peak speed). "
             "`allow_unstable=true` was passed. "
             "Stable: finite, fractions within [0, 1], volume drift within tolerance, final E at most "
             f"{L1_FACTOR:g} x the best over the Courant numbers and below 1 (an empty grid's). The largest stable "
             "Courant number is the top of the lowest run of stable values. Commit "
             f"{a0.get('git_commit', '?')[:12]}.")
    header = ["tracker", "declared cfl_limit", "largest stable Courant number", "first unstable one above it", "why",
              "final E at the largest stable one", "unstable below it"]
    rows = []
    for ds in datasets:
        ms = float(ds.attrs["max_stable_cfl"])
        cfl = ds.cfl.values
        st = ds.stable.values
        above = [i for i in range(len(cfl)) if not st[i] and (not np.isfinite(ms) or cfl[i] > ms)]
        below = [i for i in range(len(cfl)) if not st[i] and np.isfinite(ms) and cfl[i] < ms]
        first = above[0] if above else None
        l1 = ds.l1_error.values[list(cfl).index(ms), -1] if np.isfinite(ms) else np.nan
        low = "; ".join(f"{cfl[i]:g}: {reason(ds, i)}" for i in below)
        rows.append([ds.attrs["tracker"], str(ds.attrs["cfl_limit"]), f"{ms:g}",
                     f"{cfl[first]:g}" if first is not None else "none tested",
                     reason(ds, first) if first is not None else "", f"{l1:.3e}", low])
    return header, rows, intro


def stability_markdown(datasets, path):
    """stability.md: :func:`stability_table` as Markdown."""
    header, rows, intro = stability_table(datasets)
    lines = ["# Stability map", "", intro, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines.append("")
    return _write_lines(path, lines)


def _write_lines(path, lines):
    from trackbench.io import write_text

    return write_text("\n".join(lines), path)


def cmd_stress(args):
    from trackbench.cli import UsageError, _parse_params
    from trackbench.io import write_netcdf
    from .sweep import _numbers, resolve_cases, resolve_trackers

    from trackbench.io import check_output_folder

    try:
        check_output_folder(args.out)
        trackers = resolve_trackers(args.tracker)
        case = resolve_cases(args.case)
        if len(case) != 1:
            raise ValueError("--case takes one case")
        case = case[0]
        cfls = _numbers(args.cfl, float, "--cfl")
        from .run import find_case as get_case

        long_case(get_case(case), 1)  # refuse a case without a period before any work
        params = _parse_params(args.param)
        # Every tracker takes the same --param: one that does not declare a key is refused before
        # any tracker runs (not after the first has written its maps).
        from trackbench.trackers import get_tracker

        from .run import case_dims

        dims = case_dims(get_case(case))
        refused = {}
        for tr in trackers:
            try:
                get_tracker(tr).check_dims(dims)
            except ValueError as exc:
                refused[tr] = exc.args[0]
        if refused and len(refused) == len(trackers):
            raise ValueError("; ".join(refused.values()))
        trackers = [tr for tr in trackers if tr not in refused]
        classes = [get_tracker(tr) for tr in trackers]
        resolved = {cls.name: stress_params(cls, params) for cls in classes}
        check_budget(get_case(case), args.n, cfls, args.cycles, classes, params)
    except ValueError as exc:
        raise UsageError(exc.args[0]) from None
    os.makedirs(args.out, exist_ok=True)
    from trackbench.io import check_output

    for path in [stress_filename(tr, case, args.n) for tr in trackers] + ["stability.png", "stability.md"]:
        check_output(os.path.join(args.out, path))  # every output path before the first step
    log = lambda m: print(m, file=sys.stderr)  # noqa: E731
    for tr, why in refused.items():
        log(f"stress: refused {tr}: {why}")
    rows = []
    for tr in trackers:
        ds = stress_tracker(tr, case, args.n, cfls, args.cycles, volume_tol=args.volume_tol,
                            l1_factor=args.l1_factor, log=log, **resolved[tr])
        path = write_netcdf(ds, os.path.join(args.out, stress_filename(tr, case, args.n)))
        rows.append((tr, ds.attrs["cfl_limit"], ds.attrs["max_stable_cfl"], path))
    sets = load_stress(args.out, case, args.n, args.cycles)  # this run's files at least
    png = stability_figure(sets, os.path.join(args.out, "stability.png"))
    stability_markdown(sets, os.path.join(args.out, "stability.md"))
    print(f"{'tracker':14s} {'declared cfl_limit':>18s} {'largest stable CFL':>19s}")
    for tr, lim, ms, _ in rows:
        print(f"{tr:14s} {str(lim):>18s} {ms:19.3g}")
    print(f"wrote {', '.join(r[3] for r in rows)}, {png} and stability.md")
    return 0


def add_cli(subparsers):
    from trackbench.cli import add_param_option, plain, positive_float, positive_int

    p = subparsers.add_parser("stress", help="sweep CFL upward on a long run; map the largest stable CFL",
                              description=plain(__doc__.split("\n\n")[1]))
    p.add_argument("--tracker", required=True, help="a tracker, a comma list, or 'all'")
    p.add_argument("--case", default=DEFAULT_CASE, help=f"a case with a period (default {DEFAULT_CASE})")
    p.add_argument("--n", type=positive_int, default=DEFAULT_N, help=f"cells per edge (default {DEFAULT_N})")
    p.add_argument("--cycles", type=positive_int, default=DEFAULT_CYCLES,
                   help=f"periods (revolutions) to run (default {DEFAULT_CYCLES}; the classic test is 10)")
    p.add_argument("--cfl", default=",".join(f"{c:g}" for c in DEFAULT_CFLS), help="comma list of Courant numbers")
    p.add_argument("--volume-tol", type=positive_float, default=None,
                   help="largest |volume drift| of a stable run (default max(10 volume_rtol, 1e-4, "
                        "10 x the drift at the smallest CFL))")
    p.add_argument("--l1-factor", type=positive_float, default=L1_FACTOR,
                   help=f"largest final l1 of a stable run, relative to the best over the CFLs (default {L1_FACTOR:g})")
    add_param_option(p, "tracker (given to every --tracker, each of which must declare it)")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=cmd_stress)
