"""Figures and error tables from a sweep: ``trackbench figures --from DIR --out DIR``.

Writes, from ``DIR/summary.nc`` and the per-configuration files beside it (``--from``
repeated merges sweeps, e.g. a second one at n = 200 for Rudman's disk):

- ``fig1_translation_setup.png``, ``fig3_rotation_setup.png``, ``fig5_shear_setup.png``:
  Li et al. 2011, Figs. 1, 3 and 5: (a) the velocity field, (b) the exact cell
  fractions of the initial shape, (c) the particle arrangement, (d) the marked
  boundary particles (c = 0) and the interior ones (c = 1). They need only the
  case definitions.
- ``fig2_translation.png``, ``fig4_rotation.png``, ``fig6_shear.png``: Li et al.
  2011, Figs. 2, 4 and 6: one column per tracker and one row per output time;
  each panel shows the tracker's interface (the datasets'
  ``interface_x/interface_y``) over the exact shape, its E in the title. On a
  slotted disk the panels zoom on the slot, where the trackers differ, and a
  first column shows the whole body with the zoomed region.
- ``pareto.png``: run time against E at the last output, log-log, one line per
  tracker across n (marker size grows with n), the Pareto frontier of the
  volume methods marked. Marker particles are drawn apart: they are Lagrangian
  markers, not a volume method.
- ``convergence.png``: E against n, log-log, with the fitted order of each
  tracker in the legend, fitted only to errors above :data:`ROUND_OFF` (points
  below it are drawn hollow and said to be dropped).
- ``errors.md`` and ``errors.csv``: E at every output, and the published values
  of :mod:`trackbench.flows.published` beside ours, each on its own definition
  (Rudman's normalised E or the absolute sum |C - C_exact| dx dy).

With a swept ``--cfl``, the figures use the first (smallest) Courant number.
Matplotlib is imported only here and only when a figure is drawn; drawing goes
through the Agg canvas directly, so no global backend is changed. Each figure is
built by a ``draw_*`` function that returns the matplotlib Figure (the tests read
its labels, titles and legends) and saved by the function of the same name
without the prefix.
"""
from __future__ import annotations

import math
import os
import re

import numpy as np

from trackbench.io import write_csv, write_png, write_text

from .sweep import STATUS_WORDS, last_output, output_times

#: Paper figure -> (case, file stem).
PAPER_FIGURES = {
    2: ("paper-translation", "fig2_translation"),
    4: ("paper-zalesak", "fig4_rotation"),
    6: ("paper-shear", "fig6_shear"),
}
SETUP_FIGURES = {
    1: ("paper-translation", "fig1_translation_setup"),
    3: ("paper-zalesak", "fig3_rotation_setup"),
    5: ("paper-shear", "fig5_shear_setup"),
}
#: Drawn (dotted, labelled) where no exact shape is known.
REFERENCE_TRACKER = "particles"
#: Errors (Rudman's normalised E) below this are round-off, not discretisation error: a
#: convergence fit leaves them out. Hirt-Nichols and FCT move an axis-aligned square by
#: whole fractions of a cell exactly (E ~ 1e-16), and the marker polygon's E on a
#: translation is its round-off (1e-14 to 1e-12).
ROUND_OFF = 1e-10
#: Axis labels shared by the figures (every axis says its unit, or that it has none).
X_LABEL, Y_LABEL = "x [m]", "y [m]"
E_LABEL = "E at the last output (dimensionless)"
N_LABEL = "n [cells per edge]"
RUNTIME_LABEL = "run time of the advance calls [s]"
_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#7f7f7f"]


def _figure(w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path):
    """Write a PNG atomically (:func:`trackbench.io.write_png`), cropped to its content."""
    return write_png(fig, path, bbox_inches="tight")


def color_of(tracker, trackers):
    return _COLORS[list(trackers).index(tracker) % len(_COLORS)]


def is_lagrangian(tracker) -> bool:
    """True for marker-particle trackers (family ``particles``): Lagrangian markers, not a volume method."""
    from trackbench.trackers import available

    cls = available().get(str(tracker))
    return (cls.family if cls is not None else str(tracker)) == "particles"


def load_sweeps(from_dirs):
    """One summary from one or more sweep folders (merged by tracker, case and n; file paths made absolute).

    Where two sweeps hold the same configuration, the first folder's wins.
    """

    from .gate import load_summary

    dirs = [from_dirs] if isinstance(from_dirs, (str, os.PathLike)) else list(from_dirs)
    parts = []
    for d in dirs:
        s = load_summary(os.path.join(d, "summary.nc"), "sweep summary")
        files = np.vectorize(lambda f, d=d: os.path.abspath(os.path.join(d, f)) if f else "", otypes=[object])(
            s.file.values.astype(str))
        s["file"] = (s.file.dims, files.astype(str))
        if "cfl" in s.dims and len(dirs) > 1:
            raise ValueError("merging sweeps is supported for sweeps without --cfl")
        parts.append(s)
    if len(parts) == 1:
        return parts[0]
    attrs = dict(parts[0].attrs)
    parts = [p.drop_vars("time") for p in parts]
    merged = parts[0]
    for other in parts[1:]:
        merged = merged.combine_first(other)
    times = output_times([str(c) for c in merged.case.values], merged.sizes["output"])
    merged = merged.assign_coords(time=(("case", "output"), times, {"units": "s"}))
    merged["status"] = merged.status.fillna(2).astype(np.int8)
    for v in ("error", "file"):
        merged[v] = merged[v].where(merged[v].notnull(), "").astype(str)
    attrs["failed_configurations"] = "; ".join(p.attrs.get("failed_configurations", "") for p in parts
                                               if p.attrs.get("failed_configurations"))
    attrs["merged_from"] = ", ".join(map(str, dirs))
    merged.attrs = attrs
    return merged


