"""A/B of the SPH solver against another checkout: same scenes, arrays compared, run times interleaved.

Every spec of :data:`SPECS` (a scene, a resolution, overrides and a short end time; one longer run)
is run by :func:`trackbench.sph.solver.run_scene` in two Python environments, each in a fresh
process: ``--base-python`` (default ``/work/wt/base/.venv/bin/python``, the solver as it was) and
this interpreter.  Each child writes its dataset's arrays to an ``.npz``; the parent compares every
variable (particle frames, time series, energy budget; :data:`GROUPS`) and the numeric attributes,
and reports per spec whether the outputs are bitwise equal, else the largest difference relative to
the variable's scale (:func:`_scale`).  Two yardsticks tell round-off from a change of the
physics: one evaluation of the rates on the base's last state in both versions (the difference a
single step makes), and, with ``--yardstick``, the base's own two neighbour structures (its
Verlet list against its cell list, which differ only in the order of the sums).

    python -m benchmarks.ab_sph [--only NAME ...] [--json results/sph_ab.json]
    python -m benchmarks.ab_sph --speed --rounds 3 [--only ...]     # run times, interleaved
    python -m benchmarks.ab_sph --base-python CHECKOUT/.venv/bin/python --base-spelling new  # this solver as the base

The base side's outputs are kept in ``--keep`` (default ``out/ab_sph``) and reused while the spec is
unchanged (``--force`` reruns them).  ``--speed`` runs each spec in both environments in turn,
``--rounds`` times, each child warming its kernels on a short run of the same scene first, and
reports the CPU time of the timed run (compile and cache loads excluded by the warm-up; CPU
time because the machine is shared) and the ratio.

A spec gives its overrides once, in the keys both versions accept; where the new solver names a
setting differently, ``new`` holds the new spelling.
"""
import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

BASE_PYTHON = "/work/wt/base/.venv/bin/python"
PAPER = dict(wall_model="paper", wall_force=True, images=True, alpha=1.0, beta=2.0, delta=0.0, shift=0.0)

#: name -> (scene, refine, overrides both versions take, the base's own spelling, the new one's)
SPECS = {
    "droplet-paper": ("droplet-paper", 1, dict(t_start=0.0185, t_end=0.0215), {}, {}),
    "droplet-water": ("droplet-water", 1, dict(t_start=0.0185, t_end=0.0215), {}, {}),
    "droplet-paper-set-marrone": ("droplet-paper", 1, dict(
        t_start=0.0185, t_end=0.0205, st_pressure="set", surface_method="marrone", surface_order="angle"), {}, {}),
    "droplet-paper-csf": ("droplet-water", 1, dict(t_start=0.0185, t_end=0.0205, st_model="csf"), {}, {}),
    "droplet-physical": ("droplet-physical", 1, dict(t_end=0.0212), {}, {}),
    "droplet-physical-cell-list": ("droplet-physical", 1, dict(t_end=0.0205, neighbour_skin=0.0), {}, {}),
    "still-tank": ("still-tank", 1, dict(t_end=0.05), {}, {}),
    "still-tank-cell-list": ("still-tank", 1, dict(t_end=0.03, neighbour_skin=0.0), {}, {}),
    "dam-break": ("dam-break", 1, dict(t_end=0.08), {}, {}),
    "dam-break-paper": ("dam-break", 1, dict(PAPER, t_end=0.08), {}, {}),
    "dam-break-molteni-tensile": ("dam-break", 1, dict(PAPER, t_end=0.05, delta=0.1, delta_form="molteni",
                                                       tensile_eps=0.2), {}, {}),
    "laplace-drop": ("laplace-drop", 1, dict(t_end=0.02), {}, {}),
    "sessile-drop": ("sessile-drop", 1, dict(t_end=0.01), {}, {}),
    "sessile-drop-image-wall": ("sessile-drop", 1, dict(
        t_end=0.01, wall_model="paper", wall_force=False, images=True, image_velocity="opposite"),
        dict(st_wetting="mirror", neighbour_skin=0.0, wall_cohesion_balance=False), {}),
    "sessile-drop-cohesive-pressure": ("sessile-drop", 1, dict(t_end=0.01), dict(
        wall_cohesion_balance=False, wall_cohesive_pressure=True), dict(wall_cohesion="pressure")),
    "disk": ("disk", 1, dict(t_end=0.004, output_every=0.001), {}, {}),
    # the longer ones: the whole default dam break at 3200 particles; the paper's droplet to 35 ms,
    # on its 60 mm wall and on the unbounded floor (its jets pass the 60 mm wall's ends)
    "dam-break-r2-whole": ("dam-break", 2, {}, {}, {}),
    "droplet-paper-whole-60mm": ("droplet-paper", 1, {}, {}, dict(wall_length=0.06)),
    "droplet-paper-whole": ("droplet-paper", 1, {}, {}, {}),
    # whole runs of the small scenes, for the speed A/B (the short ones above last a fraction of a second)
    "still-tank-whole": ("still-tank", 1, {}, {}, {}),
    "laplace-drop-whole": ("laplace-drop", 1, {}, {}, {}),
    "sessile-drop-whole": ("sessile-drop", 1, dict(t_end=0.05), {}, {}),
}
#: the variables reported together: the particles' state, the time series, the energy budget
GROUPS = {"state": ("x", "y", "u", "v", "rho", "p"),
          "series": ("base_radius", "wetted_radius", "height", "max_speed", "rho_min", "rho_max", "front",
                     "dt_bound", "n_surface", "n_below_wall", "is_surface"),
          "energy": tuple(f"energy_{k}" for k in (
              "kinetic", "gravity", "elastic", "wall", "surface", "dissipated", "surface_work", "image_work",
              "residual", "surface_mismatch", "dissipated_av", "delta_work", "shift", "residual_physical",
              "surface_contour"))}
