"""Key figures of the verification scenes, written as dataset attributes.

* still-tank: ``pressure_error_max`` = max_i |<p_i> - rho0 g (H - <y_i>)| / (rho0 g H), with <.> the
  time average over the last quarter of the outputs (after settling).
* dam-break: ``front_error_max`` = max |Z(T) - Z_KO(T)| / Z_KO(T) over the Koshizuka & Oka 1996
  points with 0 < T <= 2.5 (Z = x_front / L, T = t sqrt(2 g / L)); ``front_error_mm_max`` against
  Martin & Moyce 1952 likewise.
* still-tank and dam-break: ``pressure_noise_rms`` = time mean over the last half of the outputs
  of :func:`pressure_noise` / (rho0 g H) (H = 2L for the dam break): particle-scale pressure
  (density) noise, the quantity delta-SPH is meant to reduce.
* sessile-drop: ``contact_angle_deg`` from the cap's height and base (:func:`sessile_shape`).
* laplace-drop: ``pressure_jump_pa`` = <p> over particles within R/2 of the drop centre, time
  averaged over the last quarter; ``pressure_jump_exact_pa`` = sigma / R.
"""
import numpy as np

from .kernels import cubic_spline_np
from .pairs import pairs_within
from .scenes import KOSHIZUKA_OKA, MARTIN_MOYCE


def pressure_noise(x, y, p, vol, h):
    """Particle-scale pressure noise: rms over particles of p_i - <p>_i, with <p>_i the
    Shepard-normalised kernel average sum_j p_j W_ij V_j / sum_j W_ij V_j (j includes i).
    A smooth (e.g. hydrostatic) field gives nearly zero; checkerboard noise does not."""
    x, y, p, vol = (np.asarray(a, float) for a in (x, y, p, vol))
    pi, pj = pairs_within(x, y, 2.0 * h)
    w = cubic_spline_np(np.hypot(x[pi] - x[pj], y[pi] - y[pj]), h)[0]
    w0 = cubic_spline_np(0.0, h)[0]
    num = w0 * p * vol
    den = w0 * vol
    num += np.bincount(pi, w * p[pj] * vol[pj], x.size) + np.bincount(pj, w * p[pi] * vol[pi], x.size)
    den += np.bincount(pi, w * vol[pj], x.size) + np.bincount(pj, w * vol[pi], x.size)
    return float(np.sqrt(np.mean((p - num / den) ** 2)))


def _noise_attr(ds, p, scale, frac=0.5):
    sl = _tail(ds, frac)
    vol = ds["mass"].values[None, :] / ds["rho"].isel(time=sl).values
    x, y, pr = (ds[k].isel(time=sl).values for k in ("x", "y", "p"))
    vals = [pressure_noise(x[k], y[k], pr[k], vol[k], p.h) for k in range(x.shape[0])]
    return float(np.mean(vals) / scale)


def lowest_per_column(x, y, width, origin=0.0):
    """Indices of the lowest point of each column of ``width`` (columns floor((x - origin) / width)),
    in column order: the film's underside, for the gap and wall-contact measures."""
    col = np.floor((np.asarray(x) - origin) / width).astype(int)
    order = np.lexsort((y, col))
    return order[np.unique(col[order], return_index=True)[1]]