def _sel(summary, **idx):
    if "cfl" in summary.dims:  # figures use the first swept Courant number
        idx.setdefault("cfl", float(summary.cfl.values[0]))
    return summary.sel(idx)


def pick_n(summary, n=None, prefer=100):
    ns = [int(v) for v in summary.n.values]
    if n is not None:
        if n not in ns:
            raise ValueError(f"n = {n} is not in the sweep (it has {', '.join(map(str, ns))})")
        return n
    return prefer if prefer in ns else max(ns)


def _number(v) -> str:
    """A parameter value as a reader writes it: 3.14159... as pi, 0.5 as 0.5."""
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(_number(e) for e in v) + ")"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        for k, name in ((1, "pi"), (2, "2 pi"), (0.5, "pi/2"), (4, "4 pi"), (10, "10 pi")):
            if v != 0 and abs(v - k * math.pi) < 1e-12 * abs(v):
                return name
        return f"{v:.4g}"
    return str(v)


def flow_label(flow) -> str:
    """The velocity field in words, with its parameters (no Python repr): e.g.
    'rigid rotation about a centre: omega = pi, centre = (0.5, 0.5)'."""
    fields = {k: v for k, v in vars(flow).items() if not k.startswith("_")}
    words = getattr(flow, "description", "") or type(flow).__name__
    if not fields:
        return words
    return f"{words}: " + ", ".join(f"{k} = {_number(v)}" for k, v in fields.items())


# ---------------------------------------------------------------------------------------------
# Figs. 1, 3, 5: the set-up
# ---------------------------------------------------------------------------------------------

def draw_setup(case_name, n=None):
    """Li et al. 2011, Fig. 1/3/5: velocity field, exact cell fractions, particles, marked particles."""
    from trackbench.flows import cell_fractions, get_case

    case = get_case(case_name)
    n = n or case.n
    grid = case.grid(n)
    shape = case.shape
    fig = _figure(14, 4.4)
    axes = fig.subplots(1, 4)
    x0, x1, y0, y1 = case.domain
    # (a) velocity field
    ax = axes[0]
    m = 17
    X, Y = np.meshgrid(np.linspace(x0, x1, m), np.linspace(y0, y1, m))
    u, v = case.flow.velocity(X, Y, 0.0)
    u, v = np.broadcast_to(u, X.shape), np.broadcast_to(v, X.shape)
    q = ax.quiver(X, Y, u, v, np.hypot(u, v), cmap="viridis", angles="xy")
    _colorbar(fig, q, ax, "speed |u| [m/s]")
    import textwrap

    ax.set_title("\n".join(textwrap.wrap(f"(a) velocity field at t = 0: {flow_label(case.flow)}", 44)), fontsize=8)
    # (b) initial shape on the grid: exact cell fractions
    ax = axes[1]
    c = cell_fractions(shape.polygon(), grid)
    edges = dict(edgecolors=(0.5, 0.5, 0.5, 0.5), linewidth=0.15) if n <= 40 else {}
    mesh = ax.pcolormesh(grid.x_faces, grid.y_faces, c, cmap="Blues", vmin=0, vmax=1, shading="flat", **edges)
    _colorbar(fig, mesh, ax, "volume fraction C (dimensionless)")
    _outline(ax, shape, "r", lw=0.8)
    ax.set_title(f"(b) exact cell fractions on the {n} x {n} grid\n(red: the exact boundary)", fontsize=8)
    # (c) particle arrangement, (d) marked particles
    spacing = min(grid.dx, grid.dy)
    bnd = np.asarray(shape.boundary_markers(spacing))
    inner = np.asarray(shape.interior_particles(spacing))
    ms = max(0.5, 12.0 / math.sqrt(len(bnd) + len(inner)))
    axes[2].plot(inner[:, 0], inner[:, 1], ".", color="0.2", ms=ms)
    axes[2].plot(bnd[:, 0], bnd[:, 1], ".", color="0.2", ms=ms)
    axes[2].set_title(f"(c) particle arrangement, spacing {spacing:g} m\n{len(bnd) + len(inner)} particles",
                      fontsize=8)
    axes[3].plot(inner[:, 0], inner[:, 1], ".", color="#1f77b4", ms=ms, label=f"interior, c = 1 ({len(inner)})")
    axes[3].plot(bnd[:, 0], bnd[:, 1], ".", color="#d62728", ms=1.6 * ms, label=f"boundary, c = 0 ({len(bnd)})")
    axes[3].set_title("(d) marked particles", fontsize=8)
    bx0, by0, bx1, by1 = shape.polygon().bounds
    pad = 0.1 * max(bx1 - bx0, by1 - by0)
    for k, ax in enumerate(axes):
        ax.set_aspect("equal")
        if k < 2:
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
        else:
            ax.set_xlim(bx0 - pad, bx1 + pad)
            # room below the body for the legend of (d), outside the particles
            ax.set_ylim(by0 - (3.5 if k == 3 else 1) * pad, by1 + pad)
        ax.set_xlabel(X_LABEL, fontsize=8)
        ax.set_ylabel(Y_LABEL, fontsize=8)
        ax.tick_params(labelsize=7)
    axes[3].legend(loc="lower center", fontsize=7, markerscale=3, ncol=2, frameon=False)
    fig.suptitle(f"{case.name}: {case.description}", fontsize=9)
    return fig


