"""The results page: ``trackbench report --runs DIR --out results [--html SITE]``.

One command makes everything the page shows: the sweeps it needs (:func:`page_sweeps`: every
tracker on every preset at n = 50, 100 and 200, the single vortex at its published 32, 64 and
128, and the option rows such as ``youngs normal=elvira`` at the published grids), the
stability maps (:data:`STRESS`), the figures of :mod:`trackbench.compare.figures`, and the page
itself, ``OUT/README.md``: for each case a ranking at its published grids beside the published
counterpart on the same definition, the state of the art, run time, throughput and volume
error; every figure with a caption; the caveats a reader needs; and every other file of
``OUT`` linked with what it holds and the command that made it (:data:`FILES`). Runs are
kept in ``DIR`` (one netCDF file per configuration, so a rerun only runs what is missing;
``--no-run`` uses what is there, and a missing configuration shows as "not run").

``--html SITE`` writes the same page as static HTML, ``SITE/index.html`` with the figures
copied beside it: no script, no network, one stylesheet inline.

The page is built as a list of blocks (:class:`Block`) and rendered twice, as Markdown and
as HTML, so the two always say the same.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import glob
import html as _html
import os
import re
import shutil
import sys

import numpy as np

from .ranking import fmt_value as _f

PAGE = "README.md"
#: The trackers of the page's sweeps and stability maps ("all": every registered one).
TRACKERS = "all"
#: Grids of the full sweep (convergence and cost figures; 100 and 200 are published grids).
SWEEP_N = (50, 100, 200)
#: Option rows beside the defaults: (tracker, parameter, value).
OPTIONS = (("youngs", "normal", "myc"), ("youngs", "normal", "elvira"))
#: The paper's own grid for its three cases (Li et al. 2011 publish figures, not error values).
PAPER_N = 100
#: Stability maps: (case, n, periods, Courant numbers or None for the stress default).
STRESS = (("zalesak", 64, 1, None), ("rudman-shear", 64, 1, (0.25, 0.5, 0.75, 1.0, 1.25, 1.5)))


@dataclasses.dataclass
class Block:
    """One piece of the page: ``kind`` is h1/h2/h3, p, ul, table, figure or pre."""

    kind: str
    text: str = ""
    items: list = dataclasses.field(default_factory=list)  # ul items; table rows
    header: list = dataclasses.field(default_factory=list)  # table header
    src: str = ""  # figure file, relative to the page


# ---------------------------------------------------------------------------------------------
# What the page needs
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class SweepPlan:
    folder: str
    trackers: str
    cases: tuple
    ns: tuple
    params: tuple = ()


def published_grids() -> dict:
    """``{case: [n, ...]}``: the grids with published values, and the paper's grid for its cases."""
    from trackbench.flows import case_names
    from trackbench.flows.published import published, published_cases

    out = {c: sorted({r.n for r in published(c)}) for c in published_cases()}
    for c in case_names():
        if c.startswith("paper-"):
            out.setdefault(c, [PAPER_N])
    return out


def grids_cases() -> list:
    """The cases of the page: every preset."""
    from trackbench.flows import case_names

    return case_names()


def page_sweeps() -> list:
    """The sweeps behind the page, each in its own folder under the runs folder."""
    plans = [SweepPlan("default", TRACKERS, tuple(grids_cases()), SWEEP_N)]
    grids = published_grids()
    extra = sorted({n for ns in grids.values() for n in ns} - set(SWEEP_N))
    for case, ns in grids.items():
        more = tuple(n for n in ns if n in extra)
        if more:
            plans.append(SweepPlan(case, TRACKERS, (case,), more))
    from .sweep import resolve_trackers

    chosen = resolve_trackers(TRACKERS)
    for tracker, key, value in OPTIONS:
        if tracker not in chosen:
            continue
        for case, ns in grids.items():
            if case.startswith("paper-"):
                continue
            plans.append(SweepPlan(os.path.join("options", f"{tracker}__{key}-{value}", case), tracker, (case,),
                                   tuple(ns), ((key, value),)))
    return plans


def run_page_sweeps(runs, workers=1, log=None) -> list:
    """Run what is missing of :func:`page_sweeps` (idempotent); returns ``[(plan, folder)]``."""
    from .sweep import check_budgets, expand, run_sweep

    out = []
    for plan in page_sweeps():
        folder = os.path.join(runs, plan.folder)
        configs = expand(plan.trackers, ",".join(plan.cases), list(plan.ns), None, dict(plan.params))
        check_budgets(configs)
        run_sweep(configs, folder, workers=workers, log=log or (lambda m: None))
        out.append((plan, folder))
    return out


def stress_folder(runs, case):
    return os.path.join(runs, f"stress-{case}")


def run_page_stress(runs, log=None) -> None:
    """The stability maps of :data:`STRESS`: one stress file per tracker, reused when it exists
    (:func:`load_page_stress` reads them)."""
    from trackbench.io import read_netcdf, write_netcdf

    from .stress import DEFAULT_CFLS, stress_filename, stress_tracker
    from .sweep import resolve_trackers

    for case, n, cycles, cfls in STRESS:
        folder = stress_folder(runs, case)
        os.makedirs(folder, exist_ok=True)
        want = tuple(cfls or DEFAULT_CFLS)
        for tr in resolve_trackers(TRACKERS):
            path = os.path.join(folder, stress_filename(tr, case, n))
            ds = read_netcdf(path) if os.path.isfile(path) else None
            if ds is None or int(ds.attrs.get("cycles", -1)) != cycles or \
                    not np.allclose(sorted(ds.cfl.values), sorted(want)):
                write_netcdf(stress_tracker(tr, case, n, want, cycles, log=log), path, announce=False)


def load_page_stress(runs) -> dict:
    """The stress files of :data:`STRESS` found under ``runs`` (``{case: [datasets]}``)."""
    from .stress import load_stress

    found = {case: load_stress(stress_folder(runs, case), case, n, cycles) for case, n, cycles, _ in STRESS}
    return {case: sets for case, sets in found.items() if sets}


# ---------------------------------------------------------------------------------------------
# Rows of the rankings
# ---------------------------------------------------------------------------------------------

def _summaries(runs):
    """``[(plan, summary)]`` for the page's sweeps found under ``runs`` (file paths made absolute)."""
    from .figures import load_sweeps

    folders = [(plan, os.path.join(runs, plan.folder)) for plan in page_sweeps()]
    return [(plan, load_sweeps(d)) for plan, d in folders if os.path.isfile(os.path.join(d, "summary.nc"))]


def case_rows(summaries, case, n) -> list:
    """Every ranked row for ``case`` at ``n``: the defaults of every tracker, then the option rows."""
    from .ranking import rank, ranking_rows

    rows, seen = [], set()
    for plan, s in summaries:
        if case not in s.case.values or n not in s.n.values:
            continue
        for r in ranking_rows(s, case, n, plan.params):
            if r["tracker"] in seen or r["status"] == "not run":
                continue
            seen.add(r["tracker"])
            rows.append(r)
    return rank(rows)


