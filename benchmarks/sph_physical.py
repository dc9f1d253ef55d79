"""The physical droplet configuration: resolution series, energy budget, spreading law.

``python -m benchmarks.sph_physical --runs DIR [--levels 1 2 4] [--out results]`` runs
``droplet-physical`` (:mod:`sph.scenes`) at refine 1, 2, 4 (26.6, 53, 106 particles per
diameter), keeping each run as ``DIR/droplet-physical_rK.nc``, and the paper's model
(``droplet-paper``) at refine 1.  A kept file made with the same parameters is reused, so the
analysis can be redone without rerunning; one made with others is refused (``benchmarks.sph_kept_runs``), and
``--force`` reruns.
It writes

* ``sph_physical.csv``: base radius vs time (19-30 ms) of every level, the Richardson-extrapolated
  curve and its uncertainty band, and the paper's curve;
* ``sph_physical.json``: RMS differences between successive levels, observed order, energy budget
  of every run (kinetic, potential, internal, surface, dissipated physical / numerical, wall and
  shifting works, residuals), the spreading-law fit, run costs;
* ``sph_physical.png``: the curves with the band, beside the paper's.

``--set KEY=VALUE --tag T`` runs the series with a solver parameter changed (e.g.
``--set wall_cohesion=none --tag _no_balance``) and names its runs and files with T.

``--sessile`` runs the sessile-drop scene at refine 1 and 2 with and without the wall cohesion
balance, on the image wall and on the cohesive-pressure wall, and writes ``sph_sessile.json``.

``--onoff`` instead runs refine 1 with one change at a time (delta, shifting, sigma, AV, cfl,
c0, wall reflection, the wall variants) and writes ``sph_physical_onoff.json``.

``--early-impact`` runs the first 0.25 ms after contact (outputs every 2.5 us) at refine 2, 4, 8,
16 with the scene's c0 = 40 m/s and at 4, 8 with c0 = 400 m/s, and fits the half-width of the
lowest particle layer to Wagner's law over 20-60 us after contact (``sph_physical_early.json``,
``.png``): the test of the spreading law that the 3 dx band cannot make.

Extrapolation (Richardson; band after Roache's grid convergence index with safety factor 1.25):
with the observed order p = log2(RMS(R1 - R2) / RMS(R2 - R4)), R_ext = R4 + (R4 - R2) / (2^p - 1)
pointwise and band = 1.25 |R4 - R2| / (2^p - 1).  Not computed when the differences do not shrink.

Spreading law: base(t) = C (t - t_c)^n fitted (least squares in log-log) from the analytic contact
time t_c over t_c + 0.25 ms .. t_c + 3 ms, beside Wagner's 2D impact theory (Wagner 1932,
ZAMM 12:193): half-width of the wetted region of a cylinder entering a flat surface
c(t) = 2 sqrt(R V t), i.e. n = 1/2 and C = 2 sqrt(R V).
"""
import argparse
import csv
import io
import json
import os

import numpy as np

from benchmarks.outputs import check_outputs

from trackbench.sph.scenes import COHESIVE_PRESSURE_WALL, IMAGE_WALL

T0, T1 = 0.019, 0.030
BAND = 1.13e-3        # 3 dx of the coarsest level (refine 1), fixed for every level


def contact_time(v0=2.0, g=9.81, gap=0.040):
    """Analytic free-fall time from the drop's start (bottom 40 mm above the wall, 2 m/s down)."""
    return (-v0 + np.sqrt(v0 * v0 + 2 * g * gap)) / g


def _run(name, refine, path, force=False, **over):
    """The run of scene ``name`` at ``refine`` kept in ``path``: reused when it was made with
    these parameters (``benchmarks.sph_kept_runs``), refused when not, rerun with ``force``."""
    from benchmarks.sph_kept_runs import kept_or_run
    from trackbench.sph.scenes import get_scene
    # with the particle frames (footprint variants offline)
    return kept_or_run(get_scene(name, refine=refine, **over), path, force)


