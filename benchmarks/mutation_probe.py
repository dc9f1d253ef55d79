"""Mutation probe: does the fast test suite catch deliberately planted bugs?

Each mutant is a one-line text patch of the source (a wrong coefficient, a swapped
argument, a dropped term) in the trackers, the flows, the metrics or the SPH
solver. The probe copies the tracked source tree once into a temporary folder
(with ``trackbench/flows`` etc. as links, so that ``PYTHONPATH`` makes the copy
the imported package instead of the editable install), checks that the
unmutated suite passes there, then applies each patch alone, runs
``pytest -x -q`` on the copy (with numba's caches cleared: they do not track
functions inlined from other files) and restores the file. A mutant is caught
when the suite fails. Nothing in the checkout is modified.

Usage::

    python -m benchmarks.mutation_probe                      # every mutant, the whole fast suite
    python -m benchmarks.mutation_probe --only rk4-third-stage,face-velocity-dx-dy
    python -m benchmarks.mutation_probe --tests tests/test_accuracy.py --json out/mutants.json

``--tests`` restricts the suite (faster, but then a mutant that escapes it may
be caught by a test not run: say so when quoting the result).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from benchmarks.outputs import check_outputs

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Top-level folders installed as ``trackbench.NAME`` (pyproject.toml's package-dir).
SUBPACKAGES = ("flows", "trackers", "compare", "sph")


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str
    old: str
    new: str
    what: str
    #: False for a patch of plain Python (no numba kernel inlines it): the numba caches are kept.
    numba: bool = True


MUTANTS = [
    Mutant("rk4-third-stage", "trackers/particles.py", "k3 = f(xy + 0.5 * dt * k2", "k3 = f(xy + 0.5 * dt * k1",
           "particles: RK4's third stage evaluated from k1 instead of k2 (second order)"),
    Mutant("face-velocity-dx-dy", "flows/velocity.py",
           "u_face = (psi[1:, :] - psi[:-1, :]) / grid.dy\n            v_face = -(psi[:, 1:] - psi[:, :-1]) / grid.dx",
           "u_face = (psi[1:, :] - psi[:-1, :]) / grid.dx\n            v_face = -(psi[:, 1:] - psi[:, :-1]) / grid.dy",
           "flows: dx and dy swapped in the face velocities (invisible while dx = dy)"),
    Mutant("weno-weights-swapped", "trackers/levelset/weno.py", "_D0, _D1, _D2 = 0.1, 0.6, 0.3",
           "_D0, _D1, _D2 = 0.3, 0.6, 0.1", "levelset: WENO5 ideal weights of the outer stencils swapped"),
    Mutant("hirt-nichols-no-cf", "trackers/vof/hirt_nichols.py", "    return min(fad * v + cf, fd)",
           "    return min(fad * v, fd)", "hirt-nichols: donor-acceptor flux without the CF correction"),
    Mutant("fct-unlimited-outflow", "trackers/vof/fct.py",
           "rm = min(1.0, max(cl - lo, 0.0) / pout) if pout > 0.0 else 0.0", "rm = 1.0",
           "fct: the Zalesak limiter's outflow factor R- fixed at 1"),
    Mutant("youngs-normal-sign", "trackers/vof/normals.py", "mx = -((b[2, 2] + 2.0 * b[1, 2]",
           "mx = ((b[2, 2] + 2.0 * b[1, 2]", "youngs: x component of the Youngs normal with the wrong sign"),
    Mutant("flair-face-mean", "trackers/vof/flair.py", "    c = 0.5 * (fl + fr)", "    c = 0.5 * (fl + fl)",
           "flair: the face-line mean taken from one side only"),
    Mutant("split-dilatation-sign", "trackers/vof/sweep.py",
           "- cc[U(cb + i)] * (a[U(fb + i)] - a[U(fb + fup + i)])",
           "+ cc[U(cb + i)] * (a[U(fb + i)] - a[U(fb + fup + i)])",
           "split VOF: the Weymouth-Yue dilatation term of the face-flux sweep with the wrong sign"),
    Mutant("shear-reversal-late", "flows/velocity.py", "return 1.0 if t < self.reverse_at else -1.0",
           "return 1.0 if t < 1.02 * self.reverse_at else -1.0", "flows: the shear reverses 2 % late"),
    Mutant("slot-width", "flows/shapes.py", "a = 0.5 * self.slot_width", "a = 0.45 * self.slot_width",
           "flows: the slotted disk's slot 10 % narrower"),
    # (Rudman's L1 normalised by the exact fractions at t instead of t = 0 is no mutant: on the rigid
    # motions and the returning shear both sums are the body's exact area, so nothing observable changes.)
    Mutant("volume-error-sign", "compare/metrics.py", "return float((c.sum() - total) / total)",
           "return float((total - c.sum()) / total)", "metrics: relative volume change with the wrong sign"),
    Mutant("kernel-normalisation", "sph/kernels.py",
           "    s = 10.0 / (7.0 * math.pi * h * h)\n    t = max(2.0 - q, 0.0)",
           "    s = 10.0 / (7.0 * h * h)\n    t = max(2.0 - q, 0.0)",
           "sph: cubic-spline kernel value without its 1/pi"),
    Mutant("tait-exponent", "sph/eos.py", "out[i] = b * (r2 * r2 * r2 * r - 1.0) + p_atm",
           "out[i] = b * (r2 * r2 * r2 - 1.0) + p_atm", "sph: Tait pressure with exponent 6 instead of 7"),
    Mutant("sph-gravity-half", "sph/solver.py", "rates.finish(A, S, nf, c, p.g,",
           "rates.finish(A, S, nf, c, 0.5 * p.g,", "sph: half the gravity"),
    Mutant("rotation-exact-sense", "flows/velocity.py", "return RigidMotion(self.omega * t, self.centre, (0.0, 0.0))",
           "return RigidMotion(-self.omega * t, self.centre, (0.0, 0.0))",
           "flows: the exact solution of the rotation turns the wrong way"),
    # The gate, the run's measurements, the sweep, the files and the contract checks (plain Python).
    Mutant("gate-nan-now-passes", "compare/gate.py", "                            if not np.isfinite(nv):\n",
           "                            if False:\n", "gate: a NaN now where the baseline has a number is not a "
           "regression (it compares as neither better nor worse)", numba=False),
    # (A check that gates 0 values is refused twice over, by Report.ok and by the "nothing" row that
    # says why; removing either alone changes nothing observable, so neither is a mutant.)
    Mutant("gate-fewer-than-recorded-passes", "compare/gate.py",
           "elif recorded is not None and compared < int(recorded) and not rep.regressed:", "elif False:",
           "gate: fewer values gated than the baseline recorded passes", numba=False),
    Mutant("gate-baseline-holes-ignored", "compare/gate.py", "    if holes:\n        raise BaselineHoles(holes)",
           "    if False:\n        raise BaselineHoles(holes)",
           "gate: a baseline NaN where a value is expected is taken as nothing to compare", numba=False),
    Mutant("gate-last-output-only", "compare/gate.py",
           "for k, (bv, nv) in enumerate(zip(bv_all, nv_all)):",
           "for k, (bv, nv) in list(enumerate(zip(bv_all, nv_all)))[-1:]:",
           "gate: only each configuration's last output is compared", numba=False),
    Mutant("gate-rtol-tenfold", "compare/gate.py", "elif nv > bv * (1 + rtol) + atol:",
           "elif nv > bv * (1 + 10 * rtol) + atol:", "gate: regressions gated at ten times --rtol", numba=False),
    Mutant("l1-denominator-at-t", "compare/run.py", 'rec["l1"] = metrics.l1_error(c, ce, exact0)',
           'rec["l1"] = metrics.l1_error(c, ce, ce)',
           "run: Rudman's E normalised by the exact volume at t instead of t = 0", numba=False),
    Mutant("l1-denominator-tracker", "compare/run.py", 'rec["l1"] = metrics.l1_error(c, ce, exact0)',
           'rec["l1"] = metrics.l1_error(c, ce, c_start)',
           "run: Rudman's E normalised by the tracker's initial volume instead of the exact one", numba=False),
    Mutant("volume-error-against-exact", "compare/run.py",
           'rec["volume_error"] = metrics.volume_error(c, c_start)',
           'rec["volume_error"] = metrics.volume_error(c, exact0)',
           "run: the volume change measured against the exact initial fractions, not the tracker's own",
           numba=False),
    Mutant("nan-fractions-unchecked", "compare/run.py",
           "bad = int(c.size - np.count_nonzero(np.isfinite(c)))", "bad = 0",
           "run: NaN fractions with a finite state() pass as a run that went well", numba=False),
    Mutant("resume-trusts-file-names", "compare/sweep.py", "why = mismatch(cfg, attrs)", 'why = ""',
           "sweep: a file under a configuration's name is reused whatever it records", numba=False),
    Mutant("temp-file-left-on-failure", "trackbench/io.py", "                os.unlink(tmp)\n",
           "                pass\n", "io: a failed or interrupted write leaves its temporary file", numba=False),
    Mutant("schedule-steps-floor", "flows/case.py", "steps = max(1, math.ceil((t1 - t0) / dt * (1 - 1e-12)))",
           "steps = max(1, math.floor((t1 - t0) / dt))",
           "flows: an interval split into floor(interval / dt) steps, so steps exceed the requested one",
           numba=False),
    Mutant("circle-area", "flows/shapes.py", "return math.pi * self.radius ** 2",
           "return math.pi * self.radius ** 2 * (1 + 1e-3)", "flows: the circle's exact area 0.1 % high",
           numba=False),
    Mutant("fraction-cache-ignores-grid", "flows/fractions.py",
           "key = (shapely.to_wkb(polygon), np.asarray(grid.x_faces).tobytes(), np.asarray(grid.y_faces).tobytes())",
           "key = (shapely.to_wkb(polygon),)",
           "flows: the cell-fraction cache returns a polygon's fractions on the previous grid", numba=False),
    Mutant("fraction-no-neighbour-candidates", "flows/fractions.py",
           "        for dj in range(3):\n            for di in range(3):",
           "        for dj in (1,):\n            for di in (1,):",
           "flows: only the cells holding a boundary sample are clipped (not their neighbours)", numba=False),
    Mutant("coarse-grid-accepted", "flows/case.py", "if across < MIN_CELLS_ACROSS:", "if across < 0:",
           "flows: a grid with the body under 1.5 cells across is run", numba=False),
    Mutant("plugin-takes-builtin-name", "trackers/registry.py", "key=lambda e: (not _is_builtin(e), e.name)",
           "key=lambda e: e.name", "registry: entry points loaded by name alone, so a plugin can take 'youngs'",
           numba=False),
    Mutant("work-budget-per-step", "trackbench/budget.py", "if steps * cells > CELL_STEP_BUDGET:",
           "if steps > CELL_STEP_BUDGET:", "budget: the work budget counts time steps, not cell-steps",
           numba=False),
    Mutant("accuracy-floor-off", "trackbench/testing.py", "assert got < ACCURACY_FRACTION * frozen",
           "assert got < 10 * ACCURACY_FRACTION * frozen",
           "testing: the accuracy floor lets a tracker that never moves the body pass", numba=False),
]


def tracked_files(root=ROOT) -> list:
    out = subprocess.run(["git", "-C", root, "ls-files"], capture_output=True, text=True, check=True).stdout
    return [p for p in out.splitlines() if p and not p.startswith((".venv/", "out/"))]


def make_copy(dest, root=ROOT) -> str:
    """The tracked tree under ``dest``, importable as ``trackbench`` with ``PYTHONPATH=dest``."""
    for rel in tracked_files(root):
        src = os.path.join(root, rel)
        if not os.path.isfile(src):
            continue
        target = os.path.join(dest, rel)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copy2(src, target)
    for sub in SUBPACKAGES:
        link = os.path.join(dest, "trackbench", sub)
        if not os.path.lexists(link):
            os.symlink(os.path.join("..", sub), link)
    return dest


def clear_numba_cache(copy):
    """Remove numba's cache files from the copy.

    ``cache=True`` keys a kernel's cache on its own file only: a kernel in
    youngs.py that inlines a function of normals.py keeps the unmutated code
    after normals.py is patched. Every mutant therefore compiles afresh.
    """
    for folder, _, names in os.walk(copy):
        for name in names:
            if name.endswith((".nbi", ".nbc")):
                os.unlink(os.path.join(folder, name))


def run_suite(copy, tests, timeout):
    env = dict(os.environ, PYTHONPATH=copy, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    tick = time.perf_counter()
    try:
        res = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", "", time.perf_counter() - tick
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", res.stdout, re.M)
    summary = failed[0] if failed else (res.stdout.strip().splitlines() or [""])[-1]
    return res.returncode, summary, time.perf_counter() - tick


def probe(mutants, tests=(), timeout=1800, log=print, check_clean=True) -> list:
    rows = []
    with tempfile.TemporaryDirectory(prefix="trackbench-mutants-") as tmp:
        copy = make_copy(os.path.join(tmp, "src"))
        if check_clean:
            rc, last, secs = run_suite(copy, tests, timeout)
            log(f"unmutated suite: exit {rc} in {secs:.0f} s ({last})")
            if rc != 0:
                raise SystemExit("the unmutated suite does not pass in the copy; the probe would mean nothing")
        for m in mutants:
            path = os.path.join(copy, m.path)
            text = open(path).read()
            if text.count(m.old) != 1:
                rows.append({"name": m.name, "what": m.what, "result": "patch does not apply"})
                log(f"{m.name:32s} PATCH DOES NOT APPLY ({text.count(m.old)} matches in {m.path})")
                continue
            with open(path, "w") as fh:
                fh.write(text.replace(m.old, m.new))
            if m.numba:
                clear_numba_cache(copy)
            try:
                rc, first, secs = run_suite(copy, tests, timeout)
            finally:
                with open(path, "w") as fh:
                    fh.write(text)
            result = "caught" if rc not in (0, 5) else "ESCAPED"
            rows.append({"name": m.name, "what": m.what, "result": result, "exit": rc, "by": first,
                         "seconds": round(secs, 1)})
            log(f"{m.name:32s} {result:8s} {secs:6.0f} s  {first}")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help="comma list of mutant names (default: all)")
    ap.add_argument("--tests", nargs="*", default=[], help="test paths or node ids (default: the whole fast suite)")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds per suite run")
    ap.add_argument("--no-clean-check", action="store_true", help="skip the run of the unmutated suite")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--json", help="write the rows to this JSON file")
    args = ap.parse_args(argv)
    check_outputs(ap, files=(args.json,))   # before the first run
    chosen = MUTANTS
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:32s} {m.path:30s} {m.what}")
        return 0
    if args.only:
        names = [s.strip() for s in args.only.split(",")]
        unknown = sorted(set(names) - {m.name for m in MUTANTS})
        if unknown:
            ap.error(f"unknown mutant(s): {', '.join(unknown)}")
        chosen = [m for m in MUTANTS if m.name in names]
    rows = probe(chosen, args.tests, args.timeout, check_clean=not args.no_clean_check)
    caught = sum(r["result"] == "caught" for r in rows)
    print(f"mutation probe: {caught} of {len(rows)} caught by "
          f"{' '.join(args.tests) if args.tests else 'the fast suite (pytest -x -q)'}")
    if args.json:
        from trackbench.io import write_json

        write_json({"tests": args.tests or "fast suite", "rows": rows}, args.json)
    return 0 if caught == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