def verdict(row) -> str:
    """met / missed by x% against the published counterpart (same definition), or ''."""
    q = row["ours_over_published"]
    if not np.isfinite(q):
        return ""
    if q <= 1.0:
        return "met"
    pct = 100 * (q - 1)
    return f"missed by {pct:.0f}%" if pct >= 1 else f"missed by {pct:.1f}%"  # 1.004 is not "missed by 0%"


# ---------------------------------------------------------------------------------------------
# Files of the results folder: what each holds and which command makes it
# ---------------------------------------------------------------------------------------------

REPORT_CMD = "trackbench report --runs runs/page --out results --html results"
#: Every file the results folder may hold: section, caption (what it shows and how to read it), command.
FILES = {
    "README.md": ("page", "this page", REPORT_CMD),
    "index.html": ("page", "this page as HTML", REPORT_CMD),
    "fig1_translation_setup.png": (
        "paper", "**Fig. 1, the translation's set-up**: (a) the velocity field, "
        "(b) the exact cell fractions of the square on the 100 x 100 grid, (c) the marker particles at spacing "
        "0.01 and (d) the boundary markers (red) apart from the interior ones.", REPORT_CMD),
    "fig2_translation.png": (
        "paper", "**Fig. 2, the translated square** at n = 100: each column one tracker, "
        "each row one output time; solid, the tracker's interface; dashed, the exact square. Hirt-Nichols and FCT "
        "carry the axis-aligned square exactly, and the marker particles nearly so (E at round-off); flair, youngs "
        "and the level set round its corners.", REPORT_CMD),
    "fig3_rotation_setup.png": (
        "paper", "**Fig. 3, the slotted disk's set-up**: the rigid rotation, the exact cell "
        "fractions of the disk, its marker particles and the marked boundary.", REPORT_CMD),
    "fig4_rotation.png": (
        "paper", "**Fig. 4, the slotted disk** after a quarter and a half turn at n = 100, "
        "zoomed on the slot (the first column shows the whole disk and the zoomed box); dashed, the exact disk. "
        "Read the slot's walls and corners, where the methods differ: fct and hirt-nichols leave wavy walls, flair, "
        "youngs and the level set round the corners by about a cell, and the marker polygon keeps them.", REPORT_CMD),
    "fig5_shear_setup.png": (
        "paper", "**Fig. 5, the reversing shear's set-up**: Rudman's vortex, the circle's "
        "exact cell fractions, its markers and the marked boundary.", REPORT_CMD),
    "fig6_shear.png": (
        "paper", "**Fig. 6, the reversing shear** at n = 100. At t = 1 s, the turning "
        "point, no exact shape is known: the dotted curve there is the marker particles' interface, a reference "
        "drawn for the eye, not an error measure. At t = 2 s the exact circle (dashed) is back and E is measured.",
        REPORT_CMD),
    "pareto.png": (
        "cost", "**Cost against accuracy.** Each panel one case; each line one tracker across n = 50, 100, 200 "
        "(marker size grows with n); run time of the advance calls against E at the last output, log-log. Lower "
        "left is better; the dotted staircase is the Pareto frontier of the volume methods; the marker particles "
        "(dashed, hollow) stand apart from it.", REPORT_CMD),
    "convergence.png": (
        "cost", "**Convergence.** E at each case's last output against n, log-log, with the least-squares order p "
        "(E ~ n^-p) in each legend. Errors below 1e-10 are round-off (a tracker exact on that case): drawn hollow in "
        "the grey band and left out of the fit.",
        REPORT_CMD),
    "errors.md": ("data", "every error at every grid and the published values beside ours, as tables", REPORT_CMD),
    "errors.csv": ("data", "the long table behind errors.md: case, tracker, n, time, E, E_abs, volume error, run "
                   "time, published value", REPORT_CMD),
    "baseline.nc": ("data", "the CI gate's baseline: every tracker on every preset at n = 32 (`trackbench check "
                    "--baseline results/baseline.nc`)", "trackbench check --baseline results/baseline.nc --write"),
}
_SPHINV = "python -m benchmarks.sph_investigate --out results --keep runs/page/sph-onoff"
_PHYS = "python -m benchmarks.sph_physical --runs out/sph_physical --out results"
_NOTE_PAPER = "docs/notes/2026-12-24-sph-droplet-paper.md"
_NOTE_PHYS = "docs/notes/2026-12-24-sph-physical-droplet.md"
FILES.update({
    "fig7_droplet.png": (
        "sph", "**Fig. 7, the droplet as printed** (Li et al. 2011, Fig. 7) at 21-33 ms: the fluid particles "
        "(grey), the free-surface particles found by the paper's column method (red) and by Marrone et al. 2010 "
        "(blue rings). Read the bottom layer: the column method, read literally, flags it too, so a curve through "
        "its particles in x order zig-zags between top and bottom; particles past the wall's end are counted at "
        "the edge.", _SPHINV),
    "spread.png": (
        "sph", "**Spreading of the droplet**, as printed and with one ingredient changed: base radius and height "
        "against time, 18-35 ms. The paper's model is the black dashed reference (surface tension off coincides "
        "with it); the dotted lines are the paper's maximum spread (24 ms) and end of rebound (33 ms). No run "
        "that keeps the energy budget shows the paper's rebound; the one that recoils (CSF on the zig-zag "
        "surface) injects energy.", _SPHINV),
    "sph_spread_more.png": (
        "sph", "**The other on/off runs and probes** (wall force, image particles, artificial viscosity, sound "
        "speed, surface tension as a boundary condition), drawn as in the figure above; runs that leave the "
        "height axis are ones whose energy budget broke.", _SPHINV),
    "sph_convergence_paper.png": (
        "sph", "**Resolution study of the paper's configuration**: base radius against time at 556, 2220 and 8896 "
        "particles. With the artificial viscosity fixed, a finer h means less viscosity and faster spreading: "
        "the curves do not converge (RMS differences in the title).",
        "python -m benchmarks.sph_convergence --config paper --out results"),
    "sph_convergence_remedy.png": (
        "sph", "**Resolution study with delta-SPH**, a small artificial viscosity and a viscosity that dominates "
        "it (fixed dt): the differences between successive resolutions shrink, about first order, until the "
        "film reaches the wall's end near 27 ms.",
        "python -m benchmarks.sph_convergence --config remedy --out results"),
    "sph_convergence_remedy-adaptive.png": (
        "sph", "**The same with the adaptive step**: the energy budget closes, but the early-time differences no "
        "longer shrink.", "python -m benchmarks.sph_convergence --config remedy-adaptive --out results"),
    "sph_physical.png": (
        "sph", "**The physical droplet's resolution series** (26.6 to 212 particles per diameter): base radius "
        "of the particles within 3 dx of the wall (left) and within a fixed 1.13 mm (right) against time, with "
        "the extrapolated curve and its band, the paper's model and Wagner's 2D law. On the fixed band the "
        "differences shrink at every level; on the 3 dx band only on the three finest.", _PHYS + " --levels 1 2 4 8"),
    "sph_physical_no_balance.png": (
        "sph", "**The physical series without the wall cohesion balance**, drawn as above: the lamella lifts off "
        "the wall and the coarse levels do not converge.",
        _PHYS + " --set wall_cohesion=none --tag _no_balance"),
    "sph_physical_cohesive_pressure.png": (
        "sph", "**The physical series with the cohesive-pressure wall** instead of the balance, drawn as above: "
        "neutral at rest, but its film reaches the wall line and the series does not converge in the impact.",
        _PHYS + " --levels 1 2 4 8 --set wall_cohesion=pressure "
        "--tag _cohesive_pressure"),
    "sph_physical_early.png": (
        "sph", "**The first 0.3 ms after contact**, against Wagner's 2D law, log-log: the half-width of the "
        "lowest particle layer against the time since the analytic contact, at four resolutions and two sound "
        "speeds. Between the grey lines (20-60 us) the finest runs follow 2 sqrt(R V t).",
        "python -m benchmarks.sph_physical --early-impact --out results"),
    "vof3d_cost.png": (
        "speed", "**Cost of a step against n in 3D**: youngs on LeVeque's deformation, one thread, log-log, from the "
        "sphere at t = 0 and from the stretched field at T/2; the full grid (dashed) against the active set (solid), "
        "with n^3 and n^2 for reference.",
        "NUMBA_NUM_THREADS=1 python -m benchmarks.vof3d --only cost --big --json results/vof3d_cost.json "
        "--figure results/vof3d_cost.png"),
    "vof3d_shape.png": (
        "3d", "**LeVeque's deformation at 64^3**, youngs (Youngs normals): the iso-surface C = 0.5 at the most "
        "stretched time T/2 = 1.5 and back at T = 3, beside the exact sphere at T (the iso-surface of its exact "
        "cell fractions); marching cubes from scikit-image, drawn with matplotlib. At 64^3 the sheet at T/2 is "
        "thinner than a cell in places, tears into holes, and returns as a sphere with fragments beside it.",
        "NUMBA_NUM_THREADS=1 python -m benchmarks.vof3d --only shape --shape-n 64 --figure results/vof3d_shape.png"),
    "cost_vs_n.png": (
        "speed", "**Cost of a step against n** on the slotted disk, one thread, log-log: the full grid (dashed) "
        "grows as n^2, the active set (solid) as n, so the active set's speed-up grows with n.",
        "NUMBA_NUM_THREADS=1 python -m benchmarks.speed --out results"),
    "pareto_speed.png": (
        "speed", "**E at n = 200 against the time per step** on the slotted disk (default mode, one thread), "
        "the Pareto frontier of the volume and level-set methods circled; the marker particles (red triangle) are "
        "drawn apart, off the frontier.",
        "NUMBA_NUM_THREADS=1 python -m benchmarks.speed --out results"),
    # data
    "bench.json": ("data", "throughput of every tracker, full grid against active set, n = 128-4096, and E at the "
                   "default n (the rows behind the two figures above)",
                   "NUMBA_NUM_THREADS=1 python -m benchmarks.speed --out results"),
    "vof_bench.json": ("data", "the four VOF trackers side by side, n = 128-512 (docs/notes: vof-youngs-fct)",
                       "python -m benchmarks.bench_vof --json results/vof_bench.json"),
    "vof_convergence.json": ("data", "youngs (three normals) and fct at n = 50-400, with orders",
                             "python -m benchmarks.bench_vof --convergence --json results/vof_convergence.json"),
    "vof_ensemble.json": ("data", "the round-off spread of youngs and fct over 7 perturbed starts",
                          "python -m benchmarks.bench_vof --ensemble --json results/vof_ensemble.json"),
    "vof_corners.json": ("data", "where youngs' error sits: the share within 6 cells of the slot's corners",
                         "python -m benchmarks.bench_vof --corners --json results/vof_corners.json"),
    "vof_gap.json": ("data", "the causes tried for the gap to Rudman's figures (placement, stencil weights, "
                     "reconstruction, dilatation)", "python -m benchmarks.vof_gap --json results/vof_gap.json"),
    "vof_hn_flair.json": ("data", "hirt-nichols and flair convergence at n = 50-400",
                          "NUMBA_NUM_THREADS=1 python -m tests.test_vof_flair --out results/vof_hn_flair.json"),
    "vof3d_leveque.json": ("data", "3D: youngs (Youngs and MYC normals) on LeVeque's deformation at 32^3-128^3: "
                           "E_abs at T = 3, volume error and run time, beside the published values and their source "
                           "status (docs/notes: vof-3d)",
                           "NUMBA_NUM_THREADS=1 python -m benchmarks.vof3d --only errors "
                           "--json results/vof3d_leveque.json"),
    "vof3d_leveque_more.json": ("data", "3D: hirt-nichols and fct on LeVeque's deformation at 32^3 and 64^3 (not "
                                "run at 128^3: an estimated 40 min each here), as vof3d_leveque.json",
                                "NUMBA_NUM_THREADS=1 python -m benchmarks.vof3d --only errors "
                                "--more-only --grids 32,64 --json results/vof3d_leveque_more.json"),
    "vof3d_cost.json": ("data", "3D: seconds per step of youngs on LeVeque's deformation, active set against full "
                        "grid, 32^3 to 256^3, interleaved from the same states, bitwise the same fields",
                        "NUMBA_NUM_THREADS=1 python -m benchmarks.vof3d --only cost --big "
                        "--json results/vof3d_cost.json --figure results/vof3d_cost.png"),
    "levelset3d.json": ("data", "3D: the level set (narrow band; the full grid beside it at 32^3) on LeVeque's "
                        "deformation and the 3D translation at 32^3-128^3: E_abs at T, volume change and run time "
                        "(docs/notes: vof-3d, its level-set section)",
                        "NUMBA_NUM_THREADS=1 python -m benchmarks.levelset3d --grids 32,64 --full 32 "
                        "--json results/levelset3d.json && NUMBA_NUM_THREADS=1 python -m benchmarks.levelset3d "
                        "--grids 128 --json results/levelset3d.json --merge"),
    "levelset_errors.csv": ("data", "the level set's E and volume error under each reinitialisation variant",
                            "python -m benchmarks.levelset_errors"),
    "levelset_errors.json": ("data", "the same as levelset_errors.csv, with the run parameters",
                             "python -m benchmarks.levelset_errors"),
    "levelset_bench.json": ("data", "the level set's full grid against its narrow band, n = 256",
                            "python -m benchmarks.bench_levelset --n 256 --repeats 2 "
                            "--json results/levelset_bench.json"),
    "levelset_bench_shear_setting.json": (
        "data", "the same with the shear setting (HJ-WENO5 reinitialisation, 4 steps every 2)",
        "python -m benchmarks.bench_levelset --n 256 --repeats 2 --param reinit_order=5 --param reinit_every=2 "
        "--param reinit_steps=4 --json results/levelset_bench_shear_setting.json"),
    "adaptive_accuracy.json": ("data", "adaptive against fixed time steps at the same Courant number: steps and "
                               "final error of every grid tracker on every time-dependent preset and Basilisk's "
                               "reversed vortex (target E ratio <= 1.05)",
                               "python -m benchmarks.adaptive_accuracy --out results/adaptive_accuracy.json"),
    "undeclared_bench.json": ("data", "an undeclared user field against the declared steady one at 256^2: CPU "
                              "throughput ratio of each tracker (target 0.8) and where a user step's time goes",
                              "python -m benchmarks.bench_undeclared --json results/undeclared_bench.json"),
    "timedep_bench.json": ("data", "time-dependent flows against the same tracker on the steady flow, 256^2",
                           "python -m benchmarks.bench_timedep --trackers youngs,fct,flair,hirt-nichols,levelset "
                           "--steps 100 --rounds 5 --json results/timedep_bench.json"),
    "startup.json": ("data", "start-up cost of a small `trackbench run`",
                     "python -m benchmarks.startup --repeats 7 --json results/startup.json"),
    "sph_timeline.csv": ("data", "one row per on/off run of the droplet as printed: time of maximum spread, "
                         "base radius and height at 24 / 33 / 35 ms, rebound, density range, energy", _SPHINV),
    "sph_detection.csv": ("data", "the column method against Marrone et al. on the falling drop: rim coverage",
                          _SPHINV),
    "sph_dt_scan.csv": ("data", "the stability margin of the paper's fixed dt = 1e-5 s",
                        "python -m benchmarks.sph_investigate --dt-scan --out results"),
    "sph_clumping.csv": ("data", "particle clumping with and without Monaghan's artificial stress",
                         "python -m benchmarks.sph_investigate --clumping --out results"),
    "sph_dambreak_robustness.csv": ("data", "the dam-break front error under one change at a time (paper "
                                    "ingredients)", "python -m benchmarks.sph_dambreak --out results"),
    "sph_physical.csv": ("data", "the physical droplet's base radius against time at each resolution",
                         _PHYS + " --levels 1 2 4 8"),
    "sph_physical.json": ("data", "the physical series' differences, orders, energy and cost per level",
                          _PHYS + " --levels 1 2 4 8"),
    "sph_physical_no_balance.csv": ("data", "the series without the wall cohesion balance",
                                    _PHYS + " --set wall_cohesion=none --tag _no_balance"),
    "sph_physical_no_balance.json": ("data", "its differences, orders and energy",
                                     _PHYS + " --set wall_cohesion=none --tag _no_balance"),
    "sph_physical_cohesive_pressure.csv": ("data", "the series with the cohesive-pressure wall",
                                           _PHYS + " --levels 1 2 4 8 --set wall_cohesion=pressure "
                                           "--tag _cohesive_pressure"),
    "sph_physical_cohesive_pressure.json": ("data", "its differences, orders and energy",
                                            _PHYS + " --levels 1 2 4 8 --set wall_cohesion=pressure "
                                            "--tag _cohesive_pressure"),
    "sph_physical_early.json": ("data", "the early-impact fits against Wagner's law",
                                "python -m benchmarks.sph_physical --early-impact --out results"),
    "sph_physical_energy_works.json": ("data", "the energy budget of the physical droplet, term by term",
                                       "python -m benchmarks.sph_physical --energy-works --out results"),
    "sph_physical_onoff.json": ("data", "the physical droplet with one ingredient changed at a time",
                                "python -m benchmarks.sph_physical --onoff --out results"),
    "sph_physical_shift0.json": ("data", "the finest physical run without particle shifting",
                                 _PHYS + " --levels 8 --set shift=0 --tag _shift0"),
    "sph_sessile.json": ("data", "a drop at rest on the wall: contact angle and lift-off with each wall option",
                         "python -m benchmarks.sph_physical --sessile --out results"),
    "sph_still_tank.json": ("data", "the hydrostatic tank at three resolutions and three draws",
                            "python -m benchmarks.sph_dambreak --still-tank --levels 1 2 4 --draws 3 --out results"),
    "sph_dambreak_physical.json": ("data", "the dam break with the physical configuration against Koshizuka & Oka "
                                   "and Martin & Moyce", "python -m benchmarks.sph_dambreak --physical --out results"),
    "pysph_dambreak.json": ("data", "PySPH's dam_break_2d at three spacings, run side by side for comparison",
                            "python -m benchmarks.peer_pysph_dambreak analyse out/pysph_raw.json --out results"),
    "peer_basilisk.json": ("data", "Basilisk beside youngs on Basilisk's reversed vortex and on the slotted "
                           "disk at equal steps: CPU time, steps and error of each, three interleaved rounds "
                           "(docs/notes: reversed-vortex)",
                           "python -m benchmarks.peer_basilisk run --basilisk /path/to/basilisk/src --levels 7 8 "
                           "--rounds 3 --cflags=-O2 '--cflags=-O3 -march=native' --out results/peer_basilisk.json"),
    "sph_bench.json": ("data", "SPH throughput: lattice, shuffled and developed states",
                       "NUMBA_NUM_THREADS=1 python -m benchmarks.bench_sph --json results/sph_bench.json"),
    "sph_ab.json": ("data", "every SPH scene against the solver before its redesign: the largest differences of the "
                    "state, the series and the energy budget, beside the base's own cell list against its Verlet "
                    "list and one evaluation of the rates",
                    "python -m benchmarks.ab_sph --yardstick --json results/sph_ab.json"),
    "sph_ab_speed.json": ("data", "every SPH scene's run against the solver before its redesign, alternated: CPU "
                          "seconds of the same run in each",
                          "python -m benchmarks.ab_sph --speed --rounds 9 --only droplet-paper droplet-water "
                          "droplet-physical still-tank-whole dam-break laplace-drop-whole sessile-drop-whole disk "
                          "--json results/sph_ab_speed.json"),
    "grid_ab_speed.json": ("data", "every grid tracker's time step against the code before its sweeps and velocity "
                           "sampling were rewritten (f9793f8), side by side and interleaved: CPU microseconds a step "
                           "of each (the best burst of 40 steps over 3 runs of 21), and their ratio",
                           "python -m benchmarks.ab_grid --base CHECKOUT_OF_f9793f8 --timing --rounds 21 --runs 3 "
                           "--json results/grid_ab_speed.json"),
    "pysph_speed_default.json": ("data", "whole dam-break runs, ours (the default, physical configuration) against "
                                 "PySPH's dam_break_2d at the same particle counts, alternated: fluid particle-steps "
                                 "per CPU second",
                                 "python -m benchmarks.peer_pysph_dambreak speed --pysph-python PYSPH_VENV/bin/python "
                                 "--refine 2 3 --rounds 3 --json results/pysph_speed_default.json"),
    "pysph_speed_paper.json": ("data", "the same with our paper configuration (artificial viscosity, Lennard-Jones "
                               "wall and images), the like of PySPH's WCSPH",
                               "python -m benchmarks.peer_pysph_dambreak speed --pysph-python PYSPH_VENV/bin/python "
                               "--refine 2 3 --rounds 3 --paper --json results/pysph_speed_paper.json"),
    "sph_bench_speed.json": ("data", "the Verlet list against the cell list, developed dam break",
                             "NUMBA_NUM_THREADS=1 python -m benchmarks.bench_sph --verlet-speed "
                             "results/sph_bench_speed.json --state-dir /tmp/sph_states"),
    "sph_bench_droplet.json": ("data", "the physical configuration's cost per particle-step on the droplet",
                               "python -m benchmarks.bench_sph --droplet-cost results/sph_bench_droplet.json"),
    "sph_bench_dambreak.json": ("data", "the same on the dam break",
                                "python -m benchmarks.bench_sph --dambreak-cost results/sph_bench_dambreak.json"),
    "sph_step_profile.json": ("data", "where an SPH step's time goes (cProfile per kernel)",
                              "NUMBA_NUM_THREADS=1 python -m benchmarks.sph_step_profile --particles 12800 "
                              "--configs paper,default --state-dir /tmp/sph_states "
                              "--json results/sph_step_profile.json"),
})
SECTION_INTROS_SPH = (f"The droplet as printed and in a physical configuration; what each run shows is in the notes "
                      f"on [the droplet as printed](../{_NOTE_PAPER}) and [the physical droplet](../{_NOTE_PHYS}).")


