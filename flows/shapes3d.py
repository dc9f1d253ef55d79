"""Exact initial bodies in 3D: a sphere and Zalesak's slotted sphere (Enright et al. 2002).

Each body gives its exact volume, its exact signed distance (negative inside),
its bounding box and its exact cell fractions on a :class:`~flows.grid3d.Grid3D`
(:func:`~flows.fractions3d.cell_fractions_3d`). A body moves rigidly by
:meth:`Shape3D.moved` with a :class:`~flows.velocity3d.RigidMotion3D` (a turn
about an axis parallel to z, then a shift), which is what the 3D presets need.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
import math

import numpy as np


class Shape3D(ABC):
    """A closed body in space, with its exact geometry."""

    #: Number of space dimensions.
    dims = 3

    @property
    @abstractmethod
    def volume(self) -> float:
        """Exact volume."""

    @abstractmethod
    def signed_distance(self, x, y, z):
        """Exact signed distance to the boundary, negative inside (vectorised)."""

    @property
    @abstractmethod
    def bounds(self) -> tuple:
        """``(x0, x1, y0, y1, z0, z1)``: a box that holds the body."""

    @abstractmethod
    def moved(self, motion) -> "Shape3D":
        """This body carried by a :class:`~flows.velocity3d.RigidMotion3D` (None: unchanged)."""

    @property
    def length_scale(self) -> float:
        return 1.0

    def cell_fractions(self, grid) -> np.ndarray:
        """Exact fraction of each cell of ``grid`` inside the body, shape ``grid.shape``."""
        from .fractions3d import cell_fractions_3d
        return cell_fractions_3d(self, grid)


class _Ball(Shape3D):
    """A body within the ball of ``radius`` about ``centre``: its length scale and bounding box."""

    @property
    def length_scale(self):
        return self.radius

    @property
    def bounds(self):
        (cx, cy, cz), r = self.centre, self.radius
        return (cx - r, cx + r, cy - r, cy + r, cz - r, cz + r)


class Sphere(_Ball):
    """Ball of radius ``radius`` about ``centre`` (LeVeque 1996: r = 0.15 at (0.35, 0.35, 0.35))."""

    def __init__(self, centre=(0.35, 0.35, 0.35), radius=0.15):
        if len(centre) != 3:
            raise ValueError(f"a sphere's centre has three coordinates, got {centre!r}")
        self.centre = tuple(float(c) for c in centre)
        self.radius = float(radius)
        if not (all(math.isfinite(c) for c in self.centre) and math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"sphere needs a finite centre and radius > 0, got {centre!r}, {radius!r}")

    @property
    def volume(self):
        return 4.0 / 3.0 * math.pi * self.radius ** 3

    def signed_distance(self, x, y, z):
        cx, cy, cz = self.centre
        return np.sqrt((np.asarray(x) - cx) ** 2 + (np.asarray(y) - cy) ** 2 + (np.asarray(z) - cz) ** 2) - self.radius

    def moved(self, motion):
        if motion is None or motion.is_identity:
            return self
        return Sphere(motion.apply(*self.centre), self.radius)

    def __repr__(self):
        return f"Sphere(centre={self.centre}, radius={self.radius})"


class SlottedSphere(_Ball):
    """Zalesak's disk in 3D: a ball minus a slot that runs through it along z.

    In the body's frame, with ``q = p - centre``, ``x' = q . e1``, ``y' = q . e2``
    for ``e1 = (cos angle, sin angle, 0)`` and ``e2 = (-sin angle, cos angle, 0)``,
    the slot is ``|x'| < slot_width / 2`` and ``y' < slot_length - radius``: it
    opens at the sphere's bottom (towards ``-e2``; towards ``-y`` at ``angle = 0``),
    reaches ``slot_length`` up from there, and crosses the whole sphere in z.

    Enright, Fedkiw, Ferziger & Mitchell 2002 (J. Comput. Phys. 183:83-116):
    radius 15 at (50, 75, 50) in [0, 100]^3, slot 5 wide, turned about the
    z-parallel axis through (50, 50). The slot's length is 25 here: Zalesak's
    2D proportions (width r / 3, length 5 r / 3), which Mitchell's ToolboxLS
    (``shapeZalesakDisk``, by a co-author of that paper) extrudes through the
    sphere in the same way. See ``docs/notes/2026-12-24-3d-cases.md`` for what
    could and could not be checked of that reading.

    Parameters
    ----------
    centre : 3 floats
    radius : float
    slot_width : float
        ``0 < slot_width < 2 radius``.
    slot_length : float
        From the sphere's bottom to the slot's top; the top must lie between the
        rims of the slot walls, ``|slot_length - radius| < sqrt(radius^2 - (slot_width / 2)^2)``.
    angle : float
        Turn of the slot about z, radians (0: the slot opens towards -y).
    """

    def __init__(self, centre=(50.0, 75.0, 50.0), radius=15.0, slot_width=5.0, slot_length=25.0, angle=0.0):
        if len(centre) != 3:
            raise ValueError(f"a slotted sphere's centre has three coordinates, got {centre!r}")
        self.centre = tuple(float(c) for c in centre)
        self.radius = float(radius)
        self.slot_width = float(slot_width)
        self.slot_length = float(slot_length)
        self.angle = float(angle)
        vals = [*self.centre, self.radius, self.slot_width, self.slot_length, self.angle]
        if not all(math.isfinite(v) for v in vals):
            raise ValueError("slotted sphere parameters must be finite")
        a = 0.5 * self.slot_width
        if not (self.radius > 0 and 0 < a < self.radius):
            raise ValueError("slotted sphere needs radius > 0 and 0 < slot_width < 2 radius")
        self._rim = math.sqrt(self.radius ** 2 - a ** 2)
        if not abs(self.slot_length - self.radius) < self._rim:
            raise ValueError("the slot's top must lie inside the sphere between the rims of its walls: "
                             f"|slot_length - radius| < {self._rim:.6g}")

    # Body frame -------------------------------------------------------------------------------
    @property
    def half_width(self) -> float:
        return 0.5 * self.slot_width

    @property
    def slot_top(self) -> float:
        """``h``: the slot's top, measured along ``e2`` from the centre."""
        return self.slot_length - self.radius

    @property
    def frame(self) -> tuple:
        """``(e1x, e1y, e2x, e2y)``: the slot's across and along directions in the x-y plane."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return (c, s, -s, c)

    def _local(self, x, y, z):
        cx, cy, cz = self.centre
        e1x, e1y, e2x, e2y = self.frame
        qx, qy = np.asarray(x, dtype=float) - cx, np.asarray(y, dtype=float) - cy
        return qx * e1x + qy * e1y, qx * e2x + qy * e2y, np.asarray(z, dtype=float) - cz

    # Geometry ---------------------------------------------------------------------------------
    @property
    def slot_volume(self) -> float:
        """Volume of the ball that the slot removes (derived in the class notes below)."""
        return _slot_volume(self.radius, self.half_width, self.slot_top)

    @property
    def volume(self):
        return 4.0 / 3.0 * math.pi * self.radius ** 3 - self.slot_volume

    def signed_distance(self, x, y, z):
        """Exact signed distance: the nearest of the boundary's four pieces.

        The pieces are the sphere outside the slot's window, the two walls
        (discs of radius ``sqrt(r^2 - a^2)`` on ``x' = +-a``, cut at ``y' = h``) and
        the slot's top (the disc of radius ``sqrt(r^2 - h^2)`` on ``y' = h``, cut to
        ``|x'| <= a``). Where the radial foot on the sphere falls in the window the
        sphere piece is skipped: its nearest point is then on the window's rim,
        which belongs to a wall or the top, already counted.
        """
        xl, yl, zl = self._local(x, y, z)
        r, a, h = self.radius, self.half_width, self.slot_top
        rho = np.sqrt(xl * xl + yl * yl + zl * zl)
        safe = np.where(rho > 0, rho, 1.0)
        in_window = (np.abs(r * xl / safe) < a) & (r * yl / safe < h) & (rho > 0)
        in_window |= (rho == 0) & (h > 0)
        d_sphere = np.where(in_window, np.inf, np.abs(rho - r))
        wall = _segment_disc_distance(yl, zl, self._rim, h)
        d_plus = np.hypot(xl - a, wall)
        d_minus = np.hypot(xl + a, wall)
        # the top: a disc cut to the strip |x'| <= a, symmetric in x', so the segment x' <= a seen from |x'|
        d_top = np.hypot(yl - h, _segment_disc_distance(np.abs(xl), zl, math.sqrt(r * r - h * h), a))
        d = np.minimum(np.minimum(d_sphere, d_top), np.minimum(d_plus, d_minus))
        inside = (rho < r) & ~((np.abs(xl) < a) & (yl < h))
        return np.where(inside, -d, d)

    def moved(self, motion):
        if motion is None or motion.is_identity:
            return self
        return SlottedSphere(motion.apply(*self.centre), self.radius, self.slot_width, self.slot_length,
                             self.angle + motion.angle)

    def __repr__(self):
        return (f"SlottedSphere(centre={self.centre}, radius={self.radius}, slot_width={self.slot_width}, "
                f"slot_length={self.slot_length}, angle={self.angle})")


def _slot_volume(r: float, a: float, h: float) -> float:
    """Volume of ``{|q| < r, |x| < a, y < h}`` for ``|h| < sqrt(r^2 - a^2)``.

    With ``R^2 = r^2 - x^2``, the slot's slice at fixed x is a disc segment, and
    ``V = int_{-a}^{a} [h sqrt(R^2 - h^2) + R^2 (asin(h / R) + pi / 2)] dx``. Term by
    term, with ``q^2 = r^2 - h^2``:

    - ``h int sqrt(q^2 - x^2) dx = h (a sqrt(q^2 - a^2) + q^2 asin(a / q))``;
    - ``pi / 2 int (r^2 - x^2) dx = pi (a r^2 - a^3 / 3)``;
    - ``int (r^2 - x^2) asin(h / R) dx``, by parts with ``v = r^2 x - x^3 / 3``:
      ``2 v(a) asin(h / sqrt(r^2 - a^2)) - h (K1 / 3 + 2 r^2 K2 / 3)``, where
      ``K1 = int x^2 / sqrt(q^2 - x^2) dx = q^2 asin(a / q) - a sqrt(q^2 - a^2)`` and
      ``K2 = int x^2 / ((r^2 - x^2) sqrt(q^2 - x^2)) dx = -2 asin(a / q) + r^2 J``,
      ``J = int dx / ((r^2 - x^2) sqrt(q^2 - x^2)) = 2 atan(a |h| / (r sqrt(q^2 - a^2))) / (r |h|)``
      (``2 a / (r^2 sqrt(r^2 - a^2))`` at ``h = 0``), all integrals over ``[-a, a]``.
    """
    q2 = r * r - h * h
    q = math.sqrt(q2)
    sa = math.sqrt(q2 - a * a)
    term1 = h * (a * sa + q2 * math.asin(a / q))
    term2 = math.pi * (a * r * r - a ** 3 / 3.0)
    k1 = q2 * math.asin(a / q) - a * sa
    if h == 0.0:
        j = 2.0 * a / (r * r * math.sqrt(r * r - a * a))
    else:
        j = 2.0 * math.atan(a * abs(h) / (r * sa)) / (r * abs(h))
    k2 = -2.0 * math.asin(a / q) + r * r * j
    v_a = r * r * a - a ** 3 / 3.0
    term3 = 2.0 * v_a * math.asin(h / math.sqrt(r * r - a * a)) - h * (k1 / 3.0 + 2.0 * r * r * k2 / 3.0)
    return term1 + term2 + term3


def _segment_disc_distance(u, v, radius, cut):
    """Distance in a plane from ``(u, v)`` to the disc segment ``{u^2 + v^2 <= radius^2, u <= cut}``.

    The region is convex, so outside it the distance is the nearer of its arc
    (where the radial foot has ``u <= cut``, else the arc's ends) and its chord
    ``u = cut, |v| <= sqrt(radius^2 - cut^2)``.
    """
    s = np.hypot(u, v)
    half = math.sqrt(max(radius * radius - cut * cut, 0.0))
    foot_on_arc = radius * u <= cut * np.where(s > 0, s, 1.0)
    ends = np.hypot(u - cut, np.abs(v) - half)
    d_arc = np.where(foot_on_arc, np.abs(s - radius), ends)
    d_chord = np.hypot(u - cut, v - np.clip(v, -half, half))
    inside = (s <= radius) & (u <= cut)
    return np.where(inside, 0.0, np.minimum(d_arc, d_chord))
