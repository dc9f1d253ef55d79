"""The ``trackbench`` command line (above both ``compare`` and ``sph``, which never import each other).

Subcommands live beside the code they drive; a module joins the CLI by exposing
``add_cli(subparsers)`` and being named in ``_PLUGINS``. Bad input gets a one-line
error and exit status 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import sys

#: Modules that add subcommands; a module that is absent is skipped.
_PLUGINS = ("trackbench.compare.ranking", "trackbench.compare.sweep", "trackbench.compare.figures",
            "trackbench.compare.stress", "trackbench.compare.report", "trackbench.compare.gate",
            "trackbench.compare.bench", "trackbench.sph.cli")


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


def _parse_params(items):
    from trackbench.parameters import parse_assignments

    try:
        return parse_assignments(items, "--param")
    except ValueError as exc:
        raise UsageError(exc.args[0]) from None


class ListedHelp(str):
    """A help text whose ``{choices}`` is filled in only when ``--help`` is shown.

    Listing the registered trackers imports them all; a command that is not
    asking for help should not pay for that.
    """

    def __new__(cls, text, names):
        obj = super().__new__(cls, text)
        obj.names = names
        return obj

    def __mod__(self, params):
        listed = ", ".join(self.names()).replace("%", "%%")
        return str.__mod__(str(self).replace("{choices}", listed), params)


def add_param_option(parser, what="tracker", grid=False):
    """``--param KEY=VALUE`` (also spelled ``--set``), repeatable; with ``grid``, a comma list or a repeated
    key is an axis of a parameter grid (:func:`trackbench.parameters.parse_grid`)."""
    if grid:
        text = (f"{what} parameter, applied to the trackers that declare it; KEY=V1,V2 or a repeated KEY makes "
                "a grid: every combination runs, one file each (--set is the same option)")
    else:
        text = f"{what} parameter (repeatable, one value per key; --set is the same option)"
    parser.add_argument("--param", "--set", dest="param", action="append", metavar="KEY=VALUE",
                        help=text + "; the keys: trackbench list --params TRACKER")


def _scene_description(name, fn):
    """One whole, plain sentence for ``trackbench list``: the scene's own description, or the first
    sentence of its docstring's first paragraph (never a line cut mid-sentence, never RST markup)."""
    from trackbench.sph.cli import SCENE_DESCRIPTIONS

    if name in SCENE_DESCRIPTIONS:
        return plain(SCENE_DESCRIPTIONS[name])
    return first_sentence(getattr(fn, "__doc__", None) or "")


def first_sentence(doc) -> str:
    """The first sentence of the first paragraph of ``doc``, on one line, as plain text (:func:`plain`)."""
    import re

    para = " ".join(doc.strip().split("\n\n")[0].split())
    m = re.search(r"[.!?](?=\s+[A-Z(])", para)
    return plain(para[: m.end()] if m else para)


def _scene_names():
    try:
        from trackbench.sph.scenes import SCENES
    except ModuleNotFoundError:
        return {}
    return SCENES


def plain(text):
    """A docstring paragraph as plain help text: RST roles and literal quotes removed."""
    import re

    text = re.sub(r":[a-z]+:`~?([^`]+)`", lambda m: m.group(1).split(".")[-1] if m.group(0).count("~") else m.group(1),
                  text)
    return text.replace("``", "")


def positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value == value and value not in (float("inf"), float("-inf")) and value > 0):
        raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text!r}")
    return value


def _list_params(name):
    """``trackbench list --params NAME``: a tracker's parameters, or the droplet solver's (``droplet``)."""
    from trackbench.trackers import get_tracker

    if name in ("droplet", "sph"):
        from trackbench.sph.params import NOT_SETTABLE, SPHParams

        params = {k: p for k, p in SPHParams.parameters().items() if k not in NOT_SETTABLE}
        head = "trackbench droplet --set KEY=VALUE (also --param):"
    else:
        try:
            cls = get_tracker(name)
        except KeyError as exc:
            raise UsageError(f"{exc.args[0]}; or 'droplet' for the SPH solver") from None
        params = cls.all_parameters()
        head = f"trackbench run --tracker {cls.name} --param KEY=VALUE (also --set):"
    return head, params


