"""A/B of the grid trackers against another checkout: the same outputs bit for bit, and the run times.

    python -m benchmarks.ab_grid --base /work/wt/base               # every configuration at n = 32
    python -m benchmarks.ab_grid --base /work/wt/base --quick       # a few per tracker
    python -m benchmarks.ab_grid --base /work/wt/base --timing      # run times, interleaved, at larger n
    python -m benchmarks.ab_grid --base /work/wt/base --timing --rounds 21 --runs 3 --json T.json
    python -m benchmarks.ab_grid --base OTHER --time-step case      # each case's own stepping, both sides
    python -m benchmarks.ab_grid --base /work/wt/base --instructions  # instructions a step executes (valgrind)

Two worker processes run the configurations: one in the other checkout's venv (``BASE/.venv``,
with its own numba cache folder, so that nothing is written into that checkout) and one in this
interpreter. Each configuration is a whole :func:`trackbench.compare.run_case` (warm-up outside
the timing): every registered grid tracker with every option set it has (normals, split variants,
``mode=full`` and ``mode=active``, narrow band on and off, ...), on every preset and on user
fields of every time declaration (steady, piecewise with ``field_key`` and ``breakpoints``,
separable, undeclared with a stream function, undeclared with velocities only). Every numeric
variable of the two records (the fields at each output time, the errors, the diagnostics) is
compared with ``np.array_equal`` (NaN equal to NaN; -0.0 equal to 0.0) and the differences are
listed with their largest size. Both sides step alike: by default every run takes the fixed schedule
(``time_step="fixed"``, what a revision without adaptive steps does anyway), so that a preset or
user field that steps adaptively by default is compared with the same steps as the other side;
``--time-step case`` lets each side step as its cases declare (against a revision that has adaptive
steps too: the adaptive runs' outputs). With ``--timing`` both workers set each configuration up
(compiled and a few steps in) and then time ``--rounds`` bursts of 40 steps in turn, alternating
which goes first; a burst is timed in the worker's CPU time (``time.process_time``: the other work
on a shared machine does not count, though it still disturbs the caches), and the best burst of
each side (the least disturbed) and their ratio (this checkout over the base) are reported; the
steps timed are the fixed schedule's on both sides (the same ``t`` and ``dt``), so an adaptive
run's step sizing is not in them. ``--runs N`` goes over the whole list N times and keeps each
side's best over all of them.

With ``--instructions`` the timing configurations are counted instead of timed, because run times
here swing by 10-50% between processes (where each places its arrays, what the neighbours do to the
caches), more than the differences between two revisions of a kernel. Each side runs them once
natively (to fill its numba cache) and once under callgrind (``valgrind --tool=callgrind
--cache-sim=no``, instrumentation off until the first counted step), which counts the instructions
of ``--steps`` steps of each, after three that load its kernels, through callgrind's client requests
(a two-function C library, ``counter.so``, built with the system's gcc against valgrind/callgrind.h). The counts are
the same on any load. They are not run times: memory stalls, vector widths and placement are not in
them, and the Python driver around the kernels is. A side takes 5-10 minutes.

Only the public run API (``run_case``, ``flows``) is used, so any two revisions compare.
"""
from __future__ import annotations

import argparse
import glob
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile

import numpy as np

# ---------------------------------------------------------------------------------------------
# The user fields of every declaration kind (defined here, so that both workers have them).


