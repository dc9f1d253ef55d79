"""``trackbench droplet``: run an SPH scene and write a netCDF file (``python -m sph`` works too).

Bad input, a conflict between options and a run beyond the memory or work budget are refused
before any work, in one line, with exit status 2.
"""
import argparse
import math
import sys


#: One line per scene for ``trackbench list`` (a scene not named here shows its docstring's first line).
SCENE_DESCRIPTIONS = {
    "droplet-paper": ("Li et al. 2011 sec. 3: 10 mm water drop at 2 m/s onto a wall, their sigma 7.3e-4 N/m, "
                      "556 particles"),
    "droplet-water": "the same drop with water's surface tension 0.0728 N/m",
    "droplet-physical": ("the same water drop with pair cohesion, Adami walls, delta-SPH and shifting "
                         "(the physical configuration)"),
    "still-tank": "hydrostatic tank 40 mm square: the pressure must stay hydrostatic (verification)",
    "dam-break": ("water column L = 0.1 m collapsing in a tank; front position against Koshizuka & Oka 1996 "
                  "(verification)"),
    "laplace-drop": "a free 2D drop relaxing under CSF surface tension: pressure jump sigma / R (verification)",
    "disk": "a free disk without forces: it must stay still (verification)",
    "sessile-drop": ("a 4 x 2 mm liquid block relaxing on a wall without gravity: its contact angle "
                     "(90 degrees, neutral wetting)"),
}


def _positive(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite positive number, got {text!r}")
    return v


def _dt(text):
    return 0.0 if text == "adaptive" else _positive(text)


def _configure(p):
    from trackbench.cli import positive_int

    from .scenes import SCENES
    p.add_argument("--scene", default="droplet-paper", choices=sorted(SCENES),
                   help="scene preset (default droplet-paper)")
    p.add_argument("--t-end", type=_positive, help="end time [s] (droplet default 0.035)")
    p.add_argument("--dt", type=_dt, help="fixed time step [s], or 'adaptive'")
    p.add_argument("--refine", type=positive_int, default=1, help="linear resolution factor (1, 2, 4)")
    p.add_argument("--out", help="output netCDF file (default out/sph_SCENE.nc)")
    p.add_argument("--set", "--param", dest="set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a solver parameter (repeatable), e.g. --set st_model=csf; "
                        "the keys: trackbench list --params droplet")
    p.add_argument("--max-wall-s", type=_positive, help="stop after this many seconds of run time")
    p.add_argument("--max-steps", type=positive_int,
                   help="allow up to this many time steps (default: refuse a run over 4e9 particle-steps, "
                        "about an hour)")
    p.set_defaults(func=cmd_droplet)


def add_cli(subparsers):
    """Add the ``droplet`` subcommand to the ``trackbench`` parser, and ``--sph`` to ``bench``."""
    p = subparsers.add_parser("droplet", help="SPH droplet impact and verification scenes (trackbench list)")
    _configure(p)
    from .bench import add_cli as add_bench
    add_bench(subparsers)
    return p


def overrides(args):
    """The settings the command line asks for, as flat keys; a key given twice is refused."""
    from trackbench.parameters import parse_assignments

    from .params import SPHParams
    seen = {}
    for item in args.set:
        key = item.partition("=")[0].strip()
        if key in seen:
            raise ValueError(f"--set {key} is given twice ({seen[key]!r} and {item!r}): give it once")
        seen[key] = item
    over = {k: SPHParams.coerce(k, v) for k, v in parse_assignments(args.set, "--set").items()}
    for key, opt, value in (("t_end", "--t-end", args.t_end), ("dt", "--dt", args.dt)):
        if value is None:
            continue
        if key in over and over[key] != value:
            raise ValueError(f"{opt} {value:g} and --set {key}={over[key]:g} disagree: give one")
        over[key] = value
    return over


def summary(a):
    """The lines the command prints about a run (its dataset's attributes ``a``)."""
    lines = [f"scene {a['scene']}: {a['n_fluid']} fluid, {a['n_wall']} wall particles, "
             f"{a['steps']} steps to t = {a['t_reached']:.4g} s, status {a['status']}"]
    if "max_base_radius_m" in a:
        at = f"at t = {a['time_of_max_spread_s']:.4g} s"
        if not a.get("max_spread_reached", 1):
            at = (f"at the last output, t = {a['time_of_max_spread_s']:.4g} s: still spreading, the maximum "
                  f"spread is not reached by the end of the run")
        lines.append(f"largest base radius: {a['max_base_radius_m'] * 1e3:.3f} mm {at}")
    for k in ("pressure_error_max", "front_error_max", "front_error_mm_max", "pressure_jump_pa",
              "pressure_jump_exact_pa", "energy_residual_max", "n_below_wall_max"):
        if k in a:
            lines.append(f"{k}: {a[k]:.4g}")
    if "dt_bound_over_dt" in a:
        r = a["dt_bound_over_dt"]
        lines.append(f"dt_bound_over_dt: {r:.4g} (the smallest stable-step estimate of the run, over the fixed "
                     f"dt = {a['dt']:.4g} s; " + ("below 1: the fixed step is longer than the estimate"
                                                   if r < 1 else "at least 1: the fixed step is within it") + ")")
    lines.append(f"run time: {a['runtime_s']:.2f} s (compile/load {a['compile_s']:.2f} s), "
                 f"{a['particle_steps_per_s'] / 1e6:.3g} M particle-steps/s")
    return lines


def cmd_droplet(args):
    import os
    from .scenes import get_scene
    from .solver import NonFiniteError, plan, run_scene
    from trackbench.io import check_output, write_netcdf

    over = overrides(args)
    out = os.path.join("out", f"sph_{args.scene}.nc") if args.out is None else args.out  # '' is refused below
    if args.out is None:
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    check_output(out)  # before the first step, not after the run
    scene = get_scene(args.scene, refine=args.refine, **over)
    plan(scene.params, scene.x.size, args.max_steps)
    try:
        ds = run_scene(scene, progress=True, max_wall_s=args.max_wall_s, max_steps=args.max_steps)
    except (NonFiniteError, OverflowError, FloatingPointError) as exc:
        print(f"trackbench droplet: run failed: {exc}", file=sys.stderr)
        return 1
    write_netcdf(ds, out)
    print("\n".join(summary(ds.attrs)))
    print(f"wrote {out}")
    if ds.attrs["status"] != "ok":
        print(f"trackbench droplet: run {ds.attrs['status']}", file=sys.stderr)
        return 1
    return 0


def main(argv=None):
    class OneLine(argparse.ArgumentParser):
        def error(self, message):
            self.exit(2, f"{self.prog}: error: {message}\n")
    parser = OneLine(prog="python -m sph", description="trackbench SPH droplet solver")
    _configure(parser)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