for _png in [name for name in FILES if name.startswith("sph_convergence_")]:
    FILES[_png[:-4] + ".csv"] = ("data", f"the data of {_png}", FILES[_png][2])
for _i, (_case, _n, _cyc, _) in enumerate(STRESS):
    FILES[f"stability_{_case}.png"] = (
        "stability", f"**Stability map, {_case}** ({_cyc} period at n = {_n})" + (
            ": against the Courant number per face component, the final E (x: not stable), the largest volume "
            "drift, and the volume clipped to keep C in [0, 1]. A dotted vertical line marks each tracker's "
            "largest stable Courant number." if _i == 0 else ", drawn as the map above."), REPORT_CMD)


def _notes_dir(out_dir):
    return os.path.normpath(os.path.join(out_dir, os.pardir, "docs", "notes"))


# ---------------------------------------------------------------------------------------------
# The page
# ---------------------------------------------------------------------------------------------

CAVEATS = [
    "**E** is Rudman's normalised error, E = sum |C - C_exact| / sum C_exact(t = 0), summed over the cells "
    "(Rudman 1997); **E_abs** the absolute form sum |C - C_exact| dx dy (Rider & Kothe 1998), in m2. A published "
    "value is compared with ours only on its own definition (`flows/published.py` labels each); where a source "
    "does not say which it tabulates, a cross-paper comparison is good to about 25%.",
    "**The marker particles are Lagrangian markers, not a volume method.** Their E is that of the cell fractions "
    "of the marker polygon; they are ranked for reference and stand apart from the volume methods in the "
    "figures.",
    "**Hirt-Nichols and FCT are exact on an axis-aligned translation**: a square moved along the grid's axes by "
    "whole-cell fluxes keeps its fractions to round-off (E ~ 1e-16 on paper-translation). That is a property of "
    "the test, not a ranking.",
    "**The Courant number** is counted per face component, max over faces of |u_f| dt / h, as split VOF codes "
    "count it (Rudman 1997's step counts; Basilisk's `timestep()`). The vector form |u| dt / min(dx, dy) is up "
    "to sqrt 2 larger for the same dt; each netCDF file holds both (`courant`, `courant_vector`).",
    "**Run time** is the time in the tracker's advance calls (numba compilation excluded), one configuration at a "
    "time on a shared machine: read ratios, not absolute speeds. **M cell-steps/s** is n^2 x steps / run time "
    "(the same count for the marker particles, for comparison). `trackbench bench` measures throughput side by "
    "side, interleaved, on one thread.",
    "**Volume error** is the largest |sum C - sum C(t = 0)| / sum C(t = 0) over the outputs.",
    "No published FLAIR figure was found; flair's rows have no counterpart. Li et al. 2011 publish figures, not "
    "error values, for their three cases.",
    "**fct on rudman-shear is one draw of a chaotic result**: its limiter's decisions amplify round-off, so "
    "starts perturbed by 1e-13 give E from 0.132 to 0.159 (`vof_ensemble.json`), and a verdict against Rudman's "
    "1.44e-1 there can go either way. youngs's spread on the same starts is 1e-15.",
]


