"""The comparative main job: ``trackbench compare [--case C] [--n N] [--trackers all] [--out DIR]``.

Runs every registered tracker (built in or plugin: :func:`trackbench.trackers.available`) on
one case, by default the paper's slotted disk at the paper's n = 100, and prints a ranking:
the shape error E (Rudman's normalised L1 at the case's last output), its absolute form,
the largest volume error, the run time and throughput, and the published counterpart of
:mod:`trackbench.flows.published` on the same definition where one exists. It writes one
netCDF file per tracker, ``summary.nc``, ``ranking.csv`` and the interface figure (the
paper's Fig. 2, 4 or 6 for its own cases) into the output folder, and says how to open them.

The runs go through :func:`trackbench.compare.sweep.run_sweep`, one configuration at a time
by default (the run times are then not inflated by a parallel neighbour, and a tracker
registered in-process is seen), so a rerun reuses the files already there (``--force``
redoes them).
"""
from __future__ import annotations

import os
import sys

import numpy as np

DEFAULT_CASE = "paper-zalesak"
#: The default output folder: ``out/compare/CASE__nN``.
DEFAULT_OUT = os.path.join("out", "compare")
COLUMNS = ("rank", "tracker", "E", "E_abs", "volume_error", "runtime_s", "M_cell_steps_per_s",
           "published_method", "published", "published_definition", "ours_over_published", "status", "file")


def figure_name(case: str, n: int) -> str:
    """The interface figure's file name: the paper's figure name for its cases, else one named by case and n."""
    from .figures import PAPER_FIGURES

    for case_name, stem in PAPER_FIGURES.values():
        if case_name == case:
            return stem + ".png"
    return f"interfaces__{case}__n{n}.png"


def tracker_label(tracker: str, params) -> str:
    """``youngs`` or ``youngs normal=elvira``: the tracker and its non-default parameters."""
    from trackbench.trackers import available

    cls = available().get(tracker)
    defaults = {k: p.default for k, p in cls.all_parameters().items()} if cls is not None else {}
    extra = [f"{k}={v}" for k, v in dict(params).items() if k not in defaults or str(defaults[k]) != str(v)]
    return " ".join([tracker] + extra)


def ranking_rows(summary, case: str, n: int, params=()) -> list:
    """One dict per tracker of ``summary`` on ``case`` at ``n`` (keys :data:`COLUMNS`), ranked by E.

    ``params``: the sweep's tracker parameters, ``((key, value), ...)``, shown in the tracker
    label where they differ from the tracker's defaults. Failed and missing runs rank last.
    """
    from trackbench.flows.published import published

    from .figures import _sel
    from .sweep import STATUS_WORDS, last_output, parse_tracker_label

    k = last_output(summary.time.sel(case=case).values)
    rows = []
    for tr in map(str, summary.tracker.values):
        s = _sel(summary, tracker=tr, case=case, n=n)
        status = STATUS_WORDS[int(s.status)]
        e, e_abs = float(s.l1_error.values[k]), float(s.l1_error_abs.values[k])
        vol = s.volume_error.values
        vol = float(np.nanmax(np.abs(vol))) if np.isfinite(vol).any() else float("nan")
        rt, steps = float(s.runtime_s), float(s.steps)
        rate = steps * n * n / rt / 1e6 if rt > 0 else float("nan")
        # a parameter grid's rows arrive as ``youngs[normal=elvira]`` (sweep.tracker_label)
        name, own = parse_tracker_label(tr)
        label = tracker_label(name, dict(params) | dict(own))
        pub = published(case, n, name) if label == name else []  # a counterpart is a method at its defaults
        row = {"tracker": label, "E": e, "E_abs": e_abs, "volume_error": vol, "runtime_s": rt,
               "M_cell_steps_per_s": rate, "published_method": "", "published": float("nan"),
               "published_definition": "", "ours_over_published": float("nan"), "status": status,
               "file": str(s.file.values) if status != "not run" else ""}
        if pub:
            p = pub[0]
            ours = e if p.variable == "l1_error" else e_abs
            row.update(published_method=p.method, published=p.value, published_definition=p.definition,
                       ours_over_published=ours / p.value if np.isfinite(ours) else float("nan"))
        rows.append(row)
    return rank(rows)


