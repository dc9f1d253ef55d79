"""A uniform Cartesian grid of square-ish cells on a rectangle (and, in :mod:`.grid3d`, on a box)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


def _axis_property(axis: int, faces: bool) -> cached_property:
    """The cached coordinates of the cell centres (or faces) along ``axis``, as a grid property."""
    prop = cached_property(lambda self: (self._faces if faces else self._centres)(axis))
    c = "xyz"[axis]
    prop.__doc__ = (f"Cell-face {c} coordinates, shape (n{c} + 1,)." if faces
                    else f"Cell-centre {c} coordinates, shape (n{c},).")
    return prop


class UniformGrid:
    """What the 2D and 3D grids share: cell counts ``nx, ny[, nz]`` on ``domain = (x0, x1, y0, y1[, z0, z1])``.

    Arrays are indexed with the last axis first (``[j, i]``, ``[k, j, i]``; C order).
    """

    #: Number of space dimensions.
    dims = 2

    @cached_property
    def _counts(self) -> tuple:
        """Cells per axis, ``(nx, ny[, nz])``."""
        return tuple(getattr(self, k) for k in ("nx", "ny", "nz")[:self.dims])

    def __post_init__(self):
        names = "xyz"[:self.dims]
        for k in ("nx", "ny", "nz")[:self.dims]:
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v <= 0:
                raise ValueError(f"grid {k} must be a positive integer, got {v!r}")
            object.__setattr__(self, k, int(v))
        if len(self.domain) != 2 * self.dims:
            raise ValueError(f"a {self.dims}D grid domain is ({', '.join(f'{c}0, {c}1' for c in names)}), "
                             f"got {self.domain!r}")
        d = tuple(float(v) for v in self.domain)
        if not (np.isfinite(d).all() and all(d[2 * a + 1] > d[2 * a] for a in range(self.dims))):
            order = [f"{c}1 > {c}0" for c in names]
            raise ValueError(f"grid domain must be finite with {', '.join(order[:-1])} and {order[-1]}, "
                             f"got {self.domain!r}")
        object.__setattr__(self, "domain", d)

    @property
    def dx(self) -> float:
        return (self.domain[1] - self.domain[0]) / self.nx

    @property
    def dy(self) -> float:
        return (self.domain[3] - self.domain[2]) / self.ny

    @cached_property
    def shape(self) -> tuple:
        """The arrays' shape, ``(ny, nx)`` (``(nz, ny, nx)`` in 3D)."""
        return self._counts[::-1]

    @cached_property
    def spacing(self) -> tuple:
        """``(dx, dy[, dz])``."""
        return tuple(getattr(self, f"d{c}") for c in "xyz"[:self.dims])

    def _centres(self, axis: int) -> np.ndarray:
        """Cell-centre coordinates along ``axis`` (0: x, 1: y, 2: z), the grid's spacing apart."""
        return self.domain[2 * axis] + (np.arange(self._counts[axis]) + 0.5) * self.spacing[axis]

    def _faces(self, axis: int) -> np.ndarray:
        """Cell-face coordinates along ``axis``, one more than cells of them."""
        return self.domain[2 * axis] + np.arange(self._counts[axis] + 1) * self.spacing[axis]

    x, y = (_axis_property(a, False) for a in range(2))
    x_faces, y_faces = (_axis_property(a, True) for a in range(2))

    def _mesh(self, coords) -> tuple:
        """``(X, Y[, Z])`` of the product of ``coords`` (one array per axis), each of the grid's layout."""
        return tuple(np.meshgrid(*coords[::-1], indexing="ij")[::-1])

    def centres(self) -> tuple:
        """Cell centres ``(X, Y[, Z])``, each of shape :attr:`shape`."""
        return self._mesh([self._centres(a) for a in range(self.dims)])

    def corners(self) -> tuple:
        """Cell corners ``(X, Y[, Z])``, each of shape ``(ny + 1, nx + 1)`` (``(nz + 1, ny + 1, nx + 1)``)."""
        return self._mesh([self._faces(a) for a in range(self.dims)])


@dataclass(frozen=True)
class Grid(UniformGrid):
    """Uniform cell-centred grid on ``domain = (x0, x1, y0, y1)``.

    Arrays on the grid are indexed ``[j, i]`` (``y`` first, then ``x``), so that
    ``volume_fraction[j, i]`` is the cell whose centre is ``(x[i], y[j])``.

    Parameters
    ----------
    nx, ny : int
        Number of cells in x and y.
    domain : tuple of float
        ``(x0, x1, y0, y1)``.
    """

    nx: int
    ny: int
    domain: tuple = (0.0, 1.0, 0.0, 1.0)

    @classmethod
    def square(cls, n: int, domain=(0.0, 1.0, 0.0, 1.0)) -> "Grid":
        """An ``n`` by ``n`` grid."""
        return cls(n, n, domain)

    @property
    def cell_area(self) -> float:
        return self.dx * self.dy
