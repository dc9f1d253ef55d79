"""Exact initial shapes: square, circle and slotted disk (Li et al. 2011, section 2; Zalesak 1979).

Each shape gives its exact area, a signed distance (negative inside), an ordered
loop of points on its exact boundary, a fine shapely polygon for exact cell
fractions, and the paper's marked-particle arrangement.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
import math

import numpy as np
import shapely
from shapely.geometry import Polygon

#: Boundary points per unit length of the fine polygon used for "exact" geometry.
#: 2**15 points on a unit circle put the area error near 1e-9 relative.
FINE_SPACING = 2.0 * math.pi / 2 ** 15


def _sample_segment(p, q, spacing):
    """Points from p to q (q excluded) at most ``spacing`` apart."""
    n = max(1, math.ceil(math.dist(p, q) / spacing - 1e-9))
    s = np.arange(n) / n
    return np.column_stack([p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])])


def _sample_arc(centre, radius, a0, a1, spacing):
    """Points on an arc from angle a0 to a1 (a1 excluded), CCW if a1 > a0."""
    n = max(1, math.ceil(abs(a1 - a0) * radius / spacing - 1e-9))
    a = a0 + (a1 - a0) * np.arange(n) / n
    return np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)])


def _segment_distance(px, py, a, b):
    """Distance from points to the segment a-b."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(px - ax - t * dx, py - ay - t * dy)


def _point(name, value) -> tuple:
    """``value`` as a finite point ``(x, y)``; a one-line ValueError naming ``name`` otherwise."""
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a point (x, y), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x, y


def positive_finite(name, value) -> float:
    """``value`` as a finite length > 0; a one-line ValueError naming ``name`` otherwise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def _rings(centre, radius, spacing, start=0):
    """Concentric rings at spacing ``spacing`` from ``radius`` inwards (the paper's circle arrangement)."""
    pts = []
    k = start
    while radius - k * spacing > 0.5 * spacing:
        r = radius - k * spacing
        n = max(3, round(2 * math.pi * r / spacing))
        a = 2 * math.pi * np.arange(n) / n
        pts.append(np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)]))
        k += 1
    pts.append(np.array([[centre[0], centre[1]]]))
    return np.concatenate(pts)


class Shape(ABC):
    """A closed body in the plane, with its exact geometry."""

    @property
    @abstractmethod
    def area(self) -> float:
        """Exact area."""

    @abstractmethod
    def signed_distance(self, x, y):
        """Signed distance to the boundary, negative inside."""

    @abstractmethod
    def boundary_markers(self, spacing: float) -> np.ndarray:
        """Ordered CCW loop of points on the exact boundary, at most ``spacing`` apart, corners included.

        Returns an array of shape (m, 2); the loop closes from the last point to the first.
        """

    @abstractmethod
    def interior_particles(self, spacing: float) -> np.ndarray:
        """The paper's arrangement of interior (c = 1) particles, shape (k, 2)."""

    def polygon(self, spacing: float | None = None) -> Polygon:
        """A shapely polygon of the boundary with fine spacing (exact to about 1e-9 in area)."""
        pts = self.boundary_markers(spacing or FINE_SPACING * self.length_scale)
        return Polygon(pts)

    @property
    def length_scale(self) -> float:
        return 1.0

    def moved(self, motion) -> "Shape":
        """This shape carried by a :class:`~flows.velocity.RigidMotion`."""
        if motion is None or motion.is_identity:
            return self
        return MovedShape(self, motion)


class MovedShape(Shape):
    """A shape carried rigidly by a :class:`~flows.velocity.RigidMotion`."""

    def __init__(self, base: Shape, motion):
        self.base, self.motion = base, motion

    @property
    def area(self):
        return self.base.area

    @property
    def length_scale(self):
        return self.base.length_scale

    def signed_distance(self, x, y):
        return self.base.signed_distance(*self.motion.invert(x, y))

    def _map(self, pts):
        x, y = self.motion.apply(pts[:, 0], pts[:, 1])
        return np.column_stack([x, y])

    def boundary_markers(self, spacing):
        return self._map(self.base.boundary_markers(spacing))

    def interior_particles(self, spacing):
        return self._map(self.base.interior_particles(spacing))

    def __repr__(self):
        return f"MovedShape({self.base!r}, {self.motion!r})"