def energy_table(ds):
    """Energy budget at the last output, as fractions of the initial total."""
    a = ds.attrs
    k = -1
    e0 = (ds.energy_kinetic[0] + ds.energy_gravity[0] + ds.energy_elastic[0]
          + ds.energy_surface[0]).item()
    d_tot = ds.energy_dissipated[k].item()
    d_av = ds.energy_dissipated_av[k].item() if "energy_dissipated_av" in ds else 0.0
    d_delta = -ds.energy_delta_work[k].item() if "energy_delta_work" in ds else 0.0
    d_phys = d_tot - d_av
    return dict(
        n_fluid=int(a["n_fluid"]), steps=int(a["steps"]), status=a["status"],
        runtime_s=float(a["runtime_s"]), particle_steps_per_s=float(a["particle_steps_per_s"]),
        e0_J_per_m=e0,
        kinetic=ds.energy_kinetic[k].item() / e0, potential=ds.energy_gravity[k].item() / e0,
        internal=ds.energy_elastic[k].item() / e0, surface=ds.energy_surface[k].item() / e0,
        dissipated_physical=d_phys / e0, dissipated_av=d_av / e0, delta_sph_loss=d_delta / e0,
        wall_work=ds.energy_image_work[k].item() / e0,
        shift_work=ds.energy_shift[k].item() / e0 if "energy_shift" in ds else 0.0,
        numerical_over_physical=(d_av + d_delta) / d_phys if d_phys > 0 else float("nan"),
        residual_max=float(a["energy_residual_max"]),
        residual_physical_max=float(a.get("energy_residual_physical_max", np.nan)),
        n_below_wall_max=int(a["n_below_wall_max"]),
        n_wall_reflections=int(a.get("n_wall_reflections", 0)),
        surface_contour_end=ds.energy_surface_contour[k].item() / e0
        if "energy_surface_contour" in ds else float("nan"))


def near_wall_extent(ds, band=BAND):
    """Base radius measured on a fixed physical band: half the 2.5-97.5 % quantile span of the
    particles with 0 <= y < ``band`` (+ dx/2), per output (as ``Simulation.footprint`` but with
    ``band`` in metres instead of 3 dx, so that the measured layer does not thin with dx)."""
    dx = ds.attrs["dx"]
    out = np.zeros(ds.time.size)
    for k in range(ds.time.size):
        x = ds.x.values[k]
        y = ds.y.values[k]
        near = (y >= 0) & (y < band)
        if near.sum() >= 2:
            q0, q1 = np.quantile(x[near], [0.025, 0.975])
            out[k] = 0.5 * (q1 - q0) + 0.5 * dx
    return out


def _series(grid, R, levels):
    """RMS/max differences of successive levels; Richardson extrapolation when they shrink."""
    pairs = []
    for l0, l1 in zip(levels[:-1], levels[1:]):
        d = R[l0] - R[l1]
        pairs.append(dict(levels=f"{l0}-{l1}", rms_m=float(np.sqrt(np.mean(d * d))),
                          max_m=float(np.abs(d).max())))
    out = dict(differences=pairs)
    ext = band = None
    if len(pairs) >= 2:
        ratio = pairs[-2]["rms_m"] / pairs[-1]["rms_m"]
        out["rms_ratio"] = float(ratio)
        if ratio > 1.0:
            order = float(np.log2(ratio))
            out["observed_order"] = order
            f2, f4 = R[levels[-2]], R[levels[-1]]
            ext = f4 + (f4 - f2) / (2 ** order - 1)
            band = 1.25 * np.abs(f4 - f2) / (2 ** order - 1)
            out["band_rms_m"] = float(np.sqrt(np.mean(band ** 2)))
    # the same RMS differences over the early and late halves of the window (reported, not a
    # different target: the study window is 19-30 ms)
    out["windows"] = {}
    for lo, hi in ((T0, 0.025), (0.025, T1)):
        sel = (grid >= lo - 1e-9) & (grid <= hi + 1e-9)
        rms = [float(np.sqrt(np.mean((R[l0] - R[l1])[sel] ** 2))) for l0, l1 in zip(levels[:-1], levels[1:])]
        w = dict(rms_m=rms)
        if len(rms) >= 2:
            w["rms_ratio"] = rms[-2] / rms[-1]
        out["windows"][f"{lo * 1e3:.0f}-{hi * 1e3:.0f} ms"] = w
    return out, ext, band