def _case_blocks(summaries, case, n, describe=True):
    from trackbench.flows import get_case
    from trackbench.flows.published import published

    from .ranking import state_of_the_art

    c = get_case(case)
    pub = published(case, n)
    definition = pub[0].definition if pub else "normalised"
    where = f"; {pub[0].source}, {pub[0].table}" if pub else "; the paper's grid"  # no error values: see CAVEATS
    blocks = [Block("h3", f"{case}, n = {n} ({definition}{where})")]
    if describe:  # a case's description stands at its first grid only
        blocks.append(Block("p", c.description + "."))
    rows = case_rows(summaries, case, n)
    if not rows:
        return blocks + [Block("p", "Not run.")]
    show = "E_abs" if definition == "absolute" else "E"
    # the published counterpart in one cell, blank where there is none (most rows), no column where no row has one
    counter = any(r.get("published_method") for r in rows)
    head = ["rank", "tracker", "E" if show == "E" else "E_abs [m2]"] + \
        ["published counterpart: value, ours / published, verdict"] * counter + \
        ["max volume error", "run time [s]", "M cell-steps/s"]
    table = []
    for r in rows:
        if r["status"] != "ok":
            table.append(["", r["tracker"], r["status"]] + [""] * (len(head) - 3))
            continue
        against = _against(r["published_method"], r["published"], r["ours_over_published"])
        table.append([str(r["rank"]), r["tracker"], _f(r[show])] + [against] * counter +
                     [_f(r["volume_error"], ".1e"), _f(r["runtime_s"], ".2f"), _f(r["M_cell_steps_per_s"], ".0f")])
    blocks.append(Block("table", header=head, items=table))
    best = state_of_the_art(case, n)
    if best is not None:
        rest = [p for p in pub if p.tracker is None and p is not best]
        blocks.append(Block("p", f"State of the art: **{best.method}, {best.value:.3e}**"
                                 + (f" ({best.note})" if best.note else "") + "."
                                 + (f" {len(rest)} other published method{'s' * (len(rest) > 1)}: "
                                    "[errors.md](errors.md)." if rest else "")))
    return blocks