#: attributes that are the run's settings (the keys of the configuration, changed in name or in
#: which are written: only the models in use)
PARAMETER_KEYS = ("koshizuka_beta", "column_jump", "st_wetting", "wall_body_force", "wall_slip", "delta_wall",
                  "shift_wall", "wall_cohesion_balance", "wall_cohesive_pressure", "wall_cohesion", "wall_model",
                  "st_model", "wall_layers", "shift_max", "shift_surface", "st_adhesion", "sigma", "images",
                  "wall_force", "wall_d", "wall_r0_factor", "wall_n1", "wall_n2", "wall_spacing", "image_velocity",
                  "wall_reflect", "wall_length", "st_support", "st_pressure", "surface_order", "spline_smoothing",
                  "kappa_clip", "surface_every", "delta_form", "scene_wall_half", "scene_n_wall", "n_wall")
#: attributes that are timings or counts of the implementation, not results
TIMING = ("runtime_s", "cpu_s", "child_cpu_s", "compile_s", "total_s", "particle_steps_per_s", "n_list_builds",
          "n_reorders")


def _child(spec_json, out):
    """Run one spec in this interpreter's trackbench and write its arrays (``out``, .npz); with
    ``state`` in the spec, evaluate the rates once on that kept state instead."""
    spec = json.loads(spec_json)
    from trackbench.sph.scenes import get_scene
    from trackbench.sph.solver import Simulation, run_scene
    over = dict(spec["over"], **spec.get("extra", {}))
    if spec.get("state"):
        st = np.load(spec["state"])
        sim = Simulation(get_scene(spec["scene"], refine=spec["refine"], **over))
        for k in ("x", "y", "u", "v", "rho"):
            getattr(sim, k)[:] = st[f"var:{k}"][-1]
        ax, ay, dr = sim.rates(sim.x, sim.y, sim.u, sim.v, sim.rho)
        np.savez(out, **{"var:ax": ax, "var:ay": ay, "var:drho": dr, "var:rho_sum": sim.rho_sum,
                         "var:gcx": sim.gcx, "var:gcy": sim.gcy}, attrs="{}", status="ok")
        return
    if spec.get("warm"):
        # load (or compile) every kernel the scene uses, so that the timed run measures the loop
        t0 = get_scene(spec["scene"], refine=spec["refine"], **over).params.t_start
        run_scene(get_scene(spec["scene"], refine=spec["refine"], **dict(over, t_end=t0 + 1e-3,
                                                                         output_every=5e-4)))
    c0 = time.process_time()
    ds = run_scene(get_scene(spec["scene"], refine=spec["refine"], **over))
    ds.attrs["child_cpu_s"] = time.process_time() - c0
    arrays = {f"var:{k}": np.asarray(ds[k].values) for k in ds.variables}
    attrs = {k: v for k, v in ds.attrs.items() if isinstance(v, (int, float, np.integer, np.floating))}
    np.savez(out, **arrays, attrs=json.dumps({k: float(v) for k, v in attrs.items()}),
             status=str(ds.attrs.get("status")))