def spreading_fit(t, base, tc, lo=2.5e-4, hi=3.0e-3):
    sel = (t > tc + lo) & (t < tc + hi) & (base > 0)
    n, logc = np.polyfit(np.log(t[sel] - tc), np.log(base[sel]), 1)
    return float(n), float(np.exp(logc))


ONOFF = [("default", {}), ("delta 0", dict(delta=0.0)), ("delta 0.05", dict(delta=0.05)),
         ("shift 0", dict(shift=0.0)), ("sigma 0", dict(sigma=0.0)), ("alpha 0.02", dict(alpha=0.02)),
         ("cfl 0.25", dict(cfl=0.25)), ("cfl 0.0625", dict(cfl=0.0625)),
         ("c0 80 m/s (v_max 8)", dict(v_max=8.0)), ("no wall reflection", dict(wall_reflect=False)),
         ("no wall cohesion balance", dict(wall_cohesion="none")),
         ("image wall, mirror cohesion", IMAGE_WALL),
         ("cohesive pressure wall", COHESIVE_PRESSURE_WALL)]


def _budget_row(ds):
    """The energy table of a droplet run with its base radius at 24 and 30 ms (3 dx band) and
    its fixed-band extent at 30 ms, in mm (the on/off and energy-works tables)."""
    e = energy_table(ds)
    e["base_24ms_mm"] = float(np.interp(0.024, ds.time.values, ds.base_radius.values) * 1e3)
    e["base_30ms_mm"] = float(ds.base_radius.values[-1] * 1e3)
    e["band_30ms_mm"] = float(near_wall_extent(ds)[-1] * 1e3)
    return e


def onoff(out, refine=1):
    """One change at a time at refine 1: energy budget and base radius (sph_physical_onoff.json)."""
    from trackbench.io import write_json
    from trackbench.sph.scenes import get_scene
    from trackbench.sph.solver import run_scene
    rows = {}
    for label, kw in ONOFF:
        e = _budget_row(run_scene(get_scene("droplet-physical", refine=refine, **kw)))
        rows[label] = e
        print(label, {k: e[k] for k in ("residual_max", "residual_physical_max",
                                        "numerical_over_physical", "base_24ms_mm")}, flush=True)
    write_json(dict(refine=refine, runs=rows), os.path.join(out, "sph_physical_onoff.json"))
    return 0


ENERGY_WORKS = [("default", {}), ("shift 0", dict(shift=0.0)),
                ("shift_surface 0.99", dict(shift_surface=0.99))]


def energy_works(out, levels=(2, 4)):
    """The numerical works of the budget at finer levels, with the shifting as it is, off, and
    tangential-only over more of the surface layer (colour sum below 0.99 instead of 0.95):
    energy table and base radius per level and row (sph_physical_energy_works.json)."""
    from trackbench.io import write_json
    from trackbench.sph.scenes import get_scene
    from trackbench.sph.solver import run_scene
    rows = {}
    for r in levels:
        for label, kw in ENERGY_WORKS:
            e = _budget_row(run_scene(get_scene("droplet-physical", refine=r, **kw)))
            rows[f"refine{r} {label}"] = e
            print(r, label, {k: round(e[k], 4) for k in ("residual_physical_max", "delta_sph_loss", "wall_work",
                                                         "shift_work", "numerical_over_physical",
                                                         "base_30ms_mm", "band_30ms_mm")}, flush=True)
    write_json(dict(levels=list(levels), runs=rows), os.path.join(out, "sph_physical_energy_works.json"))
    return 0


# fit window after the analytic contact [s]: from after the wetted region outgrows the lowest
# lattice row at 213 per diameter (chord sqrt(2 R dx) = 0.69 mm) to Wagner's c = 0.33 R; later
# the lowest layer follows the lamella's tip, which runs ahead of Wagner's turnover point
EARLY_WINDOW = (2.0e-5, 6.0e-5)
EARLY_EVERY = 2.5e-6              # output interval of the early-impact runs [s]
EARLY_REPORT = (2e-5, 4e-5, 6e-5, 1e-4, 2e-4)   # times after contact of the reported widths [s]
# the scene's sound speed (c0 = 40 m/s: the impact pressure crosses the drop in R / c0 = 125 us,
# inside the window) and a ten times stiffer one (12.5 us), at fewer levels since dt ~ 1 / c0
EARLY_VARIANTS = [("c0 40 m/s", {}, (2, 4, 8, 16)), ("c0 400 m/s", dict(v_max=40.0), (4, 8))]