def _colorbar(fig, mappable, ax, label):
    cb = fig.colorbar(mappable, ax=ax, shrink=0.75, pad=0.02)
    cb.set_label(label, fontsize=7)
    cb.ax.tick_params(labelsize=6)
    return cb


def setup_figure(case_name, path, n=None):
    """:func:`draw_setup`, saved to ``path``."""
    return _save(draw_setup(case_name, n), path)


def _outline(ax, shape, color, lw=1.0, ls="-", label=None):
    from shapely.geometry import MultiPolygon

    poly = shape.polygon()
    polys = poly.geoms if isinstance(poly, MultiPolygon) else [poly]
    for k, p in enumerate(polys):
        xs, ys = p.exterior.xy
        ax.plot(xs, ys, color=color, lw=lw, ls=ls, label=label if k == 0 else None)
        for ring in p.interiors:
            xs, ys = ring.xy
            ax.plot(xs, ys, color=color, lw=lw, ls=ls)


# ---------------------------------------------------------------------------------------------
# Figs. 2, 4, 6: tracker by output time
# ---------------------------------------------------------------------------------------------

def interface_lines(ds, k):
    """The interface at output ``k``: the dataset's polylines, else the 0.5 contour of its volume fraction."""
    if "interface_x" in ds and np.isfinite(ds.interface_x.values[k]).any():
        return ds.interface_x.values[k], ds.interface_y.values[k]
    import contourpy

    gen = contourpy.contour_generator(ds.x.values, ds.y.values, ds.volume_fraction.values[k])
    parts = []
    for line in gen.lines(0.5):
        parts += [np.asarray(line), np.full((1, 2), np.nan)]
    xy = np.concatenate(parts) if parts else np.full((1, 2), np.nan)
    return xy[:, 0], xy[:, 1]


def zoom_box(case, t):
    """``(x0, x1, y0, y1)`` of the region a tracking figure zooms on at ``t``, or None (show the whole body).

    On a slotted disk: the slot with its corners and the bridge above it (in the body's
    frame, carried by the exact motion), where the trackers differ; elsewhere the
    circle's rim is drawn alike by all of them.
    """
    from trackbench.flows.shapes import SlottedDisk

    shape = case.shape
    motion = case.flow.exact_motion(t)
    if not isinstance(shape, SlottedDisk) or motion is None:
        return None
    cx, cy = shape.centre
    w, r = shape.slot_width, shape.radius
    xs = np.array([cx - 1.1 * w, cx + 1.1 * w, cx + 1.1 * w, cx - 1.1 * w])
    ys = np.array([cy - r - 0.3 * w, cy - r - 0.3 * w, shape.slot_top + 0.6 * w, shape.slot_top + 0.6 * w])
    px, py = motion.apply(xs, ys)
    return float(np.min(px)), float(np.max(px)), float(np.min(py)), float(np.max(py))


def _frame(bounds, margin=0.65):
    bx0, by0, bx1, by1 = bounds
    half = margin * max(bx1 - bx0, by1 - by0)
    cx, cy = 0.5 * (bx0 + bx1), 0.5 * (by0 + by1)
    return cx - half, cx + half, cy - half, cy + half


