"""Throughput benchmark over the registry: ``trackbench bench [--trackers all] [--case C] [--n 64,128] [--mode both]``.

Every selected tracker advances the same body in the same flow for the same
number of steps, in one process, one numba thread. The configurations (tracker
and mode) are timed in interleaved rounds (A, B, C, then A, B, C again, ...),
so a load spike on a shared machine hits all of them alike; compare the
ratios, not the absolute numbers. Compilation (or the numba cache load) is the
two steps on a 16^2 grid first, reported as ``compile_s`` and excluded from the rounds.

Modes: ``full`` updates every cell; ``active`` is the VOF trackers' active set
(``mode=active``, trackers/vof/active.py) and the level set's narrow band
(``narrow_band=true``). A tracker with neither has one row, mode ``full``.

``--json`` prints a JSON list, one row per (tracker, n, mode): ``tracker``,
``case``, ``n``, ``mode``, ``steps`` (per round), ``cell_steps_per_s`` (n^2 x
steps / the best round's seconds: every cell of the grid is counted, whatever
the mode), ``runtime_s`` (median round), ``runtime_min_s`` (best round),
``compile_s``, ``l1_error`` (Rudman's E at the end of the last round, time ``l1_time``; not the
case's last output),
``peak_memory_mb`` (peak numpy/Python heap while the tracker is built and
warmed up: its arrays and work buffers), ``threads``, plus ``rounds``,
``active_cells`` and ``error``. ``--sph SCENE --particles N`` times whole runs
of the SPH solver instead (:mod:`trackbench.sph.bench`).
``--out FILE.json`` or ``.csv`` keeps the table.

The method-specific studies are scripts of the repository, not of the
installed package: ``python -m benchmarks.bench_vof --n 128`` from a checkout.
"""
from __future__ import annotations

import json
import statistics
import sys
import time as _time
import tracemalloc

import numpy as np

MODES = ("full", "active")
#: Above this many bytes of tracker state in flight at once, the trackers are timed one after the
#: other (each still interleaving its own modes) instead of all together.
INTERLEAVE_BYTES = 1.5e9
#: Grid on which each configuration is compiled (or its numba cache loaded) before it is measured.
WARMUP_N = 16


def mode_params(cls, mode):
    """The tracker parameters that select ``mode`` (full/active), or None if the tracker has no such mode."""
    known = cls.all_parameters()
    if "mode" in known and known["mode"].choices and set(MODES) <= set(known["mode"].choices):
        return {"mode": mode}
    if "narrow_band" in known:
        return {"narrow_band": mode == "active"}
    return {} if mode == "full" else None


def _modes(mode):
    if mode not in (*MODES, "both"):
        raise ValueError(f"--mode must be full, active or both, got {mode!r}")
    return MODES if mode == "both" else (mode,)


def _configs(names, modes, reference) -> list:
    """``(name, mode, class, params)`` of every row to time: each tracker in each of its modes, and its
    numpy reference with ``reference``."""
    from trackbench.trackers import get_tracker

    configs = []
    for name in names:
        cls = get_tracker(name)
        for m in modes:
            params = mode_params(cls, m)
            if params is None or (m == "active" and not params):
                continue
            configs.append((name, m, cls, params))
        ref = getattr(cls, "reference_class", None) if reference else None
        if ref is not None:
            configs.append((name, "numpy", ref, {}))
    return configs


def check_budget(case, plans, steps, rounds, settle, cfl):
    """Refuse, before any tracker is built, a benchmark beyond the memory or the work budget.

    ``plans`` is ``[(n, configs), ...]``. Memory: each configuration's arrays at its ``n``
    (:func:`trackbench.budget.check_memory`; the configurations of one ``n`` are alive together
    unless they are too many, see :data:`INTERLEAVE_BYTES`). Work: every configuration's
    ``settle + rounds x steps`` steps, in cell-steps, against the default budget.
    """
    from trackbench.budget import CELL_STEP_BUDGET, BudgetExceeded, check_memory

    total = 0.0
    for n, configs in plans:
        case.check_resolves(n)
        grid = case.grid(n)
        for _, _, cls, params in configs:
            check_memory(cls, grid, cls.resolve_params(dict(params)), case.shape)
        case.schedule(n, None, cfl)  # a Courant number that gives no usable time step is refused here
        total += (settle + float(rounds) * steps) * len(configs) * grid.nx * grid.ny
    if total > CELL_STEP_BUDGET:
        raise BudgetExceeded(f"the benchmark plans {total:.3g} cell-steps ((--settle + --rounds x --steps) x "
                             f"configurations x cells), over the budget of {CELL_STEP_BUDGET:.0e} (about an hour); "
                             "use fewer --steps, --rounds, trackers or cells")


