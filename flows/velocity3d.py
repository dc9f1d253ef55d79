"""Prescribed, incompressible 3D velocity fields (LeVeque 1996; Enright et al. 2002).

Convention for the vector potential: ``u = curl A``. Where a field has one, face
fluxes are circulations of ``A`` around the faces (:mod:`.fluxes3d`), so the
discrete field is divergence-free to round-off, as the stream function makes it
in 2D.

:class:`VelocityField3D` is a :class:`~flows.velocity.VelocityField` with
``dims = 3``: the time-dependence contract (``time_dependent``,
:meth:`~flows.velocity.VelocityField.field_key` and ``breakpoints``,
:meth:`~flows.velocity.VelocityField.separable`) and ``exact_motion`` are the
2D class's, unchanged; what takes coordinates takes three.
"""
from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass
import math

import numpy as np

from . import fluxes3d
from .velocity import RigidMotion, SeparableField, VelocityField, _Periodic, _Reversing


@dataclass(frozen=True)
class RigidMotion3D(RigidMotion):
    """The map ``p -> R_z(angle) (p - centre) + centre + offset``.

    ``R_z`` turns about the axis parallel to z through ``centre = (xc, yc)``;
    the offset then shifts. Carries an exact body along a flow whose solution
    is a rigid motion (translation, rotation about z). :class:`~flows.velocity.RigidMotion`
    with a third offset component: ``apply`` and ``invert`` take and return ``x, y, z``.
    """

    offset: tuple = (0.0, 0.0, 0.0)


def _arrays(x, y, z):
    """``x, y, z`` as float arrays of one broadcast shape."""
    return np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(z, dtype=float))


class VelocityField3D(VelocityField):
    """A prescribed, incompressible 3D velocity field.

    Subclasses implement :meth:`velocity` ``(x, y, z, t) -> (u, v, w)``
    (vectorised over numpy arrays) and may implement :meth:`vector_potential`.
    The time-dependence contract is :class:`~flows.velocity.VelocityField`'s:
    time-dependent unless declared steady (``time_dependent = False``),
    piecewise steady (``field_key``, ``breakpoints``) or separable
    (``separable``); :meth:`check_declarations` refuses a false declaration.
    """

    #: Number of space dimensions.
    dims = 3
    _IDENTITY = RigidMotion3D()

    @abstractmethod
    def velocity(self, x, y, z, t=0.0):
        """Velocity ``(u, v, w)`` at points ``(x, y, z)`` and time ``t``."""

    def vector_potential(self, x, y, z, t=0.0):
        """``(A_x, A_y, A_z)`` with ``u = curl A``; None if not known."""
        return None

    @property
    def has_vector_potential(self) -> bool:
        return type(self).vector_potential is not VelocityField3D.vector_potential

    def stream_function(self, x, y, t=0.0):
        """A 3D field has no stream function; see :meth:`vector_potential`."""
        return None

    @property
    def has_stream_function(self) -> bool:
        return False

    def check_declarations(self, domain=(0.0, 1.0, 0.0, 1.0, 0.0, 1.0), t_end=1.0, points=7, rtol=1e-9):
        """Refuse a field whose declared time dependence is false (:meth:`VelocityField.check_declarations`).

        Samples the velocity on a ``points^3`` lattice in ``domain``.
        """
        return super().check_declarations(domain, t_end, points, rtol)

    def face_velocities(self, grid, t=0.0):
        """Face-averaged normal velocities ``(u_face, v_face, w_face)`` on a :class:`~flows.grid3d.Grid3D`.

        Shapes ``(nz, ny, nx + 1)``, ``(nz, ny + 1, nx)``, ``(nz + 1, ny, nx)``. With a
        vector potential these are exact face averages up to the edge quadrature
        and the discrete divergence vanishes to round-off; without one, face-centre
        values (:func:`flows.fluxes3d.face_velocities`).
        """
        return fluxes3d.face_velocities(self, grid, t)


class SeparableField3D(SeparableField, VelocityField3D):
    """A steady 3D field times an amplitude: ``u(x, t) = a(t) u_s(x)``.

    Parameters
    ----------
    steady : VelocityField3D
        ``u_s``; must declare ``time_dependent = False``.
    amplitude : callable, optional
        ``a(t)``; subclasses may override :meth:`amplitude` instead.

    Notes
    -----
    The vector potential is ``a(t) A_s``, so face fluxes stay exactly
    solenoidal, and a sampler may take the steady part's fluxes once and scale
    them by ``a(t)`` (:meth:`separable`).
    """

    def __init__(self, steady: VelocityField3D, amplitude=None):
        if not isinstance(steady, VelocityField3D):
            raise TypeError("SeparableField3D needs a steady VelocityField3D (time_dependent = False)")
        super().__init__(steady, amplitude)

    def velocity(self, x, y, z, t=0.0):
        a = self.amplitude(t)
        return tuple(a * np.asarray(c) for c in self._steady.velocity(x, y, z))

    def vector_potential(self, x, y, z, t=0.0):
        pot = self._steady.vector_potential(x, y, z)
        return None if pot is None else tuple(self.amplitude(t) * np.asarray(c) for c in pot)

    @property
    def has_vector_potential(self) -> bool:
        return self._steady.has_vector_potential