def draw_tracking(summary, case_name, n=None):
    """Li et al. 2011, Fig. 2/4/6: each tracker's interface at each output time over the exact shape."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    from trackbench.flows import get_case
    from trackbench.io import read_netcdf

    case = get_case(case_name)
    n = pick_n(summary, n)
    trackers = [str(t) for t in summary.tracker.values]
    times = list(case.times)
    zooms = [zoom_box(case, t) for t in times]
    zoomed = any(z is not None for z in zooms)
    first = 1 if zoomed else 0  # an overview column before the trackers' panels
    ncol = first + len(trackers)
    fig = _figure(2.3 * ncol + 0.6, 2.5 * len(times) + 0.9)
    axes = np.atleast_2d(fig.subplots(len(times), ncol, squeeze=False))
    # Where no exact shape is known (the shear at its turning time), the marker particles' interface is
    # drawn dotted as a visual reference, labelled as such; it is not used in any error.
    ref_lines = None
    if REFERENCE_TRACKER in trackers and any(case.exact_shape(t) is None for t in times):
        rsel = _sel(summary, tracker=REFERENCE_TRACKER, case=case_name, n=n)
        if int(rsel.status) == 0:
            rds = read_netcdf(str(rsel.file.values))
            ref_lines = [interface_lines(rds, int(np.argmin(np.abs(rds.time.values - t)))) for t in times]
    datasets = {}
    for tr in trackers:
        sel = _sel(summary, tracker=tr, case=case_name, n=n)
        datasets[tr] = (int(sel.status), read_netcdf(str(sel.file.values)) if int(sel.status) == 0 else None)
    drew_reference = False
    for it, t in enumerate(times):
        exact = case.exact_shape(t)
        if exact is not None:
            whole = _frame(exact.polygon().bounds)
        elif ref_lines is not None:  # frame the reference interface
            rx, ry = ref_lines[it]
            whole = _frame((np.nanmin(rx), np.nanmin(ry), np.nanmax(rx), np.nanmax(ry)))
        else:  # nothing to frame: the whole domain
            whole = tuple(case.domain)
        lim = zooms[it] or whole
        row_label = f"t = {t:g} s" + ("" if exact is not None else "\n(no exact shape)")
        if zoomed:
            ax = axes[it, 0]
            if exact is not None:
                _outline(ax, exact, "0.35", lw=0.9, ls="--")
            if zooms[it] is not None:
                z = zooms[it]
                ax.add_patch(Rectangle((z[0], z[2]), z[1] - z[0], z[3] - z[2], fill=False, ec="k", lw=0.8))
            ax.set_xlim(whole[0], whole[1])
            ax.set_ylim(whole[2], whole[3])
            ax.set_title("whole body (box: zoom)" if it == 0 else "", fontsize=8)
        for jt, tr in enumerate(trackers):
            ax = axes[it, first + jt]
            ax.set_xlim(lim[0], lim[1])
            ax.set_ylim(lim[2], lim[3])
            if exact is not None:
                _outline(ax, exact, "0.35", lw=0.9, ls="--")
            elif ref_lines is not None and tr != REFERENCE_TRACKER:
                ax.plot(ref_lines[it][0], ref_lines[it][1], color="k", lw=0.8, ls=":", zorder=3)
                drew_reference = True
            st, ds = datasets[tr]
            if st != 0:
                ax.text(0.5, 0.5, "failed" if st == 1 else "not run", transform=ax.transAxes,
                        ha="center", va="center", color="r")
                ax.set_title(tr, fontsize=8)
                continue
            k = int(np.argmin(np.abs(ds.time.values - t)))
            ix, iy = interface_lines(ds, k)
            ax.plot(ix, iy, color=color_of(tr, trackers), lw=1.1)
            l1 = float(ds.l1_error.values[k])
            ax.set_title(f"{tr}\nE = {l1:.2e}" if np.isfinite(l1) else f"{tr}\nE: no exact shape", fontsize=8)
        for jt in range(ncol):
            ax = axes[it, jt]
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
            ax.xaxis.set_major_locator(_ticks(3))
            ax.yaxis.set_major_locator(_ticks(3))
            if it == len(times) - 1:
                ax.set_xlabel(X_LABEL, fontsize=7)
        axes[it, 0].set_ylabel(f"{row_label}\n{Y_LABEL}", fontsize=8)
    handles = [Line2D([], [], color="0.35", ls="--", lw=0.9, label="exact shape")]
    handles += [Line2D([], [], color=color_of(tr, trackers), lw=1.1, label=f"{tr}") for tr in trackers]
    if drew_reference:
        handles.append(Line2D([], [], color="k", ls=":", lw=0.8,
                              label=f"{REFERENCE_TRACKER}' interface (reference where no exact shape is known)"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5), fontsize=7, frameon=False)
    unknown = [t for t in times if case.exact_shape(t) is None]
    title = f"{case.name}, n = {n}: each tracker's interface (solid) over the exact shape (dashed)"
    if unknown:
        when = ", ".join(f"{t:g}" for t in unknown)
        title += (f" where it is known; at t = {when} s none is known" +
                  (f" (dotted: the {REFERENCE_TRACKER}' interface, for reference)" if drew_reference else ""))
    if zoomed:
        title += "; zoomed on the slot"
    fig.suptitle(title + ". E: Rudman's normalised error", fontsize=9)
    return fig


def _ticks(k):
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(k)


def tracking_figure(summary, case_name, path, n=None):
    """:func:`draw_tracking`, saved to ``path``."""
    return _save(draw_tracking(summary, case_name, n), path)


# ---------------------------------------------------------------------------------------------
# Cost against accuracy, and convergence
# ---------------------------------------------------------------------------------------------

def pareto_front(cost, err):
    """Indices of the points not dominated in (cost, err), both minimised, sorted by cost."""
    cost, err = np.asarray(cost, float), np.asarray(err, float)
    ok = np.flatnonzero(np.isfinite(cost) & np.isfinite(err))
    order = ok[np.lexsort((err[ok], cost[ok]))]
    front, best = [], np.inf
    for i in order:
        if err[i] < best:
            front.append(int(i))
            best = err[i]
    return front


def _panels(fig, k):
    """``k`` case panels plus one panel for the legend and notes, on a grid with no empty cell if possible."""
    cols = 4 if k + 1 > 6 else min(3, k + 1)
    rows = math.ceil((k + 1) / cols)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax in axes[k + 1:]:
        ax.set_visible(False)
    return axes[:k], axes[k]


def _marker_sizes(ns):
    ns = sorted(set(int(v) for v in ns))
    return {n: 3.0 + 2.5 * i for i, n in enumerate(ns)}


def draw_pareto(summary):
    """Run time (log) against E at the last output (log), one line per tracker across n."""
    from matplotlib.lines import Line2D

    trackers = [str(t) for t in summary.tracker.values]
    cases = [str(c) for c in summary.case.values]
    ns = [int(v) for v in summary.n.values]
    sizes = _marker_sizes(ns)
    lagrangian = [tr for tr in trackers if is_lagrangian(tr)]
    fig = _figure(16, 3.6 * math.ceil((len(cases) + 1) / 4) + 0.4)
    axes, key = _panels(fig, len(cases))
    for ax, case in zip(axes, cases):
        pts = []
        for tr in trackers:
            s = _sel(summary, tracker=tr, case=case)
            rt, l1 = s.runtime_s.values, s.l1_error_final.values
            good = np.isfinite(rt) & np.isfinite(l1) & (rt > 0) & (l1 > 0)
            if not good.any():
                continue
            lag = tr in lagrangian
            col = color_of(tr, trackers)
            ax.plot(rt[good], l1[good], "--" if lag else "-", color=col, lw=1)
            for n, a, b in zip(summary.n.values[good], rt[good], l1[good]):
                ax.plot([a], [b], "o", color=col, ms=sizes[int(n)], mfc="white" if lag else col, mew=1)
                if not lag:
                    pts.append((a, b))
        if pts:
            a, b = np.array(pts).T
            f = pareto_front(a, b)
            ax.step(a[f], b[f], where="post", color="k", lw=0.8, ls=":", zorder=0)
        if ax.lines:
            ax.set_xscale("log")
            ax.set_yscale("log")
        else:
            ax.text(0.5, 0.5, "no finite errors", transform=ax.transAxes, ha="center", va="center")
        ax.set_title(case, fontsize=9)
        ax.set_xlabel(RUNTIME_LABEL, fontsize=8)
        ax.set_ylabel(E_LABEL, fontsize=8)
        _log_ticks(ax, legend=False)
    handles = [Line2D([], [], color=color_of(tr, trackers), ls="--" if tr in lagrangian else "-",
                      marker="o", mfc="white" if tr in lagrangian else color_of(tr, trackers), label=tr)
               for tr in trackers]
    handles += [Line2D([], [], color="0.4", ls="none", marker="o", ms=sizes[n], label=f"n = {n}") for n in sizes]
    handles.append(Line2D([], [], color="k", ls=":", lw=0.8, label="Pareto frontier of the volume methods"))
    key.axis("off")
    key.legend(handles=handles, loc="upper left", fontsize=7, frameon=False, ncol=2)
    if lagrangian:
        key.text(0.0, 0.02, f"{', '.join(lagrangian)} (dashed, hollow): Lagrangian marker\n"
                 "particles, not a volume method; E measures\nthe marker polygon's cell fractions. "
                 "Not on\nthe frontier.", transform=key.transAxes, fontsize=7, va="bottom")
    fig.suptitle("cost against accuracy at each grid (run times on a shared machine: read them as ratios)",
                 fontsize=10)
    return fig


def pareto_figure(summary, path):
    """:func:`draw_pareto`, saved to ``path``."""
    return _save(draw_pareto(summary), path)


def _log_ticks(ax, xticks=None, legend=True):
    """Tidy log axes: minor labels only where an axis spans less than a decade."""
    from matplotlib.ticker import NullFormatter, NullLocator

    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if axis.get_scale() == "log" and lim[0] > 0 and lim[1] / lim[0] > 10:
            axis.set_minor_formatter(NullFormatter())
    if xticks is not None and ax.get_xscale() == "log":
        ax.set_xticks(list(xticks))
        ax.set_xticklabels([f"{int(t)}" for t in xticks])
        ax.xaxis.set_minor_locator(NullLocator())
    ax.tick_params(labelsize=7)
    ax.grid(True, which="both", alpha=0.2)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6)


def fitted_order(ns, errs, floor=0.0):
    """Least-squares order p in err ~ C n^-p over the finite points above ``floor`` (NaN if < 2)."""
    ns, errs = np.asarray(ns, float), np.asarray(errs, float)
    ok = np.isfinite(errs) & (errs > max(floor, 0.0))
    if ok.sum() < 2:
        return float("nan")
    slope = np.polyfit(np.log(ns[ok]), np.log(errs[ok]), 1)[0]
    return float(-slope)


def draw_convergence(summary, floor=ROUND_OFF):
    """E at the last output against n, log-log; orders fitted to the errors above ``floor`` only."""
    trackers = [str(t) for t in summary.tracker.values]
    cases = [str(c) for c in summary.case.values]
    ns = summary.n.values.astype(float)
    fig = _figure(16, 4.6 * math.ceil((len(cases) + 1) / 4) + 0.4)
    axes, key = _panels(fig, len(cases))
    any_dropped = False
    for ax, case in zip(axes, cases):
        used_ns = set()
        dropped = []
        for tr in trackers:
            l1 = _sel(summary, tracker=tr, case=case).l1_error_final.values
            ok = np.isfinite(l1) & (l1 > 0)
            if not ok.any():
                continue
            above = ok & (l1 > floor)
            col = color_of(tr, trackers)
            p = fitted_order(ns, l1, floor)
            if np.isfinite(p):
                lab = f"{tr}: order {p:.2f}"
            elif above.any():
                lab = f"{tr}: order n/a (one point)"
            else:
                lab = f"{tr}: at round-off, not fitted"
            ax.plot(ns[ok], l1[ok], "-", color=col, lw=1, label=lab, alpha=1.0 if above.any() else 0.5)
            ax.plot(ns[above], l1[above], "o", color=col, ms=4)
            low = ok & ~above
            if low.any():
                ax.plot(ns[low], l1[low], "o", color=col, mfc="white", ms=4)
                dropped.append(tr)
            used_ns |= set(ns[ok].tolist())
        if ax.lines:
            ax.set_xscale("log")
            ax.set_yscale("log")
        if dropped:
            any_dropped = True
            ax.axhspan(ax.get_ylim()[0] if ax.get_yscale() == "log" else 0, floor, color="0.9", zorder=0)
            ax.text(0.02, 0.03, f"grey: E < {floor:g}, round-off; hollow points not fitted",
                    transform=ax.transAxes, fontsize=6, va="bottom")
        ax.set_title(case, fontsize=9)
        ax.set_xlabel(N_LABEL, fontsize=8)
        ax.set_ylabel(E_LABEL, fontsize=8)
        _log_ticks(ax, xticks=sorted(used_ns) if used_ns else None, legend=False)
        if ax.get_legend_handles_labels()[0]:  # below the axes, clear of the data
            ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    key.axis("off")
    note = ("Fitted order p: E ~ n^-p, least squares\nover the grids drawn as filled points.")
    if any_dropped:
        note += (f"\nErrors below {floor:g} are round-off (a\ntracker exact on that case): drawn hollow,"
                 "\nleft out of the fit.")
    key.text(0.0, 1.0, note, transform=key.transAxes, fontsize=8, va="top")
    fig.suptitle("convergence: E at each case's last output against the grid", fontsize=10)
    return fig


def convergence_figure(summary, path):
    """:func:`draw_convergence`, saved to ``path``."""
    return _save(draw_convergence(summary), path)


# ---------------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------------

def final_error(summary, tracker, case, n, variable="l1_error"):
    """``variable`` (``l1_error`` or ``l1_error_abs``) at the case's last output; NaN if not run or failed."""
    if n not in [int(v) for v in summary.n.values] or tracker not in summary.tracker.values:
        return float("nan")
    s = _sel(summary, tracker=tracker, case=case, n=n)
    if int(s.status) != 0:
        return float("nan")
    return float(s[variable].values[last_output(summary.time.sel(case=case).values)])