def _early_run(label, over, r, runs_dir, force=False):
    """One early-impact run reduced to its lowest-layer half-width series; kept as JSON in
    ``runs_dir`` with its parameters, and reused like the series' netCDF runs (``_run``)."""
    from trackbench.io import write_json
    from benchmarks.sph_kept_runs import refuse_stale_run
    from trackbench.sph.scenes import get_scene
    from trackbench.sph.solver import run_scene
    from benchmarks.sph_measures import lowest_layer_half_width
    path = os.path.join(runs_dir, f"early_{label.replace(' ', '').replace('/', '')}_r{r}.json")
    scene = get_scene("droplet-physical", refine=r, t_end=contact_time() + 2.5e-4,
                      output_every=EARLY_EVERY, **over)
    if os.path.exists(path) and not force:
        with open(path) as fh:
            run = json.load(fh)
        refuse_stale_run(path, run.get("params", {}), scene.params)
        return run
    ds = run_scene(scene)
    dx = float(ds.attrs["dx"])
    run = dict(t=ds.time.values.tolist(), dx=dx, n_fluid=int(ds.attrs["n_fluid"]),
               params=scene.params.to_attrs(),
               c=[lowest_layer_half_width(ds.x.values[k], ds.y.values[k], dx) for k in range(ds.time.size)],
               c0=float(ds.attrs["c0"]),
               **{k: ds.attrs[k].item() if hasattr(ds.attrs[k], "item") else ds.attrs[k]
                  for k in ("steps", "runtime_s", "status", "energy_residual_max")})
    write_json(run, path, announce=False)
    return run


