"""Figures of SPH runs (matplotlib Agg, imported lazily; no global backend is changed).

* :func:`fig7` - particles and free-surface particles at the paper's Fig. 7 instants
  (t = 21, 22, 24, 26, 29, 33 ms).
* :func:`spread` - base radius and height against time for one or more runs.

Each is drawn by a ``draw_*`` function that returns the matplotlib Figure (the tests read its
labels, legends and line styles) and saved by the function without the prefix.
"""
import numpy as np

from ..io import write_png

FIG7_TIMES = (0.021, 0.022, 0.024, 0.026, 0.029, 0.033)


def _figure(w, h, dpi):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _outline(x, y, mask, order="x"):
    """The surface particles joined into a closed curve by angle about their centroid, or None.

    Only an angle-ordered outline is a curve around the body: the paper's x order joins the
    upper and lower surface particles of each strip in turn, a zig-zag that is no outline.
    """
    from .surface import order_points
    idx = np.nonzero(mask)[0]
    if idx.size < 3 or order != "angle":
        return None
    o, closed = order_points(x[idx], y[idx], order, 1.0)
    xs, ys = x[idx][o], y[idx][o]
    if closed:
        xs, ys = np.append(xs, xs[0]), np.append(ys, ys[0])
    return xs, ys


def draw_fig7(ds, times=FIG7_TIMES, title=None, second=None, second_label="Marrone et al. 2010"):
    """Particles (grey), surface particles of the run's detection (red dots) at ``times``.

    ``second``: optional dataset of surface flags of another detection method on the same run
    (same particles), drawn as blue rings. The x range covers every particle of every frame
    drawn spans the wall; particles past its end are marked at the edge and counted, so none
    is lost from view. The aspect is 1:1.
    """
    from matplotlib.lines import Line2D

    frames = [int(np.argmin(np.abs(ds.time.values - t))) for t in times]
    wall_x = ds["wall_x"].values * 1e3
    half = float(np.ceil(np.nanmax(np.abs(wall_x))))  # the wall's extent
    ytop = max(9.0, float(np.ceil(np.nanmax([ds["y"].values[k].max() for k in frames]) * 1e3 + 1.0)))
    panel_h = 6.4 * (ytop + 1.0) / (2.0 * half)  # inches, at 1:1 aspect over a 6.4-inch wide axes
    fig = _figure(7.5, len(times) * (panel_h + 0.25) + 1.1, 150)
    axes = np.atleast_1d(fig.subplots(len(times), 1, sharex=True))
    method = ds.attrs.get("surface_method", "column")
    first_label = "the paper's column method" if method == "column" else str(method)
    drew_outline = False
    beyond = 0
    for ax, k in zip(axes, frames):
        x = ds["x"].values[k] * 1e3
        y = ds["y"].values[k] * 1e3
        s = ds["is_surface"].values[k].astype(bool)
        ax.plot(wall_x, ds["wall_y"].values * 1e3, "k-", lw=1.5)
        ax.scatter(x, y, s=1.5, c="0.45", lw=0)
        ax.scatter(x[s], y[s], s=4, c="r", lw=0)
        out = _outline(x, y, s, ds.attrs.get("surface_order", "x"))
        if out is not None:
            ax.plot(out[0], out[1], "r-", lw=0.6)
            drew_outline = True
        if second is not None:
            s2 = second["is_surface"].values[k].astype(bool)
            ax.scatter(x[s2], y[s2], s=9, facecolors="none", edgecolors="b", lw=0.4)
        far = np.abs(x) > half  # particles past the wall's end: marked at the edge, not lost from view
        beyond = max(beyond, int(far.sum()))
        for side in (-1, 1):
            on = far & (np.sign(x) == side)
            if on.any():
                ax.plot(np.full(int(on.sum()), side * half), np.clip(y[on], -1, ytop), ls="none",
                        marker=">" if side > 0 else "<", ms=4, color="m", clip_on=False)
                ax.text(0.5 + side * 0.49, 0.8, f"{int(on.sum())} beyond", transform=ax.transAxes, fontsize=6,
                        ha="right" if side > 0 else "left", color="m")
        ax.set_ylim(-1, ytop)
        ax.set_xlim(-half, half)
        ax.set_aspect("equal")
        ax.text(0.12, 0.8, f"t = {ds.time.values[k] * 1e3:.0f} ms", transform=ax.transAxes, fontsize=8)
        ax.set_ylabel("y [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("x [mm]", fontsize=9)
    handles = [Line2D([], [], color="0.45", marker=".", ls="none", label="fluid particles"),
               Line2D([], [], color="r", marker=".", ls="-" if drew_outline else "none",
                      label=f"surface particles, {first_label}" + (" (joined by angle)" if drew_outline else "")),
               Line2D([], [], color="k", lw=1.5, label="wall")]
    if second is not None:
        handles.insert(2, Line2D([], [], color="b", marker="o", mfc="none", ls="none", ms=4,
                                 label=f"surface particles, {second_label}"))
    if beyond:
        handles.append(Line2D([], [], color="m", marker=">", ls="none", ms=4,
                              label=f"particles past the wall's end (|x| > {half:g} mm), drawn at the edge"))
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=7, frameon=False)
    fig.suptitle(title or f"{ds.attrs.get('scene', '')}: particles and free-surface particles", fontsize=9)
    return fig