def error_rows(summary):
    """One row per (case, tracker, n, output time): the long table behind errors.csv."""
    from trackbench.flows.published import published

    rows = []
    for case in map(str, summary.case.values):
        times = summary.time.sel(case=case).values
        for tr in map(str, summary.tracker.values):
            for n in (int(v) for v in summary.n.values):
                s = _sel(summary, tracker=tr, case=case, n=n)
                pub = published(case, n, tr)
                for k, t in enumerate(times):
                    if not np.isfinite(t):
                        continue
                    last = k == last_output(times)
                    rows.append({
                        "case": case, "tracker": tr, "n": n, "time": float(t),
                        "status": STATUS_WORDS[int(s.status)],
                        "l1_error": float(s.l1_error.values[k]), "l1_error_abs": float(s.l1_error_abs.values[k]),
                        "volume_error": float(s.volume_error.values[k]),
                        "runtime_s": float(s.runtime_s), "steps": float(s.steps),
                        "published": float(pub[0].value) if (last and pub) else float("nan"),
                        "published_definition": pub[0].definition if (last and pub) else "",
                        "published_source": (f"{pub[0].method}; {pub[0].source}, {pub[0].table}"
                                             if (last and pub) else ""),
                    })
    return rows


def published_block(summary) -> list:
    """Markdown lines: every published value beside ours on its own definition (:mod:`flows.published`)."""
    from trackbench.flows.published import DEFINITIONS, published, published_cases

    trackers = [str(t) for t in summary.tracker.values]
    cases = set(map(str, summary.case.values))
    out = ["## Published values beside ours", "",
           "Every published value is compared with ours on its own definition: normalised, "
           f"{DEFINITIONS['normalised']}; absolute, {DEFINITIONS['absolute']}. Ours are at default settings, at "
           "the published resolution, from the sweep these tables were generated from. "
           "The table of published values is `flows/published.py`. No published FLAIR figure was found.", ""]
    for case in published_cases():
        if case not in cases:
            continue
        rows = published(case)
        for n in sorted({r.n for r in rows}):
            here = published(case, n)
            definition = here[0].definition
            variable = here[0].variable
            out.append(f"### {case}, n = {n} ({definition}; {here[0].source}, {here[0].table})")
            out.append("")
            out += [f"| tracker | ours ({definition}) | published counterpart | published ({definition}) | "
                    "ours / published |", "|---|---|---|---|---|"]
            for tr in trackers:
                ours = final_error(summary, tr, case, n, variable)
                match = [r for r in here if r.tracker == tr]
                cell = _fmt(ours) or ("not in this sweep" if n not in [int(v) for v in summary.n.values]
                                      else _status_word(_sel(summary, tracker=tr, case=case, n=n)))
                if match:
                    r = match[0]
                    ratio = ours / r.value if np.isfinite(ours) else np.nan
                    out.append(f"| {tr} | {cell} | {r.method} | {r.value:.3e} | "
                               f"{f'{ratio:.2f}' if np.isfinite(ratio) else ''} |")
                else:
                    out.append(f"| {tr} | {cell} | none | | |")
            others = [r for r in here if r.tracker is None]
            if others:
                out.append("")
                out.append("Other published methods at this resolution: " + "; ".join(
                    f"{r.method} {r.value:.3e}" + (f" ({r.note})" if r.note else "") for r in others) + ".")
            out.append("")
    return out