def early_impact(out, runs_dir, variants=EARLY_VARIANTS, force=False):
    """The first 0.25 ms after contact, outputs every 2.5 us: the half-width of the lowest layer
    (``sph.verify.lowest_layer_half_width``) against Wagner's 2D law (``sph.verify.wagner_fit``),
    which the 3 dx band of the series cannot test (its chord sqrt(2 R 3 dx) is 1.2-3.4 mm at
    contact), for each variant at its levels.  Writes ``sph_physical_early.json`` and ``.png``;
    a run whose layer does not grow over the window is reported without a fit."""
    from trackbench.io import write_json, write_png
    from benchmarks.sph_measures import wagner_fit
    tc = contact_time()
    R, V = 5.0e-3, 2.0 + 9.81 * tc
    wagner = 2 * np.sqrt(R * V)
    lo, hi = tc + EARLY_WINDOW[0], tc + EARLY_WINDOW[1]
    rows, curves = {}, {}
    for label, over, levels in variants:
        for r in levels:
            run = _early_run(label, over, r, runs_dir, force)
            t, c, dx = np.asarray(run["t"]), np.asarray(run["c"]), run["dx"]
            key = f"{label}, refine{r}"
            try:
                fit = wagner_fit(t, c, lo, hi)
                fit.update(prefactor_over_wagner=fit["prefactor"] / wagner, t0_minus_tc_s=fit["t0"] - tc)
                said = (f"C = {fit['prefactor']:.4f} m s^-1/2 ({fit['prefactor_over_wagner']:.3f} of Wagner), "
                        f"n = {fit['exponent']:.3f}, t0 - tc = {1e6 * (fit['t0'] - tc):+.1f} us, "
                        f"misfit {fit['rms_rel']:.3f}")
            except ValueError as e:
                fit, said = dict(failed=str(e)), f"no fit: {e}"
            at = {f"{1e6 * d:.0f}us": float(np.interp(tc + d, t, c)) for d in EARLY_REPORT}
            rows[key] = dict(n_fluid=run["n_fluid"], dx_m=dx, c0_m_s=run["c0"],
                             particles_per_diameter=float(2 * R / dx), steps=run["steps"],
                             runtime_s=run["runtime_s"], status=run["status"], fit=fit,
                             half_width_m_at=at,
                             over_wagner_at={k: v / (wagner * np.sqrt(float(k[:-2]) * 1e-6))
                                             for k, v in at.items()},
                             energy_residual_max=run["energy_residual_max"],
                             series_t_minus_tc_s=[float(v) for v in t - tc],
                             series_half_width_m=[float(v) for v in c])
            curves[key] = (t, c)
            print(f"{key}: N={run['n_fluid']} {said} [{run['runtime_s']:.0f} s]", flush=True)
    res = dict(t_contact_s=float(tc), impact_speed_m_s=float(V), radius_m=R,
               window_after_contact_s=list(EARLY_WINDOW), output_every_s=EARLY_EVERY,
               wagner_prefactor=float(wagner), von_karman_prefactor=float(np.sqrt(2 * R * V)),
               measure="lowest_layer_half_width (sph.verify): centres within dx of the wall, half span + dx/2",
               fit="sph.verify.wagner_fit: c^2 = C^2 (t - t0) over the window, then n in log-log with t0",
               variants={label: dict(overrides=over, levels=list(levels)) for label, over, levels in variants},
               runs=rows)
    write_json(res, os.path.join(out, "sph_physical_early.json"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for key, (t, c) in curves.items():
        ok = (t > tc) & (c > 0)
        ax.loglog((t[ok] - tc) * 1e6, c[ok] * 1e3, lw=1, ls="-" if key.startswith("c0 40 ") else "--",
                  label=f"{key} ({rows[key]['particles_per_diameter']:.0f} / D)")
    tt = np.geomspace(2e-6, 2.5e-4, 50)
    ax.loglog(tt * 1e6, wagner * np.sqrt(tt) * 1e3, "k-", lw=1.8, alpha=0.5, label="Wagner: 2 sqrt(R V t)")
    ax.loglog(tt * 1e6, np.sqrt(2 * R * V * tt) * 1e3, "k:", lw=1.2, label="geometric chord: sqrt(2 R V t)")
    for x in EARLY_WINDOW:
        ax.axvline(x * 1e6, color="0.6", lw=0.6)
    ax.set_xlabel("t - t_c [us] (t_c: analytic contact)")
    ax.set_ylabel("half-width of the lowest layer [mm]")
    ax.set_title("early impact against Wagner's 2D law (fit window between the grey lines)", fontsize=8)
    ax.legend(fontsize=6.5)
    fig.tight_layout()
    write_png(fig, os.path.join(out, "sph_physical_early.png"), dpi=130)
    plt.close(fig)
    return 0


def sessile(out, levels=(1, 2)):
    """The sessile-drop scene (a 4 x 2 mm block relaxing on the wall, no gravity, 100 ms) at each
    level with the wall cohesion balance (the default), without it, on the image wall and on the
    cohesive-pressure wall: where its lowest particle ends up, whether it touches the wall and its
    contact angle (sph_sessile.json)."""
    from trackbench.io import write_json
    from trackbench.sph.scenes import get_scene
    from trackbench.sph.solver import run_scene
    rows = {}
    for r in levels:
        for label, kw in (("balance", {}), ("no balance", dict(wall_cohesion="none")),
                          ("image wall, mirror cohesion", IMAGE_WALL),
                          ("cohesive pressure wall", COHESIVE_PRESSURE_WALL)):
            ds = run_scene(get_scene("sessile-drop", refine=r, **kw), detect_every_output=False)
            a = ds.attrs
            dx = a["dx"]
            low = ds.y.min("particle").values
            row = {k: a[k] for k in ("n_fluid", "steps", "status", "contact_angle_deg", "touching_fraction",
                                     "lowest_particle_dx", "lowest_layer_dx", "energy_residual_max",
                                     "n_wall_reflections", "runtime_s")}
            row["lowest_particle_mm_at"] = {f"{t * 1e3:.0f} ms": float(np.interp(t, ds.time.values, low) * 1e3)
                                            for t in (0.01, 0.025, 0.05, 0.1)}
            row["dx_mm"] = dx * 1e3
            rows[f"refine{r} {label}"] = row
            print(r, label, row, flush=True)
    write_json(dict(scene="sessile-drop", t_end_s=0.1, runs=rows), os.path.join(out, "sph_sessile.json"))
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.sph_physical")
    ap.add_argument("--levels", type=int, nargs="*", default=None,
                    help="refine levels (default 1 2 4; 2 4 with --energy-works, 1 2 with --sessile)")
    ap.add_argument("--runs", default="out/sph_physical",
                    help="folder for the kept runs (reused when made with the same parameters)")
    ap.add_argument("--force", action="store_true",
                    help="rerun the series' and --early-impact's kept runs (a code change is not detected)")
    ap.add_argument("--out", default="results")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--onoff", action="store_true", help="one change at a time at refine 1")
    mode.add_argument("--energy-works", action="store_true",
                      help="the budget's numerical works with the shifting on, off and tangential over "
                           "more of the surface, at --levels (default 2 4)")
    mode.add_argument("--early-impact", action="store_true",
                      help="the first 0.25 ms after contact against Wagner's 2D law, c0 = 40 m/s at "
                           "refine 2 4 8 16 and 400 m/s at 4 8, or both at --levels")
    mode.add_argument("--sessile", action="store_true",
                      help="the sessile-drop scene on each wall variant (balance, none, image wall, "
                           "cohesive pressure), at --levels (default 1 2)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a solver parameter of every physical run (repeatable); the runs and the "
                         "result files get the suffix --tag")
    ap.add_argument("--tag", default="", help="suffix of the run and result file names (with --set)")
    a = ap.parse_args(argv)
    check_outputs(ap, folders=(a.out, a.runs))   # before the first run
    study = ("--onoff" if a.onoff else "--energy-works" if a.energy_works else "--sessile" if a.sessile
             else "--early-impact" if a.early_impact else None)
    # the studies have their own variants and result files: a setting they would not apply
    # must not be silently dropped (their files would then be written as if it had been)
    if study and (a.set or a.tag):
        ap.error(f"{study} runs its own fixed variants: --set and --tag apply to the resolution series only")
    if a.onoff and a.levels is not None:
        ap.error("--onoff runs at refine 1 only: --levels does not apply")
    if a.force and study in ("--onoff", "--energy-works", "--sessile"):
        ap.error(f"{study} keeps no runs: --force does not apply")
    if a.levels is not None and (not a.levels or min(a.levels) < 1):
        ap.error("--levels needs one or more refine levels >= 1")
    from trackbench.parameters import parse_assignments
    from trackbench.sph.params import SPHParams
    over = {k: SPHParams.coerce(k, v) for k, v in parse_assignments(a.set, "--set").items()}
    if over and not a.tag:
        ap.error("--set needs --tag (the runs and results of other settings must not overwrite the default's)")
    os.makedirs(a.out, exist_ok=True)
    if a.onoff:
        return onoff(a.out)
    if a.sessile:
        return sessile(a.out, a.levels or [1, 2])
    if a.energy_works:
        return energy_works(a.out, a.levels or [2, 4])
    os.makedirs(a.runs, exist_ok=True)
    if a.early_impact:
        return early_impact(a.out, a.runs, EARLY_VARIANTS if a.levels is None
                            else [(label, kw, a.levels) for label, kw, _ in EARLY_VARIANTS], a.force)
    a.levels = a.levels or [1, 2, 4]
    tag = a.tag
    runs = {}
    for r in a.levels:
        runs[r] = _run("droplet-physical", r, os.path.join(a.runs, f"droplet-physical{tag}_r{r}.nc"),
                       a.force, **over)
        e = energy_table(runs[r])
        print(f"refine {r}: {e['n_fluid']} fluid, {e['steps']} steps, {e['runtime_s']:.0f} s, "
              f"residual {e['residual_max']:.3g}, physical residual {e['residual_physical_max']:.3g}",
              flush=True)
    paper = _run("droplet-paper", 1, os.path.join(a.runs, "droplet-paper_r1.nc"), a.force, t_start=0.018,
                 t_end=T1)
    grid = np.round(np.arange(T0, T1 + 1e-9, 2.5e-4), 7)

    def on_grid(ds):
        return np.interp(grid, ds.time.values, ds.base_radius.values)

    R = {r: on_grid(runs[r]) for r in a.levels}
    out = dict(levels=a.levels, window_s=[T0, T1], overrides=over)
    s3, ext, band = _series(grid, R, a.levels)
    out.update(s3)
    # the same on a fixed 1.13 mm band (docs/notes/2026-12-24-sph-physical-droplet.md: the 3 dx band thins with dx
    # while the lamella rides about 2 dx above the wall)
    Rb = {r: np.interp(grid, runs[r].time.values, near_wall_extent(runs[r])) for r in a.levels}
    sb, extb, bandb = _series(grid, Rb, a.levels)
    out["fixed_band"] = dict(band_m=BAND, **sb)
    tc = contact_time()
    fine = runs[a.levels[-1]]
    n, c = spreading_fit(fine.time.values, fine.base_radius.values, tc)
    out["spreading_fit"] = dict(t_contact_s=float(tc), window_after_contact_s=[2.5e-4, 3.0e-3],
                                exponent=n, prefactor_m_per_s_n=c,
                                wagner_2d_exponent=0.5,
                                wagner_2d_prefactor=float(2 * np.sqrt(5e-3 * 2.19)),
                                by_level={f"refine{r}": dict(zip(("exponent", "prefactor_m_per_s_n"),
                                                                 spreading_fit(runs[r].time.values,
                                                                               runs[r].base_radius.values, tc)))
                                          for r in a.levels})
    out["energy"] = {f"refine{r}": energy_table(runs[r]) for r in a.levels}
    out["energy"]["paper_refine1"] = energy_table(paper)
    from trackbench.io import write_json, write_text
    write_json(out, os.path.join(a.out, f"sph_physical{tag}.json"))
    rp = on_grid(paper)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["time_s"] + [f"base_radius_m_refine{r}" for r in a.levels]
               + ["base_radius_m_extrapolated", "band_m"]
               + [f"extent_1p13mm_m_refine{r}" for r in a.levels]
               + ["extent_1p13mm_m_extrapolated", "extent_band_m", "base_radius_m_paper"])

    def cols(e, b, k):
        return [f"{e[k]:.6g}", f"{b[k]:.6g}"] if e is not None else ["", ""]
    for k, t in enumerate(grid):
        w.writerow([f"{t:.5f}"] + [f"{R[r][k]:.6g}" for r in a.levels] + cols(ext, band, k)
                   + [f"{Rb[r][k]:.6g}" for r in a.levels] + cols(extb, bandb, k)
                   + [f"{rp[k]:.6g}"])
    write_text(buf.getvalue(), os.path.join(a.out, f"sph_physical{tag}.csv"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.0), sharey=True)
    for ax, RR, e, b, what, ss in ((axes[0], R, ext, band, "base radius (3 dx band)", s3),
                                   (axes[1], Rb, extb, bandb, "extent within 1.13 mm of the wall", sb)):
        for r in a.levels:
            ax.plot(grid * 1e3, RR[r] * 1e3, lw=1,
                    label=f"physical, {runs[r].attrs['n_fluid']} particles")
        if e is not None:
            ax.fill_between(grid * 1e3, (e - b) * 1e3, (e + b) * 1e3, color="k", alpha=0.15,
                            label="extrapolated, band")
            ax.plot(grid * 1e3, e * 1e3, "k-", lw=1.5)
        ax.set_title(f"{what}: " + ", ".join(f"rms|{p['levels']}| = {p['rms_m'] * 1e3:.2f} mm"
                                             for p in ss["differences"]), fontsize=8)
    axes[0].set_ylabel("base radius [mm]")
    for ax in axes:
        ax.plot(grid * 1e3, rp * 1e3, "r--", lw=1.5, label="paper's model (556 particles, 3 dx band)")
        tt = np.linspace(tc + 1e-5, T1, 200)
        ax.plot(tt * 1e3, 2 * np.sqrt(5e-3 * 2.19 * (tt - tc)) * 1e3, ":", color="0.4",
                label="Wagner 2D: 2 sqrt(R V t)")
        ax.set_xlabel("t [ms]")
        ax.set_xlim(T0 * 1e3, T1 * 1e3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    from trackbench.io import write_png
    write_png(fig, os.path.join(a.out, f"sph_physical{tag}.png"), dpi=130)
    plt.close(fig)
    print(json.dumps({k: out[k] for k in ("differences", "rms_ratio", "observed_order",
                                          "spreading_fit", "fixed_band") if k in out}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