class Translation3D(VelocityField3D):
    """Constant translation ``(u, v, w)``; ``A = (u x r) / 2``."""

    time_dependent = False
    description = "constant translation (u, v, w)"

    def __init__(self, u: float = 1.0, v: float = 1.0, w: float = 1.0):
        self.u, self.v, self.w = float(u), float(v), float(w)

    def velocity(self, x, y, z, t=0.0):
        shape = np.broadcast(np.asarray(x), np.asarray(y), np.asarray(z)).shape
        return np.full(shape, self.u), np.full(shape, self.v), np.full(shape, self.w)

    def vector_potential(self, x, y, z, t=0.0):
        x, y, z = np.asarray(x), np.asarray(y), np.asarray(z)
        return (0.5 * (self.v * z - self.w * y), 0.5 * (self.w * x - self.u * z), 0.5 * (self.u * y - self.v * x))

    def exact_motion(self, t):
        return RigidMotion3D(0.0, (0.0, 0.0), (self.u * t, self.v * t, self.w * t))


class ReversingTranslation3D(_Reversing, SeparableField3D):
    """Translation ``s(t) (u, v, w)`` with ``s = 1`` before ``reverse_at`` and ``-1`` after: there and back.

    Piecewise steady (its :meth:`field_key` is ``s``) and separable
    (:class:`Translation3D` times ``s``); the body is back at ``t = 2 reverse_at``.
    """

    description = "translation (u, v, w), reversed at t = reverse_at"

    def __init__(self, u: float = 1.0, v: float = 1.0, w: float = 1.0, reverse_at: float = 0.25):
        super().__init__("reverse_at", reverse_at, Translation3D(u, v, w))

    def exact_motion(self, t):
        st = self._steady
        shift = t if t <= self.reverse_at else 2.0 * self.reverse_at - t
        return RigidMotion3D(0.0, (0.0, 0.0), (st.u * shift, st.v * shift, st.w * shift))


class Rotation3D(VelocityField3D):
    """Rigid rotation about the axis parallel to z through ``centre``:
    ``u = -omega (y - yc)``, ``v = omega (x - xc)``, ``w = 0``;
    ``A = (0, 0, -omega ((x - xc)^2 + (y - yc)^2) / 2)``.

    Enright et al. 2002's slotted sphere: ``omega = pi / 314`` about (50, 50), one
    revolution in 628 time units.
    """

    time_dependent = False
    description = "rigid rotation about an axis parallel to z"

    def __init__(self, omega: float = math.pi / 314.0, centre=(50.0, 50.0)):
        self.omega = float(omega)
        self.centre = (float(centre[0]), float(centre[1]))

    def velocity(self, x, y, z, t=0.0):
        x, y, z = _arrays(x, y, z)
        return (-self.omega * (y - self.centre[1]), self.omega * (x - self.centre[0]), np.zeros(x.shape))

    def vector_potential(self, x, y, z, t=0.0):
        x, y, z = _arrays(x, y, z)
        zero = np.zeros(x.shape)
        return (zero, zero, -0.5 * self.omega * ((x - self.centre[0]) ** 2 + (y - self.centre[1]) ** 2))

    def exact_motion(self, t):
        return RigidMotion3D(self.omega * t, self.centre, (0.0, 0.0, 0.0))


class Deformation3D(VelocityField3D):
    """LeVeque's 3D deformation field without its time factor (LeVeque 1996, SIAM J. Numer. Anal. 33:627).

    ``u = 2 sin^2(pi x) sin(2 pi y) sin(2 pi z)``,
    ``v = -sin(2 pi x) sin^2(pi y) sin(2 pi z)``,
    ``w = -sin(2 pi x) sin(2 pi y) sin^2(pi z)``.

    It is the sum of two 2D single vortices, one in the x-y planes with stream
    function ``psi_1 = sin^2(pi x) sin^2(pi y) sin(2 pi z) / pi`` and one in the
    x-z planes with ``psi_2 = sin^2(pi x) sin(2 pi y) sin^2(pi z) / pi``, so
    ``A = (0, -psi_2, psi_1)``: ``curl A = (d psi_1/dy + d psi_2/dz, -d psi_1/dx,
    -d psi_2/dx)``, which is the field above.
    """

    time_dependent = False
    description = "LeVeque's steady 3D deformation"

    def velocity(self, x, y, z, t=0.0):
        x, y, z = np.asarray(x), np.asarray(y), np.asarray(z)
        sx, sy, sz = np.sin(np.pi * x), np.sin(np.pi * y), np.sin(np.pi * z)
        s2x, s2y, s2z = np.sin(2 * np.pi * x), np.sin(2 * np.pi * y), np.sin(2 * np.pi * z)
        return 2.0 * sx * sx * s2y * s2z, -s2x * sy * sy * s2z, -s2x * s2y * sz * sz

    def vector_potential(self, x, y, z, t=0.0):
        x, y, z = _arrays(x, y, z)
        sx, sy, sz = np.sin(np.pi * x), np.sin(np.pi * y), np.sin(np.pi * z)
        psi1 = sx * sx * sy * sy * np.sin(2 * np.pi * z) / np.pi
        psi2 = sx * sx * np.sin(2 * np.pi * y) * sz * sz / np.pi
        return np.zeros(x.shape), -psi2, psi1


class LeVequeDeformation(_Periodic, SeparableField3D):
    """LeVeque's 3D deformation, ``u = g(t) u_s(x)`` with ``g = cos(pi t / T)`` (LeVeque 1996; Enright et al. 2002).

    A sphere is drawn out into a sheet, most deformed at ``t = T / 2``, and comes
    back at ``t = T``, where ``int_0^T g dt`` vanishes. Separable
    (:class:`Deformation3D` times ``g``).
    """

    description = "LeVeque 3D deformation, u ~ cos(pi t / T), back at t = T"

    def __init__(self, period: float = 3.0):
        super().__init__("period", period, Deformation3D())
