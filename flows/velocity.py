"""Prescribed velocity fields (Li et al. 2011, section 2; Rudman 1997).

Convention for the stream function: ``u = d(psi)/dy``, ``v = -d(psi)/dx``.
Where a field has one, grid trackers take face fluxes from differences of psi at
cell corners (:meth:`VelocityField.face_velocities`), so the discrete field is
divergence-free to round-off.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class RigidMotion:
    """The map ``x -> R(angle) (x - centre) + centre + offset``.

    Used to carry an exact shape along a flow whose solution is a rigid motion.
    The turn is in the x-y plane; with a third offset component
    (:class:`~flows.velocity3d.RigidMotion3D`) the map takes and returns a z too,
    shifted by it.
    """

    angle: float = 0.0
    centre: tuple = (0.0, 0.0)
    offset: tuple = (0.0, 0.0)

    @property
    def is_identity(self) -> bool:
        return self.angle == 0.0 and tuple(self.offset) == (0.0,) * len(self.offset)

    def apply(self, x, y, *z):
        c, s = math.cos(self.angle), math.sin(self.angle)
        xr, yr = np.asarray(x) - self.centre[0], np.asarray(y) - self.centre[1]
        return (c * xr - s * yr + self.centre[0] + self.offset[0],
                s * xr + c * yr + self.centre[1] + self.offset[1], *(np.asarray(w) + self.offset[2] for w in z))

    def invert(self, x, y, *z):
        c, s = math.cos(self.angle), math.sin(self.angle)
        xr = np.asarray(x) - self.centre[0] - self.offset[0]
        yr = np.asarray(y) - self.centre[1] - self.offset[1]
        return (c * xr + s * yr + self.centre[0], -s * xr + c * yr + self.centre[1],
                *(np.asarray(w) - self.offset[2] for w in z))


#: Interior times, as fractions of the run, at which declarations are checked (irrational, so no
#: period is hit by accident); in 2D and 3D alike.
_CHECK_FRACTIONS = (0.1234567, 0.2718282, 0.3141593, 0.5772157, 0.6931472, 0.8414710)


def check_time_declarations(field, sample, t_end=1.0, rtol=1e-9) -> int:
    """Refuse a field whose declared time dependence is false; return the number of times compared.

    Dimension-generic: ``sample(f, t)`` returns the velocity of field ``f`` at
    time ``t`` on a fixed lattice, stacked into one array. Times are the ends
    and interior times at irrational fractions of ``[0, t_end]``, breakpoints
    excluded. Two times with the same ``field_key`` must give the same velocity,
    and a ``separable`` field must equal ``a(t)`` times its steady part.

    Raises
    ------
    ValueError
        Naming the two times and the largest difference.
    """
    times = [0.0] + [t_end * f for f in _CHECK_FRACTIONS] + [t_end]
    stops = sorted(field.breakpoints(t_end))
    times = [t for t in times if all(abs(t - b) > 1e-9 * max(1.0, t_end) for b in stops)]
    values = {t: sample(field, t) for t in times}
    scale = max(float(np.abs(w).max()) for w in values.values()) or 1.0
    name = type(field).__name__
    seen = {}
    for t in times:
        key = field.field_key(t)
        if key in seen:
            diff = float(np.abs(values[t] - values[seen[key]]).max())
            if diff > rtol * scale:
                why = ("declares time_dependent = False" if not field.time_dependent
                       else f"gives the same field_key ({key!r})")
                raise ValueError(
                    f"velocity field {name} {why} at t = {seen[key]:.6g} and t = {t:.6g}, but its velocity "
                    f"differs by {diff:.3g} (max |u| {scale:.3g}); a field is time-dependent unless it is not: "
                    f"remove the declaration, or make field_key tell the pieces apart")
        else:
            seen[key] = t
    sep = field.separable()
    if sep is not None:
        steady, amplitude = sep
        base = sample(steady, 0.0)
        for t in times:
            diff = float(np.abs(values[t] - float(amplitude(t)) * base).max())
            if diff > rtol * scale:
                raise ValueError(
                    f"velocity field {name} declares itself separable, but at t = {t:.6g} its velocity differs "
                    f"from amplitude(t) x its steady part by {diff:.3g} (max |u| {scale:.3g})")
    return len(times)



class VelocityField(ABC):
    """A prescribed, incompressible 2D velocity field.

    Subclasses implement :meth:`velocity` (vectorised over numpy arrays), and may
    implement :meth:`stream_function`.

    The time-dependence contract
    ----------------------------
    A field is **time-dependent unless it declares otherwise**: a subclass that
    says nothing is evaluated afresh at every time level a tracker asks for, and
    nothing about it is cached. A field declares more in one of three ways:

    - ``time_dependent = False``: the same at every time (face fluxes are
      computed once);
    - :meth:`field_key`: piecewise steady, a hashable equal at two times exactly
      when the field is the same there (:class:`ReversingShear`: the sign); list
      the jump times in :meth:`breakpoints` so that a time loop lands on them;
    - :meth:`separable`: ``u(x, t) = a(t) u_s(x)`` with a steady ``u_s``
      (:class:`SeparableField`); the steady face fluxes are computed once and
      scaled by ``a(t)``.

    Grid trackers read a field through its :meth:`sampler`, which honours these
    declarations and keeps the caches (:mod:`trackbench.flows.sampler`).

    A declaration that is false gives silently wrong answers, so
    :meth:`check_declarations` samples the field at several times and refuses a
    field whose velocity differs between two times its declaration calls equal;
    :func:`trackbench.compare.run_case` calls it before every run.
    """

    #: The identity motion of the field's space (:meth:`exact_motion` where the body is back).
    _IDENTITY = RigidMotion()
    #: False only for a field that is the same at every time. The default, True, is the safe one.
    time_dependent: bool = True
    #: Short description shown in ``trackbench list``.
    description: str = ""

    @abstractmethod
    def velocity(self, x, y, t=0.0):
        """Velocity ``(u, v)`` at points ``(x, y)`` and time ``t``."""

    def stream_function(self, x, y, t=0.0):
        """Stream function psi with ``u = dpsi/dy``, ``v = -dpsi/dx``; None if not known."""
        return None

    @property
    def has_stream_function(self) -> bool:
        return type(self).stream_function is not VelocityField.stream_function

    def breakpoints(self, t_end: float) -> list:
        """Times in (0, t_end) where the field changes discontinuously."""
        return []

    def field_key(self, t: float):
        """A hashable that is equal at two times exactly when the field is the same.

        Lets grid trackers cache face fluxes: a steady field returns a constant,
        a piecewise-constant one (ReversingShear) the piece it is in, and any
        other field (the default) the time itself, so nothing is reused.
        """
        return t if self.time_dependent else 0

    def separable(self):
        """``(steady, amplitude)`` when ``u(x, t) = amplitude(t) * steady.velocity(x)``, else None.

        ``steady`` is a VelocityField with ``time_dependent = False`` and
        ``amplitude`` a function of t returning a float. Grid trackers then take
        face fluxes from the steady field once and scale them per step.
        """
        return None

    def check_declarations(self, domain=(0.0, 1.0, 0.0, 1.0), t_end=1.0, points=9, rtol=1e-9):
        """Refuse a field whose declared time dependence is false; return the number of times compared.

        Samples the velocity on a ``points`` x ``points`` lattice in ``domain`` (``points^3`` in 3D) at
        times spread over ``[0, t_end]`` (the ends, breakpoints excluded, and
        interior times at irrational fractions so that no period is hit by
        accident). Two times with the same :meth:`field_key` must give the same
        velocity; a :meth:`separable` field must equal ``a(t)`` times its steady
        part at every sampled time.

        Raises
        ------
        ValueError
            Naming the two times and the largest difference.
        """
        axes = [np.linspace(domain[2 * a], domain[2 * a + 1], points) for a in range(len(domain) // 2)]
        lattice = np.meshgrid(*axes[::-1], indexing="ij")[::-1]      # (X, Y[, Z])

        def sample(field, t):
            return np.stack([np.broadcast_to(np.asarray(c, dtype=float), lattice[0].shape)
                             for c in field.velocity(*lattice, t)])

        return check_time_declarations(self, sample, t_end, rtol)

    def exact_motion(self, t: float):
        """The rigid motion that maps the t = 0 body onto the body at ``t``, or None.

        None means no exact solution is known at ``t``.
        """
        return None

    def max_speed(self, grid, t=0.0) -> float:
        """Largest speed sampled at the grid's cell corners and centres."""
        speeds = []
        for points in (grid.corners(), grid.centres()):
            c = [np.broadcast_to(np.asarray(v, dtype=float), points[0].shape) for v in self.velocity(*points, t)]
            speeds.append(float((np.hypot(*c) if len(c) == 2 else np.sqrt(sum(v * v for v in c))).max()))
        return max(speeds)

    def sampler(self, grid):
        """The :class:`~trackbench.flows.sampler.Sampler` that grid trackers read this field through on
        ``grid`` (face velocities, Courant numbers, node velocities; the declarations above honoured)."""
        from .sampler import Sampler

        return Sampler(self, grid)

    def face_velocities(self, grid, t=0.0):
        """Face-averaged normal velocities on the grid's faces.

        Returns
        -------
        u_face : ndarray, shape (ny, nx + 1)
            Mean of u over each vertical face ``x = x_faces[i]``.
        v_face : ndarray, shape (ny + 1, nx)
            Mean of v over each horizontal face ``y = y_faces[j]``.

        Notes
        -----
        With a stream function these are exact face averages,
        ``u_face = (psi(top) - psi(bottom)) / dy``, and the discrete divergence
        of every cell vanishes to round-off. Without one, the face midpoint
        value is used (second order, not exactly solenoidal).
        """
        Xc, Yc = grid.corners()
        psi = self.stream_function(Xc, Yc, t)
        if psi is not None:
            psi = np.broadcast_to(psi, Xc.shape)
            u_face = (psi[1:, :] - psi[:-1, :]) / grid.dy
            v_face = -(psi[:, 1:] - psi[:, :-1]) / grid.dx
            return np.ascontiguousarray(u_face), np.ascontiguousarray(v_face)
        Xu, Yu = np.meshgrid(grid.x_faces, grid.y)
        Xv, Yv = np.meshgrid(grid.x, grid.y_faces)
        u_face = np.broadcast_to(self.velocity(Xu, Yu, t)[0], Xu.shape)
        v_face = np.broadcast_to(self.velocity(Xv, Yv, t)[1], Xv.shape)
        return np.ascontiguousarray(u_face, dtype=float), np.ascontiguousarray(v_face, dtype=float)

    def __repr__(self):
        fields = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.startswith("_"))
        return f"{type(self).__name__}({fields})"


