"""Named cases. Names are a contract; each ``description`` names its source.

- ``paper-translation``, ``paper-zalesak``, ``paper-shear``: Li et al. 2011 (J.
  Hydrodynamics 23(4):447), section 2, on the unit square at 100^2 with dt = 0.001.
- ``rudman-zalesak``: Rudman 1997 (Int. J. Numer. Meth. Fluids 24:671)'s slotted
  disk, as reproduced by Xie & Xiao 2017 (J. Comput. Phys. 349:415, sec. 3.4):
  [0, 4]^2 at 200^2, a disk of radius 0.5 at (2, 2.75) minus the slot
  |x - 2| <= 0.06, y <= 2.85 (25 cells of radius, a 6 x 30-cell slot), rigid
  rotation u = -0.5 (y - 2), v = 0.5 (x - 2) for one revolution (T = 4 pi) at a
  Courant number of 0.25 per face component.
- ``zalesak``: Zalesak 1979's disk scaled to the unit square (Enright et al. 2002;
  Xie & Xiao 2017, Table 7): radius 0.15 at (0.5, 0.75), slot 0.05 x 0.25, one
  revolution about (0.5, 0.5); 30 cells of radius at 200^2.
- ``rudman-shear``: Rudman 1997's shearing vortex (T = 10 pi on [0, pi]^2) on the
  unit square: T = 10, reversed at 5, 100^2, 0.25 per face component (2000 steps
  each way).
- ``single-vortex``: Rider & Kothe 1998 (J. Comput. Phys. 141:112), sec. 4.2: a
  circle of radius 0.15 at (0.5, 0.75) in psi = sin^2(pi x) sin^2(pi y)
  cos(pi t / 8) / pi, back at t = 8; published at 32^2, 64^2 and 128^2.

Time steps: the paper's presets (dt = 0.001) and Rudman's two (his fixed Courant number 0.25,
2513 and 2 x 2000 steps) keep fixed steps; ``zalesak`` and ``single-vortex``, whose sources publish
no step count, step adaptively (each step sized from the field's current Courant number,
:mod:`trackbench.trackers.timestep`; on the rigid rotation these are the fixed steps).

Published errors for these cases are in :mod:`.published`. To add a case,
append one entry to ``PRESETS``::

    PRESETS["my-case"] = Case("my-case", Rotation(), Circle((0.5, 0.75), 0.15),
                              times=(1.0, 2.0), n=128, cfl=0.25)
"""
from __future__ import annotations

import math

from ..names import lookup
from .case import Case
from .shapes import Circle, SlottedDisk, Square
from .velocity import ReversingShear, Rotation, SingleVortex, Translation

PRESETS: dict[str, Case] = {}


def _add(case: Case):
    PRESETS[case.name] = case


_add(Case("paper-translation", Translation(0.5, -0.5), Square((0.25, 0.75), 0.2),
          times=(0.5, 1.0), n=100, dt=0.001,
          description="Li et al. 2011 sec. 2.1: square side 0.2, (u, v) = (0.5, -0.5); centre from their Fig. 1"))
_add(Case("paper-zalesak", Rotation(math.pi, (0.5, 0.5)), SlottedDisk((0.5, 0.5), 0.4, 0.15, 0.5),
          times=(0.5, 1.0), n=100, dt=0.001,
          description="Li et al. 2011 sec. 2.2: disk r 0.4 at the rotation centre, slot 0.15 wide to the centre"))
_add(Case("paper-shear", ReversingShear(1.0), Circle((0.5, 0.3), 0.2),
          times=(1.0, 2.0), n=100, dt=0.001,
          description="Li et al. 2011 sec. 2.3: circle r 0.2 at (0.5, 0.3), Rudman's vortex reversed at t = 1"))
_add(Case("rudman-zalesak", Rotation(0.5, (2.0, 2.0)), SlottedDisk((2.0, 2.75), 0.5, 0.12, 2.85),
          times=(4 * math.pi,), domain=(0.0, 4.0, 0.0, 4.0), n=200, cfl=0.25, time_step="fixed",
          description="Rudman 1997 (Xie & Xiao 2017 sec. 3.4): [0, 4]^2, disk r 0.5 at (2, 2.75), slot 0.12 x 0.6, "
                      "omega 0.5 about (2, 2), one revolution"))
_add(Case("zalesak", Rotation(math.pi, (0.5, 0.5)), SlottedDisk((0.5, 0.75), 0.15, 0.05, 0.85),
          times=(2.0,), n=200, cfl=0.25,
          description="Zalesak 1979 on the unit square (Xie & Xiao 2017 Table 7): disk r 0.15 at (0.5, 0.75), "
                      "slot 0.05 x 0.25, one revolution"))
_add(Case("rudman-shear", ReversingShear(5.0), Circle((0.5, 0.2 * (math.pi + 1) / math.pi), 0.2),
          times=(5.0, 10.0), n=100, cfl=0.25, time_step="fixed",
          description="Rudman 1997 shearing vortex on the unit square: T = 10 (10 pi on [0, pi]^2), reversed at 5"))
_add(Case("single-vortex", SingleVortex(8.0), Circle((0.5, 0.75), 0.15),
          times=(4.0, 8.0), n=128, cfl=0.25,
          description="Rider & Kothe 1998 sec. 4.2: circle r 0.15 at (0.5, 0.75), psi ~ cos(pi t / 8), back at t = 8"))


def case_names() -> list:
    return sorted(PRESETS)


def get_case(name: str) -> Case:
    """Look a preset up by name, with a "did you mean" hint."""
    return lookup(PRESETS, name, "case")
