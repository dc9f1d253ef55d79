"""Sweeps: every tracker on every case at every resolution (and Courant number).

``trackbench sweep --trackers a,b|all --cases c,d|all --n 50,100 [--cfl 0.1,0.25] [--param K=V1,V2] --out DIR``
runs the Cartesian product of the options. ``--param`` is a grid, after
ann-benchmarks' arg-groups: a comma list (``normal=youngs,elvira``) or a
repeated key (``--param normal=youngs --param normal=elvira``) is an axis, and
each tracker runs every combination of the parameters it declares. Each
configuration writes its own netCDF file in ``DIR``, named from its parameters
(:meth:`Config.filename`), so an interrupted sweep resumes: a rerun skips every
configuration whose file is there and records that configuration (its own
tracker, case, n, Courant number and tracker parameters: a file copied or
renamed into the folder is rerun, and the log says so), unless ``--force``. A
configuration that fails is recorded in ``NAME.failed.nc`` with its error
message (and the partial dataset when the state went non-finite) and is retried
by the next run; the others go on.

At the end the sweep writes ``DIR/summary.nc``, with dimensions
``(tracker, case, n, output)`` (and ``cfl`` when it is swept):

- ``l1_error``, ``l1_error_abs``, ``volume_error`` over ``output``;
- ``runtime_s``, ``compile_s``, ``steps``, ``status`` (0 ok, 1 failed, 2 not run,
  3 refused: the tracker has no form in the case's dimensions), ``error`` (the failure
  or refusal message), ``tracker_params`` (every parameter of the
  run, defaults included) and ``file``;
- ``time(case, output)``: the time of each output.

A tracker label carries the sweep's parameters of that row, ``youngs[normal=elvira]``
(:func:`tracker_label`), so that each setting of a grid has its own row; a sweep
without ``--param`` labels its rows with the tracker names alone.

Why an output index and not time: the cases have different output times (0.5
and 1 s for translation, 2 s for Rudman's disk, 5 and 10 s for his vortex), so a
shared time axis would be mostly NaN. ``output = 0`` is t = 0 and ``output = k``
the case's k-th output time; a case with fewer outputs than the longest is
NaN-padded (``time`` is NaN there too). ``l1_error_final`` holds each case's
last output.

Local parallelism uses processes (``--workers``, default the core count), each
pinned to one numba thread; ``--scheduler tcp://host:port`` sends the same tasks
to a dask.distributed cluster (``pip install trackbench[distributed]``). Workers
return the datasets and this process writes every file, so a remote cluster
needs no shared file system.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass
import itertools
import os
import signal
import sys
import threading
import time as _time
import traceback

import numpy as np

from trackbench.io import terminate_on_sigterm

#: The metrics over output times that the summary holds.
TIME_METRICS = ("l1_error", "l1_error_abs", "volume_error")
#: Scalars per configuration.
SCALAR_METRICS = ("runtime_s", "compile_s", "steps")
STATUS_OK, STATUS_FAILED, STATUS_MISSING, STATUS_REFUSED = 0, 1, 2, 3
#: A configuration's status in words.
STATUS_WORDS = {STATUS_OK: "ok", STATUS_FAILED: "failed", STATUS_MISSING: "not run", STATUS_REFUSED: "refused"}
SUMMARY = "summary.nc"
#: Lock file of a sweep folder: one sweep writes a folder at a time.
LOCK = ".sweep.lock"
#: Seconds between a worker's checks that its parent is alive (where prctl is not available).
PARENT_POLL_S = 1.0
#: Seconds to wait for a dask scheduler before giving up.
CONNECT_TIMEOUT = 20


@dataclass(frozen=True)
class Config:
    """One configuration of a sweep."""

    tracker: str
    case: str
    n: int
    cfl: float | None = None
    params: tuple = ()  # ((key, value), ...) tracker parameters

    @property
    def stem(self) -> str:
        s = f"{self.tracker}__{self.case}__n{self.n}"
        if self.cfl is not None:
            s += f"__cfl{self.cfl:g}"
        for k, v in self.params:
            s += f"__{k}-{v}".replace(os.sep, "_")
        return s

    def filename(self) -> str:
        return self.stem + ".nc"

    def failed_filename(self) -> str:
        return self.stem + ".failed.nc"

    def corrupt_filename(self) -> str:
        return self.stem + ".corrupt.nc"

    @property
    def tracker_label(self) -> str:
        """The tracker with its sweep parameters, ``youngs[normal=elvira]``: the summary's ``tracker`` label."""
        return tracker_label(self.tracker, self.params)

    def label(self) -> str:
        s = f"{self.tracker_label} {self.case} n={self.n}"
        return s + (f" cfl={self.cfl:g}" if self.cfl is not None else "")