def fig7(ds, path, times=FIG7_TIMES, title=None, second=None, second_label="Marrone et al. 2010"):
    """:func:`draw_fig7`, saved to ``path`` (PNG, 150 dpi, written atomically)."""
    return write_png(draw_fig7(ds, times, title, second, second_label), path)


def draw_spread(runs, title="Base radius and height against time", mark=(0.024, 0.033), reference=None):
    """``runs``: dict label -> dataset. Two panels: base radius, height, against time.

    ``reference`` (default: the first run) is drawn last, black and thicker, so that a run
    that coincides with it cannot hide it; such a run's label says so.
    """
    from matplotlib.lines import Line2D

    reference = next(iter(runs)) if reference is None else reference
    fig = _figure(7.5, 7.2, 130)
    a1, a2 = fig.subplots(2, 1, sharex=True)
    ref = runs.get(reference)
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
               "#bcbd22", "#17becf"]
    # more runs than colours: the second ten dash-dotted
    styles = iter([(c, ls) for ls in ("-", "-.", ":") for c in palette])
    handles = []
    for label, ds in runs.items():
        if label == reference:
            continue
        t = ds.time.values * 1e3
        col, ls = next(styles)
        same = ref is not None and _coincides(ds, ref)
        a1.plot(t, ds["base_radius"].values * 1e3, lw=1.0, color=col, ls=ls)
        a2.plot(t, ds["height"].values * 1e3, lw=1.0, color=col, ls=ls)
        handles.append(Line2D([], [], color=col, lw=1.0, ls=ls,
                              label=label + (" (coincides with the reference)" if same else "")))
    if ref is not None:
        t = ref.time.values * 1e3
        for a, v in ((a1, "base_radius"), (a2, "height")):
            a.plot(t, ref[v].values * 1e3, color="k", lw=2.0, ls=(0, (4, 2)), zorder=5)
        handles.insert(0, Line2D([], [], color="k", lw=2.0, ls=(0, (4, 2)), label=f"{reference} (reference)"))
    for m in mark:
        for a in (a1, a2):
            a.axvline(m * 1e3, color="k", lw=0.6, ls=":")
    if mark:
        handles.append(Line2D([], [], color="k", lw=0.6, ls=":",
                              label="the paper's maximum spread (24 ms) and end of rebound (33 ms)"))
    a1.set_ylabel("base radius [mm]")
    a2.set_ylabel("height [mm]")
    a2.set_xlabel("t [ms]")
    a1.set_xlim(18, None)
    a2.set_ylim(0, 12)
    a1.set_title(title, fontsize=9)
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=6.5, frameon=False)
    return fig


def _coincides(a, b, tol=0.02):
    """True when two runs' base radius and height agree within ``tol`` of the reference's range."""
    if a.time.size != b.time.size or not np.allclose(a.time.values, b.time.values):
        return False
    return not any(np.nanmax(np.abs(a[v].values - b[v].values)) > tol * max(np.nanmax(np.abs(b[v].values)), 1e-12)
                   for v in ("base_radius", "height"))


def spread(runs, path, title="Base radius and height against time", mark=(0.024, 0.033), reference=None):
    """:func:`draw_spread`, saved to ``path`` (PNG, 130 dpi, written atomically)."""
    return write_png(draw_spread(runs, title, mark, reference), path)
