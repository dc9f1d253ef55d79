"""Exact cell fractions of a polygon on a grid: polygon-cell intersection areas."""
from __future__ import annotations

import numpy as np
import shapely


#: The last call's inputs and result: a run clips its initial shape twice (the tracker's
#: initialisation and the run's exact reference at t = 0), each 30-100 ms at 128^2.
_last: tuple = (None, None)


def cell_fractions(polygon, grid) -> np.ndarray:
    """Fraction of each grid cell covered by ``polygon``.

    Parameters
    ----------
    polygon : shapely geometry
        A Polygon or MultiPolygon (an invalid one is repaired with ``make_valid``).
    grid : flows.Grid

    Returns
    -------
    ndarray, shape (ny, nx)
        Intersection area over cell area, in [0, 1]. Cells wholly inside are
        exactly 1 and cells wholly outside exactly 0; only cells the boundary
        crosses are clipped (shapely/GEOS, exact up to round-off).
        The cost grows with the boundary's length in cells, not with the grid.
    """
    global _last
    key = (shapely.to_wkb(polygon), np.asarray(grid.x_faces).tobytes(), np.asarray(grid.y_faces).tobytes())
    if _last[0] == key:
        return _last[1].copy()
    out = _cell_fractions(polygon, grid)
    _last = (key, out.copy())
    return out


def _cell_fractions(polygon, grid) -> np.ndarray:
    if not polygon.is_valid:
        polygon = shapely.make_valid(polygon)
    out = np.zeros(grid.shape)
    if polygon.is_empty:
        return out
    x0, y0, x1, y1 = polygon.bounds
    xf, yf = grid.x_faces, grid.y_faces
    i0, i1 = index_range(xf, x0, x1)
    j0, j1 = index_range(yf, y0, y1)
    if i1 <= i0 or j1 <= j0:
        return out
    # Cells the boundary can cross: those holding a point of the boundary sampled every quarter
    # cell, and their 8 neighbours (a quarter-cell chord cannot leave that block). Every other
    # cell is wholly inside or outside, which its centre tells; only the candidates are clipped,
    # each against the polygon's piece in its row, so the cost grows with the boundary's length.
    h = 0.25 * min(grid.dx, grid.dy)
    rings = [np.asarray(r.coords) for g in getattr(polygon, "geoms", [polygon])
             for r in ([g.exterior, *g.interiors] if hasattr(g, "exterior") else [])]
    pts = [np.asarray(shapely.segmentize(shapely.linestrings(r), h).coords) for r in rings if len(r) > 1]
    nx_, ny_ = i1 - i0, j1 - j0
    cand = np.zeros((ny_, nx_), bool)
    if pts:
        pts = np.concatenate(pts)
        ci = np.clip(np.searchsorted(xf, pts[:, 0], side="right") - 1 - i0, 0, nx_ - 1)
        cj = np.clip(np.searchsorted(yf, pts[:, 1], side="right") - 1 - j0, 0, ny_ - 1)
        hit = np.zeros((ny_ + 2, nx_ + 2), bool)
        hit[cj + 1, ci + 1] = True
        for dj in range(3):
            for di in range(3):
                cand |= hit[dj:dj + ny_, di:di + nx_]
    shapely.prepare(polygon)
    xc = 0.5 * (xf[i0:i1] + xf[i0 + 1:i1 + 1])
    yc = 0.5 * (yf[j0:j1] + yf[j0 + 1:j1 + 1])
    X, Y = np.meshgrid(xc, yc)
    sub = np.where(shapely.contains_xy(polygon, X, Y), 1.0, 0.0)
    rows, cols = np.nonzero(cand)
    if len(rows):
        piece_of = np.empty(ny_, dtype=object)
        _row_pieces(polygon, xf[i0], xf[i1], yf[j0:j1 + 1], 0, ny_, piece_of)
        if not shapely.is_valid(piece_of).all():
            _row_pieces(polygon, xf[i0], xf[i1], yf[j0:j1 + 1], 0, ny_, piece_of, _overlay_clip)
        boxes = shapely.box(xf[i0 + cols], yf[j0 + rows], xf[i0 + cols + 1], yf[j0 + rows + 1])
        # A candidate wholly inside (or outside) is exactly 1 (or 0), as before; only the
        # cells the boundary really crosses are clipped.
        inside = shapely.contains_properly(polygon, boxes)
        touched = shapely.intersects(polygon, boxes) & ~inside
        sub[rows, cols] = np.where(inside, 1.0, 0.0)
        if touched.any():
            area = shapely.area(shapely.intersection(boxes[touched], piece_of[rows[touched]]))
            sub[rows[touched], cols[touched]] = np.clip(area / grid.cell_area, 0.0, 1.0)
    out[j0:j1, i0:i1] = sub
    return out


def index_range(faces, lo, hi):
    """``(i0, i1)``: the cells ``i0 <= i < i1`` of a face array that overlap [lo, hi] (``i1 <= i0``: none)."""
    i0 = max(0, int(np.searchsorted(faces, lo, side="right")) - 1)
    i1 = min(len(faces) - 1, int(np.searchsorted(faces, hi, side="left")))
    return i0, max(i0, i1)


def _row_pieces(geom, x0, x1, yf, lo, hi, out, clip=shapely.clip_by_rect):
    """``out[j] = geom`` clipped to row ``j`` of ``yf`` for ``lo <= j < hi``, by halving: each level
    of the recursion clips every vertex once, so the cost is (vertices) x log2(rows), not their product.

    ``clip`` is GEOS's rectangle clipping (``clip_by_rect``: one pass over the vertices, 2-20x
    faster than the general overlay on the 50 000-vertex disks); the caller checks the pieces'
    validity, which that clipping does not promise, and falls back to :func:`_overlay_clip`.
    """
    if hi - lo == 1 or geom.is_empty:
        out[lo:hi] = geom
        return
    mid = (lo + hi) // 2
    below = clip(geom, x0, yf[lo], x1, yf[mid])
    above = clip(geom, x0, yf[mid], x1, yf[hi])
    _row_pieces(below, x0, x1, yf, lo, mid, out, clip)
    _row_pieces(above, x0, x1, yf, mid, hi, out, clip)


def _overlay_clip(geom, x0, y0, x1, y1):
    """The general (robust) overlay: ``geom`` intersected with the box."""
    return shapely.intersection(geom, shapely.box(x0, y0, x1, y1))