def tracker_label(tracker, params=()) -> str:
    """``tracker`` or ``tracker[k=v,k2=v2]``: a configuration's row in a sweep summary (a parameter grid
    gives each setting its own row)."""
    return tracker + ("[" + ",".join(f"{k}={v}" for k, v in params) + "]" if params else "")


def parse_tracker_label(label):
    """``(tracker, ((k, v), ...))`` from :func:`tracker_label`'s text; a ValueError if it is malformed."""
    label = str(label)
    if not label.endswith("]") or "[" not in label:
        if "[" in label or "]" in label:
            raise ValueError(f"malformed tracker label {label!r}")
        return label, ()
    name, _, inner = label[:-1].partition("[")
    params = []
    for item in inner.split(","):
        k, sep, v = item.partition("=")
        if not sep or not k or not name:
            raise ValueError(f"malformed tracker label {label!r}")
        params.append((k, v))
    return name, tuple(sorted(params))


def _split(text):
    if isinstance(text, str):
        return [t.strip() for t in text.split(",") if t.strip()]
    return list(text)


def _resolve(spec, what, everything, lookup) -> list:
    """``"all"`` (``everything()``, which must not be empty) or a comma list (or a list) of names,
    each checked by ``lookup(name).name`` (a KeyError with a "did you mean" becomes a ValueError);
    duplicates dropped, order kept."""
    names = _split(spec)
    if not names:
        raise ValueError(f"no {what}s given")
    if names == ["all"]:
        every = list(everything())
        if not every:
            raise ValueError(f"no {what}s are registered")
        return every
    out = []
    for name in names:
        try:
            out.append(lookup(name).name)
        except KeyError as exc:
            raise ValueError(exc.args[0]) from None
    return list(dict.fromkeys(out))


def resolve_trackers(spec) -> list:
    """``"all"`` or a comma list (or a list) of tracker names, validated against the registry."""
    from trackbench.trackers import available, get_tracker

    return _resolve(spec, "tracker", available, get_tracker)


def resolve_cases(spec) -> list:
    """``"all"`` (every 2D preset), ``"all-3d"`` (every 3D preset) or a comma list (or a list) of preset
    names, 2D or 3D (:func:`.run.find_case`)."""
    from trackbench.flows import case_names, case_names_3d

    from .run import find_case

    if _split(spec) == ["all-3d"]:
        return _resolve("all", "case", case_names_3d, find_case)
    return _resolve(spec, "case", case_names, find_case)


def refusal(cfg: Config) -> str:
    """Why ``cfg``'s tracker cannot run its case (it has no form in the case's dimensions), or ``""``.

    A refused configuration is recorded in the summary (status 3, with this message) and not run.
    """
    from trackbench.trackers import get_tracker

    from .run import case_dims, find_case

    try:
        get_tracker(cfg.tracker).check_dims(case_dims(find_case(cfg.case)))
    except ValueError as exc:
        return str(exc.args[0])
    return ""


def _numbers(spec, kind, what):
    if spec is None:
        return []
    vals = []
    for item in _split(spec) if isinstance(spec, str) else list(spec):
        try:
            v = kind(item)
            if kind is int and float(item) != v:
                raise ValueError
        except (TypeError, ValueError):
            raise ValueError(f"{what} expects a comma list of {'integers' if kind is int else 'numbers'}, "
                             f"got {item!r}") from None
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{what} values must be finite and > 0, got {item!r}")
        vals.append(v)
    if not vals:
        raise ValueError(f"{what} is empty")
    return sorted(set(vals))


def _grid_axes(params) -> dict:
    """``{key: [value, ...]}`` from ``{key: value}`` or ``{key: [values]}`` (see ``parameters.parse_grid``)."""
    out = {}
    for k, v in dict(params or {}).items():
        values = [v] if isinstance(v, str) or not hasattr(v, "__iter__") else list(v)
        if not values:
            raise ValueError(f"--param {k} has no value")
        out[str(k)] = list(dict.fromkeys(str(x) for x in values))
    return out


