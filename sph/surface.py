"""Free-surface particle search, spline curvature and surface tension.

Detection (pluggable, ``detect_surface(method=...)``):

* ``'column'`` - the paper's method (Li et al. 2011, sec. 1.3): first the Koshizuka density test
  (Koshizuka, Nobe & Oka 1998, Int. J. Numer. Meth. Fluids 26:751) keeps as candidates the
  particles whose *summation* density sum_j m_j W_ij is below beta rho0 (beta = 0.99); then the
  domain is cut into x strips of one particle spacing, each strip is sorted by y, a jump
  dy > 1.5 dx marks both particles of the jump, and a strip without a jump marks its top particle.
* ``'marrone'`` - a general method for closed surfaces: Marrone et al. 2010 (J. Sci. Comput. 48:
  3, sec. 2.2-2.3): lambda_i, the smallest eigenvalue of L_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij,
  is <= 0.2 on the surface, > 0.75 inside; particles in between are tested by the "umbrella" scan
  region around the normal n_i = -L_i^{-1} sum_j V_j grad_i W_ij.

Curvature (paper sec. 1.3): the surface particles are ordered (by x as printed, or by angle
about their centroid), a parametric cubic spline is fitted with ``scipy.interpolate.splprep``, and
kappa = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2), signed positive where the fluid is convex.  Its
magnitude is capped at ``kappa_clip / dx`` (our addition: a curvature above 1/dx is unresolved).

Surface tension:

* ``'paper'`` - Young-Laplace pressure (paper eq. 6): p = p0 + sigma kappa on each surface particle
  and, with ``support=True`` (as in the paper), on every particle inside the kernel support (2h)
  of a surface particle (it takes the kappa of the nearest one).  ``st_pressure='set'`` reads eq. 6
  as a boundary condition instead: the surface particles' pressure is replaced by p0 + sigma
  kappa (the particles in the support still get the increment added).
* ``'csf'`` - beyond the paper: continuum surface force (Brackbill, Kothe & Zemach 1992,
  J. Comput. Phys. 100:335; Morris 2000, Int. J. Numer. Meth. Fluids 33:333) with the interface
  delta integrated onto the surface particles: a_i = sigma kappa_i ds_i n_i / m_i, kappa and the
  arc length ds_i from the same spline (see :func:`surface_force`).
"""
import math

import numpy as np
from numba import njit

from .kernels import cubic_spline
from .pairs import pairs_within

#: Koshizuka et al. 1998's density ratio below which a particle is a surface candidate
KOSHIZUKA_BETA = 0.99
#: the column method's discontinuity: a gap of more than this many dx in a strip (Li et al. 2011 sec. 1.3)
COLUMN_JUMP = 1.5


# ----------------------------------------------------------------------------- detection
def column_method(x, y, rho_sum, rho0, dx, beta=KOSHIZUKA_BETA, jump=COLUMN_JUMP):
    """The paper's search: Koshizuka density filter, then x-strip columns (boolean mask)."""
    mask = np.zeros(x.shape[0], bool)
    cand = np.nonzero(rho_sum < beta * rho0)[0]
    if cand.size == 0:
        return mask
    xc = x[cand]
    yc = y[cand]
    # strips of width dx centred on the leftmost candidate (robust for lattice positions)
    strip = np.floor((xc - xc.min()) / dx + 0.5).astype(np.int64)
    o = np.lexsort((yc, strip))
    s = strip[o]
    ys = yc[o]
    same = s[1:] == s[:-1]
    jmp = same & (np.diff(ys) > jump * dx)
    mask[cand[o[1:][jmp]]] = True
    mask[cand[o[:-1][jmp]]] = True
    last = np.append(~same, True)          # last element of each strip = its top particle
    has_jump = np.zeros(s.max() + 1, bool)
    has_jump[s[1:][jmp]] = True
    top = last & ~has_jump[s]
    mask[cand[o[top]]] = True
    return mask


def koshizuka_only(rho_sum, rho0, beta=KOSHIZUKA_BETA):
    """Koshizuka density test alone (rho_sum < beta rho0)."""
    return rho_sum < beta * rho0


