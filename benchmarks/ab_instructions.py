"""A/B of the grid trackers' steps in executed instructions, against another checkout (needs valgrind).

    python -m benchmarks.ab_instructions --base /work/wt/base
    python -m benchmarks.ab_instructions --base /work/wt/base --trackers youngs,fct --steps 20 --json I.json

Run times on a shared machine swing by 10-50% between processes (where each process places its
arrays, what the neighbours do to the caches; benchmarks/ab_grid.py --timing), which is more than the
differences one wants to resolve between two revisions of a kernel. The number of instructions a
step executes does not swing: each side's worker runs the configurations of ``ab_grid --timing``
under callgrind (``valgrind --tool=callgrind --cache-sim=no``), with instrumentation off until the
first measured step, and counts the instructions of ``--steps`` steps of each configuration (after
three steps that load its compiled kernels), through callgrind's client requests (a 3-function C
helper compiled with the system's gcc against valgrind/callgrind.h). The same run gives the same
counts on any load. An instruction count is not a run time: it does not see memory stalls, the
width of the vector instructions or the placement effects above, and it counts the Python driver
around the kernels as well; it measures the work a step does.

Each side's numba cache is filled by a native run first, so that no compilation happens under
valgrind. A worker takes 2-10 minutes (the interpreter's start-up runs about 20x slower there).
"""
from __future__ import annotations

import argparse
import glob
import os
import re
import subprocess
import sys
import tempfile

_HELPER = r"""
#include <valgrind/callgrind.h>
void ab_start(void) { CALLGRIND_START_INSTRUMENTATION; CALLGRIND_ZERO_STATS; CALLGRIND_TOGGLE_COLLECT; }
void ab_stop(const char *label) { CALLGRIND_TOGGLE_COLLECT; CALLGRIND_DUMP_STATS_AT(label); }
"""


def worker(jobs_file, helper, steps):
    """Run each configuration of ``jobs_file`` (one ``tracker|mode|case|n`` a line) and, with a
    helper, count the instructions of ``steps`` steps of each."""
    import ctypes
    import json

    import ab_grid          # beside this file: the user fields of every declaration kind
    from trackbench.flows import get_case
    from trackbench.trackers import get_tracker

    users = ab_grid._user_fields()
    lib = ctypes.CDLL(helper) if helper else None
    with open(jobs_file) as f:
        jobs = [json.loads(line) for line in f if line.strip()]
    for job in jobs:
        case = users[job["case"]] if job["case"] in users else get_case(job["case"])
        cls = get_tracker(job["tracker"])
        trk = cls(case.grid(job["n"]), **job["params"])
        trk.initialize(case.shape)
        times = [(seg.t0 + k * seg.dt, seg.dt) for seg in case.schedule(job["n"]) for k in range(seg.steps)]
        if len(times) < 3 + steps:
            raise SystemExit(f"{job}: only {len(times)} steps in its schedule")
        for t, dt in times[:3]:
            trk.advance(case.flow, t, dt)
        if lib:
            lib.ab_start()
        for t, dt in times[3:3 + steps]:
            trk.advance(case.flow, t, dt)
        if lib:
            lib.ab_stop(job["label"].encode())


def _count(python, cache_dir, jobs_file, helper, steps, out_dir, label):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    if cache_dir:
        env["NUMBA_CACHE_DIR"] = cache_dir
    me = os.path.abspath(__file__)
    args = ["--worker", jobs_file, "--steps", str(steps)]
    # Run from a neutral folder, so that each interpreter imports its own installed checkout.
    cwd = tempfile.gettempdir()
    print(f"{label}: filling the numba cache (native run)", flush=True)
    subprocess.run([python, me, *args], env=env, cwd=cwd, check=True)
    print(f"{label}: counting under callgrind", flush=True)
    subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--collect-atstart=no",
                    "--cache-sim=no", f"--callgrind-out-file={out_dir}/{label}.%p", python, me, *args,
                    "--helper", helper], env=env, cwd=cwd, check=True, stderr=subprocess.DEVNULL)
    counts = {}
    for path in glob.glob(os.path.join(out_dir, f"{label}.*.*")):
        with open(path) as f:
            text = f.read()
        which = re.search(r"^desc: Trigger: Client Request: (.*)$", text, re.M)
        total = re.search(r"^(?:summary|totals): (\d+)", text, re.M)
        if which and total:
            counts[which.group(1)] = int(total.group(1)) / steps
    return counts


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", help="the other checkout (with its venv in BASE/.venv)")
    ap.add_argument("--trackers", help="comma-separated subset")
    ap.add_argument("--cases", help="comma-separated subset")
    ap.add_argument("--steps", type=int, default=20, help="steps counted per configuration")
    ap.add_argument("--json", help="write the rows to this JSON file")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--helper", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        return worker(a.worker, a.helper, a.steps)
    if not a.base:
        ap.error("--base is required")
    base_python = os.path.join(a.base, ".venv", "bin", "python")
    if not os.path.exists(base_python):
        ap.error(f"no venv at {base_python}")
    for tool in ("valgrind", "gcc"):
        if subprocess.run(["which", tool], capture_output=True).returncode:
            ap.error(f"{tool} is not installed")
    from benchmarks.ab_grid import label, timing_configurations

    jobs = timing_configurations(a.trackers.split(",") if a.trackers else None,
                                 a.cases.split(",") if a.cases else None)
    import json

    with tempfile.TemporaryDirectory(prefix="trackbench-abi-") as tmp:
        src = os.path.join(tmp, "helper.c")
        helper = os.path.join(tmp, "helper.so")
        with open(src, "w") as f:
            f.write(_HELPER)
        built = subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", helper, src], capture_output=True, text=True)
        if built.returncode:
            sys.exit(f"could not build the callgrind helper (is valgrind's callgrind.h installed?):\n{built.stderr}")
        jobs_file = os.path.join(tmp, "jobs.jsonl")
        with open(jobs_file, "w") as f:
            for job in jobs:
                f.write(json.dumps({**job, "label": label(job)}) + "\n")
        cache = os.path.join(tempfile.gettempdir(), "trackbench-ab-base-numba")
        counts = {"base": _count(base_python, cache, jobs_file, helper, a.steps, tmp, "base"),
                  "new": _count(sys.executable, None, jobs_file, helper, a.steps, tmp, "new")}
    rows = []
    for job in jobs:
        key = label(job)
        b, n = counts["base"].get(key), counts["new"].get(key)
        row = {**job, "base_instructions_per_step": b, "new_instructions_per_step": n,
               "ratio": round(n / b, 4) if b and n else None}
        rows.append(row)
        shown = f"new/base {row['ratio']:5.3f}" if row["ratio"] else "missing"
        print(f"{key}  base {b or 0:12.0f}  new {n or 0:12.0f} instructions/step  {shown}", flush=True)
    if a.json:
        from trackbench.io import write_json

        write_json({"rows": rows, "steps": a.steps, "counter": "callgrind Ir (--cache-sim=no)",
                    "command": "python -m benchmarks.ab_instructions " + " ".join(argv)}, a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