def expand(trackers="all", cases="all", ns=(50, 100), cfls=None, params=None) -> list:
    """The Cartesian product of the options, as a list of :class:`Config`.

    ``params`` maps a tracker parameter to a value or a list of values (a grid axis, as
    ann-benchmarks' arg-groups): each tracker runs every combination of the values of the
    parameters it declares; the others are not passed to it.
    """
    from trackbench.trackers import get_tracker

    tr, cs = resolve_trackers(trackers), resolve_cases(cases)
    ns = _numbers(ns, int, "--n")
    cf = _numbers(cfls, float, "--cfl") if cfls is not None else [None]
    axes = _grid_axes(params)
    if axes:
        known = set().union(*(get_tracker(t).all_parameters() for t in tr))
        unknown = sorted(set(axes) - known)
        if unknown:
            raise ValueError(f"no selected tracker has the parameter(s) {', '.join(unknown)}")
    configs = []
    for t in tr:
        cls = get_tracker(t)
        mine = sorted(k for k in axes if k in cls.all_parameters())
        settings = [tuple(zip(mine, combo)) for combo in itertools.product(*(axes[k] for k in mine))]
        for p in settings:
            cls.resolve_params(dict(p))  # a bad value is bad input, before any work
        for c, n, f, p in itertools.product(cs, ns, cf, settings):
            configs.append(Config(t, c, int(n), None if f is None else float(f), p))
    return configs


def _die_with_parent(parent_pid):
    """Make this worker exit when the sweep that started it dies (SIGKILL included).

    On Linux the kernel sends SIGKILL on the parent's death (``prctl(PR_SET_PDEATHSIG)``);
    elsewhere a daemon thread polls ``os.getppid()``. Without this, a killed sweep
    leaves its workers blocked forever on writes to a pipe nobody reads.
    """
    if parent_pid is None:
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        if libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent_pid:  # the parent died before the prctl call
                os._exit(1)
            return
    except (OSError, AttributeError, TypeError):
        pass

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            _time.sleep(PARENT_POLL_S)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _worker_init(parent_pid=None):
    """Initializer of a sweep worker: die with the parent, one numba thread."""
    _die_with_parent(parent_pid)
    _single_thread()