class Square(Shape):
    """Axis-aligned square (Li et al. 2011, section 2.1: side 0.2)."""

    def __init__(self, centre=(0.25, 0.75), side=0.2):
        self.centre = _point("square centre", centre)
        self.side = positive_finite("square side", side)

    @property
    def area(self):
        return self.side ** 2

    @property
    def length_scale(self):
        return self.side

    def signed_distance(self, x, y):
        h = 0.5 * self.side
        qx = np.abs(np.asarray(x) - self.centre[0]) - h
        qy = np.abs(np.asarray(y) - self.centre[1]) - h
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
        return outside + np.minimum(np.maximum(qx, qy), 0.0)

    def _corners(self):
        cx, cy = self.centre
        h = 0.5 * self.side
        return [(cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)]

    def boundary_markers(self, spacing):
        c = self._corners()
        return np.concatenate([_sample_segment(c[k], c[(k + 1) % 4], spacing) for k in range(4)])

    def polygon(self, spacing=None):
        return Polygon(self._corners())

    def interior_particles(self, spacing):
        # Rectangular arrangement: lattice points strictly inside the edges.
        n = max(1, round(self.side / spacing))
        s = -0.5 * self.side + self.side * np.arange(1, n) / n
        X, Y = np.meshgrid(self.centre[0] + s, self.centre[1] + s)
        return np.column_stack([X.ravel(), Y.ravel()])

    def __repr__(self):
        return f"Square(centre={self.centre}, side={self.side})"


class Circle(Shape):
    """Disk of radius ``radius`` (Li et al. 2011, section 2.3: r = 0.2 at (0.5, 0.3))."""

    def __init__(self, centre=(0.5, 0.3), radius=0.2):
        self.centre = _point("circle centre", centre)
        self.radius = positive_finite("circle radius", radius)

    @property
    def area(self):
        return math.pi * self.radius ** 2

    @property
    def length_scale(self):
        return self.radius

    def signed_distance(self, x, y):
        return np.hypot(np.asarray(x) - self.centre[0], np.asarray(y) - self.centre[1]) - self.radius

    def boundary_markers(self, spacing):
        return _sample_arc(self.centre, self.radius, 0.0, 2 * math.pi, spacing)

    def interior_particles(self, spacing):
        return _rings(self.centre, self.radius, spacing, start=1)

    def __repr__(self):
        return f"Circle(centre={self.centre}, radius={self.radius})"