def rank(rows) -> list:
    """``rows`` sorted by E, failed and missing runs last, each with its ``rank`` ('' for those)."""
    rows = sorted(rows, key=lambda r: (r["status"] != "ok", not np.isfinite(r["E"]),
                                       r["E"] if np.isfinite(r["E"]) else 0))
    for i, r in enumerate(rows, 1):
        r["rank"] = i if r["status"] == "ok" else ""
    return rows


def state_of_the_art(case: str, n: int):
    """The lowest published value on ``case`` at ``n`` (a :class:`~trackbench.flows.published.PublishedValue`),
    or None."""
    from trackbench.flows.published import published

    rows = published(case, n)
    return min(rows, key=lambda r: r.value) if rows else None


def fmt_value(v, fmt=".3e") -> str:
    """``v`` in ``fmt``, or "-" where it is not a finite number."""
    return f"{v:{fmt}}" if isinstance(v, float) and np.isfinite(v) else "-"


def format_ranking(rows, case: str, n: int) -> str:
    """The ranking as a plain-text table, with a line on the published values of the case."""
    import textwrap

    from trackbench.flows.published import DEFINITIONS, published, published_cases

    from .figures import is_lagrangian

    head = (f"{'rank':>4s}  {'tracker':24s} {'E':>10s} {'E_abs':>10s} {'volume err':>10s} {'run time':>9s} "
            f"{'M cell-steps/s':>14s}  published counterpart (same definition)")
    out = [head, "-" * len(head)]
    for r in rows:
        if r["status"] != "ok":
            out.append(f"{'':>4s}  {r['tracker']:24s} {r['status']}")
            continue
        pub = (f"{r['published_method']}: {r['published']:.3e} ({r['published_definition']}), "
               f"ours / published = {r['ours_over_published']:.2f}") if r["published_method"] else "none"
        out.append(f"{r['rank']:>4d}  {r['tracker']:24s} {fmt_value(r['E'])} {fmt_value(r['E_abs'])} "
                   f"{fmt_value(r['volume_error'], '.1e'):>10s} "
                   f"{r['runtime_s']:8.3f}s {fmt_value(r['M_cell_steps_per_s'], '14.1f')}  {pub}")
    out.append("")
    notes = ("E: Rudman's normalised L1 error at the last output, " + DEFINITIONS["normalised"].split(" (")[0]
             + "; E_abs: " + DEFINITIONS["absolute"].split(" (")[0] + " [m2]; volume err: the largest |relative "
             "volume change|; run time: the advance calls only (numba compile excluded); M cell-steps/s: grid "
             "cells x steps per second (for marker particles, the same count, for comparison).")
    lagrangian = [r["tracker"] for r in rows if is_lagrangian(r["tracker"].split()[0])]
    if lagrangian:
        notes += (f" {', '.join(lagrangian)}: Lagrangian marker particles, not a volume method; E measures the "
                  "cell fractions of the marker polygon, so it ranks apart from the volume methods.")
    out += textwrap.wrap(notes, 110)
    best = state_of_the_art(case, n)
    if best is not None:
        line = (f"State of the art published for {case} at n = {n}: {best.method}, {best.value:.3e} "
                f"({best.definition}; {best.source}, {best.table}).")
    else:
        grids = sorted({p.n for p in published(case)})
        line = (f"No published error for {case} at n = {n}"
                + (f"; published at n = {', '.join(map(str, grids))} (run with --n)." if grids else
                   " (the paper shows figures, not error values); cases with published values: "
                   f"{', '.join(published_cases())} (--case)."))
    out += textwrap.wrap(line, 110)
    return "\n".join(out)


def write_ranking_csv(rows, path):
    from trackbench.io import write_csv

    return write_csv([{k: (f"{v:.6e}" if isinstance(v, float) else v) for k, v in
                       ((c, r.get(c, "")) for c in COLUMNS)} for r in rows], path, fieldnames=list(COLUMNS),
                     announce=False)