def _stop_pool(pool):
    """Cancel what has not started and end the workers now (they hold only unsaved results)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():
            p.kill()


def _single_thread():
    """Pin this worker to one numba / BLAS thread (set before numba's first parallel call)."""
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    try:
        import numba

        numba.set_num_threads(1)
    except Exception:  # numba built without a threading layer: nothing to pin
        pass


def run_config(cfg: Config, single_thread: bool = True) -> dict:
    """Run one configuration and return ``{"config", "status", "dataset", "error", "seconds"}``.

    Never raises for a failure of the run itself: the error message (and, for a
    non-finite state, the partial dataset) is returned. Meant to run in a worker.
    """
    if single_thread:
        _single_thread()
    from .run import NonFiniteState, run_case

    tick = _time.perf_counter()
    out = {"config": cfg, "status": STATUS_OK, "dataset": None, "error": ""}
    try:
        out["dataset"] = run_case(cfg.tracker, cfg.case, n=cfg.n, cfl=cfg.cfl, params=dict(cfg.params))
    except NonFiniteState as exc:
        out.update(status=STATUS_FAILED, dataset=exc.dataset, error=str(exc))
    except Exception as exc:  # any failure of one configuration is data, not a crash of the sweep
        msg = str(exc.args[0]) if len(exc.args) == 1 else str(exc)
        out.update(status=STATUS_FAILED, error=f"{type(exc).__name__}: {msg}",
                   traceback=traceback.format_exc(limit=6))
    out["seconds"] = _time.perf_counter() - tick
    return out


def _failure_dataset(cfg: Config, result: dict):
    import xarray as xr

    ds = result.get("dataset")
    ds = xr.Dataset() if ds is None else ds.copy()
    ds.attrs.update({"tracker": cfg.tracker, "case": cfg.case, "n": cfg.n, "status": "failed",
                     "error": result["error"], "traceback": result.get("traceback", ""),
                     "sweep_cfl": "none" if cfg.cfl is None else cfg.cfl})
    return ds


def _save(result: dict, out_dir: str) -> None:
    from trackbench.io import write_netcdf

    cfg = result["config"]
    ok_path = os.path.join(out_dir, cfg.filename())
    bad_path = os.path.join(out_dir, cfg.failed_filename())
    if result["status"] == STATUS_OK:
        ds = result["dataset"]
        ds.attrs["sweep_cfl"] = "none" if cfg.cfl is None else cfg.cfl
        ds.attrs["status"] = "ok"
        write_netcdf(ds, ok_path, announce=False)
        if os.path.exists(bad_path):
            os.unlink(bad_path)
    else:
        write_netcdf(_failure_dataset(cfg, result), bad_path, announce=False)


def _file_attrs(path):
    """The global attributes of the netCDF file at ``path``, or None if it does not open as netCDF."""
    try:
        import netCDF4

        with netCDF4.Dataset(path, "r") as nc:
            return {k: nc.getncattr(k) for k in nc.ncattrs()}
    except Exception:  # OSError "NetCDF: HDF error", a truncated or foreign file
        return None


def _same_value(recorded, wanted) -> bool:
    """A netCDF attribute against the value it records (bools are stored as 0/1, numbers may come back
    as numpy scalars)."""
    if isinstance(wanted, bool):
        wanted = int(wanted)
    if isinstance(wanted, (int, float)) and not isinstance(recorded, str):
        try:
            return float(recorded) == float(wanted)
        except (TypeError, ValueError):
            return False
    return str(recorded) == str(wanted)


def mismatch(cfg: Config, attrs) -> str:
    """Why a run file with global attributes ``attrs`` is not a run of ``cfg`` ('' if it is one).

    Checked: the tracker, the case, n, the sweep's Courant number and every tracker parameter
    (the file's ``param_*``, against the configuration's parameters resolved with the defaults).
    """
    from trackbench.trackers import get_tracker

    if "tracker" not in attrs or "case" not in attrs or "n" not in attrs:
        return "it is not a trackbench run (no tracker, case and n attributes)"
    got = []
    for key, want in (("tracker", cfg.tracker), ("case", cfg.case), ("n", cfg.n)):
        if not _same_value(attrs[key], want):
            got.append(f"{key} {attrs[key]}")
    cfl = attrs.get("sweep_cfl", "none")
    if not (str(cfl) == "none" if cfg.cfl is None else _same_value(cfl, cfg.cfl)):
        got.append(f"cfl {cfl}")
    if not got:
        try:
            want = get_tracker(cfg.tracker).resolve_params(dict(cfg.params))
        except (KeyError, ValueError):
            want = {}
        for k, v in sorted(want.items()):
            rec = attrs.get(f"param_{k}")
            if rec is None or not _same_value(rec, v):
                got.append(f"{k}={rec if rec is not None else '(not recorded)'} (want {v})")
    return ("it was made with " + ", ".join(got)) if got else ""


def is_done(cfg: Config, out_dir: str, log=None) -> bool:
    """True when the configuration's file exists, opens and is a run of this configuration.

    Files are written atomically, but a copy, a full disk or a file system
    without atomic rename can still leave a truncated one: it is moved aside to
    ``NAME.corrupt.nc`` (kept for inspection) and the configuration reruns. A
    file that opens but records another configuration (another tracker, case,
    n, Courant number or tracker parameters: a file copied or renamed into the
    folder) is never reused: the configuration reruns and replaces it, and the
    log says so.
    """
    path = os.path.join(out_dir, cfg.filename())
    if not os.path.isfile(path):
        return False
    attrs = _file_attrs(path)
    if attrs is None:
        os.replace(path, os.path.join(out_dir, cfg.corrupt_filename()))
        if log:
            log(f"sweep: {cfg.filename()} does not open; kept as {cfg.corrupt_filename()} and rerun")
        return False
    why = mismatch(cfg, attrs)
    if why:
        if log:
            log(f"sweep: {cfg.filename()} is not a run of {cfg.label()}: {why}; rerunning it")
        return False
    return True


@contextlib.contextmanager
def folder_lock(out_dir):
    """Hold ``out_dir/.sweep.lock`` (an advisory lock the kernel drops when the process dies).

    A second sweep on the same folder is refused with a ValueError naming the
    pid of the one writing there.
    """
    import fcntl

    path = os.path.join(out_dir, LOCK)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            other = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise ValueError(f"another sweep is writing here (pid {other}): {out_dir}") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)