def _against(method, value, q):
    """One table cell: the published counterpart, its value, ours / published and the verdict (blank: none)."""
    return f"{method}: {_f(value)}, {_f(q, '.2f')}, {verdict({'ours_over_published': q})}" if method else ""


def verdict_rows(summaries) -> list:
    """One row per published case and grid: our best volume method, the state of the art, the counterparts."""
    from trackbench.flows.published import published

    from .figures import is_lagrangian
    from .ranking import state_of_the_art

    out = []
    for case, ns in published_grids().items():
        if not published(case):
            continue
        for n in ns:
            rows = [r for r in case_rows(summaries, case, n) if r["status"] == "ok"]
            if not rows:
                continue
            best = state_of_the_art(case, n)
            show = "E_abs" if best is not None and best.definition == "absolute" else "E"
            vol = [r for r in rows if not is_lagrangian(r["tracker"].split()[0])]
            ours = min(vol, key=lambda r: r[show]) if vol else None
            counterparts = "; ".join(f"{r['tracker']} {verdict(r)} ({r['ours_over_published']:.2f})"
                                     for r in rows if r["published_method"])
            out.append([f"{case}, n = {n}", best.definition if best else "",
                        f"{ours['tracker']} {ours[show]:.3e}" if ours else "-",
                        f"{best.method} {best.value:.3e}" if best else "-", counterparts or "none"])
    return out


