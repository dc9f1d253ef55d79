"""A uniform Cartesian grid of cells on a box: the 3D counterpart of :class:`~flows.grid.Grid`."""
from __future__ import annotations

from dataclasses import dataclass
from .grid import UniformGrid, _axis_property


@dataclass(frozen=True)
class Grid3D(UniformGrid):
    """Uniform cell-centred grid on ``domain = (x0, x1, y0, y1, z0, z1)``.

    Arrays on the grid are indexed ``[k, j, i]`` (``z`` first, then ``y``, then
    ``x``; C order), so that ``volume_fraction[k, j, i]`` is the cell whose centre
    is ``(x[i], y[j], z[k])``: the 2D grid's ``[j, i]`` with ``z`` in front.

    Parameters
    ----------
    nx, ny, nz : int
        Number of cells in x, y and z.
    domain : tuple of float
        ``(x0, x1, y0, y1, z0, z1)``.
    """

    nx: int
    ny: int
    nz: int
    domain: tuple = (0.0, 1.0, 0.0, 1.0, 0.0, 1.0)

    #: Number of space dimensions (the 2D :class:`~flows.grid.Grid` has two).
    dims = 3

    @classmethod
    def cube(cls, n: int, domain=(0.0, 1.0, 0.0, 1.0, 0.0, 1.0)) -> "Grid3D":
        """An ``n`` x ``n`` x ``n`` grid."""
        return cls(n, n, n, domain)

    @property
    def dz(self) -> float:
        return (self.domain[5] - self.domain[4]) / self.nz

    @property
    def cell_volume(self) -> float:
        return self.dx * self.dy * self.dz

    z, z_faces = _axis_property(2, False), _axis_property(2, True)