def remove_stale_temp_files(out_dir) -> list:
    """Remove the temporary files a killed sweep left in ``out_dir`` (call with the folder lock held)."""
    import glob

    from trackbench.io import temp_files

    stale = temp_files(out_dir) + glob.glob(os.path.join(glob.escape(out_dir), "*.nc.*.tmp"))
    for path in stale:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
    return stale


def _iter_local(todo, workers):
    if workers <= 1 or len(todo) <= 1:
        for cfg in todo:
            yield run_config(cfg, single_thread=False)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # Spawned workers inherit this environment: one numba thread each from the start.
    saved = {v: os.environ.get(v) for v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS")}
    os.environ.update(NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    try:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                   initializer=_worker_init, initargs=(os.getpid(),))
        finished = False
        try:
            futures = {pool.submit(run_config, cfg): cfg for cfg in todo}
            for fut in as_completed(futures):
                try:
                    res = fut.result()
                except Exception as exc:  # the worker process died
                    res = {"config": futures[fut], "status": STATUS_FAILED, "dataset": None,
                           "error": f"worker failed: {type(exc).__name__}: {exc}", "seconds": float("nan")}
                yield res
            finished = True
        finally:
            # An exception, a signal turned into SystemExit, or the generator closed early:
            # no worker outlives the sweep.
            if finished:
                pool.shutdown(wait=True)
            else:
                _stop_pool(pool)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _iter_dask(todo, address):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ValueError("--scheduler needs dask.distributed: pip install 'trackbench[distributed]'") from None
    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT}s")
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"cannot connect to the dask scheduler at {address}: {exc}") from None
    try:
        futures = client.map(run_config, todo, pure=False)
        index = {f.key: cfg for f, cfg in zip(futures, todo)}
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except Exception as exc:
                yield {"config": index[fut.key], "status": STATUS_FAILED, "dataset": None,
                       "error": f"dask task failed: {type(exc).__name__}: {exc}", "seconds": float("nan")}
            fut.release()
    finally:
        client.close()


def run_sweep(configs, out_dir, workers=None, scheduler=None, force=False, progress=None, log=None) -> dict:
    """Run ``configs`` (skipping finished ones unless ``force``), then write ``out_dir/summary.nc``.

    Returns ``{"ran": k, "skipped": k, "failed": [labels], "refused": [labels], "summary": path}``.
    """
    from trackbench.io import check_writable

    if not configs:
        raise ValueError("the sweep is empty")
    os.makedirs(out_dir, exist_ok=True)
    check_writable(os.path.join(out_dir, SUMMARY))
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    log = log or (lambda msg: print(msg, file=sys.stderr))
    with folder_lock(out_dir), terminate_on_sigterm():
        stale = remove_stale_temp_files(out_dir)
        if stale:
            log(f"sweep: removed {len(stale)} stale temporary file(s) of an interrupted sweep in {out_dir}")
        return _run_locked(configs, out_dir, workers, scheduler, force, progress, log)


def _run_locked(configs, out_dir, workers, scheduler, force, progress, log):
    refused = [c for c in configs if refusal(c)]
    for c in refused:
        log(f"sweep: refused {c.label()}: {refusal(c)}")
    runnable = [c for c in configs if c not in refused]
    todo = [c for c in runnable if force or not is_done(c, out_dir, log)]
    skipped = len(runnable) - len(todo)
    if skipped:
        log(f"sweep: {skipped} of {len(configs)} configurations already done in {out_dir} (--force reruns them)")
    failed = []
    if todo:
        from tqdm import tqdm

        tty = sys.stderr.isatty() if progress is None else progress
        bar = tqdm(total=len(todo), desc="sweep", unit="config", file=sys.stderr, disable=not tty,
                   dynamic_ncols=True)
        results = _iter_dask(todo, scheduler) if scheduler else _iter_local(todo, workers)
        try:
            for k, res in enumerate(results, 1):
                _save(res, out_dir)
                cfg = res["config"]
                if res["status"] != STATUS_OK:
                    failed.append(cfg.label())
                    msg = f"sweep: FAILED {cfg.label()}: {res['error']}"
                    bar.write(msg, file=sys.stderr) if tty else log(msg)
                elif not tty:
                    log(f"sweep: [{k}/{len(todo)}] {cfg.label()} ok ({res['seconds']:.1f} s)")
                bar.set_postfix_str(cfg.label(), refresh=False)
                bar.update(1)
        finally:
            bar.close()
            if hasattr(results, "close"):
                results.close()  # runs the pool's shutdown now, not at garbage collection
    path = write_summary(configs, out_dir)
    return {"ran": len(todo), "skipped": skipped, "failed": failed, "refused": [c.label() for c in refused],
            "summary": path}