def cmd_list(args):
    from trackbench.flows import PRESETS, PRESETS_3D
    from trackbench.trackers import available

    if args.params:
        head, params = _list_params(args.params)
        if args.json:
            print(json.dumps({k: {"type": p.kind.__name__, "default": p.default, "doc": p.doc,
                                  "choices": list(p.choices) if p.choices else None,
                                  "minimum": p.minimum, "maximum": p.maximum} for k, p in params.items()}, indent=2))
            return 0
        print(head)
        for k, p in params.items():
            print(f"  {k:18s} {plain(' '.join(p.describe().split()))}")
        return 0
    trackers = available()
    scenes = _scene_names()
    info = {
        "trackers": list(trackers),
        "cases": sorted(PRESETS),
        "scenes": sorted(scenes),
        "cases_3d": sorted(PRESETS_3D),
        "tracker_info": {name: {"family": cls.family, "description": cls.description,
                                "dims": list(getattr(cls, "dims", (2,))),
                                "cfl_limit": cls.cfl_limit if cls.cfl_limit != float("inf") else None,
                                "parameters": {k: {"default": p.default, "doc": p.doc}
                                               for k, p in cls.all_parameters().items()}}
                         for name, cls in trackers.items()},
        **{key: {name: {"description": c.description, "n": c.n, "times": list(c.times),
                        **({"grids": list(c.grids)} if hasattr(c, "grids") else {}),
                        "flow": repr(c.flow), "shape": repr(c.shape)} for name, c in sorted(table.items())}
           for key, table in (("case_info", PRESETS), ("case_3d_info", PRESETS_3D))},
        "scene_info": {name: {"description": _scene_description(name, fn)} for name, fn in sorted(scenes.items())},
    }
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print("trackers (trackbench run --tracker; parameters: trackbench list --params TRACKER):")
    for name, cls in trackers.items():
        dims = "/".join(f"{d}D" for d in getattr(cls, "dims", (2,)))
        print(f"  {name:14s} {cls.family:9s} {dims:6s} {plain(cls.description)}")
    for title, table, width in (("cases (trackbench run --case):", PRESETS, 18),
                                ("3D cases (trackbench run --case, with a tracker whose dimensions include 3D):",
                                 PRESETS_3D, 22)):
        print(title)
        for name, c in sorted(table.items()):
            print(f"  {name:{width}s} n={c.n:<4d} t={','.join(f'{t:g}' for t in c.times):8s} {c.description}")
    if scenes:
        print("SPH scenes (trackbench droplet --scene; parameters: trackbench list --params droplet):")
        for name, d in info["scene_info"].items():
            print(f"  {name:18s} {d['description']}")
    return 0


def default_output(tracker, case, n):
    return os.path.join("out", f"{tracker}__{case}__n{n}.nc")


def print_summary(ds, file=None):
    file = file or sys.stdout
    a = ds.attrs
    step = (f"adaptive dt {a['dt_min']:.4g} to {a['dt_max']:.4g} (median {a['dt_median']:.4g})"
            if a.get("time_step") == "adaptive" else f"dt = {a['dt']:.4g}")
    print(f"{a['tracker']} on {a['case']}: n = {a['n']}, {step}, CFL = {a['courant']:.3g}, "
          f"{a['steps']} steps", file=file)
    print(f"{'time':>8s} {'l1_error':>11s} {'l1_error_abs':>13s} {'volume_error':>13s}", file=file)
    # ds[name]: an xarray.Dataset's variable or a RunRecord's array; both index the same way.
    for k in range(ds.sizes["time"]):
        print(f"{float(ds['time'][k]):8.4g} {float(ds['l1_error'][k]):11.4e} {float(ds['l1_error_abs'][k]):13.4e} "
              f"{float(ds['volume_error'][k]):13.4e}", file=file)
    print(f"runtime {a['runtime_s']:.3f} s ({a['cell_steps_per_s'] / 1e6:.1f} M cell-steps/s), "
          f"compile/warm-up {a['compile_s']:.3f} s", file=file)