def _user_fields():
    from trackbench import flows

    class Steady(flows.VelocityField):
        """Declared steady (the deforming vortex without its time factor)."""

        time_dependent = False

        def velocity(self, x, y, t=0.0):
            return (np.sin(np.pi * x) ** 2 * np.sin(2 * np.pi * y), -np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2)

        def stream_function(self, x, y, t=0.0):
            return (np.sin(np.pi * x) * np.sin(np.pi * y)) ** 2 / np.pi

    class Piecewise(Steady):
        """Piecewise steady: reversed at t = 1 (``field_key`` and ``breakpoints``)."""

        time_dependent = True

        def _s(self, t):
            return 1.0 if t < 1.0 else -1.0

        def velocity(self, x, y, t=0.0):
            u, v = super().velocity(x, y)
            return self._s(t) * u, self._s(t) * v

        def stream_function(self, x, y, t=0.0):
            return self._s(t) * super().stream_function(x, y)

        def field_key(self, t):
            return self._s(t)

        def breakpoints(self, t_end):
            return [1.0] if t_end > 1.0 else []

    class Separable(flows.SeparableField):
        """Declared separable: cos(pi t / 2) times the steady vortex."""

        def __init__(self):
            super().__init__(Steady())

        def amplitude(self, t):
            return math.cos(math.pi * t / 2.0)

        def exact_motion(self, t):
            return flows.RigidMotion() if abs(t) < 1e-12 or abs(t - 2.0) < 1e-9 else None

    class Undeclared(flows.VelocityField):
        """Nothing declared (as a user writes a field), with a stream function."""

        def velocity(self, x, y, t=0.0):
            a = np.cos(np.pi * t / 2.0)
            return (a * np.sin(np.pi * x) ** 2 * np.sin(2 * np.pi * y),
                    -a * np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2)

        def stream_function(self, x, y, t=0.0):
            return np.cos(np.pi * t / 2.0) * (np.sin(np.pi * x) * np.sin(np.pi * y)) ** 2 / np.pi

        def exact_motion(self, t):
            return flows.RigidMotion() if abs(t) < 1e-12 or abs(t - 2.0) < 1e-9 else None

    class UndeclaredVelocity(Undeclared):
        """Nothing declared, velocities only (face-midpoint values)."""

        stream_function = flows.VelocityField.stream_function

    circle = flows.Circle((0.5, 0.72), 0.15)
    cases = {}
    for name, flow, times in (("user-steady", Steady(), (0.5, 1.0)), ("user-piecewise", Piecewise(), (1.0, 2.0)),
                              ("user-separable", Separable(), (1.0, 2.0)),
                              ("user-undeclared", Undeclared(), (1.0, 2.0)),
                              ("user-velocity", UndeclaredVelocity(), (1.0, 2.0))):
        cases[name] = flows.Case(name, flow, circle, times=times, n=64, cfl=0.25)
    return cases


USER_CASES = ("user-steady", "user-piecewise", "user-separable", "user-undeclared", "user-velocity")

#: Option sets per tracker (each VOF set runs in both modes).
OPTIONS = {
    "youngs": [{}, {"normal": "myc"}, {"normal": "elvira"}, {"split": "fixed"}, {"split": "strang"},
               {"split": "strang", "normal": "elvira"}, {"dilatation": "fraction"}, {"clip": False}],
    "fct": [{}, {"bounds": "box"}, {"split": "strang"}, {"split": "fixed", "bounds": "box"},
            {"dilatation": "fraction"}, {"clip": False}],
    "hirt-nichols": [{}, {"surface_only": False}, {"split": "strang"}, {"emf": 1e-4, "split": "fixed"}],
    "flair": [{}, {"split": "strang"}, {"split": "fixed"}, {"dilatation": "fraction"}],
    "levelset": [{}, {"narrow_band": False}, {"form": "conservative"}, {"scheme": "upwind1"},
                 {"scheme": "upwind1", "integrator": "euler"}, {"node_velocity": "exact"}, {"reinit_order": 5},
                 {"subcell": "subcell"}, {"subcell": "frozen", "band_width": 3.0}, {"reinit_tol": 0.01},
                 {"mass_correction": True}],
    "particles": [{}, {"insert_markers": True}],
}
VOF = ("youngs", "fct", "hirt-nichols", "flair")
QUICK = {"youngs": [{}, {"split": "strang"}], "fct": [{}, {"bounds": "box"}], "hirt-nichols": [{}], "flair": [{}],
         "levelset": [{}, {"narrow_band": False}], "particles": [{}]}


def configurations(quick=False, n=32, trackers=None, cases=None):
    """Every (tracker, params, case, n) of the output comparison."""
    from trackbench.flows import case_names

    table = QUICK if quick else OPTIONS
    out = []
    for name, sets in table.items():
        if trackers and name not in trackers:
            continue
        for params in sets:
            modes = ("active", "full") if name in VOF else (None,)
            for mode in modes:
                p = dict(params, **({"mode": mode} if mode else {}))
                for case in (cases or [*case_names(), *USER_CASES]):
                    out.append({"tracker": name, "params": p, "case": case, "n": n})
    return out