def sessile_shape(ds, dx, frac=0.25):
    """Shape of a drop resting on the wall y = 0, averaged over the last ``frac`` of the outputs.

    ``lowest_particle_dx``: the lowest particle's height / dx (0.5 for a wall layer at rest);
    ``lowest_layer_dx``: the median over dx-wide columns of each column's lowest particle / dx;
    ``contact_angle_deg``: for a circular cap of half-width b and height H_d,
    tan(theta / 2) = H_d / b, with b = half the x-span of the particles within dx of the wall
    + dx / 2 and H_d = the highest particle + dx / 2 (particles stand for cells of side dx),
    averaged over the frames where the drop touches the wall (NaN if it touches in none);
    ``touching_fraction``: the share of those frames."""
    sl = _tail(ds, frac)
    th, low, low_col = [], [], []
    frames = range(*sl.indices(ds.time.size))
    for k in frames:
        x, y = ds["x"].values[k], ds["y"].values[k]
        low.append(y.min() / dx)
        low_col.append(np.median(y[lowest_per_column(x, y, dx)]) / dx)
        near = y < dx
        if near.sum() >= 2:
            b = 0.5 * (x[near].max() - x[near].min()) + 0.5 * dx
            th.append(2.0 * np.degrees(np.arctan2(y.max() + 0.5 * dx, b)))
    return dict(contact_angle_deg=float(np.mean(th)) if th else float("nan"),
                touching_fraction=len(th) / max(1, len(frames)),
                lowest_particle_dx=float(np.mean(low)), lowest_layer_dx=float(np.mean(low_col)))


def _tail(ds, frac=0.25):
    n = ds.time.size
    return slice(max(0, n - max(1, int(round(frac * n)))), n)


def hydrostatic_error(ds, rho0, g, H, frac=0.25):
    """Per particle, (<p> - rho0 g (H - <y>)) / (rho0 g H) with <.> the time average over the last
    ``frac`` of the outputs (signed), and <y>; the still tank's ``pressure_error_*`` are its
    max of abs and rms."""
    sl = _tail(ds, frac)
    pm = ds["p"].isel(time=sl).mean("time").values
    ym = ds["y"].isel(time=sl).mean("time").values
    return (pm - rho0 * g * (H - ym)) / (rho0 * g * H), ym


def add_metrics(ds, scene):
    kind = scene.info.get("kind")
    p = scene.params
    if kind == "tank":
        H = scene.info["H"]
        err, _ = hydrostatic_error(ds, p.rho0, p.g, H)
        ds.attrs["pressure_error_max"] = float(np.max(np.abs(err)))
        ds.attrs["pressure_error_rms"] = float(np.sqrt(np.mean(err ** 2)))
        ds.attrs["pressure_noise_rms"] = _noise_attr(ds, p, p.rho0 * p.g * H)
    elif kind == "dam":
        L = scene.info["L"]
        T = ds.time.values * np.sqrt(2 * p.g / L)
        Z = ds["x"].max("particle").values / L
        ds["front"] = ("time", Z, dict(units="1", long_name="front position x/L"))
        ds["T"] = ("time", T, dict(units="1", long_name="t sqrt(2g/L)"))
        ds.attrs["pressure_noise_rms"] = _noise_attr(ds, p, p.rho0 * p.g * 2.0 * L)
        for name, ref in (("front_error_max", KOSHIZUKA_OKA), ("front_error_mm_max", MARTIN_MOYCE)):
            sel = (ref[:, 0] > 0) & (ref[:, 0] <= min(2.5, T[-1] + 1e-9))
            if sel.any():
                zs = np.interp(ref[sel, 0], T, Z)
                ds.attrs[name] = float(np.max(np.abs(zs - ref[sel, 1]) / ref[sel, 1]))
    elif kind == "sessile":
        ds.attrs.update(sessile_shape(ds, p.dx))
    elif kind == "laplace":
        sl = _tail(ds)
        R = scene.info["radius"]
        x, y, pr = (ds[k].isel(time=sl).values for k in ("x", "y", "p"))
        jump = np.mean([pr[k][np.hypot(x[k] - x[k].mean(), y[k] - y[k].mean()) < 0.5 * R].mean()
                        for k in range(x.shape[0])])
        ds.attrs["pressure_jump_pa"] = float(jump)
        ds.attrs["pressure_jump_exact_pa"] = float(p.sigma / R)
        ds.attrs["pressure_jump_rel_error"] = float(abs(jump - p.sigma / R) / (p.sigma / R))
    return ds