def _run(python, spec, out, warm=False):
    here = os.path.abspath(__file__)
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    r = subprocess.run([python, here, "--child", json.dumps(dict(spec, warm=warm)), os.path.abspath(out)],
                       capture_output=True, text=True, env=env, cwd="/tmp")
    if r.returncode != 0:
        raise RuntimeError(f"{python} failed on {spec['scene']}: {r.stderr.strip().splitlines()[-1:]}")
    return np.load(out)


def _spec(name, side):
    scene, refine, over, base, new = SPECS[name]
    return dict(scene=scene, refine=refine, over=over, extra=new if side == "new" else base)


def _scale(base, name):
    """The scale a difference of variable ``name`` is measured against: its own largest magnitude;
    for an energy, the largest of all energies (J/m); 1 for the budget's dimensionless ratios."""
    if name.startswith("energy_residual") or name.endswith("mismatch"):
        return 1.0
    keys = [k for k in base.files if k.startswith("var:energy_") and not k.startswith("var:energy_residual")
            and not k.endswith("mismatch")] if name.startswith("energy_") else [f"var:{name}"]
    vals = [float(np.nanmax(np.abs(base[k]))) for k in keys if base[k].size and np.isfinite(base[k]).any()]
    return max(vals, default=1.0) or 1.0


def compare(base, new):
    """Per variable: bitwise equal (0.0), or the largest |new - base| relative to :func:`_scale`."""
    rows = {}
    keys = sorted(k for k in set(base.files) | set(new.files) if k.startswith("var:"))
    for k in keys:
        name = k[4:]
        if k not in base.files or k not in new.files:
            rows[name] = "only in " + ("new" if k in new.files else "base")
            continue
        a, b = base[k], new[k]
        if a.shape != b.shape:
            rows[name] = f"shape {a.shape} -> {b.shape}"
            continue
        if a.dtype.kind not in "fiub":
            rows[name] = "equal" if np.array_equal(a, b) else "differs"
            continue
        a = a.astype(float)
        b = b.astype(float)
        if np.array_equal(a, b, equal_nan=True):
            rows[name] = 0.0
            continue
        rows[name] = float(np.nanmax(np.abs(a - b)) / _scale(base, name))
    ab, an = json.loads(str(base["attrs"])), json.loads(str(new["attrs"]))
    attrs = {}
    for k in sorted(set(ab) | set(an)):
        if k in TIMING:
            continue
        if k not in ab or k not in an:
            attrs[k] = "only in " + ("new" if k in an else "base")
        elif ab[k] != an[k] and not (np.isnan(ab[k]) and np.isnan(an[k])):
            attrs[k] = (ab[k], an[k])
    return rows, attrs, (str(base["status"]), str(new["status"]))


def outputs(names, base_python, keep, force=False, log=print, base_only=False, yardstick=False, spelling="base"):
    """Run every spec on both sides and compare; returns one dict per spec.  ``spelling``: the
    base side's spelling of the settings, ``base`` (the start's) or ``new`` (a checkout of this
    solver)."""
    os.makedirs(keep, exist_ok=True)
    res = []
    for name in names:
        sb, sn = _spec(name, spelling), _spec(name, "new")
        key = hashlib.sha1(json.dumps(sb, sort_keys=True).encode()).hexdigest()[:10]
        pb = os.path.join(keep, f"base_{name}_{key}.npz")
        if force or not os.path.exists(pb):
            _run(base_python, sb, pb)
        base = np.load(pb)
        if base_only:
            log(f"{name:32s} base kept in {pb}")
            continue
        pn = os.path.join(keep, f"new_{name}.npz")
        new = _run(sys.executable, sn, pn)
        rows, attrs, status = compare(base, new)
        differ = {k: v for k, v in rows.items() if v != 0.0 and v != "equal"}
        worst = {k: max((v for k2, v in differ.items() if isinstance(v, float) and k2 in group), default=0.0)
                 for k, group in GROUPS.items()}
        params = {k: v for k, v in attrs.items() if k in PARAMETER_KEYS}
        res.append(dict(name=name, bitwise=not differ, status=status, max_rel_diff=worst, variables=differ,
                        attrs={k: v for k, v in attrs.items() if k not in params}, parameter_attrs=params))
        if yardstick and "neighbour_skin" not in {**sb["over"], **sb["extra"]}:
            # the base's own two neighbour structures (Verlet list and cell list): the size of a
            # change of summation order
            sy = dict(sb, extra=dict(sb["extra"], neighbour_skin=0.0))
            py = os.path.join(keep, f"base_cell_list_{name}_{key}.npz")
            if force or not os.path.exists(py):
                _run(base_python, sy, py)
            yrows = compare(base, np.load(py))[0]
            res[-1]["base_cell_list_vs_base"] = {
                k: max((v for k2, v in yrows.items() if isinstance(v, float) and k2 in group), default=0.0)
                for k, group in GROUPS.items()}
        # one evaluation of the rates on the base's last state, in both versions: the per-step difference
        ps = dict(sb, state=os.path.abspath(pb))
        one = {}
        for side, py in (("base", base_python), ("new", sys.executable)):
            one[side] = _run(py, dict(ps, extra=_spec(name, spelling if side == "base" else side)["extra"]),
                             os.path.join(keep, f"rates_{side}_{name}.npz"))
        res[-1]["one_evaluation"] = {k[4:]: float(np.max(np.abs(one["new"][k] - one["base"][k]))
                                                  / max(float(np.max(np.abs(one["base"][k]))), 1e-300))
                                     for k in one["base"].files if k.startswith("var:")}
        line = "outputs bitwise equal" if res[-1]["bitwise"] else ", ".join(
            f"{k} {v:.1e}" for k, v in worst.items())
        if "base_cell_list_vs_base" in res[-1]:
            line += "  (base's cell list vs its list: " + ", ".join(
                f"{k} {v:.1e}" for k, v in res[-1]["base_cell_list_vs_base"].items()) + ")"
        line += f"; one evaluation: {max(res[-1]['one_evaluation'].values()):.1e}"
        log(f"{name:32s} {status[0]:>3s}/{status[1]:<3s} {line}")
    return res