def timing_configurations(trackers=None, cases=None):
    """Configurations for the run-time comparison: defaults and full mode, steady and time-dependent."""
    out = []
    for name in ("youngs", "fct", "hirt-nichols", "flair", "levelset", "particles"):
        if trackers and name not in trackers:
            continue
        modes = ({"mode": "active"}, {"mode": "full"}) if name in VOF else (
            ({}, {"narrow_band": False}) if name == "levelset" else ({},))
        for p in modes:
            for case, n in (("zalesak", 200), ("rudman-shear", 100), ("single-vortex", 128), ("user-undeclared", 128)):
                if (name == "particles" and case != "zalesak") or (cases and case not in cases):
                    continue
                out.append({"tracker": name, "params": p, "case": case, "n": n})
    return out


# ---------------------------------------------------------------------------------------------
# The worker: one configuration per line of stdin, one JSON reply per line of stdout.

def worker():
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    from trackbench import compare
    from trackbench.flows import get_case

    import time

    from trackbench.trackers import get_tracker

    users = _user_fields()
    out = sys.stdout
    sys.stdout = sys.stderr       # nothing else may write to the reply channel
    live = {}
    for line in sys.stdin:
        job = json.loads(line)
        if job.get("op") == "steps":
            # Time ``k`` steps of a live tracker, going on along its run (started afresh at the end).
            trk, case, times, pos = live[job["key"]]
            tick = time.process_time()
            for _ in range(job["k"]):
                if pos == len(times):
                    trk.initialize(case.shape)
                    pos = 0
                trk.advance(case.flow, *times[pos])
                pos += 1
            live[job["key"]][3] = pos
            out.write(json.dumps({"ok": True, "seconds": time.process_time() - tick}) + "\n")
            out.flush()
            continue
        if job.get("op") == "setup":
            case = users[job["case"]] if job["case"] in users else get_case(job["case"])
            cls = get_tracker(job["tracker"])
            cls.warm_up(case, cls.resolve_params(job["params"]))
            trk = cls(case.grid(job["n"]), **job["params"])
            trk.initialize(case.shape)
            times = [(seg.t0 + k * seg.dt, seg.dt) for seg in case.schedule(job["n"]) for k in range(seg.steps)]
            live.clear()
            live[job["key"]] = [trk, case, times, 0]
            out.write(json.dumps({"ok": True, "steps": len(times)}) + "\n")
            out.flush()
            continue
        try:
            case = users[job["case"]] if job["case"] in users else get_case(job["case"])
            ds = compare.run_case(job["tracker"], case, n=job["n"], params=job["params"], warmup=True,
                                  **_time_step(compare.run_case, job.get("time_step", "fixed")))
            data = ds.data if isinstance(getattr(ds, "data", None), dict) else {
                k: (None, ds[k].values, None) for k in ds.data_vars}
            arrays = {k: np.asarray(v[1]) for k, v in data.items() if np.asarray(v[1]).dtype.kind in "fiub"}
            if job.get("path"):
                np.savez(job["path"], **arrays)
            reply = {"ok": True, "runtime_s": float(ds.attrs["runtime_s"]), "steps": int(ds.attrs["steps"])}
        except Exception as exc:  # reported, not fatal: the other side may fail alike
            reply = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
        out.write(json.dumps(reply) + "\n")
        out.flush()


def _time_step(run_case, time_step):
    """``run_case``'s keyword for ``time_step`` ("fixed", or "case": the case's own), where it has one: a
    revision without adaptive steps steps fixed anyway."""
    import inspect

    if time_step == "case" or "time_step" not in inspect.signature(run_case).parameters:
        return {}
    return {"time_step": time_step}


