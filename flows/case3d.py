"""A 3D test case: a flow, a body, output times, a box and its published grids."""
from __future__ import annotations

from dataclasses import dataclass, field

from .case import CaseRules, check_resolution
from .grid3d import Grid3D
from .shapes3d import Shape3D
from .velocity3d import VelocityField3D


@dataclass(frozen=True)
class Case3D(CaseRules):
    """A prescribed-velocity advection test in 3D.

    The run's time steps follow the 2D case's rules (:class:`~flows.case.CaseRules`) with a third
    axis: the Courant number is per face component, the largest over the faces of ``|u_f| dt / h``
    along each of x, y and z.

    Parameters
    ----------
    name : str
    flow : VelocityField3D
    shape : Shape3D
        The body at t = 0.
    times : tuple of float
        Output times (> 0), measured at exactly.
    domain : tuple
        ``(x0, x1, y0, y1, z0, z1)``.
    n : int
        Default cells per edge.
    grids : tuple of int
        The cells per edge at which the case is published.
    cfl : float
        Default Courant number per face component, ``max |u_f| dt / h``.
    description : str
        One line, with the source of the case.
    sources : tuple of str
        The references that define the configuration, and what each fixes.
    """

    name: str
    flow: VelocityField3D
    shape: Shape3D
    times: tuple
    domain: tuple = (0.0, 1.0, 0.0, 1.0, 0.0, 1.0)
    n: int = 64
    grids: tuple = ()
    cfl: float = 0.25
    description: str = ""
    sources: tuple = field(default_factory=tuple)

    #: Number of space dimensions.
    dims = 3
    _FLOW, _SHAPE, _GRID = VelocityField3D, Shape3D, Grid3D

    def __post_init__(self):
        self._check_common()
        if self.cfl is None:
            raise ValueError("cfl must be finite and > 0, got None")
        object.__setattr__(self, "grids", tuple(check_resolution(g) for g in self.grids))
        Grid3D.cube(1, self.domain)  # validates the box

    def exact_shape(self, t: float):
        """The exact body at ``t``, or None where no exact solution is known (at t = 0, the body itself)."""
        return self.shape if t == 0.0 else super().exact_shape(t)

    def _body_extent(self):
        b = self.shape.bounds
        return (b[0], b[1]), (b[2], b[3]), (b[4], b[5])

    def check_declarations(self) -> int:
        """Check the flow's time declarations over the case's box and run (``VelocityField3D.check_declarations``)."""
        return self.flow.check_declarations(self.domain, self.t_end)

    def exact_fractions(self, t: float = 0.0, n: int | None = None):
        """Exact cell fractions of the body at ``t`` on the case's grid, or None where unknown."""
        body = self.exact_shape(t)
        return None if body is None else body.cell_fractions(self.grid(n))