class SlottedDisk(Shape):
    """Zalesak's slotted disk: a disk minus the slot ``{|x - cx| <= w/2, y <= slot_top}``.

    Li et al. 2011, section 2.2: r = 0.4 at (0.5, 0.5), slot 0.15 wide up to the
    centre (its "length 0.393" is ``sqrt(0.4^2 - 0.075^2)``). Rudman 1997 /
    Zalesak 1979: r = 0.15 at (0.5, 0.75), slot 0.05 wide up to y = 0.85.
    """

    def __init__(self, centre=(0.5, 0.5), radius=0.4, slot_width=0.15, slot_top=0.5):
        self.centre = _point("slotted disk centre", centre)
        self.radius = positive_finite("slotted disk radius", radius)
        self.slot_width = positive_finite("slot width", slot_width)
        self.slot_top = float(slot_top)
        if not math.isfinite(self.slot_top):
            raise ValueError(f"slot_top must be finite, got {slot_top!r}")
        a = 0.5 * self.slot_width
        if not (self.radius > 0 and 0 < a < self.radius):
            raise ValueError("slotted disk needs radius > 0 and 0 < slot_width < 2 radius")
        self._h = math.sqrt(self.radius ** 2 - a ** 2)
        if not (self.centre[1] - self._h < self.slot_top < self.centre[1] + self._h):
            raise ValueError("slot_top must lie inside the disk between the slot walls' rim points")

    @property
    def area(self):
        # Disk minus the part of the slot inside it: the integral over |x| <= a of
        # (slot_top - cy + sqrt(r^2 - x^2)).
        r, a = self.radius, 0.5 * self.slot_width
        slot = 2 * a * (self.slot_top - self.centre[1]) + a * self._h + r * r * math.asin(a / r)
        return math.pi * r * r - slot

    @property
    def length_scale(self):
        return self.radius

    def _pieces(self):
        cx, cy = self.centre
        a, h, yt = 0.5 * self.slot_width, self._h, self.slot_top
        p_right, p_left = (cx + a, cy - h), (cx - a, cy - h)
        return p_right, p_left, (cx - a, yt), (cx + a, yt)

    def signed_distance(self, x, y):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        cx, cy = self.centre
        a, r = 0.5 * self.slot_width, self.radius
        p_right, p_left, q_left, q_right = self._pieces()
        # Distance to the arc: radial where the point's angle is on the arc, else to its ends.
        ang = np.arctan2(y - cy, x - cx)
        gap = math.asin(a / r)
        on_gap = np.abs(ang + 0.5 * math.pi) < gap
        rho = np.hypot(x - cx, y - cy)
        d_arc = np.where(on_gap,
                         np.minimum(np.hypot(x - p_right[0], y - p_right[1]), np.hypot(x - p_left[0], y - p_left[1])),
                         np.abs(rho - r))
        d = np.minimum.reduce([d_arc,
                               _segment_distance(x, y, p_left, q_left),
                               _segment_distance(x, y, q_left, q_right),
                               _segment_distance(x, y, q_right, p_right)])
        inside = (rho < r) & ~((np.abs(x - cx) < a) & (y < self.slot_top))
        return np.where(inside, -d, d)

    def boundary_markers(self, spacing):
        cx, cy = self.centre
        p_right, p_left, q_left, q_right = self._pieces()
        a0 = math.atan2(p_right[1] - cy, p_right[0] - cx)
        a1 = math.atan2(p_left[1] - cy, p_left[0] - cx) + 2 * math.pi
        return np.concatenate([
            _sample_arc(self.centre, self.radius, a0, a1, spacing),
            _sample_segment(p_left, q_left, spacing),
            _sample_segment(q_left, q_right, spacing),
            _sample_segment(q_right, p_right, spacing),
        ])

    def interior_particles(self, spacing):
        # The paper's rings, kept where they lie at least half a spacing inside the body.
        pts = _rings(self.centre, self.radius, spacing, start=1)
        return pts[self.signed_distance(pts[:, 0], pts[:, 1]) < -0.5 * spacing]

    def __repr__(self):
        return (f"SlottedDisk(centre={self.centre}, radius={self.radius}, "
                f"slot_width={self.slot_width}, slot_top={self.slot_top})")


class PolygonShape(Shape):
    """Any simple polygon, given by its CCW vertices: for user-defined cases."""

    def __init__(self, vertices):
        try:
            v = np.asarray(vertices, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("PolygonShape needs an (m >= 3, 2) array of vertices (numbers)") from None
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise ValueError("PolygonShape needs an (m >= 3, 2) array of vertices")
        if not np.isfinite(v).all():
            raise ValueError("PolygonShape vertices must be finite")
        poly = Polygon(v)
        if not poly.is_valid or poly.area <= 0:
            raise ValueError("PolygonShape vertices must form a simple polygon of positive area")
        self._poly = shapely.geometry.polygon.orient(poly, 1.0)
        self.vertices = np.asarray(self._poly.exterior.coords)[:-1]

    @property
    def area(self):
        return float(self._poly.area)

    @property
    def length_scale(self):
        return math.sqrt(self.area)

    def signed_distance(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        pts = shapely.points(x, y)
        d = shapely.distance(pts, self._poly.exterior)
        return np.where(shapely.contains_xy(self._poly, x, y), -d, d)

    def boundary_markers(self, spacing):
        v = self.vertices
        return np.concatenate([_sample_segment(v[k], v[(k + 1) % len(v)], spacing) for k in range(len(v))])

    def polygon(self, spacing=None):
        return self._poly

    def interior_particles(self, spacing):
        x0, y0, x1, y1 = self._poly.bounds
        X, Y = np.meshgrid(np.arange(x0, x1, spacing), np.arange(y0, y1, spacing))
        keep = self.signed_distance(X, Y) < -0.5 * spacing
        return np.column_stack([X[keep], Y[keep]])