class Worker:
    def __init__(self, python, label, cache_dir=None, cwd=None):
        env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
        if cache_dir:
            env["NUMBA_CACHE_DIR"] = cache_dir
        # Run from a neutral folder, so that each interpreter imports its own installed checkout.
        self.proc = subprocess.Popen([python, os.path.abspath(__file__), "--worker"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env, cwd=cwd or tempfile.gettempdir())
        self.label = label

    def run(self, job):
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the {self.label} worker died")
        return json.loads(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def compare_files(a, b):
    """``[(variable, largest |difference|, cells that differ)]`` of two saved records (empty: identical)."""
    diffs = []
    with np.load(a) as fa, np.load(b) as fb:
        for k in sorted(set(fa.files) | set(fb.files)):
            if k.startswith("diagnostic_t_") and k.endswith("_s"):
                continue           # the level set's timers
            if k not in fa.files or k not in fb.files:
                diffs.append((k, math.inf, -1))
                continue
            x, y = fa[k], fb[k]
            if x.shape != y.shape:
                diffs.append((k, math.inf, -1))
            elif not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
                d = np.abs(x.astype(float) - y.astype(float))
                same = (x == y) | (np.isnan(x) & np.isnan(y)) if x.dtype.kind == "f" else (x == y)
                diffs.append((k, float(np.nanmax(d)) if np.isfinite(d).any() else math.inf, int((~same).sum())))
    return diffs


def label(job):
    p = ",".join(f"{k}={v}" for k, v in sorted(job["params"].items()))
    return f"{job['tracker']:12s} {p:38s} {job['case']:17s} n={job['n']}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="the other checkout (with its venv in BASE/.venv)")
    ap.add_argument("--n", type=int, default=32, help="grid of the output comparison")
    ap.add_argument("--quick", action="store_true", help="a few option sets per tracker")
    ap.add_argument("--trackers", help="comma-separated subset")
    ap.add_argument("--cases", help="comma-separated subset")
    ap.add_argument("--timing", action="store_true", help="compare run times instead of outputs")
    ap.add_argument("--rounds", type=int, default=15, help="--timing: bursts of steps per side")
    ap.add_argument("--runs", type=int, default=1, help="--timing: passes over the configurations (best of all)")
    ap.add_argument("--time-step", choices=("fixed", "case"), default="fixed",
                    help="outputs: fixed steps on both sides (the default), or each case's own time_step")
    ap.add_argument("--instructions", action="store_true",
                    help="count the instructions of the timing configurations' steps (valgrind) instead")
    ap.add_argument("--steps", type=int, default=20, help="--instructions: steps counted per configuration")
    ap.add_argument("--json", help="write the rows to this JSON file")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    argv = sys.argv[1:] if argv is None else argv
    if "--worker" in argv:
        return worker()
    if "--instructions-worker" in argv:
        wp = argparse.ArgumentParser()
        for opt, kind in (("--instructions-worker", str), ("--counter", str), ("--steps", int)):
            wp.add_argument(opt, type=kind)
        w = wp.parse_args(argv)
        return instructions_worker(w.instructions_worker, w.counter, w.steps)
    a = ap.parse_args(argv)
    base_python = os.path.join(a.base, ".venv", "bin", "python")
    if not os.path.exists(base_python):
        ap.error(f"no venv at {base_python}")
    trackers = a.trackers.split(",") if a.trackers else None
    cases = a.cases.split(",") if a.cases else None
    if a.instructions:
        rows = instructions(base_python, timing_configurations(trackers, cases), a.steps)
        rows["command"] = "python -m benchmarks.ab_grid " + " ".join(argv)
        if a.json:
            from trackbench.io import write_json

            write_json(rows, a.json)
        return 0
    cache = os.path.join(tempfile.gettempdir(), "trackbench-ab-base-numba")
    base = Worker(base_python, "base", cache_dir=cache)
    new = Worker(sys.executable, "new")
    rows = []
    try:
        with tempfile.TemporaryDirectory(prefix="trackbench-ab-") as tmp:
            if a.timing:
                rows = timing(base, new, timing_configurations(trackers, cases), a.rounds, a.runs)
                rows["command"] = "python -m benchmarks.ab_grid " + " ".join(argv)
            else:
                jobs = [dict(job, time_step=a.time_step) for job in configurations(a.quick, a.n, trackers, cases)]
                rows = outputs(base, new, jobs, tmp)
    finally:
        base.close()
        new.close()
    if a.json:
        from trackbench.io import write_json

        write_json(rows, a.json)
    return 0


def outputs(base, new, jobs, tmp):
    rows = []
    same = 0
    for k, job in enumerate(jobs):
        pa, pb = os.path.join(tmp, "a.npz"), os.path.join(tmp, "b.npz")
        ra = base.run(dict(job, path=pa))
        rb = new.run(dict(job, path=pb))
        row = {**job, "base_ok": ra["ok"], "new_ok": rb["ok"]}
        if ra["ok"] and rb["ok"]:
            diffs = compare_files(pa, pb)
            row["differences"] = [{"variable": v, "max_abs": m, "count": c} for v, m, c in diffs]
            row["base_s"], row["new_s"] = ra["runtime_s"], rb["runtime_s"]
            same += not diffs
            first = sorted(diffs, key=lambda d: (d[0] != "volume_fraction", d[0] != "volume_error", d[0]))
            shown = "identical" if not diffs else "; ".join(f"{v} {m:.2e} ({c})" for v, m, c in first[:3]) + (
                f" +{len(diffs) - 3} more" if len(diffs) > 3 else "")
        else:
            shown = f"base: {ra.get('error', 'ok')} | new: {rb.get('error', 'ok')}"
            row["errors"] = shown
        print(f"[{k + 1}/{len(jobs)}] {label(job)}  {shown}", flush=True)
        rows.append(row)
    print(f"{same} of {len(jobs)} configurations identical", flush=True)
    return rows


def timing(base, new, jobs, rounds, runs=1, steps=40):
    """Per configuration: both workers set the tracker up (compiled, a few steps in), then take
    ``rounds`` bursts of ``steps`` steps each, alternating which goes first; the best burst of each
    (the least disturbed by other work on the machine) and their ratio are reported. With ``runs`` > 1
    the whole list is run that many times over (each configuration set up afresh each time), and
    each side's best over every run is taken."""
    best = [{"base": [], "new": []} for _ in jobs]
    for run in range(runs):
        for job, kept in zip(jobs, best):
            times = {"base": [], "new": []}
            for w, key in ((base, "base"), (new, "new")):
                rep = w.run({**job, "op": "setup", "key": 0})
                if not rep.get("ok"):
                    raise RuntimeError(f"{key}: {label(job)}: {rep.get('error')}")
                w.run({"op": "steps", "key": 0, "k": 3})
            for r in range(rounds):
                order = ((base, "base"), (new, "new")) if r % 2 == 0 else ((new, "new"), (base, "base"))
                for w, key in order:
                    times[key].append(w.run({"op": "steps", "key": 0, "k": steps})["seconds"] / steps)
            for key in kept:
                kept[key].append(min(times[key]))
            tb, tn = min(times["base"]), min(times["new"])
            print(f"{'' if runs == 1 else f'run {run + 1}: '}{label(job)}  base {tb * 1e6:9.1f} us/step  "
                  f"new {tn * 1e6:9.1f} us/step  new/base {tn / tb:5.2f}", flush=True)
    rows = []
    for job, kept in zip(jobs, best):
        tb, tn = min(kept["base"]), min(kept["new"])
        rows.append({**job, "base_us_per_step": round(tb * 1e6, 2), "new_us_per_step": round(tn * 1e6, 2),
                     "ratio": round(tn / tb, 4),
                     "ratio_per_run": [round(n / b, 4) for b, n in zip(kept["base"], kept["new"])]})
        if runs > 1:
            print(f"best of {runs} runs: {label(job)}  base {tb * 1e6:9.1f}  new {tn * 1e6:9.1f} us/step  "
                  f"new/base {tn / tb:5.2f}", flush=True)
    ratios = [row["ratio"] for row in rows]
    gmean = math.exp(statistics.fmean(math.log(r) for r in ratios))
    print(f"geometric mean new/base {gmean:.3f}, largest {max(ratios):.2f}", flush=True)
    return {"rows": rows, "runs": runs, "rounds": rounds, "steps_per_burst": steps, "clock": "CPU time (process_time)",
            "geometric_mean": round(gmean, 4), "largest": max(ratios)}


# ---------------------------------------------------------------------------------------------
# Executed instructions (--instructions).

_COUNTER_SOURCE = r"""
#include <valgrind/callgrind.h>
void ab_start(void) { CALLGRIND_START_INSTRUMENTATION; CALLGRIND_ZERO_STATS; CALLGRIND_TOGGLE_COLLECT; }
void ab_stop(const char *label) { CALLGRIND_TOGGLE_COLLECT; CALLGRIND_DUMP_STATS_AT(label); }
"""


def instructions_worker(jobs_file, counter, steps):
    """Run each configuration of ``jobs_file`` (JSON lines) ``steps`` steps after three; with a
    ``counter`` library, callgrind counts those steps (one dump per configuration, named by its label)."""
    import ctypes

    from trackbench.flows import get_case
    from trackbench.trackers import get_tracker

    users = _user_fields()
    lib = ctypes.CDLL(counter) if counter else None
    with open(jobs_file) as f:
        jobs = [json.loads(line) for line in f if line.strip()]
    for job in jobs:
        case = users[job["case"]] if job["case"] in users else get_case(job["case"])
        trk = get_tracker(job["tracker"])(case.grid(job["n"]), **job["params"])
        trk.initialize(case.shape)
        times = [(seg.t0 + k * seg.dt, seg.dt) for seg in case.schedule(job["n"]) for k in range(seg.steps)]
        if len(times) < 3 + steps:
            raise SystemExit(f"{job['label']}: only {len(times)} steps in its schedule")
        for t, dt in times[:3]:
            trk.advance(case.flow, t, dt)
        if lib:
            lib.ab_start()
        for t, dt in times[3:3 + steps]:
            trk.advance(case.flow, t, dt)
        if lib:
            lib.ab_stop(job["label"].encode())
    return 0


def _count_instructions(python, cache_dir, jobs_file, counter, steps, out_dir, side):
    """``{label: instructions per step}`` of one side."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    if cache_dir:
        env["NUMBA_CACHE_DIR"] = cache_dir
    args = [os.path.abspath(__file__), "--instructions-worker", jobs_file, "--steps", str(steps)]
    cwd = tempfile.gettempdir()           # a neutral folder: each interpreter imports its own checkout
    print(f"{side}: filling the numba cache (native run)", flush=True)
    subprocess.run([python, *args], env=env, cwd=cwd, check=True)
    print(f"{side}: counting under callgrind", flush=True)
    subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--collect-atstart=no", "--cache-sim=no",
                    f"--callgrind-out-file={out_dir}/{side}.%p", python, *args, "--counter", counter],
                   env=env, cwd=cwd, check=True, stderr=subprocess.DEVNULL)
    counts = {}
    for path in glob.glob(os.path.join(out_dir, f"{side}.*.*")):
        with open(path) as f:
            text = f.read()
        which = re.search(r"^desc: Trigger: Client Request: (.*)$", text, re.M)
        total = re.search(r"^(?:summary|totals): (\d+)", text, re.M)
        if which and total:
            counts[which.group(1)] = int(total.group(1)) / steps
    return counts


def instructions(base_python, jobs, steps):
    """Instructions per step of each configuration on both sides, and their ratio (new / base)."""
    for tool in ("valgrind", "gcc"):
        if subprocess.run(["which", tool], capture_output=True).returncode:
            sys.exit(f"--instructions needs {tool}, which is not installed")
    with tempfile.TemporaryDirectory(prefix="trackbench-abi-") as tmp:
        src, counter = os.path.join(tmp, "counter.c"), os.path.join(tmp, "counter.so")
        with open(src, "w") as f:
            f.write(_COUNTER_SOURCE)
        built = subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", counter, src], capture_output=True, text=True)
        if built.returncode:
            sys.exit(f"could not build counter.so (is valgrind's callgrind.h installed?):\n{built.stderr}")
        jobs_file = os.path.join(tmp, "jobs.jsonl")
        with open(jobs_file, "w") as f:
            for job in jobs:
                f.write(json.dumps({**job, "label": label(job)}) + "\n")
        cache = os.path.join(tempfile.gettempdir(), "trackbench-ab-base-numba")
        base = _count_instructions(base_python, cache, jobs_file, counter, steps, tmp, "base")
        new = _count_instructions(sys.executable, None, jobs_file, counter, steps, tmp, "new")
    rows = []
    for job in jobs:
        b, n = base.get(label(job)), new.get(label(job))
        rows.append({**job, "base_instructions_per_step": b, "new_instructions_per_step": n,
                     "ratio": round(n / b, 4) if b and n else None})
        shown = f"new/base {rows[-1]['ratio']:5.3f}" if rows[-1]["ratio"] else "missing"
        print(f"{label(job)}  base {b or 0:12.0f}  new {n or 0:12.0f} instructions/step  {shown}", flush=True)
    return {"rows": rows, "steps": steps, "counter": "callgrind Ir, --cache-sim=no"}


if __name__ == "__main__":
    sys.exit(main())
