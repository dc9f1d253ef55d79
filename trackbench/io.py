"""Self-describing netCDF files (and small JSON tables), written atomically and only as regular files.

Every file trackbench writes goes through :func:`write_atomically`: the data go to a
temporary file beside the target, named ``.NAME.XXXXXXXX.trackbench-tmp`` (one
``.gitignore`` pattern, ``*.trackbench-tmp``, matches them all; a sweep removes
its own stale ones when it starts), which then replaces the target with
``os.replace``. Output paths are checked by :func:`check_output` before any work
starts: a device node, FIFO, socket or folder is refused; a symlink is written
through (its target is replaced, the link itself never is); an existing file
keeps its permission bits and the replacement is announced on stderr.
"""
from __future__ import annotations

import contextlib
import errno
import glob
import json
import os
import signal
import stat
import sys
import tempfile
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # xarray is imported where a dataset is read (0.2-0.5 s; not for JSON or text)
    import xarray as xr

#: Suffix of every temporary file trackbench writes (``.gitignore``: ``*.trackbench-tmp``).
TMP_SUFFIX = ".trackbench-tmp"


def check_output(path) -> str:
    """The regular file that writing to ``path`` will replace; a one-line ValueError otherwise.

    A symlink resolves to its target (the link is kept). Refused: a folder, a
    device node, a FIFO, a socket, a missing or unwritable parent folder.
    """
    path = os.fspath(path)
    if not path.strip():
        raise ValueError("output path is empty")
    if path.endswith((os.sep, os.sep + ".", os.sep + "..")) or path in (".", ".."):
        raise ValueError(f"output path {path} names a folder; give a file name")
    target = os.path.realpath(path) if os.path.islink(path) else os.path.abspath(path)
    if os.path.isdir(target):
        raise ValueError(f"output path is a folder: {path}")
    if os.path.lexists(target):
        mode = os.stat(target).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a FIFO" if stat.S_ISFIFO(mode) else "a device node" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                    else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
            raise ValueError(f"output path {path} is {kind}; trackbench writes only regular files")
    folder = os.path.dirname(target) or "."
    if not os.path.isdir(folder):
        raise ValueError(f"output folder {folder} is not a folder" if os.path.lexists(folder)
                         else f"output folder does not exist: {folder}")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"output folder is not writable: {folder}")
    return target


#: The old name of :func:`check_output`.
check_writable = check_output


def check_output_folder(path) -> str:
    """The folder that outputs under ``path`` will go to; a one-line ValueError otherwise.

    Refused: an empty path, a path that exists as something other than a folder (or has such a
    thing among its parents), and a folder, or the nearest existing parent of one still to be
    made, that is not writable. Nothing is created: a study checks its folders before the
    first run, and makes them when it writes.
    """
    path = os.fspath(path)
    if not path:
        raise ValueError("output folder is empty")
    target = os.path.abspath(path)
    if os.path.lexists(target) and not os.path.isdir(target):
        raise ValueError(f"output folder {path} exists and is not a folder")
    probe = target
    while not os.path.lexists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise ValueError(f"output folder {path} cannot be made: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"output folder is not writable: {probe}")
    return target


def netcdf_attrs(attrs: dict) -> dict:
    """``attrs`` with every value netCDF-legal: bools as 0/1, None dropped, string lists joined, dicts as repr."""
    out = {}
    for k, v in attrs.items():
        if v is None:
            continue
        if isinstance(v, bool) or type(v).__name__ == "bool_":
            v = int(v)
        elif isinstance(v, (list, tuple)) and all(isinstance(e, str) for e in v):
            v = ", ".join(v)
        elif isinstance(v, dict):
            v = repr(v)
        out[k] = v
    return out


def _encodable(ds: xr.Dataset) -> xr.Dataset:
    """A shallow copy of ``ds`` whose attributes are all netCDF-legal (:func:`netcdf_attrs`)."""
    ds = ds.copy()
    ds.attrs = netcdf_attrs(ds.attrs)
    for name in ds.variables:
        ds[name].attrs = netcdf_attrs(ds[name].attrs)
    return ds


def temp_files(folder, stem="") -> list:
    """trackbench temporary files in ``folder`` (of outputs whose name starts with ``stem``)."""
    return sorted(glob.glob(os.path.join(glob.escape(folder), f".{glob.escape(stem)}*{TMP_SUFFIX}")))


#: Below this much free space (or the size of the file being written), a write that failed is taken
#: to have failed on a full disk: HDF5 reports one as "Permission denied" or "NetCDF: HDF error".
FULL_DISK_MARGIN = 64 * 1024


def _free_bytes(folder):
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    return st.f_bavail * st.f_frsize


def _no_space(path, free=None, need=None) -> OSError:
    detail = "" if free is None else f" ({free / 1e3:.3g} kB free" + (
        f", the file needs about {need / 1e3:.3g} kB)" if need else ")")
    err = OSError(errno.ENOSPC, f"No space left on device{detail}", os.fspath(path))
    return err


def _temp_prefix(target) -> str:
    """``.NAME.`` for the temporary file of ``target``, NAME cut so that the whole temporary name
    (prefix, mkstemp's 8 random characters, :data:`TMP_SUFFIX`) stays within the folder's NAME_MAX."""
    folder, name = os.path.split(target)
    try:
        name_max = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        name_max = 255
    room = max(1, name_max - len(TMP_SUFFIX) - 8 - 2)
    encoded = name.encode(sys.getfilesystemencoding(), "surrogateescape")
    if len(encoded) > room:
        name = encoded[:room].decode(sys.getfilesystemencoding(), "ignore")
    return "." + name + "."


@contextlib.contextmanager
def terminate_on_sigterm():
    """Within the block, SIGTERM raises SystemExit(143) in the main thread, so ``finally`` and
    ``except BaseException`` blocks run (temporary files removed, worker pools shut down), as they do
    on SIGINT. Outside the main thread: no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise SystemExit(128 + signum)

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def write_atomically(path, write, announce=True, size=None) -> str:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then ``os.replace`` it onto ``path``.

    A crash mid-write leaves any earlier file at ``path`` intact and no partial
    file; so does SIGINT or SIGTERM (turned into SystemExit here) at any point
    between making the temporary file and the rename. ``path`` is checked with
    :func:`check_output` (a symlink is written through). An existing file keeps
    its permission bits; with ``announce``, "replaced PATH" goes to stderr.
    ``size``, the bytes the file will take at least if known, lets a full disk
    be refused before writing. A full disk is reported as ``OSError(ENOSPC)``
    naming ``path``. Returns ``path`` as given.

    One limit: when HDF5 fails to flush a netCDF file (a full disk), netCDF4 cannot close it, so the
    removed temporary file keeps its descriptor, and its blocks, until the process exits.
    """
    target = check_output(path)
    folder = os.path.dirname(target)
    try:
        old_mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        old_mode = None
    free = _free_bytes(folder)
    if size is not None and free is not None and free < size:
        raise _no_space(path, free, size)
    with terminate_on_sigterm():
        try:
            fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(target), suffix=TMP_SUFFIX, dir=folder)
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise _no_space(path, free) from None
            raise
        try:
            os.close(fd)
            write(tmp)
            if old_mode is None:
                # mkstemp makes the file private (0600); give it the permissions of a normal new file.
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o666 & ~umask)
            else:
                os.chmod(tmp, old_mode)
            os.replace(tmp, target)
        except BaseException as exc:
            left = _free_bytes(folder)  # measured with the partial file still there
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            if isinstance(exc, Exception) and _full_disk(exc, left, size):
                raise _no_space(path, left, size) from exc
            raise
    if old_mode is not None and announce:
        print(f"replaced {os.fspath(path)}", file=sys.stderr)
    return os.fspath(path)