def bench(trackers="all", case="zalesak", ns=(64, 128), steps=50, rounds=3, cfl=0.25, log=None,
          mode="both", settle=2, reference=False) -> list:
    """Time ``steps`` advance calls per round for every (tracker, mode); return one dict per (tracker, n, mode).

    Each configuration is compiled on a 16^2 grid (``compile_s``), then takes ``settle``
    steps, so the rounds start from a state a few steps in. ``reference`` adds, for every tracker
    with a plain numpy version of its update (``reference_class``), a row of mode ``numpy``.
    """
    from trackbench.flows import cell_fractions, get_case

    from . import metrics
    from .sweep import _numbers, _single_thread, resolve_trackers

    _single_thread()
    import numba

    names = resolve_trackers(trackers)
    case = get_case(case) if isinstance(case, str) else case
    ns = _numbers(ns, int, "--n")
    modes = _modes(mode)
    if steps < 1 or rounds < 1 or settle < 1:
        raise ValueError("--steps, --rounds and --settle must be >= 1")
    log = log or (lambda m: None)
    plans = [(n, _configs(names, modes, reference)) for n in ns]
    check_budget(case, plans, steps, rounds, settle, cfl)
    rows = []
    for n, configs in plans:
        grid = case.grid(n)
        dt = case.schedule(n, None, cfl)[0].dt
        groups = [configs]
        if len(configs) * 10 * 8 * n * n > INTERLEAVE_BYTES:
            groups = [[cf for cf in configs if cf[0] == name] for name in names]
        for group in groups:
            live = []
            for name, m, cls, params in group:
                st = {"name": name, "mode": m, "tracker": None, "times": [], "compile_s": np.nan,
                      "peak": np.nan, "error": "", "t": 0.0}
                if "allow_unstable" in cls.all_parameters():
                    params = dict(params, allow_unstable=True)
                try:
                    # Compile (or load the numba cache) on a small grid first, so that the traced
                    # peak below is the tracker's own arrays and not the compiler's.
                    tick = _time.perf_counter()
                    small = case.grid(WARMUP_N)
                    warm = cls(small, **params)
                    warm.initialize(case.shape)
                    small_dt = case.schedule(WARMUP_N, None, cfl)[0].dt
                    for k in range(2):
                        warm.advance(case.flow, k * small_dt, small_dt)
                    warm.volume_fraction()
                    st["compile_s"] = _time.perf_counter() - tick
                    del warm
                    tracemalloc.start()
                    trk = cls(grid, **params)
                    trk.initialize(case.shape)
                    for k in range(settle):
                        trk.advance(case.flow, k * dt, dt)
                    trk.volume_fraction()
                    st["peak"] = tracemalloc.get_traced_memory()[1] / 2**20
                    st["tracker"], st["t"] = trk, settle * dt
                except Exception as exc:
                    st["error"] = f"{type(exc).__name__}: {exc}"
                finally:
                    tracemalloc.stop()
                live.append(st)
            for r in range(rounds):
                for st in live:
                    trk = st["tracker"]
                    if trk is None:
                        continue
                    try:
                        tick = _time.perf_counter()
                        for k in range(steps):
                            trk.advance(case.flow, st["t"], dt)
                            st["t"] += dt
                        trk.volume_fraction()
                        st["times"].append(_time.perf_counter() - tick)
                    except Exception as exc:
                        st["tracker"], st["error"] = None, f"{type(exc).__name__}: {exc}"
                log(f"bench: n = {n}, {', '.join(sorted({s['name'] for s in live}))}: round {r + 1}/{rounds} done")
            exact0 = cell_fractions(case.shape.polygon(), grid)
            for st in live:
                trk, times = st["tracker"], st["times"]
                ok = trk is not None and len(times) == rounds
                l1 = np.nan
                if ok:
                    shape = case.exact_shape(st["t"])
                    if shape is not None:
                        l1 = metrics.l1_error(np.asarray(trk.volume_fraction()),
                                              cell_fractions(shape.polygon(), grid), exact0)
                best = min(times) if ok else np.nan
                act = getattr(trk, "active", None)
                rows.append({"tracker": st["name"], "case": case.name, "n": n, "mode": st["mode"], "steps": steps,
                             "cell_steps_per_s": float(n * n * steps / best) if ok else np.nan,
                             "runtime_s": float(statistics.median(times)) if ok else np.nan,
                             "runtime_min_s": float(best), "compile_s": float(st["compile_s"]),
                             "l1_error": float(l1), "l1_time": float(st["t"]), "peak_memory_mb": float(st["peak"]),
                             "threads": int(numba.get_num_threads()), "rounds": rounds,
                             "active_cells": int(act.cells(1)) if act is not None and hasattr(act, "cells") else None,
                             "error": st["error"]})
                st["tracker"] = None
            live.clear()
    return rows