@njit(cache=True)
def _marrone(x, y, vol, nf, h, pi, pj, lam_lo, lam_hi):
    n = x.shape[0]
    l11 = np.zeros(n)
    l12 = np.zeros(n)
    l21 = np.zeros(n)
    l22 = np.zeros(n)
    gx = np.zeros(n)
    gy = np.zeros(n)
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        dx = x[i] - x[j]
        dy = y[i] - y[j]
        r = math.sqrt(dx * dx + dy * dy)
        if r == 0.0:
            continue
        dw = cubic_spline(r, h)[1]
        wx = dw * dx / r     # grad_i W_ij; grad_j W_ji = -grad_i W_ij, x_i - x_j = -(x_j - x_i)
        wy = dw * dy / r
        # L_i += V_j (x_j - x_i) (x) grad_i W_ij ; L_j += V_i (x_i - x_j) (x) grad_j W_ji
        l11[i] += vol[j] * (-dx) * wx
        l12[i] += vol[j] * (-dx) * wy
        l21[i] += vol[j] * (-dy) * wx
        l22[i] += vol[j] * (-dy) * wy
        l11[j] += vol[i] * (-dx) * wx
        l12[j] += vol[i] * (-dx) * wy
        l21[j] += vol[i] * (-dy) * wx
        l22[j] += vol[i] * (-dy) * wy
        gx[i] += vol[j] * wx
        gy[i] += vol[j] * wy
        gx[j] -= vol[i] * wx
        gy[j] -= vol[i] * wy
    lam = np.empty(nf)
    nx = np.zeros(nf)
    ny = np.zeros(nf)
    for i in range(nf):
        a = l11[i]
        b = 0.5 * (l12[i] + l21[i])
        d = l22[i]
        tr = 0.5 * (a + d)
        disc = math.sqrt(max(0.25 * (a - d) ** 2 + b * b, 0.0))
        lam[i] = tr - disc
        det = l11[i] * l22[i] - l12[i] * l21[i]
        if abs(det) > 1e-12:
            # n = -L^{-1} grad c   (Marrone et al. 2010 eq. 8)
            ix = (l22[i] * gx[i] - l12[i] * gy[i]) / det
            iy = (-l21[i] * gx[i] + l11[i] * gy[i]) / det
        else:
            ix = gx[i]
            iy = gy[i]
        nn = math.sqrt(ix * ix + iy * iy)
        if nn > 0.0:
            nx[i] = -ix / nn
            ny[i] = -iy / nn
    surf = np.zeros(nf, np.bool_)
    blocked = np.zeros(nf, np.bool_)
    s2 = math.sqrt(2.0)
    for k in range(pi.shape[0]):
        for t in range(2):
            i, j = (pi[k], pj[k]) if t == 0 else (pj[k], pi[k])
            if i >= nf or blocked[i]:
                continue
            if lam[i] > lam_hi or lam[i] <= lam_lo:
                continue
            # umbrella-shaped scan region (Marrone et al. 2010, sec. 2.3)
            rx = x[j] - x[i]
            ry = y[j] - y[i]
            rr = math.sqrt(rx * rx + ry * ry)
            tx = x[i] + h * nx[i]
            ty = y[i] + h * ny[i]
            jtx = x[j] - tx
            jty = y[j] - ty
            if rr >= s2 * h:
                if math.sqrt(jtx * jtx + jty * jty) < h:
                    blocked[i] = True
            else:
                # tau = n rotated by 90 degrees
                # |n . x_jT| + |tau . x_ji| < h  (a square of half-diagonal h centred on T)
                if abs(nx[i] * jtx + ny[i] * jty) + abs(-ny[i] * rx + nx[i] * ry) < h:
                    blocked[i] = True
    for i in range(nf):
        surf[i] = lam[i] <= lam_lo or (lam[i] <= lam_hi and not blocked[i])
    return surf, lam, nx, ny


def marrone_method(x, y, vol, nf, h, lam_lo=0.2, lam_hi=0.75):
    """Marrone et al. 2010 detection on fluid (first ``nf``) plus image particles.

    Returns (mask over the nf fluid particles, lambda, normal x, normal y).
    """
    pi, pj = pairs_within(x, y, 2.0 * h)
    return _marrone(x, y, vol, nf, h, pi, pj, lam_lo, lam_hi)