def configs_from_summary(summary) -> list:
    """The configurations a summary dataset was built from (used by ``trackbench check``).

    A tracker label with parameters (``youngs[normal=elvira]``) gives them; a plain label takes the
    summary's ``sweep_params`` that the tracker declares (summaries written before labels carried them).
    """
    cfls = [None] if "cfl" not in summary.dims else [float(v) for v in summary.cfl.values]
    from trackbench.trackers import available

    text = str(summary.attrs.get("sweep_params", ""))
    shared = dict(kv.split("=", 1) for kv in text.split(";") if "=" in kv)
    reg = available()
    out = []
    for label, c, n, f in itertools.product(summary.tracker.values, summary.case.values, summary.n.values, cfls):
        t, p = parse_tracker_label(label)
        if not p:
            known = reg[t].all_parameters() if t in reg else {}
            p = tuple(sorted((k, v) for k, v in shared.items() if k in known))
        out.append(Config(t, str(c), int(n), f, p))
    return out


def _read_result(cfg, out_dir):
    from trackbench.io import read_netcdf

    why = refusal(cfg)
    if why:
        return STATUS_REFUSED, None, why, ""
    ok = os.path.join(out_dir, cfg.filename())
    bad = os.path.join(out_dir, cfg.failed_filename())
    if os.path.isfile(ok):
        return STATUS_OK, read_netcdf(ok), "", cfg.filename()
    if os.path.isfile(bad):
        ds = read_netcdf(bad)
        return STATUS_FAILED, ds, str(ds.attrs.get("error", "failed")), cfg.failed_filename()
    return STATUS_MISSING, None, "not run", ""