def _figure_blocks(out_dir, section, names=None):
    """A figure block for each figure of ``section`` in :data:`FILES` (or of ``names``) found in ``out_dir``."""
    return [Block("figure", caption, src=name) for name, (sec, caption, _) in FILES.items()
            if (name in names if names else sec == section) and name.endswith(".png")
            and os.path.isfile(os.path.join(out_dir, name))]


def stability_blocks(out_dir, stress):
    from .stress import stability_table

    blocks, said = [], False
    for case, n, cycles, _ in STRESS:
        if case not in stress:
            continue
        blocks += _figure_blocks(out_dir, "stability", [f"stability_{case}.png"])
        head, rows, intro = stability_table(stress[case])
        if said:  # the criteria are the same for every map: state them once
            intro = intro.split(" (per face component")[0] + "; criteria as above."
        said = True
        keep = [i for i in range(len(head)) if any(row[i] for row in rows)]  # no column that no row fills
        blocks += [Block("p", intro), Block("table", header=[head[i] for i in keep],
                                            items=[[row[i] for i in keep] for row in rows])]
    return blocks


def data_blocks(out_dir, described):
    """Every file of ``out_dir`` not shown above, linked with what it holds and the command that made it."""
    rows, last = [], None
    for name in sorted(os.listdir(out_dir)):
        if name in described or name.startswith(".") or os.path.isdir(os.path.join(out_dir, name)):
            continue
        sec, caption, cmd = FILES.get(name, ("data", "", ""))
        # one command written once for the files listed one after another that it makes
        made = "as above" if cmd and cmd == last else (f"`{cmd}`" if cmd else "")
        last = cmd
        rows.append([f"[{name}]({name})", caption or "(not described)", made])
    return [Block("table", header=["file", "what it holds", "made by"], items=rows)] if rows else []


#: The 3D results the page reads (benchmarks/vof3d.py writes them), in this order; a missing file is skipped.
RESULTS_3D = ("vof3d_leveque.json", "vof3d_leveque_more.json", "levelset3d.json")
#: Our 3D configuration -> the published method it is held against on the same definition: Youngs' normals
#: against Jofre et al.'s Youngs, and the best youngs option (MYC) against LVIRA, the best plane of Jofre et al.
COUNTERPARTS_3D = {"youngs": "Youngs (Jofre et al. 2014)", "youngs normal=myc": "LVIRA (Jofre et al. 2014)"}


def rows_3d(out_dir) -> list:
    """Our rows on LeVeque's deformation from :data:`RESULTS_3D` in ``out_dir`` (the first file's row wins),
    labelled as the 2D rows are (:func:`.ranking.tracker_label`: the tracker and its non-default parameters)."""
    import json

    from .ranking import tracker_label

    out, seen = [], set()
    for name in RESULTS_3D:
        path = os.path.join(out_dir, name)
        if not os.path.isfile(path):
            continue
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
        # levelset3d.json holds rows of several cases, the narrow band's and the full grid's
        rows = data.get("errors") or [dict(r, volume_error=r["volume_change"]) for r in data.get("rows", [])
                                      if r.get("case") == "leveque-deformation" and r.get("narrow_band", True)]
        for r in rows:
            key = (tracker_label(r["tracker"], sorted((r.get("params") or {}).items())), int(r["n"]))
            if key not in seen:
                seen.add(key)
                out.append(dict(r, label=key[0], file=name))
    return out


def _status(p) -> str:
    return "verified" if p.verified else "second-hand"


def _counterpart_3d(row, pub):
    """``(published value, ours / published)`` of the method :data:`COUNTERPARTS_3D` holds ``row`` against."""
    p = next((p for p in pub if p.method == COUNTERPARTS_3D.get(row["label"])), None)
    return p, (row["l1_error_abs"] / p.value if p else float("nan"))


def verdict_rows_3d(out_dir) -> list:
    """Rows of the Verdict table for LeVeque's deformation at each published grid our 3D results reach."""
    from trackbench.flows.published import published_3d

    ours = rows_3d(out_dir)
    out = []
    for n in sorted({int(r["n"]) for r in ours}):
        here = [r for r in ours if int(r["n"]) == n]
        pub = published_3d("leveque-deformation", n)
        if not pub:
            continue
        best = min(pub, key=lambda p: p.value)
        top = min(here, key=lambda r: r["l1_error_abs"])
        counterparts = []
        for r in here:
            p, q = _counterpart_3d(r, pub)
            if p:
                counterparts.append(f"{r['label']} {verdict({'ours_over_published': q})} ({q:.2f}, {_status(p)})")
        out.append([f"leveque-deformation, n = {n}^3", "absolute-3d", f"{top['label']} {top['l1_error_abs']:.3e}",
                     f"{best.method} {best.value:.3e}", "; ".join(counterparts) or "none"])
    return out


def three_d_blocks(out_dir) -> list:
    """The "Three dimensions" section: LeVeque's deformation at 32^3-128^3, ours beside
    :data:`flows.published.PUBLISHED_3D` with each value's source status, verdicts on the same definition."""
    from trackbench.flows import get_case_3d
    from trackbench.flows.published import DEFINITIONS, published_3d

    ours = rows_3d(out_dir)
    case = get_case_3d("leveque-deformation")
    definition = DEFINITIONS.get("absolute-3d", "E = sum |C - C_exact| dx dy dz")
    b = [Block("h2", "Three dimensions"),
         Block("p", f"leveque-deformation: {case.description}. Every value below, ours "
                    f"and published, is the error at T = 3 on one definition, E_abs = {definition}. The "
                    "deformation has no exact shape at T/2. Source status: verified, read in the source itself; "
                    "second-hand, as quoted, the source not read. Ours: CFL 0.25 per face component, one thread, "
                    "from " + ", ".join(f"[{n}]({n})" for n in RESULTS_3D
                                                     if os.path.isfile(os.path.join(out_dir, n)))
                    + "; run times are single wall-clock runs on a shared machine.")]
    if not ours:
        return b + [Block("p", "Not run: `" + FILES["vof3d_leveque.json"][2] + "` writes the rows.")]
    for n in case.grids:
        here = [r for r in ours if int(r["n"]) == n]
        pub = published_3d("leveque-deformation", n)
        b.append(Block("h3", f"leveque-deformation, n = {n}^3"))
        if not here:
            b.append(Block("p", "Not run at this grid."))
        absent = [t for t in dict.fromkeys(r["label"] for r in ours) if t not in {r["label"] for r in here}]
        best = min(pub, key=lambda p: p.value) if pub else None
        table = []
        for r in sorted(here, key=lambda r: r["l1_error_abs"]):
            p, q = _counterpart_3d(r, pub)
            table.append([r["label"], _f(r["l1_error_abs"]), _f(r["volume_error"], ".1e"), _f(r["runtime_s"], ".1f"),
                          _against(p.method, p.value, q) if p else "",
                          f"{r['l1_error_abs'] / best.value:.2f}" if best else ""])
        if table:
            # the state of the art and each value's source status: the Verdict and the published table below
            b.append(Block("table", header=["tracker", "E_abs [m3]", "max volume error", "run time [s]",
                                            "published counterpart: value, ours / published, verdict",
                                            "ours / state of the art"], items=table))
        if here and absent:
            b.append(Block("p", f"Not run at {n}^3: {', '.join(absent)}."))
    # every published value once, in one table over the grids (repeated per grid it doubled the section)
    methods = {}
    for n in case.grids:
        for p in published_3d("leveque-deformation", n):
            methods.setdefault(p.method, {"src": f"{p.source}, {p.table}", "status": _status(p)})[n] = p.value
    if methods:
        b.append(Block("h3", "Published values on LeVeque's deformation"))
        b.append(Block("table", header=["method"] + [f"{n}^3" for n in case.grids] + ["source", "status"],
                       items=[[m] + [_f(v.get(n, float("nan"))) for n in case.grids] + [v["src"], v["status"]]
                              for m, v in methods.items()]))
    b += _figure_blocks(out_dir, "3d")
    return b