def speed(names, base_python, rounds, keep, log=print, spelling="base"):
    """Loop run times (``runtime_s``) of each spec, base and new in turn, ``rounds`` times."""
    os.makedirs(keep, exist_ok=True)
    res = []
    for name in names:
        t = {"base": [], "new": []}
        for _ in range(rounds):
            for side, py in (("base", base_python), ("new", sys.executable)):
                d = _run(py, _spec(name, spelling if side == "base" else side), os.path.join(keep, f"speed_{side}.npz"),
                         warm=True)
                t[side].append(json.loads(str(d["attrs"]))["child_cpu_s"])
        ratio = [b / n for b, n in zip(t["base"], t["new"])]
        res.append(dict(name=name, base_s=t["base"], new_s=t["new"], speedup_per_round=ratio,
                        speedup_median=statistics.median(ratio)))
        log(f"{name:32s} base {statistics.median(t['base']):7.2f} s  new {statistics.median(t['new']):7.2f} s CPU  "
            f"speed-up per round {', '.join(f'{r:.2f}' for r in ratio)}")
    return res


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"]:
        _child(argv[1], argv[2])
        return 0
    ap = argparse.ArgumentParser(prog="python -m benchmarks.ab_sph", description=__doc__.split("\n\n")[0])
    ap.add_argument("--base-python", default=BASE_PYTHON)
    ap.add_argument("--only", nargs="+", choices=list(SPECS), help="specs to run (default all)")
    ap.add_argument("--keep", default="out/ab_sph", help="folder of the base side's kept outputs")
    ap.add_argument("--force", action="store_true", help="rerun the base side's kept outputs")
    ap.add_argument("--base-only", action="store_true", help="run and keep the base side only")
    ap.add_argument("--yardstick", action="store_true",
                    help="also compare the base's cell list (neighbour_skin 0) with its Verlet list")
    ap.add_argument("--speed", action="store_true", help="time the specs instead, interleaved")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--base-spelling", choices=("base", "new"), default="base",
                    help="the base side's spelling of the settings: the start's (base) or this solver's (new, "
                         "for a checkout of this solver)")
    ap.add_argument("--json", help="write the rows to this JSON file")
    a = ap.parse_args(argv)
    if a.json:
        from benchmarks.outputs import check_outputs
        check_outputs(ap, files=(a.json,))
    names = a.only or list(SPECS)
    tick = time.perf_counter()
    rows = (speed(names, a.base_python, a.rounds, a.keep, spelling=a.base_spelling) if a.speed
            else outputs(names, a.base_python, a.keep, a.force, base_only=a.base_only, yardstick=a.yardstick,
                         spelling=a.base_spelling))
    if a.json:
        from trackbench.io import write_json
        write_json(dict(command="python -m benchmarks.ab_sph " + " ".join(argv), rows=rows,
                        seconds=time.perf_counter() - tick), a.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