class Translation(VelocityField):
    """Constant translation, ``(u, v) = (u, v)`` (Li et al. 2011, section 2.1)."""

    time_dependent = False
    description = "constant translation (u, v)"

    def __init__(self, u: float = 0.5, v: float = -0.5):
        self.u, self.v = float(u), float(v)

    def velocity(self, x, y, t=0.0):
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.full(shape, self.u), np.full(shape, self.v)

    def stream_function(self, x, y, t=0.0):
        return self.u * np.asarray(y) - self.v * np.asarray(x)

    def exact_motion(self, t):
        return RigidMotion(0.0, (0.0, 0.0), (self.u * t, self.v * t))


class Rotation(VelocityField):
    """Rigid rotation, ``u = -omega (y - yc)``, ``v = omega (x - xc)`` (Li et al. 2011, section 2.2)."""

    time_dependent = False
    description = "rigid rotation about a centre"

    def __init__(self, omega: float = math.pi, centre=(0.5, 0.5)):
        self.omega = float(omega)
        self.centre = (float(centre[0]), float(centre[1]))

    def velocity(self, x, y, t=0.0):
        return (-self.omega * (np.asarray(y) - self.centre[1]),
                self.omega * (np.asarray(x) - self.centre[0]))

    def stream_function(self, x, y, t=0.0):
        return -0.5 * self.omega * ((np.asarray(x) - self.centre[0]) ** 2 + (np.asarray(y) - self.centre[1]) ** 2)

    def exact_motion(self, t):
        return RigidMotion(self.omega * t, self.centre, (0.0, 0.0))