# ----------------------------------------------------------------------------- curvature
def order_points(x, y, how, dx):
    """Order surface points into a curve; returns (index order, closed?).

    ``how='x'``: left to right as printed in the paper (open curve).  ``how='angle'``: by angle
    about the centroid; the curve is closed unless its largest gap exceeds 3 dx, where it is cut.
    """
    if how == "x":
        return np.argsort(x, kind="stable"), False
    cx, cy = x.mean(), y.mean()
    o = np.argsort(np.arctan2(y - cy, x - cx), kind="stable")
    xo, yo = x[o], y[o]
    gap = np.hypot(np.roll(xo, -1) - xo, np.roll(yo, -1) - yo)
    k = int(np.argmax(gap))
    if gap[k] > 3.0 * dx:
        return np.roll(o, -(k + 1)), False
    return o, True


def spline_curvature(xs, ys, closed, smoothing=0.0, dx=1.0):
    """Signed curvature (left-normal convention) and arc length at ordered points.

    Fits ``scipy.interpolate.splprep`` (cubic, chord-length parameter; periodic if closed).
    ``smoothing`` sets s = n (smoothing dx)^2.  Returns (k_signed, tx, ty, ds, length), with
    (tx, ty) the unit tangent and ds the arc length attributed to each point.
    """
    from scipy.interpolate import splprep, splev
    out = np.zeros((4, xs.size))  # k_signed, tx, ty, ds: zero where the points make no curve
    if xs.size < 5:
        return (*out, 0.0)
    seg = np.hypot(np.diff(xs), np.diff(ys))
    keep = np.concatenate([[True], seg > 1e-9 * dx])
    xs, ys = xs[keep], ys[keep]
    if closed:
        xs = np.append(xs, xs[0])
        ys = np.append(ys, ys[0])
    seg = np.hypot(np.diff(xs), np.diff(ys))
    if xs.size < 5 or np.any(seg <= 0):
        return (*out, 0.0)
    t = np.concatenate([[0.0], np.cumsum(seg)])
    t /= t[-1]
    s = smoothing**2 * dx * dx * xs.size if smoothing > 0 else 0.0
    import warnings
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tck, _ = splprep([xs, ys], u=t, s=s, k=3, per=1 if closed else 0, quiet=2)
    except Exception:  # degenerate point sets
        return (*out, 0.0)
    d1 = np.array(splev(t, tck, der=1))
    d2 = np.array(splev(t, tck, der=2))
    sp = np.hypot(d1[0], d1[1])
    sp = np.where(sp > 0, sp, 1.0)
    k = (d1[0] * d2[1] - d1[1] * d2[0]) / sp**3
    tx, ty = d1[0] / sp, d1[1] / sp
    # arc length per point: half of the adjacent segments
    dsp = np.zeros(t.size)
    dsp[:-1] += 0.5 * seg
    dsp[1:] += 0.5 * seg
    length = float(seg.sum())
    if closed:
        k, tx, ty = k[:-1], tx[:-1], ty[:-1]
        dsp = dsp[:-1]
        dsp[0] += 0.5 * seg[-1]
    out[:, keep] = k, tx, ty, dsp
    return (*out, length)


def surface_curvature(x, y, mask, gradc_x, gradc_y, dx, order="x", smoothing=0.0,
                      kappa_clip=1.0, full=False):
    """Curvature kappa (positive where the fluid is convex) at the surface particles.

    Returns (indices of surface particles, kappa, perimeter length); with ``full=True`` also
    (n_in_x, n_in_y, ds): the inward unit normal and the arc length of each surface particle.
    The sign is fixed by the colour gradient (which points into the fluid).
    |kappa| <= kappa_clip / dx.
    """
    idx = np.nonzero(mask)[0]
    if idx.size < 5:
        z = np.zeros(idx.size)
        return (idx, z, 0.0, z, z, z) if full else (idx, z, 0.0)
    o, closed = order_points(x[idx], y[idx], order, dx)
    idx = idx[o]
    ks, tx, ty, ds, length = spline_curvature(x[idx], y[idx], closed, smoothing, dx)
    # left normal (-ty, tx); curvature vector = ks * left normal; convex <=> it points into fluid
    side = -ty * gradc_x[idx] + tx * gradc_y[idx]
    sgn = np.where(side >= 0, 1.0, -1.0)
    kappa = ks * sgn
    if kappa_clip is not None and kappa_clip > 0:
        kappa = np.clip(kappa, -kappa_clip / dx, kappa_clip / dx)
    if full:
        return idx, kappa, length, -ty * sgn, tx * sgn, ds
    return idx, kappa, length