def _status_word(sel):
    return {**STATUS_WORDS, 0: "n/a"}[int(sel.status)]


def _fmt(v):
    return "" if not np.isfinite(v) else f"{v:.3e}"


def errors_tables(summary, md_path, csv_path):
    """errors.md (readable tables) and errors.csv (the long table)."""
    rows = error_rows(summary)
    write_csv([{k: (f"{v:.6e}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows], csv_path,
              fieldnames=list(rows[0]) if rows else [], lineterminator="\n")

    trackers = [str(t) for t in summary.tracker.values]
    ns = [int(v) for v in summary.n.values]
    out = ["# Shape errors", "",
           "Rudman's normalised L1 error, E = sum |C - C_exact| / sum C_exact(t = 0), at each case's last output "
           "(the t = 0 value is each tracker's initialisation error and is in errors.csv). "
           f"Generated by `trackbench figures` from a sweep at n = {', '.join(map(str, ns))} "
           f"(commit {summary.attrs.get('git_commit', '?')}).", ""]
    out += published_block(summary)
    block = out[out.index("## Published values beside ours"):]
    out += ["## All cases", ""]
    for case in map(str, summary.case.values):
        times = summary.time.sel(case=case).values
        tlast = float(times[np.isfinite(times)].max())
        out.append(f"### {case}, t = {tlast:g}")
        out.append("")
        # Merged sweeps: show the resolutions this case was run at (by any tracker).
        ran = [n for n in ns if any(int(_sel(summary, tracker=tr, case=case, n=n).status) != 2 for tr in trackers)]
        cns = ran or ns
        out += ["| tracker | " + " | ".join(f"n = {n}" for n in cns) + " | order | max abs volume error |",
                "|" + "---|" * (3 + len(cns))]
        for tr in trackers:
            s = _sel(summary, tracker=tr, case=case)
            vals = s.sel(n=cns).l1_error_final.values
            p = fitted_order(cns, vals, ROUND_OFF) if len(cns) > 1 else np.nan
            vol = np.nanmax(np.abs(s.volume_error.values)) if np.isfinite(s.volume_error.values).any() else np.nan
            cells = [_fmt(v) if int(_sel(summary, tracker=tr, case=case, n=n).status) == 0
                     else _status_word(_sel(summary, tracker=tr, case=case, n=n)) for n, v in zip(cns, vals)]
            out.append(f"| {tr} | " + " | ".join(cells) + f" | {p:.2f} | {_fmt(vol)} |" if np.isfinite(p)
                       else f"| {tr} | " + " | ".join(cells) + f" | | {_fmt(vol)} |")
        out.append("")
    failed = summary.attrs.get("failed_configurations", "")
    if failed:
        out += ["## Failed configurations", "", failed.replace("; ", "\n\n"), ""]
    write_text("\n".join(out), md_path)
    return md_path, csv_path, "\n".join(["#" + line if line.startswith("#") else line for line in block])


README_BEGIN = "<!-- trackbench:errors:begin (written by trackbench figures --readme; do not edit) -->"
README_END = "<!-- trackbench:errors:end -->"


def _block_rows(block) -> dict:
    """``{"case, n = N": {tracker, ...}}`` of the README block's tables: the trackers with a value of ours."""
    out, case = {}, None
    for line in block.splitlines():
        # headings read "#### CASE, n = N (definition; source)"; one table per case and published grid
        m = re.match(r"#+ ([\w.-]+, n = \d+) \(", line)
        if m:
            case = m.group(1)
            out[case] = set()
        elif case and line.startswith("| ") and not line.startswith("| tracker") and "not in this sweep" not in line:
            out[case].add(line.split("|")[1].strip())
    return out


def update_readme(path, block, force=False):
    """Replace the text between the README markers with ``block`` (the published-values tables).

    Refuses (unless ``force``) a block that would lose a case's table or a
    tracker's row the README holds: a smaller sweep must not delete results
    it does not have.
    """
    text = open(path).read()
    if README_BEGIN not in text or README_END not in text:
        raise ValueError(f"{path} has no '{README_BEGIN}' ... '{README_END}' block to update")
    head, rest = text.split(README_BEGIN, 1)
    old, tail = rest.split(README_END, 1)
    if not force:
        before, after = _block_rows(old), _block_rows(block)
        lost = [f"{case} (the whole table)" if case not in after else f"{case}: {', '.join(sorted(rows - after[case]))}"
                for case, rows in before.items() if case not in after or rows - after[case]]
        if lost:
            raise ValueError(f"{path}: this sweep would delete README rows it does not hold: {'; '.join(lost)}; "
                             "run figures on a sweep with them, or pass --force to drop them")
    write_text(head + README_BEGIN + "\n" + block.strip() + "\n" + README_END + tail, path)
    return path


def make_figures(from_dirs, out_dir, n=None, only=None, log=None, readme=None, force=False) -> list:
    """Every figure and table of the module docstring, from a sweep folder; returns the paths written."""
    summary = load_sweeps(from_dirs)
    os.makedirs(out_dir, exist_ok=True)
    log = log or (lambda m: None)
    written = []
    cases = set(map(str, summary.case.values))
    want = set(only) if only else None

    def go(key, fn, *a):
        if want is None or key in want:
            p = fn(*a)
            written.append(p)
            log(f"wrote {p}")

    from .run import case_dims, find_case

    solid = sorted(c for c in cases if case_dims(find_case(c)) == 3)
    if solid:
        log(f"figures: 3D cases {', '.join(solid)}: in the error tables, the Pareto and convergence plots; "
            "the paper's figures 1-6 are 2D drawings and skip them (their shapes: benchmarks/vof3d.py --only shape)")
    for num, (case, stem) in SETUP_FIGURES.items():
        go(f"fig{num}", setup_figure, case, os.path.join(out_dir, stem + ".png"))
    for num, (case, stem) in PAPER_FIGURES.items():
        if case in cases:
            go(f"fig{num}", tracking_figure, summary, case, os.path.join(out_dir, stem + ".png"), n)
    go("pareto", pareto_figure, summary, os.path.join(out_dir, "pareto.png"))
    go("convergence", convergence_figure, summary, os.path.join(out_dir, "convergence.png"))
    if want is None or "errors" in want:
        md, cs, block = errors_tables(summary, os.path.join(out_dir, "errors.md"), os.path.join(out_dir, "errors.csv"))
        written += [md, cs]
        log(f"wrote {md} and {cs}")
        if readme:
            written.append(update_readme(readme, block, force))
            log(f"updated the error tables in {readme}")
    return written


def cmd_figures(args):
    from trackbench.cli import UsageError

    for d in args.from_dir:
        if not os.path.isdir(d):
            raise UsageError(f"sweep folder not found: {d}")
    only = [s.strip() for s in args.only.split(",")] if args.only else None
    valid = {f"fig{k}" for k in range(1, 7)} | {"pareto", "convergence", "errors"}
    if only and not set(only) <= valid:
        raise UsageError(f"--only takes {', '.join(sorted(valid))}; got {args.only!r}")
    try:
        if args.readme and not os.path.isfile(args.readme):
            raise ValueError(f"--readme file not found: {args.readme}")
        if args.readme:
            from trackbench.io import check_output

            check_output(args.readme)  # before drawing anything
        paths = make_figures(args.from_dir, args.out, n=args.n, only=only, log=print, readme=args.readme,
                             force=args.force)
    except ValueError as exc:
        raise UsageError(exc.args[0]) from None
    print(f"figures: {len(paths)} files in {args.out}")
    return 0


def add_cli(subparsers):
    from trackbench.cli import positive_int

    p = subparsers.add_parser("figures", help="the paper's figures, Pareto and convergence plots, error tables",
                              description="Figures and error tables from a sweep folder (see compare/figures.py).")
    p.add_argument("--from", dest="from_dir", required=True, action="append",
                   help="sweep folder (with summary.nc); repeat to merge sweeps (e.g. one more resolution)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--n", type=positive_int,
                   help="resolution of Figs. 2, 4, 6 (default: 100 if swept, else the largest)")
    p.add_argument("--only", help="comma list of fig1..fig6, pareto, convergence, errors")
    p.add_argument("--readme", help="also write the published-values tables into this file, between the "
                   "trackbench:errors markers (e.g. README.md)")
    p.add_argument("--force", action="store_true", help="with --readme: replace the block even if this sweep lacks "
                   "cases or trackers the README's tables hold")
    p.set_defaults(func=cmd_figures)