class SineVortex(VelocityField):
    """The steady cellular vortex ``psi = sin(pi x) sin(pi y) / pi`` on the unit square (Rudman 1997).

    ``u = sin(pi x) cos(pi y)``, ``v = -cos(pi x) sin(pi y)``.
    """

    time_dependent = False
    description = "steady vortex psi = sin(pi x) sin(pi y) / pi"

    def velocity(self, x, y, t=0.0):
        x, y = np.asarray(x), np.asarray(y)
        return (np.sin(np.pi * x) * np.cos(np.pi * y), -np.cos(np.pi * x) * np.sin(np.pi * y))

    def stream_function(self, x, y, t=0.0):
        return np.sin(np.pi * np.asarray(x)) * np.sin(np.pi * np.asarray(y)) / np.pi


class DeformingVortex(VelocityField):
    """The steady single vortex ``psi = sin^2(pi x) sin^2(pi y) / pi`` (Bell, Colella & Glaz 1989;
    Rider & Kothe 1998, eq. 20 without its time factor).

    ``u = sin^2(pi x) sin(2 pi y)``, ``v = -sin(2 pi x) sin^2(pi y)``.
    """

    time_dependent = False
    description = "steady single vortex psi = sin^2(pi x) sin^2(pi y) / pi"

    def velocity(self, x, y, t=0.0):
        x, y = np.asarray(x), np.asarray(y)
        return (np.sin(np.pi * x) ** 2 * np.sin(2 * np.pi * y), -np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2)

    def stream_function(self, x, y, t=0.0):
        return (np.sin(np.pi * np.asarray(x)) * np.sin(np.pi * np.asarray(y))) ** 2 / np.pi