def build_summary(configs, out_dir):
    """The summary dataset of ``configs`` from their files in ``out_dir`` (see the module docstring)."""
    import xarray as xr

    from .run import find_case as get_case

    trackers = list(dict.fromkeys(c.tracker_label for c in configs))
    cases = list(dict.fromkeys(c.case for c in configs))
    ns = sorted(set(c.n for c in configs))
    swept_cfl = any(c.cfl is not None for c in configs)
    cfls = sorted(set(c.cfl for c in configs if c.cfl is not None)) if swept_cfl else [None]
    n_out = 1 + max(len(get_case(c).times) for c in cases)
    times = output_times(cases, n_out)

    shape_s = (len(trackers), len(cases), len(ns), len(cfls))
    shape_t = shape_s + (n_out,)
    data_t = {m: np.full(shape_t, np.nan) for m in TIME_METRICS}
    data_s = {m: np.full(shape_s, np.nan) for m in SCALAR_METRICS}
    status = np.full(shape_s, STATUS_MISSING, dtype=np.int8)
    error = np.full(shape_s, "", dtype=object)
    files = np.full(shape_s, "", dtype=object)
    courant = np.full(shape_s, np.nan)
    realised = np.full(shape_s, "", dtype=object)
    params = set()
    for cfg in configs:
        idx = (trackers.index(cfg.tracker_label), cases.index(cfg.case), ns.index(cfg.n),
               cfls.index(cfg.cfl) if swept_cfl else 0)
        params.add(cfg.params)
        st, ds, err, fname = _read_result(cfg, out_dir)
        status[idx], error[idx], files[idx] = st, err, fname
        if st != STATUS_OK:
            continue
        ic = idx[1]
        for k, t in enumerate(ds.time.values):
            j = int(np.nanargmin(np.abs(times[ic] - t)))
            if not np.isclose(times[ic, j], t, rtol=1e-9, atol=1e-12):
                continue  # not one of the case's output times (a custom run): not summarised
            for m in TIME_METRICS:
                data_t[m][idx + (j,)] = float(ds[m].values[k])
        for m in SCALAR_METRICS:
            data_s[m][idx] = float(ds.attrs.get(m, np.nan))
        courant[idx] = float(ds.attrs.get("courant", np.nan))
        realised[idx] = str(ds.attrs.get("tracker_params", ""))

    def squeeze(a):
        return a if swept_cfl else a[:, :, :, 0]

    dims_s = ("tracker", "case", "n") + (("cfl",) if swept_cfl else ())
    dims_t = dims_s + ("output",)
    # The last output of each case (cases differ in how many outputs they have).
    last = np.array([last_output(times[ic]) for ic in range(len(cases))])
    l1_final = np.take_along_axis(data_t["l1_error"], last[None, :, None, None, None]
                                  * np.ones(shape_s + (1,), dtype=int), axis=-1)[..., 0]
    units = {"l1_error": "1", "l1_error_abs": "m2", "volume_error": "1"}
    long = {"l1_error": "Rudman normalised L1 shape error sum|C - C_exact| / sum C_exact(t=0)",
            "l1_error_abs": "absolute L1 shape error sum|C - C_exact| dx dy",
            "volume_error": "relative volume change (sum C - sum C(t=0)) / sum C(t=0)"}
    data = {m: (dims_t, squeeze(data_t[m]), {"units": units[m], "long_name": long[m],
                                             "comment": "NaN: no exact shape, no such output, or failed"})
            for m in TIME_METRICS}
    data["l1_error_final"] = (dims_s, squeeze(l1_final),
                              {"units": "1", "long_name": "l1_error at the case's last output"})
    data["runtime_s"] = (dims_s, squeeze(data_s["runtime_s"]), {"units": "s", "long_name": "time in advance calls"})
    data["compile_s"] = (dims_s, squeeze(data_s["compile_s"]), {"units": "s", "long_name": "numba warm-up run"})
    data["steps"] = (dims_s, squeeze(data_s["steps"]), {"units": "1", "long_name": "time steps taken"})
    data["courant"] = (dims_s, squeeze(courant),
                       {"units": "1", "long_name": "Courant number per face component, max |u_f| dt / h"})
    data["status"] = (dims_s, squeeze(status), {"long_name": "configuration status",
                                                "flag_values": np.array(list(STATUS_WORDS), dtype=np.int8),
                                                "flag_meanings": " ".join(w.replace(" ", "_")
                                                                          for w in STATUS_WORDS.values())})
    data["error"] = (dims_s, squeeze(error).astype(str), {"long_name": "failure message ('' when ok)"})
    data["tracker_params"] = (dims_s, squeeze(realised).astype(str),
                              {"long_name": "every tracker parameter of the run, defaults included ('' if not run)"})
    data["file"] = (dims_s, squeeze(files).astype(str), {"long_name": "the configuration's netCDF file in this folder"})
    coords = {
        "tracker": ("tracker", np.array(trackers, dtype=str),
                    {"long_name": "tracker, with the sweep's tracker parameters in brackets where given"}),
        "case": ("case", np.array(cases, dtype=str), {"long_name": "case (trackbench list)"}),
        "n": ("n", np.array(ns, dtype=np.int64), {"units": "1", "long_name": "cells per edge"}),
        "output": ("output", np.arange(n_out),
                   {"units": "1", "long_name": "output index: 0 is t = 0, k the case's k-th output time"}),
        "time": (("case", "output"), times,
                 {"units": "s", "long_name": "time of each output (NaN: the case has no such output)"}),
    }
    if swept_cfl:
        coords["cfl"] = ("cfl", np.array(cfls, dtype=float),
                         {"units": "1", "long_name": "requested Courant number per face component"})
    from trackbench.provenance import provenance

    nfail = int((status == STATUS_FAILED).sum())
    nmiss = int((status == STATUS_MISSING).sum())
    nref = int((status == STATUS_REFUSED).sum())
    attrs = {"title": "trackbench sweep summary", "Conventions": "CF-1.8",
             "configurations": len(configs), "failed": nfail, "not_run": nmiss, "refused": nref,
             "failed_configurations": "; ".join(
                 c.label() for c in configs
                 if _status_of(status, trackers, cases, ns, cfls, swept_cfl, c) == STATUS_FAILED),
             "sweep_params": ";".join(sorted({f"{k}={v}" for p in params for k, v in p})),
             "comment": "dims (tracker, case, n, output[, cfl]); see compare/sweep.py"}
    attrs.update(provenance())
    return xr.Dataset(data, coords=coords, attrs=attrs)


def output_times(cases, n_out) -> np.ndarray:
    """A summary's ``time(case, output)``: t = 0 and each case's output times, NaN-padded to ``n_out``."""
    from .run import find_case

    times = np.full((len(cases), n_out), np.nan)
    for ic, c in enumerate(cases):
        tt = (0.0,) + tuple(find_case(c).times)
        times[ic, : len(tt)] = tt
    return times


