"""Exact cell fractions of a sphere or a slotted sphere on a 3D grid.

The volume of a body inside a cell ``[x0, x1] x [y0, y1] x [z0, z1]`` is the
integral over z of the area of the body's slice inside the cell's square. A
slice of a ball is a disc of radius ``rho(z) = sqrt(r^2 - (z - cz)^2)``; a slice
of the slotted sphere is that disc minus the slot, whose cross-section does not
depend on z. The slice's area inside the square is therefore

    A(z) = |disc(rho) n square| - |disc(rho) n (square n slot)|,

each term the exact area of a disc and a convex polygon (a sum over the
polygon's edges of disc-triangle areas, segments and sectors in closed form).

``A`` is analytic in z except where the circle's crossing pattern with a polygon
changes: where ``rho(z)`` equals a vertex's distance from the slice centre or
an edge line's distance (tangency, where ``A`` behaves like ``(z - z*)^(3/2)``),
and at the poles. Those z are found in closed form and the integral is split
there; on each piece the substitution ``z = z_a + (z_b - z_a)(3 t^2 - 2 t^3)``
makes the half-integer powers at the ends analytic in t, and Gauss-Legendre in
t converges geometrically (``GAUSS_POINTS`` points per piece reach round-off:
see ``tests/test_flows3d.py``). Only the cells the surface can cross are
integrated: a cell whose centre is farther from the surface than its
half-diagonal is wholly inside (1) or outside (0), which the exact signed
distance tells.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fractions import index_range
from .shapes3d import Sphere, SlottedSphere

#: Gauss-Legendre points per smooth piece of the z integral.
GAUSS_POINTS = 24

_MAXV = 8      # vertices of a square clipped by three half-planes: at most 7
_MAXB = 96     # z break points of one cell: faces, poles, equator and 2 per distance (at most 44)


def _gauss(n):
    t, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (t + 1.0), 0.5 * w


@njit(cache=True, inline="always")
def _disc_triangle_area(ax, ay, bx, by, r):
    """Signed area of ``disc(0, r) n triangle(0, a, b)`` (positive for a CCW triangle).

    The edge a-b is cut where it crosses the circle; each piece contributes its
    triangle with the origin when inside and the sector it subtends when outside.
    """
    dx, dy = bx - ax, by - ay
    aa = dx * dx + dy * dy
    if aa == 0.0:
        return 0.0
    b = ax * dx + ay * dy
    c = ax * ax + ay * ay - r * r
    disc = b * b - aa * c
    t1, t2 = 1.0, 1.0
    if disc > 0.0:
        s = math.sqrt(disc)
        t1 = (-b - s) / aa
        t2 = (-b + s) / aa
        t1 = min(max(t1, 0.0), 1.0)
        t2 = min(max(t2, 0.0), 1.0)
    area = 0.0
    ta = 0.0
    for piece in range(3):
        tb = t1 if piece == 0 else (t2 if piece == 1 else 1.0)
        if tb > ta:
            px, py = ax + ta * dx, ay + ta * dy
            qx, qy = ax + tb * dx, ay + tb * dy
            cross = px * qy - py * qx
            tm = 0.5 * (ta + tb)
            mx, my = ax + tm * dx, ay + tm * dy
            if disc > 0.0 and mx * mx + my * my < r * r:
                area += 0.5 * cross
            else:
                area += 0.5 * r * r * math.atan2(cross, px * qx + py * qy)
            ta = tb
    return area


@njit(cache=True, inline="always")
def _disc_polygon_area(px, py, m, r):
    """Area of ``disc(0, r) n polygon`` for a CCW convex polygon of ``m`` vertices."""
    area = 0.0
    for v in range(m):
        w = v + 1 if v + 1 < m else 0
        area += _disc_triangle_area(px[v], py[v], px[w], py[w], r)
    return area


@njit(cache=True, inline="always")
def _clip(px, py, m, nx, ny, c, ox, oy):
    """Sutherland-Hodgman: the part of the polygon with ``nx x + ny y <= c``, written to (ox, oy)."""
    k = 0
    for v in range(m):
        w = v + 1 if v + 1 < m else 0
        fv = nx * px[v] + ny * py[v] - c
        fw = nx * px[w] + ny * py[w] - c
        if fv <= 0.0:
            ox[k] = px[v]
            oy[k] = py[v]
            k += 1
        if (fv < 0.0 < fw) or (fw < 0.0 < fv):
            s = fv / (fv - fw)
            ox[k] = px[v] + s * (px[w] - px[v])
            oy[k] = py[v] + s * (py[w] - py[v])
            k += 1
    return k


@njit(cache=True, inline="always")
def _add_distances(px, py, m, d, nd):
    """Append the polygon's vertex distances and its edge lines' distances (foot on the edge) to d."""
    for v in range(m):
        w = v + 1 if v + 1 < m else 0
        d[nd] = math.sqrt(px[v] * px[v] + py[v] * py[v])
        nd += 1
        ex, ey = px[w] - px[v], py[w] - py[v]
        ee = ex * ex + ey * ey
        if ee > 0.0:
            t = -(px[v] * ex + py[v] * ey) / ee
            if 0.0 < t < 1.0:
                fx, fy = px[v] + t * ex, py[v] + t * ey
                d[nd] = math.sqrt(fx * fx + fy * fy)
                nd += 1
    return nd


@njit(cache=True)
def _cut_cell_volumes(ks, js, is_, xf, yf, zf, cx, cy, cz, r, slotted, a, h, e1x, e1y, e2x, e2y,
                      nodes, weights):
    """Volume of the body in each listed cell (see the module docstring)."""
    n = ks.shape[0]
    out = np.zeros(n)
    sqx = np.empty(4)
    sqy = np.empty(4)
    bx = np.empty(_MAXV)
    by = np.empty(_MAXV)
    tx = np.empty(_MAXV)
    ty = np.empty(_MAXV)
    d = np.empty(48)
    zb = np.empty(_MAXB)
    for c in range(n):
        k, j, i = ks[c], js[c], is_[c]
        x0, x1 = xf[i] - cx, xf[i + 1] - cx
        y0, y1 = yf[j] - cy, yf[j + 1] - cy
        z0, z1 = zf[k], zf[k + 1]
        sqx[0], sqy[0] = x0, y0
        sqx[1], sqy[1] = x1, y0
        sqx[2], sqy[2] = x1, y1
        sqx[3], sqy[3] = x0, y1
        nd = _add_distances(sqx, sqy, 4, d, 0)
        mp = 0
        if slotted:
            # square n slot: |q . e1| <= a and q . e2 <= h (relative to the slice centre)
            m1 = _clip(sqx, sqy, 4, e1x, e1y, a, bx, by)
            m2 = _clip(bx, by, m1, -e1x, -e1y, a, tx, ty)
            mp = _clip(tx, ty, m2, e2x, e2y, h, bx, by)
            if mp >= 3:
                nd = _add_distances(bx, by, mp, d, nd)
        nb = 0
        zb[nb] = z0
        nb += 1
        zb[nb] = z1
        nb += 1
        for zc in (cz - r, cz, cz + r):
            if z0 < zc < z1:
                zb[nb] = zc
                nb += 1
        for q in range(nd):
            if d[q] < r:
                off = math.sqrt((r - d[q]) * (r + d[q]))
                for zc in (cz - off, cz + off):
                    if z0 < zc < z1:
                        zb[nb] = zc
                        nb += 1
        zs = np.sort(zb[:nb])
        vol = 0.0
        for p in range(nb - 1):
            za, zz = zs[p], zs[p + 1]
            length = zz - za
            if length <= 0.0:
                continue
            if za >= cz + r or zz <= cz - r:
                continue
            part = 0.0
            for g in range(nodes.shape[0]):
                t = nodes[g]
                z = za + length * t * t * (3.0 - 2.0 * t)
                jac = 6.0 * length * t * (1.0 - t)
                rr = (r - (z - cz)) * (r + (z - cz))
                if rr <= 0.0:
                    continue
                rho = math.sqrt(rr)
                area = _disc_polygon_area(sqx, sqy, 4, rho)
                if mp >= 3:
                    area -= _disc_polygon_area(bx, by, mp, rho)
                part += weights[g] * jac * area
            vol += part
        out[c] = vol
    return out


def _body(shape):
    """The kernel's parameters of a supported body."""
    if isinstance(shape, SlottedSphere):
        e1x, e1y, e2x, e2y = shape.frame
        return (*shape.centre, shape.radius, True, shape.half_width, shape.slot_top, e1x, e1y, e2x, e2y)
    if isinstance(shape, Sphere):
        return (*shape.centre, shape.radius, False, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
    raise TypeError(f"exact 3D cell fractions are known for Sphere and SlottedSphere, not {type(shape).__name__}")


def cut_cell_volumes(shape, grid, k, j, i, points: int = GAUSS_POINTS) -> np.ndarray:
    """Exact volume of ``shape`` inside each cell ``[k, j, i]`` (index arrays), by the slice integral."""
    nodes, weights = _gauss(points)
    k, j, i = (np.ascontiguousarray(v, dtype=np.int64).ravel() for v in (k, j, i))
    return _cut_cell_volumes(k, j, i, grid.x_faces, grid.y_faces, grid.z_faces, *_body(shape), nodes, weights)


def cell_fractions_3d(shape, grid, points: int = GAUSS_POINTS) -> np.ndarray:
    """Exact fraction of each cell of ``grid`` inside ``shape`` (a Sphere or a SlottedSphere).

    Parameters
    ----------
    shape : Sphere or SlottedSphere
    grid : Grid3D
    points : int
        Gauss-Legendre points per smooth piece of the z integral.

    Returns
    -------
    ndarray, shape (nz, ny, nx)
        In [0, 1]. Cells the surface cannot reach are exactly 0 or 1; the others
        are integrated to round-off (about 1e-15 of a cell; the tests bound it).
    """
    _body(shape)  # refuses a body with no exact fractions before any work
    out = np.zeros(grid.shape)
    x0, x1, y0, y1, z0, z1 = shape.bounds
    i0, i1 = index_range(grid.x_faces, x0, x1)
    j0, j1 = index_range(grid.y_faces, y0, y1)
    k0, k1 = index_range(grid.z_faces, z0, z1)
    if i1 <= i0 or j1 <= j0 or k1 <= k0:
        return out
    Z, Y, X = np.meshgrid(grid.z[k0:k1], grid.y[j0:j1], grid.x[i0:i1], indexing="ij")
    sd = shape.signed_distance(X, Y, Z)
    half_diagonal = 0.5 * math.sqrt(grid.dx ** 2 + grid.dy ** 2 + grid.dz ** 2)
    # The signed distance is exact, hence 1-Lipschitz: a cell whose centre lies farther than its
    # half-diagonal from the surface holds none of it. The margin covers the distance's round-off.
    reach = half_diagonal * (1.0 + 1e-9)
    block = np.where(sd < 0.0, 1.0, 0.0)
    kk, jj, ii = np.nonzero(np.abs(sd) < reach)
    if len(kk):
        vol = cut_cell_volumes(shape, grid, kk + k0, jj + j0, ii + i0, points)
        block[kk, jj, ii] = np.clip(vol / grid.cell_volume, 0.0, 1.0)
    out[k0:k1, j0:j1, i0:i1] = block
    return out