def cmd_run(args):
    from trackbench.trackers import get_tracker
    from .budget import ANNOUNCE_CELL_STEPS
    from .io import check_output, write_netcdf
    from trackbench.compare.run import NonFiniteState, find_case, plan, run_record

    try:
        cls = get_tracker(args.tracker)
        case = find_case(args.case)
    except KeyError as exc:
        raise UsageError(exc.args[0]) from None
    try:
        cls.check_dims(getattr(case, "dims", 2))      # a 2D-only tracker on a 3D case: one line, before any work
    except ValueError as exc:
        raise UsageError(f"{exc.args[0]}; case {case.name!r} is {getattr(case, 'dims', 2)}D") from None
    params = _parse_params(args.param)
    cls.resolve_params(params)  # reject unknown parameters before any work
    n = args.n or case.n
    if args.out is not None and not args.out.strip():
        raise UsageError("--out is empty; give a file name (default: out/TRACKER__CASE__nN.nc)")
    out = args.out or default_output(cls.name, case.name, n)
    if args.out is None:
        os.makedirs(os.path.dirname(out), exist_ok=True)
    check_output(out)
    p = plan(cls, case, n=n, dt=args.dt, cfl=args.cfl, params=params, max_steps=args.max_steps,
             time_step=args.time_step)
    note = cut_step_note(p)
    if note:
        print(f"trackbench: note: {note}", file=sys.stderr)
    grid = p["grid"]
    if p["steps"] * grid.nx * grid.ny * getattr(grid, "nz", 1) > ANNOUNCE_CELL_STEPS:
        size = " x ".join(str(k) for k in reversed(grid.shape))
        print(f"trackbench: planned {p['steps']} time steps on {size} cells", file=sys.stderr)
    try:
        ds = run_record(cls, case, n=n, dt=args.dt, cfl=args.cfl, progress=_is_tty(sys.stderr),
                        max_steps=args.max_steps, params=params, time_step=args.time_step)
    except NonFiniteState as exc:
        if exc.dataset is not None:
            write_netcdf(exc.dataset, out)
            print(f"partial results written to {out}", file=sys.stderr)
        print(f"trackbench: run failed: {exc}", file=sys.stderr)
        return 1
    write_netcdf(ds, out)
    print_summary(ds)
    print(f"wrote {out}")
    return 0


def cut_step_note(p) -> str:
    """The note that a run's steps are shorter than requested because an interval between outputs (or
    flow breakpoints) is shorter than the requested step; '' when no interval is.

    Every interval is split into equal steps no longer than the requested one, so steps are a little
    shorter almost always: that alone is not worth a note.
    """
    short = [s for s in p["schedule"] if s.t1 - s.t0 < p["dt"] * (1 - 1e-9)]
    if not short:
        return ""
    taken = max(s.dt for s in p["schedule"])
    gap = min(s.t1 - s.t0 for s in short)
    return (f"the requested step {p['dt']:.4g} (CFL {p['requested_courant']:.3g}) is longer than the interval "
            f"between outputs ({gap:.4g}); steps of at most {taken:.4g} (CFL {p['courant']:.3g}) are taken")


def _is_tty(stream) -> bool:
    try:
        return stream is not None and stream.isatty()
    except (AttributeError, ValueError, OSError):
        return False


def _tracker_names():
    from trackbench.trackers import available

    return list(available())


def _case_names():
    from trackbench.flows import case_names

    return case_names()


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports bad input in one line (exit status 2), without the usage block."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


#: Subcommands defined here; the others come from the modules in ``_PLUGINS``.
_CORE = ("list", "run")


def _version() -> str:
    from trackbench import __version__

    return __version__