def last_output(times) -> int:
    """The index of a case's last output in a summary's ``time`` row (NaN-padded beyond it)."""
    return int(np.flatnonzero(np.isfinite(times)).max())


def _status_of(status, trackers, cases, ns, cfls, swept, c):
    return status[trackers.index(c.tracker_label), cases.index(c.case), ns.index(c.n),
                  cfls.index(c.cfl) if swept else 0]


def write_summary(configs, out_dir) -> str:
    from trackbench.io import write_netcdf

    return write_netcdf(build_summary(configs, out_dir), os.path.join(out_dir, SUMMARY), announce=False)


def format_summary(path) -> str:
    """A table of l1 at each case's last output, at the largest n (and first cfl), from summary.nc."""
    from trackbench.io import read_netcdf

    s = read_netcdf(path)
    n = int(s.n.values.max())
    sel = {"n": n}
    if "cfl" in s.dims:
        sel["cfl"] = float(s.cfl.values[0])
    t = s.sel(sel)
    cases = [str(c) for c in s.case.values]
    lines = [f"l1 error at the last output, n = {n}" + (f", cfl = {sel['cfl']:g}" if "cfl" in sel else "") + ":",
             f"{'':14s}" + "".join(f"{c:>18s}" for c in cases)]
    for tr in map(str, s.tracker.values):
        cells = []
        for c in cases:
            r = t.sel(tracker=tr, case=c)
            st = int(r.status)
            cells.append(f"{float(r.l1_error_final):18.3e}" if st == STATUS_OK
                         else f"{STATUS_WORDS.get(st, 'not run'):>18s}")
        lines.append(f"{tr:14s}" + "".join(cells))
    return "\n".join(lines)



def check_budgets(configs):
    """Refuse, before any work, a sweep with a configuration over the memory or work budget.

    A Courant number beyond a tracker's limit is not refused here: in a sweep it
    is one failed configuration, recorded as data.
    """
    from trackbench.trackers.base import UnstableTimeStep

    from .run import plan

    for cfg in configs:
        if refusal(cfg):
            continue  # recorded as refused, not run
        try:
            plan(cfg.tracker, cfg.case, n=cfg.n, cfl=cfg.cfl, params=dict(cfg.params))
        except UnstableTimeStep:
            pass
        except ValueError as exc:
            raise ValueError(f"{cfg.label()}: {exc.args[0]}") from None


def _parse_grid(items):
    from trackbench.parameters import parse_grid

    return parse_grid(items, "--param")


def cmd_sweep(args):
    from trackbench.cli import UsageError

    from trackbench.io import check_output_folder

    try:
        check_output_folder(args.out)
        configs = expand(args.trackers, args.cases, args.n, args.cfl, _parse_grid(args.param))
        check_budgets(configs)
    except ValueError as exc:
        raise UsageError(exc.args[0]) from None
    res = run_sweep(configs, args.out, workers=args.workers, scheduler=args.scheduler, force=args.force)
    print(format_summary(res["summary"]))
    refused = f", {len(res['refused'])} refused" if res["refused"] else ""
    print(f"sweep: {res['ran']} run, {res['skipped']} skipped, {len(res['failed'])} failed{refused}; "
          f"summary in {res['summary']}")
    for label in res["failed"]:
        print(f"  failed: {label}")
    return 1 if res["failed"] else 0


def add_cli(subparsers):
    from trackbench.cli import add_param_option, plain, positive_int

    p = subparsers.add_parser("sweep", help="run trackers x cases x n [x cfl], one netCDF file each, plus summary.nc",
                              description=plain(__doc__.split("\n\n")[1]))
    p.add_argument("--trackers", default="all", help="comma list or 'all' (default: all registered)")
    p.add_argument("--cases", default="all", help="comma list or 'all' (default: all presets)")
    p.add_argument("--n", default="50,100", help="comma list of cells per edge (default: 50,100)")
    p.add_argument("--cfl", default=None, help="comma list of Courant numbers (default: each case's time step)")
    p.add_argument("--out", required=True, help="output folder (created if needed)")
    p.add_argument("--workers", type=positive_int, default=None, help="local processes (default: the core count)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask.distributed scheduler, e.g. tcp://host:8786 (needs trackbench[distributed])")
    p.add_argument("--force", action="store_true", help="rerun configurations whose files exist")
    add_param_option(p, "tracker", grid=True)
    p.set_defaults(func=cmd_sweep)
