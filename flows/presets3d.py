"""Named 3D cases, as data. Names are a contract; each entry names its sources.

- ``leveque-deformation``: LeVeque 1996 (SIAM J. Numer. Anal. 33:627)'s
  deformation field as Enright et al. 2002 (J. Comput. Phys. 183:83) run it: a
  sphere of radius 0.15 at (0.35, 0.35, 0.35) in [0, 1]^3, u ~ cos(pi t / 3),
  most deformed at T/2 = 1.5 and back at T = 3. Errors are published at 32^3,
  64^3 and 128^3 (Xie & Xiao 2017, Table 12; DLR's TwoPhaseFlow test suite,
  whose ``testsuite/advection/test-Leveque`` has this sphere, T = 3 and outputs
  at 1.5 and 3).
- ``enright-slotted-sphere``: Enright et al. 2002's 3D Zalesak disk in their
  units: [0, 100]^3 at 100^3, a sphere of radius 15 at (50, 75, 50) with a slot
  5 wide and 25 long through it along z (see :class:`.SlottedSphere` for the
  reading of the slot), turned about the z-parallel axis through (50, 50) at
  omega = pi / 314: one revolution is t = 628.
- ``translation-3d``: LeVeque's sphere translated along the diagonal by 0.25 in
  each direction (8 / 16 / 32 cells at 32 / 64 / 128) and back: a smoke test. At
  a Courant number of 1 per face component a split VOF shifts whole cells and
  returns the body to round-off; at the default 0.25 it measures how much of
  the shape a scheme keeps over a short run.

These cases are not in :data:`flows.presets.PRESETS`: the run loop takes them
once 3D trackers exist.
"""
from __future__ import annotations

import math

from .case3d import Case3D
from ..names import lookup
from .shapes3d import SlottedSphere, Sphere
from .velocity3d import LeVequeDeformation, ReversingTranslation3D, Rotation3D

PRESETS_3D: dict[str, Case3D] = {}


def _add(case: Case3D):
    PRESETS_3D[case.name] = case


_add(Case3D(
    "leveque-deformation", LeVequeDeformation(3.0), Sphere((0.35, 0.35, 0.35), 0.15),
    times=(1.5, 3.0), n=64, grids=(32, 64, 128), cfl=0.25,
    description="LeVeque 1996 deformation (Enright et al. 2002): sphere r 0.15 at (0.35, 0.35, 0.35), "
                "u ~ cos(pi t / 3), outputs at T/2 and T = 3",
    sources=(
        "LeVeque 1996, SIAM J. Numer. Anal. 33:627-665: the field and g(t) = cos(pi t / T)",
        "Enright, Fedkiw, Ferziger & Mitchell 2002, J. Comput. Phys. 183:83-116: sphere r 0.15 at "
        "(0.35, 0.35, 0.35), T = 3",
        "DLR-RY/TwoPhaseFlow testsuite/advection/test-Leveque (setAlphaFieldDict, controlDict, fvSolution): "
        "radius 0.15, origin (0.35 0.35 0.35), spirallingFlow 3, endTime 3, writeInterval 1.5, grids 32/64/128",
        "Xie & Xiao 2017, J. Comput. Phys. 349:415-440, Table 12: errors at 32^3, 64^3, 128^3",
    )))
_add(Case3D(
    "enright-slotted-sphere", Rotation3D(math.pi / 314.0, (50.0, 50.0)),
    SlottedSphere((50.0, 75.0, 50.0), 15.0, slot_width=5.0, slot_length=25.0),
    times=(314.0, 628.0), domain=(0.0, 100.0, 0.0, 100.0, 0.0, 100.0), n=100, grids=(100,), cfl=0.25,
    description="Enright et al. 2002 Zalesak sphere: r 15 at (50, 75, 50) in [0, 100]^3, slot 5 wide and 25 long "
                "through z, omega pi/314 about (50, 50), one revolution t = 628",
    sources=(
        "Enright, Fedkiw, Ferziger & Mitchell 2002, J. Comput. Phys. 183:83-116: the sphere, its slot, the rotation "
        "u = (pi/314)(50 - y), v = (pi/314)(x - 50), w = 0 and the 100^3 grid",
        "Mitchell, ToolboxLS shapeZalesakDisk: the slot through the sphere along the third axis, width r/3, "
        "length 5r/3 from the bottom (the reading used here)",
        "Xie & Xiao 2017, J. Comput. Phys. 349:415-440, Table 11",
    )))
_add(Case3D(
    "translation-3d", ReversingTranslation3D(1.0, 1.0, 1.0, reverse_at=0.25), Sphere((0.35, 0.35, 0.35), 0.15),
    times=(0.25, 0.5), n=32, grids=(32, 64, 128), cfl=0.25,
    description="LeVeque's sphere translated by (0.25, 0.25, 0.25) with u = (1, 1, 1) and back at t = 0.5 "
                "(a smoke test)",
    sources=("trackbench: a smoke test on LeVeque's sphere (whole-cell shifts at 32, 64, 128)",)))


def case_names_3d() -> list:
    return sorted(PRESETS_3D)


def get_case_3d(name: str) -> Case3D:
    """Look a 3D preset up by name, with a "did you mean" hint."""
    return lookup(PRESETS_3D, name, "3D case")