def run_compare(case=DEFAULT_CASE, n=None, trackers="all", out=None, force=False, workers=1, params=None,
                log=None, figure=True) -> dict:
    """Run the comparison and write its files; returns ``{"rows", "folder", "figure", "csv", "summary", "ran",
    "skipped", "failed", "n", "case"}`` (``figure``: False skips drawing the interface figure, None in the result)."""
    from trackbench.flows import get_case

    from .figures import load_sweeps, tracking_figure
    from .sweep import check_budgets, expand, run_sweep

    case_obj = get_case(case)
    n = n or case_obj.n
    out = out or os.path.join(DEFAULT_OUT, f"{case_obj.name}__n{n}")
    configs = expand(trackers, case_obj.name, [n], None, params)
    check_budgets(configs)
    res = run_sweep(configs, out, workers=workers, force=force, log=log)
    summary = load_sweeps([out])
    rows = ranking_rows(summary, case_obj.name, n, configs[0].params if configs else ())
    if figure:
        figure = tracking_figure(summary, case_obj.name, os.path.join(out, figure_name(case_obj.name, n)), n)
    csv_path = write_ranking_csv(rows, os.path.join(out, "ranking.csv"))
    return {"rows": rows, "folder": out, "figure": figure, "csv": csv_path, "summary": res["summary"],
            "ran": res["ran"], "skipped": res["skipped"], "failed": res["failed"], "n": n, "case": case_obj.name}


def _shown(path):
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def where_text(res) -> str:
    """Where each file went and how to open it."""
    folder = _shown(res["folder"])
    ok = [r for r in res["rows"] if r["status"] == "ok"]
    example = _shown(ok[0]["file"]) if ok else os.path.join(folder, "TRACKER__CASE__nN.nc")
    runs = [os.path.basename(r["file"]) for r in res["rows"] if r["file"]]
    lines = [f"Files in {folder}/:"]
    if res["figure"]:
        lines.append(f"  {os.path.basename(res['figure'])}: each tracker's interface over the exact shape "
                     "(an image viewer)")
    lines += ["  ranking.csv: this table; summary.nc: every tracker's errors at every output time "
              "(dims tracker, case, n, output)",
              f"  {len(runs)} runs, one netCDF file per tracker (volume fraction, interface and errors at each "
              f"output time): {', '.join(runs)}",
              "Open a run in Python:",
              f"  import xarray as xr; ds = xr.open_dataset({example!r})",
              "  ds.volume_fraction.isel(time=-1).plot()   # the last output; also ds.l1_error, ds.attrs['runtime_s']"]
    return "\n".join(lines)


def cmd_compare(args):
    from trackbench.cli import UsageError, _parse_params

    params = _parse_params(args.param)
    try:
        from trackbench.flows import get_case

        get_case(args.case)
        res = run_compare(args.case, args.n, args.trackers, args.out, args.force, args.workers, params,
                          log=lambda m: print(m, file=sys.stderr))
    except (ValueError, KeyError) as exc:
        raise UsageError(exc.args[0]) from None
    print(f"{res['case']} at n = {res['n']}: {len(res['rows'])} trackers ranked by E "
          f"({res['ran']} run now, {res['skipped']} reused from {res['folder']}; --force reruns them)")
    print()
    print(format_ranking(res["rows"], res["case"], res["n"]))
    print()
    print(where_text(res))
    return 1 if res["failed"] else 0


def add_cli(subparsers):
    from trackbench.cli import ListedHelp, _case_names, add_param_option, positive_int

    p = subparsers.add_parser("compare", help="run every registered tracker on one case and rank them (the main job)",
                              description="Run every registered tracker on one case (default: the paper's slotted "
                                          "disk at n = 100) and print a ranking by shape error, with run time, "
                                          "throughput and the published counterpart; write each run's netCDF, "
                                          "summary.nc, ranking.csv and the interface figure.")
    p.add_argument("--case", default=DEFAULT_CASE,
                   help=ListedHelp(f"one of: {{choices}} (default {DEFAULT_CASE})", _case_names))
    p.add_argument("--n", type=positive_int, help="cells per edge (default: the case's, 100 for the paper's cases)")
    p.add_argument("--trackers", default="all", help="comma list or 'all' (default: every registered tracker)")
    p.add_argument("--out", help=f"output folder (default: {DEFAULT_OUT}/CASE__nN)")
    p.add_argument("--force", action="store_true", help="rerun the trackers whose files exist")
    p.add_argument("--workers", type=positive_int, default=1,
                   help="local processes (default 1: run times measured one at a time)")
    add_param_option(p, "tracker (applied to the trackers that declare it)")
    p.set_defaults(func=cmd_compare)