def format_rows(rows) -> str:
    lines = [f"{'tracker':14s} {'mode':6s} {'n':>5s} {'s / step':>10s} {'M cell-steps/s':>15s} {'x full':>7s} "
             f"{'E(t_end)':>9s} {'peak MB':>8s}"]
    full = {(r["tracker"], r["n"]): r["runtime_min_s"] for r in rows if r["mode"] == "full" and not r["error"]}
    for r in rows:
        if r["error"]:
            lines.append(f"{r['tracker']:14s} {r['mode']:6s} {r['n']:5d}  failed: {r['error']}")
            continue
        ref = full.get((r["tracker"], r["n"]), np.nan)
        lines.append(f"{r['tracker']:14s} {r['mode']:6s} {r['n']:5d} {r['runtime_min_s'] / r['steps']:10.3e} "
                     f"{r['cell_steps_per_s'] / 1e6:15.2f} {ref / r['runtime_min_s']:7.2f} "
                     f"{r['l1_error']:9.3e} {r['peak_memory_mb']:8.1f}")
    t_b = sorted({round(r["l1_time"], 12) for r in rows if np.isfinite(r.get("l1_time", np.nan))})
    import textwrap

    lines += textwrap.wrap(
              "x full: the full mode's best round time over this row's. E(t_end): Rudman's normalised L1 shape "
              f"error sum|C - C_exact| / sum C_exact(0) at the end of the benchmark's steps (--settle + --rounds x "
              f"--steps), t_end = {', '.join(f'{t:.4g}' for t in t_b) or '?'} s, not at the case's last output "
              "(trackbench run gives that E). peak MB: the largest numpy/Python heap (tracemalloc, MB = 2^20 "
              "bytes) while the tracker is built and takes its --settle steps: its arrays and work buffers.", 110)
    return "\n".join(lines)


def write_rows(rows, path):
    from trackbench.io import write_csv, write_json

    if path.endswith(".json"):
        return write_json(rows, path)
    if path.endswith(".csv"):
        return write_csv(rows, path, lineterminator="\n")
    raise ValueError(f"--out must end in .json or .csv, got {path!r}")


def cmd_bench(args):
    from trackbench.cli import UsageError

    if args.out is not None and not args.out.endswith((".json", ".csv")):
        raise UsageError(f"--out must end in .json or .csv, got {args.out!r}")
    if args.out is not None:
        from trackbench.io import check_output

        check_output(args.out)  # a bad output path is refused before the work, not after it
    log = (lambda m: None) if args.json else (lambda m: print(m, file=sys.stderr))
    try:
        rows = bench(args.trackers, args.case, args.n, args.steps, args.rounds, args.cfl, log=log,
                     mode=args.mode, settle=args.settle, reference=args.numpy)
    except (ValueError, KeyError) as exc:
        raise UsageError(exc.args[0]) from None
    if args.json:
        print(json.dumps(rows, indent=1, default=float))
    else:
        print(f"throughput on {args.case}, {args.steps} steps x best of {args.rounds} interleaved rounds, one thread:")
        print(format_rows(rows))
    if args.out is not None:
        path = write_rows(rows, args.out)
        if not args.json:
            print(f"wrote {path}")
    return 0


def add_cli(subparsers):

    from trackbench.cli import plain, positive_float, positive_int

    p = subparsers.add_parser("bench", help="throughput of every registered tracker, side by side",
                              description=plain(__doc__.split("\n\n")[1]))
    p.add_argument("--trackers", default="all", help="comma list or 'all'")
    p.add_argument("--case", default="zalesak", help="case whose flow and body are advanced")
    p.add_argument("--n", default="64,128", help="comma list of cells per edge (default 64,128)")
    p.add_argument("--steps", type=positive_int, default=50, help="steps per round (default 50)")
    p.add_argument("--rounds", type=positive_int, default=3, help="interleaved rounds; the best is kept (default 3)")
    p.add_argument("--cfl", type=positive_float, default=0.25, help="Courant number (default 0.25)")
    p.add_argument("--mode", default="both", help="full, active or both (default both; see above)")
    p.add_argument("--settle", type=positive_int, default=2,
                   help="steps taken before the rounds (default 2)")
    p.add_argument("--numpy", action="store_true",
                   help="add a row of mode numpy for trackers with a plain numpy version of their update")
    p.add_argument("--json", action="store_true", help="print the rows as a JSON list instead of the table")
    p.add_argument("--out", help="write the table to FILE.json or FILE.csv")
    p.set_defaults(func=cmd_bench)