def surface_force(nf, idx, kappa, nx_in, ny_in, ds, sigma, m):
    """Beyond the paper: CSF force with the interface delta integrated onto the surface particles.

    Brackbill et al. 1992 write the surface force as a volume force sigma kappa n delta_s; its
    integral across the interface is sigma kappa n per unit length.  Here each detected surface
    particle carries the force of its arc length ds_i: a_i = sigma kappa_i ds_i n_in,i / m_i.
    (Spreading delta_s over the SPH colour gradient instead, as in Morris 2000 eq. 15, gives only
    about half the force on a free surface, because the colour is about 0.5, not 0, at the last
    particle layer.)  Returns (ax, ay) over the nf fluid particles.
    """
    ax = np.zeros(nf)
    ay = np.zeros(nf)
    if idx.size:
        f = sigma * kappa * ds / m[idx]
        ax[idx] = f * nx_in
        ay[idx] = f * ny_in
    return ax, ay


def spread_to_support(x, y, idx, kappa, reach, support=True):
    """Per-particle kappa: of the nearest surface particle within ``reach`` (paper sec. 1.3).

    With ``support=False`` only the surface particles themselves get a value.
    """
    out = np.zeros(x.shape[0])
    if idx.size == 0:
        return out
    if not support:
        out[idx] = kappa
        return out
    from scipy.spatial import cKDTree
    tree = cKDTree(np.column_stack([x[idx], y[idx]]))
    d, k = tree.query(np.column_stack([x, y]), distance_upper_bound=reach)
    ok = np.isfinite(d)
    out[ok] = kappa[k[ok]]
    return out


# ----------------------------------------------------------------------------- interface length
@njit(cache=True)
def _colour_grid(x, y, vol, h, x0, y0, step, nx, ny):
    """Colour function c(x) = sum_j V_j W(x - x_j) sampled on an nx x ny grid (row = y)."""
    c = np.zeros((ny, nx))
    reach = 2.0 * h
    for j in range(x.shape[0]):
        i0 = max(int((x[j] - reach - x0) / step), 0)
        i1 = min(int((x[j] + reach - x0) / step) + 1, nx - 1)
        k0 = max(int((y[j] - reach - y0) / step), 0)
        k1 = min(int((y[j] + reach - y0) / step) + 1, ny - 1)
        for k in range(k0, k1 + 1):
            gy = y0 + k * step
            for i in range(i0, i1 + 1):
                gx = x0 + i * step
                c[k, i] += vol[j] * cubic_spline(math.sqrt((gx - x[j]) ** 2 + (gy - y[j]) ** 2), h)[0]
    return c


def free_surface_length(x, y, vol, h, wall_y=None, level=0.5):
    """Length of the liquid-gas interface: the ``level`` iso-line of the SPH colour function.

    An independent measure of sigma L for the energy budget, insensitive to the ordering and
    noise of the detected surface particles (which the spline through them is not: on a thin,
    torn film its length grows several-fold).  The colour is sampled on a grid of spacing h/4
    and contoured (marching squares, ``contourpy``).  With ``wall_y`` the segments lying within
    h/2 of the wall (the wetted base, a liquid-solid interface) are left out.
    """
    import contourpy
    x, y, vol = (np.asarray(a, float) for a in (x, y, vol))
    if x.size == 0:
        return 0.0
    step = 0.25 * h
    x0 = x.min() - 3.0 * h
    y0 = y.min() - 3.0 * h
    nx = int((x.max() + 3.0 * h - x0) / step) + 2
    ny = int((y.max() + 3.0 * h - y0) / step) + 2
    c = _colour_grid(x, y, vol, h, x0, y0, step, nx, ny)
    gen = contourpy.contour_generator(z=c, line_type="Separate")
    total = 0.0
    for line in gen.lines(level):
        px = x0 + line[:, 0] * step
        py = y0 + line[:, 1] * step
        seg = np.hypot(np.diff(px), np.diff(py))
        if wall_y is not None:
            mid = 0.5 * (py[1:] + py[:-1])
            seg = seg[mid > wall_y + 0.5 * h]
        total += float(seg.sum())
    return total