def build_parser(plugins=True):
    """The argument parser; ``plugins=False`` leaves out the subcommands of ``_PLUGINS`` (and their imports)."""
    parser = OneLineParser(prog="trackbench", description="Compare interface-tracking methods "
                                     "(after Li et al. 2011, J. Hydrodynamics 23(4):447-456).")
    parser.add_argument("--version", action="version", version=f"trackbench {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("list", help="list trackers, cases and SPH scenes (or one's parameters)")
    p.add_argument("--json", action="store_true", help="print JSON: {'trackers': [...], 'cases': [...], ...}")
    p.add_argument("--params", metavar="TRACKER", help="list the parameters of TRACKER (or 'droplet': the SPH "
                   "solver's --set keys) with their types, defaults and allowed values")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("run", help="run one tracker on one case and write a netCDF file")
    p.add_argument("--tracker", required=True, help=ListedHelp("one of: {choices}", _tracker_names))
    p.add_argument("--case", required=True, help=ListedHelp("one of: {choices}", _case_names))
    p.add_argument("--n", type=positive_int, help="cells per edge (default: the case's)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--dt", type=positive_float, help="time step")
    g.add_argument("--cfl", type=positive_float,
                   help="Courant number per face component: max over faces and times of |u_f| dt / h, u_f the "
                        "face-normal velocity and h the cell size along it (default: the case's)")
    p.add_argument("--time-step", choices=("fixed", "adaptive"), default=None,
                   help="fixed: equal steps from the run's peak speed; adaptive: each step sized from the field's "
                        "current Courant number (target --cfl). Default: fixed with --dt and on the presets that "
                        "reproduce a published step (paper-*, rudman-*), else adaptive")
    p.add_argument("--out", help="output netCDF file (default: out/TRACKER__CASE__nN.nc; its folder must exist)")
    add_param_option(p)
    p.add_argument("--max-steps", type=positive_int, default=None,
                   help="allow up to this many time steps (default: refuse a run over 1e12 cell-steps, about an hour)")
    p.set_defaults(func=cmd_run)

    for mod in _PLUGINS if plugins else ():
        try:
            module = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name == mod:
                continue
            raise
        if hasattr(module, "add_cli"):
            module.add_cli(sub)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    # `run` and `list` need none of the other subcommands' modules (0.1 s of imports): a small run
    # should not pay for the sweep, the figures or the SPH solver.
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(plugins=command not in _CORE)
    args = parser.parse_args(argv)
    from trackbench.nonfinite import TrackerError
    from trackbench.trackers.base import UnstableTimeStep

    try:
        return args.func(args) or 0
    except TrackerError as exc:  # a tracker broke its contract (a failed run), or refused its grid (bad input)
        bad_input = isinstance(exc, ValueError)
        print(f"trackbench: {'error' if bad_input else 'run failed'}: {exc}", file=sys.stderr)
        return 2 if bad_input else 1
    except (UsageError, UnstableTimeStep, ValueError, KeyError) as exc:
        msg = exc.args[0] if exc.args else str(exc)
        print(f"trackbench: error: {msg}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `trackbench list | head`: the reader has gone; nothing to report
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as exc:  # a folder that cannot be made or written, a file that cannot be read, a full disk
        import errno

        full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
        print(f"trackbench: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": ")
              + ("; nothing was written there (an earlier file at that path is kept)" if full else ""),
              file=sys.stderr)
        return 1 if full else 2
    except KeyboardInterrupt:
        print("trackbench: interrupted", file=sys.stderr)
        return 130


def console_main():
    """The ``trackbench`` executable (and ``python -m trackbench``): :func:`main`, then a cheap exit.

    ``gc.freeze()`` moves every live object to the permanent generation, so the collection at
    interpreter shutdown does not walk the objects numba, scipy and netCDF4 leave behind (0.16 s
    of a small ``trackbench run`` on this machine, ``benchmarks/startup.py``); atexit handlers,
    buffered output and open files are finished as usual. Not done in :func:`main`, which a
    program may call many times.
    """
    import gc

    _standard_streams()
    code = main()
    gc.freeze()
    return code


def _standard_streams():
    """Give a closed standard stream (``2>&-``) a file descriptor, and send messages meant for a closed
    stderr to stdout.

    With descriptor 2 closed, the first file the program opens would get it, and a library that writes a
    diagnostic to descriptor 2 (HDF5 does) would write it into that file; and every message of the
    program would be lost. So /dev/null takes the closed descriptors, and a closed stderr's messages go
    to stdout, where the user still sees why a run failed.
    """
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    if sys.stderr is None and sys.stdout is not None:
        sys.stderr = sys.stdout


if __name__ == "__main__":
    # `python -m trackbench.cli`: run the module as imported under its own name, so that the subcommand
    # modules' `from trackbench.cli import UsageError` is the class main() catches (not a second copy).
    from trackbench.cli import console_main as _console_main

    sys.exit(_console_main())