class SeparableField(VelocityField):
    """A steady field times an amplitude: ``u(x, t) = a(t) u_s(x)``.

    Parameters
    ----------
    steady : VelocityField
        ``u_s``; must declare ``time_dependent = False``.
    amplitude : callable, optional
        ``a(t)`` returning a float; subclasses may override :meth:`amplitude` instead.

    Notes
    -----
    The stream function is ``a(t) psi_s``, so face fluxes stay exactly solenoidal,
    and grid trackers take the steady part's face fluxes once and scale them by
    ``a(t)`` at each step (:meth:`separable`). The exact solution is the initial
    body wherever ``A(t) = integral of a from 0 to t`` vanishes; subclasses say
    where (:meth:`exact_motion`).
    """

    def __init__(self, steady: VelocityField, amplitude=None):
        if not isinstance(steady, VelocityField) or steady.time_dependent:
            raise TypeError("SeparableField needs a steady VelocityField (time_dependent = False)")
        self._steady = steady
        if amplitude is not None:
            if not callable(amplitude):
                raise TypeError("amplitude must be a function of t")
            self._amplitude = amplitude

    def amplitude(self, t) -> float:
        """``a(t)``."""
        return float(self._amplitude(t))

    def separable(self):
        return self._steady, self.amplitude

    def velocity(self, x, y, t=0.0):
        a = self.amplitude(t)
        u, v = self._steady.velocity(x, y)
        return a * np.asarray(u), a * np.asarray(v)

    def stream_function(self, x, y, t=0.0):
        psi = self._steady.stream_function(x, y)
        return None if psi is None else self.amplitude(t) * np.asarray(psi)

    @property
    def has_stream_function(self) -> bool:
        return self._steady.has_stream_function

    def face_velocities(self, grid, t=0.0):
        a = self.amplitude(t)
        return tuple(a * f for f in self._steady.face_velocities(grid))

    def max_speed(self, grid, t=0.0) -> float:
        return abs(self.amplitude(t)) * self._steady.max_speed(grid)

    def __repr__(self):
        fields = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.startswith("_"))
        return f"{type(self).__name__}({fields or repr(self._steady)})"


class _ComesBack:
    """A separable field whose body is back where it started at ``t = 0`` and at :meth:`_back_at`.

    Its one parameter (``reverse_at``, ``period``) is a time, positive and finite.
    """

    def __init__(self, name, value, steady):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be positive and finite, got {value!r}")
        setattr(self, name, float(value))
        super().__init__(steady)

    def exact_motion(self, t):
        if abs(t) < 1e-12 or abs(t - self._back_at()) < 1e-9 * max(1.0, t):
            return self._IDENTITY
        return None


class _Reversing(_ComesBack):
    """The amplitude ``s(t) = 1`` before ``reverse_at`` and ``-1`` after, of a separable field: piecewise
    steady (its :meth:`field_key` is ``s``), with one breakpoint; the body is back at ``2 reverse_at``."""

    def _back_at(self):
        return 2.0 * self.reverse_at

    def amplitude(self, t):
        return 1.0 if t < self.reverse_at else -1.0

    def field_key(self, t):
        return self.amplitude(t)

    def breakpoints(self, t_end):
        return [self.reverse_at] if 0.0 < self.reverse_at < t_end else []


class _Periodic(_ComesBack):
    """The amplitude ``cos(pi t / T)`` of a separable field: its integral vanishes at ``t = T``, where the body
    is back."""

    def _back_at(self):
        return self.period

    def amplitude(self, t):
        return math.cos(math.pi * t / self.period)


class ReversingShear(_Reversing, SeparableField):
    """Reversing single-vortex shear (Rudman 1997; Li et al. 2011, section 2.3).

    ``u = s(t) sin(pi x) cos(pi y)``, ``v = -s(t) cos(pi x) sin(pi y)``, with
    ``s = 1`` for ``t < reverse_at`` and ``s = -1`` after, so the body returns to
    its initial shape at ``t = 2 reverse_at``. Piecewise steady (its
    :meth:`field_key` is ``s``) and separable (:class:`SineVortex` times ``s``).
    """

    description = "single vortex, reversed at t = reverse_at"

    def __init__(self, reverse_at: float = 1.0):
        super().__init__("reverse_at", reverse_at, SineVortex())  # undone only at t = 0 and t = 2 reverse_at


class SingleVortex(_Periodic, SeparableField):
    """Rider & Kothe's single vortex (J. Comput. Phys. 141:112, 1998, sec. 4.2, eq. 20):
    ``psi = sin^2(pi x) sin^2(pi y) cos(pi t / T) / pi`` on the unit square.

    A circle is drawn out into a filament that winds about the centre and comes
    back at ``t = T``, where ``integral of cos(pi t / T)`` vanishes. Separable
    (:class:`DeformingVortex` times ``cos(pi t / T)``).
    """

    description = "Rider-Kothe single vortex, psi ~ cos(pi t / T), back at t = T"

    def __init__(self, period: float = 8.0):
        super().__init__("period", period, DeformingVortex())