def build_page(out_dir, summaries, stress, notes=(), html_here=False) -> list:
    """The page as blocks (see the module docstring); figures must already be in ``out_dir``."""
    from trackbench.provenance import git_commit

    grids = published_grids()
    commit = git_commit()
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d")
    twin = ("The same page as HTML: [index.html](index.html)." if html_here
            else "The same page as HTML: add `--html DIR`.")
    b = [Block("h1", "trackbench results"),
         Block("p", f"Generated by `{REPORT_CMD}` on {when} from commit `{commit[:12]}`: every table and figure "
                    f"below comes from the runs that command keeps (one netCDF file per configuration). {twin} "
                    "What each method is and how each gap was studied is in the research notes (below).")]
    b += [Block("h2", "Verdict"),
          Block("p", "At each published grid: our most accurate volume method, the lowest published value (the "
                     "state of the art), and each tracker of ours that has a published counterpart, with ours / "
                     "published on the same definition (met: at or below it)."),
          Block("table", header=["case and grid", "definition", "our best volume method", "state of the art",
                                 "published counterparts"], items=verdict_rows(summaries) + verdict_rows_3d(out_dir))]
    b += [Block("h2", "Read this first"), Block("ul", items=list(CAVEATS))]
    b += [Block("h2", "Rankings at the published grids"),
          Block("p", "Every registered tracker at its defaults, and the option rows (`youngs normal=myc`, "
                     "`normal=elvira`) beside them; ranked by the error of the published definition. Each row is "
                     "one run: `trackbench run --tracker T --case C --n N [--param key=value]`, or all of them at "
                     "once with `trackbench compare --case C --n N`.")]
    order = [c for c in grids if not c.startswith("paper-")] + [c for c in grids if c.startswith("paper-")]
    for case in order:
        for i, n in enumerate(grids[case]):
            b += _case_blocks(summaries, case, n, describe=i == 0)
    b += three_d_blocks(out_dir)
    b += [Block("h2", "Figures"), Block("h3", "The paper's three tests (Li et al. 2011, Figs. 1-6)")]
    b += _figure_blocks(out_dir, "paper")
    b += [Block("h3", "Cost and convergence")] + _figure_blocks(out_dir, "cost")
    if stress:
        b += [Block("h3", "Stability")] + stability_blocks(out_dir, stress)
    extra = [s for s in dict.fromkeys(v[0] for v in FILES.values()) if s not in ("page", "paper", "cost",
                                                                                  "stability", "data", "3d")]
    for sec in extra:
        blocks = _figure_blocks(out_dir, sec)
        if blocks:
            b += [Block("h3", SECTION_TITLES.get(sec, sec))]
            intro = SECTION_INTROS.get(sec)
            if intro:
                b.append(Block("p", intro))
            b += blocks
    described = {blk.src for blk in b if blk.kind == "figure"} | {PAGE, "index.html"}
    b += [Block("h2", "Data files")] + data_blocks(out_dir, described)
    if notes:
        b += [Block("h2", "Research notes"),
              Block("ul", items=[f"[{t.replace('`', '') or os.path.basename(p)}]({p})" for p, t in notes])]
    b += [Block("h2", "Regenerate"), Block("pre", REGENERATE)]
    return b


#: Titles and introductions of the sections other modules' figures go to.
SECTION_TITLES = {"sph": "The SPH droplet (Li et al. 2011, sec. 3)", "speed": "Speed"}
SECTION_INTROS = {"sph": SECTION_INTROS_SPH}  # the speed figures' captions say how they were measured
REGENERATE = f"""# this page, its figures and tables, and the sweeps and stability maps behind them
# (reused from the runs folder; about 20 min on one core from nothing)
{REPORT_CMD}
# the CI gate's baseline (all trackers, all presets, n = 32)
trackbench check --baseline results/baseline.nc --write
# the benchmark and SPH data files: the command beside each in the table of data files above"""


# ---------------------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------------------

def _alt(caption):
    """A figure's alternative text: the bold head of its caption, without markup."""
    m = re.match(r"\*\*(.+?)\*\*", caption)
    return re.sub(r"[*\[\]`]", "", m.group(1) if m else caption.split(". ")[0]).rstrip(".")


def _md_cell(text):
    return str(text).replace("|", "\\|")


def to_markdown(blocks) -> str:
    out = []
    for blk in blocks:
        if blk.kind in ("h1", "h2", "h3"):
            out += ["#" * int(blk.kind[1]) + " " + blk.text, ""]
        elif blk.kind == "p":
            out += [blk.text, ""]
        elif blk.kind == "ul":
            out += [f"- {item}" for item in blk.items] + [""]
        elif blk.kind == "table":
            out += ["| " + " | ".join(map(_md_cell, blk.header)) + " |", "|" + "---|" * len(blk.header)]
            out += ["| " + " | ".join(map(_md_cell, row)) + " |" for row in blk.items] + [""]
        elif blk.kind == "figure":
            out += [f"![{_alt(blk.text)}]({blk.src})", "", blk.text, ""]
        elif blk.kind == "pre":
            out += ["```sh", blk.text, "```", ""]
    return "\n".join(out)


def _inline(text) -> str:
    """Markdown inline markup (``code``, **bold**, [link](href)) as HTML, everything else escaped."""
    parts = re.split(r"(`[^`]+`)", text)
    out = []
    for part in parts:
        if part.startswith("`") and part.endswith("`") and len(part) > 1:
            out.append(f"<code>{_html.escape(part[1:-1])}</code>")
            continue
        s = _html.escape(part, quote=False)
        s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
        s = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", lambda m: f'<a href="{_html.escape(m.group(2))}">{m.group(1)}</a>', s)
        out.append(s)
    return "".join(out)


STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1200px;margin:2em auto;
 padding:0 1em;color:#222;line-height:1.45}
h1,h2,h3{line-height:1.2} h2{border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;font-size:.88em}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top} th{background:#f3f3f3}
tr:nth-child(even) td{background:#fafafa} td.num{white-space:nowrap;text-align:right}
figure{margin:1.5em 0} figure img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.92em;color:#333;max-width:60em}
code{background:#f4f4f4;padding:0 .2em} pre{background:#f4f4f4;padding:.8em;overflow-x:auto}
"""


def to_html(blocks, notes_href=None) -> str:
    """The page as one HTML document; figures are referenced by file name, beside it."""
    title = next((b.text for b in blocks if b.kind == "h1"), "trackbench results")
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{_html.escape(title)}</title>", f"<style>{STYLE}</style>", "</head>", "<body>"]
    for blk in blocks:
        if blk.kind in ("h1", "h2", "h3"):
            slug = re.sub(r"[^a-z0-9]+", "-", blk.text.lower()).strip("-")
            out.append(f'<{blk.kind} id="{slug}">{_inline(blk.text)}</{blk.kind}>')
        elif blk.kind == "p":
            out.append(f"<p>{_inline(blk.text)}</p>")
        elif blk.kind == "ul":
            out.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in blk.items) + "</ul>")
        elif blk.kind == "table":
            head = "".join(f"<th>{_inline(h)}</th>" for h in blk.header)
            body = "".join("<tr>" + "".join(_td(c) for c in row) + "</tr>" for row in blk.items)
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif blk.kind == "figure":
            out.append(f'<figure><img src="{_html.escape(blk.src)}" alt="{_html.escape(_alt(blk.text))}">'
                       f"<figcaption>{_inline(blk.text)}</figcaption></figure>")
        elif blk.kind == "pre":
            out.append(f"<pre>{_html.escape(blk.text)}</pre>")
    out += ["</body>", "</html>", ""]
    return "\n".join(out)


def _td(cell):
    text = str(cell)
    number = re.fullmatch(r"[-+]?[0-9.]+(e[-+]?\d+)?|-", text)
    return f'<td class="num">{_inline(text)}</td>' if number else f"<td>{_inline(text)}</td>"


def write_html(blocks, out_dir, site) -> str:
    """``site/index.html`` and every file the page links, copied beside it."""
    from trackbench.io import write_text

    os.makedirs(site, exist_ok=True)
    linked = {b.src for b in blocks if b.kind == "figure"}
    for b in blocks:
        for text in [b.text] + [str(c) for row in b.items for c in (row if isinstance(row, list) else [row])]:
            linked |= {m for m in re.findall(r"\]\(([^)]+)\)", text) if "/" not in m}
    for name in sorted(linked):
        src = os.path.join(out_dir, name)
        if os.path.isfile(src) and os.path.abspath(src) != os.path.abspath(os.path.join(site, name)):
            shutil.copyfile(src, os.path.join(site, name))
    html_blocks = blocks
    if os.path.abspath(site) != os.path.abspath(out_dir):
        # links into the repository (docs/notes) hold only beside the page: elsewhere they become plain text
        html_blocks = [dataclasses.replace(b, text=_unlink_outside(b.text), items=[
            [_unlink_outside(str(c)) for c in row] if isinstance(row, list) else _unlink_outside(row)
            for row in b.items]) for b in blocks]
    return write_text(to_html(html_blocks), os.path.join(site, "index.html"), announce=False)


def _unlink_outside(text):
    return re.sub(r"\[([^\]]+)\]\(([^)]*/[^)]*)\)", r"\1 (`\2`)", text)


# ---------------------------------------------------------------------------------------------
# The command
# ---------------------------------------------------------------------------------------------

def note_titles(out_dir) -> list:
    """``[(relative path, first heading)]`` of the research notes, newest first."""
    folder = _notes_dir(out_dir)
    out = []
    for path in sorted(glob.glob(os.path.join(glob.escape(folder), "*.md")), reverse=True):
        with open(path) as fh:
            first = next((line[2:].strip() for line in fh if line.startswith("# ")), "")
        out.append((os.path.relpath(path, out_dir), first))
    return out


def make_report(runs, out_dir, html=None, run=True, workers=1, log=None) -> dict:
    """Everything of the module docstring; returns ``{"page", "html", "figures"}``."""
    from trackbench.io import write_text

    from .figures import make_figures
    from .stress import stability_figure

    log = log or (lambda m: None)
    os.makedirs(out_dir, exist_ok=True)
    if run:
        run_page_sweeps(runs, workers, log)
        run_page_stress(runs, log)
    summaries = _summaries(runs)
    folders = [os.path.join(runs, p.folder) for p, _ in summaries if not p.params]
    if not folders:
        raise ValueError(f"no sweep of the page under {runs}: run without --no-run first")
    from .figures import load_sweeps

    n_fig = PAPER_N if PAPER_N in [int(v) for v in load_sweeps(folders).n.values] else None
    figures = make_figures(folders, out_dir, n=n_fig, log=log)
    stress = load_page_stress(runs)
    for case, sets in stress.items():
        figures.append(stability_figure(sets, os.path.join(out_dir, f"stability_{case}.png")))
    here = bool(html) and os.path.abspath(html) == os.path.abspath(out_dir)
    blocks = build_page(out_dir, summaries, stress, note_titles(out_dir), html_here=here)
    page = write_text(to_markdown(blocks), os.path.join(out_dir, PAGE), announce=False)
    site = write_html(blocks, out_dir, html) if html else None
    return {"page": page, "html": site, "figures": figures, "blocks": blocks}


def cmd_report(args):
    from trackbench.cli import UsageError
    from trackbench.io import check_output_folder

    try:
        check_output_folder(args.out)
        if args.html:
            check_output_folder(args.html)
        res = make_report(args.runs, args.out, args.html, run=not args.no_run, workers=args.workers,
                          log=lambda m: print(m, file=sys.stderr))
    except ValueError as exc:
        raise UsageError(exc.args[0]) from None
    print(f"wrote {res['page']}" + (f" and {res['html']}" if res["html"] else ""))
    return 0


def add_cli(subparsers):
    from trackbench.cli import positive_int

    p = subparsers.add_parser("report", help="the results page: run what it needs, write its figures and README.md",
                              description="Write the results page (OUT/README.md, and --html) from the sweeps and "
                                          "stability maps it needs, running what is missing.")
    p.add_argument("--runs", default=os.path.join("runs", "page"),
                   help="folder that keeps the runs (default runs/page; reused on the next report)")
    p.add_argument("--out", default="results", help="the results folder (default results)")
    p.add_argument("--html", metavar="DIR", help="also write the page as HTML: DIR/index.html and its figures")
    p.add_argument("--no-run", action="store_true", help="use only the runs already there")
    p.add_argument("--workers", type=positive_int, default=1,
                   help="local processes for the sweeps (default 1: run times measured one at a time)")
    p.set_defaults(func=cmd_report)