def _full_disk(exc, free, size) -> bool:
    """Whether the write that raised ``exc`` failed for want of space (``free`` bytes left beside the
    partial file). ENOSPC and EDQUOT say so; HDF5's "Permission denied" and "HDF error" do not, so
    for them the free space decides."""
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    if not isinstance(exc, (OSError, RuntimeError)) or free is None:
        return False
    return free < max(FULL_DISK_MARGIN, size or 0)


def write_netcdf(ds: xr.Dataset, path, announce=True) -> str:
    """Write ``ds`` to ``path`` atomically (see :func:`write_atomically`).

    ``ds`` is an :class:`xarray.Dataset`, or a :class:`~trackbench.compare.record.RunRecord`,
    which is written through netCDF4 alone, in the same layout, without importing xarray.
    """
    if hasattr(ds, "write_netcdf") and not hasattr(ds, "to_netcdf"):
        record = ds
        record.attrs = netcdf_attrs(record.attrs)
        size = sum(v.nbytes for _, v, _ in [*record.data.values(), *record.coords.values()])
        return write_atomically(path, record.write_netcdf, announce, size=size)
    return write_atomically(path, lambda tmp: _encodable(ds).to_netcdf(tmp, engine="netcdf4"), announce,
                            size=int(ds.nbytes))


def write_text(text, path, announce=True) -> str:
    """Write the string ``text`` to ``path`` atomically (tables, Markdown, CSV, the README block)."""
    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(text)
    return write_atomically(path, write, announce, size=len(text.encode()))


def write_csv(rows, path, fieldnames=None, header=None, announce=True, lineterminator="\r\n") -> str:
    """Write a table to ``path`` atomically as CSV (the ``csv`` module's default dialect, or another
    ``lineterminator``).

    ``rows`` are dicts (columns ``fieldnames``, default the first row's keys) or, with
    ``header`` (a list of column names), sequences.  The table is rendered in memory first, so
    a crash while a study writes its result leaves the previous file whole.
    """
    import csv
    import io

    rows = list(rows)
    buf = io.StringIO()
    if header is not None:
        w = csv.writer(buf, lineterminator=lineterminator)
        w.writerow(header)
        w.writerows(rows)
    else:
        if not rows and fieldnames is None:
            raise ValueError("an empty table needs fieldnames")
        w = csv.DictWriter(buf, fieldnames=list(fieldnames if fieldnames is not None else rows[0]),
                           lineterminator=lineterminator)
        w.writeheader()
        w.writerows(rows)
    return write_text(buf.getvalue(), path, announce)


def write_png(fig, path, dpi=None, announce=True, **savefig_kw) -> str:
    """Save a matplotlib figure to ``path`` as PNG atomically (``dpi`` default: the figure's);
    further keywords go to ``savefig`` (e.g. ``bbox_inches``)."""
    return write_atomically(path, lambda tmp: fig.savefig(tmp, format="png", dpi=fig.dpi if dpi is None else dpi,
                                                          **savefig_kw), announce)


def write_json(obj, path, indent=1, announce=True) -> str:
    """Write ``obj`` as JSON to ``path`` atomically (benchmark and investigation tables)."""
    return write_text(json.dumps(obj, indent=indent) + "\n", path, announce)


def read_netcdf(path) -> xr.Dataset:
    """Read a trackbench netCDF file fully into memory (the file is closed on return)."""
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()
