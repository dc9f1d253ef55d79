"""Published shape errors for the presets, as data, each with its error definition and source.

Three definitions are in use, and a value is only compared with ours on its own:

- ``"normalised"``: Rudman 1997's E = sum |C - C_exact| / sum C_exact(t = 0)
  (``l1_error`` in trackbench's netCDF);
- ``"absolute"``: Rider & Kothe 1998's sum |C - C_exact| dx dy (Xie & Xiao 2017,
  eq. 34; ``l1_error_abs``);
- ``"absolute-3d"``: its 3D form, sum |C - C_exact| dx dy dz (``l1_error_abs`` of a
  3D run), for the 3D cases of :mod:`.presets3d` (:data:`PUBLISHED_3D`).

Sources:

- Rudman, M. 1997, Volume-tracking methods for interfacial flow calculations,
  Int. J. Numer. Meth. Fluids 24:671-691.
- Rider, W. J. & Kothe, D. B. 1998, Reconstructing volume tracking, J. Comput.
  Phys. 141:112-152.
- Xie, B. & Xiao, F. 2017, Toward efficient and accurate interface capturing on
  arbitrary hybrid unstructured grids: the THINC method with quadratic surface
  representation and Gaussian quadrature, J. Comput. Phys. 349:415-440
  (doi 10.1016/j.jcp.2017.08.028), Tables 7-10, which quote the older figures
  beside their own; Table 12 holds LeVeque's 3D deformation.
- DLR-RY/TwoPhaseFlow (isoAdvector and plicRDF in OpenFOAM), the stored
  expected results of its test suite (``testsuite/advection/test-Leveque``).

``tracker`` names the trackbench method that the row is the published figure
of (same method family and error definition); rows with ``tracker = None``
(other methods) are shown as the state of the art, not as targets.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Definitions of the error forms, keyed as in :attr:`PublishedValue.definition`.
DEFINITIONS = {
    "normalised": "E = sum |C - C_exact| / sum C_exact(t = 0) (Rudman 1997)",
    "absolute": "sum |C - C_exact| dx dy (Rider & Kothe 1998)",
    "absolute-3d": "sum |C - C_exact| dx dy dz (the absolute form with cell volumes; Xie & Xiao 2017, Table 12; "
                   "TwoPhaseFlow's volumeFractionError, domainIntegrate |alpha - alpha_exact|)",
}
#: The dataset variable that holds each definition.
VARIABLE = {"normalised": "l1_error", "absolute": "l1_error_abs", "absolute-3d": "l1_error_abs"}


@dataclass(frozen=True)
class PublishedValue:
    """One published error: ``value`` on ``case`` at ``n`` x ``n`` by ``method``."""

    case: str
    n: int
    method: str
    value: float
    definition: str
    source: str
    table: str
    tracker: str | None = None
    note: str = ""

    def __post_init__(self):
        if self.definition not in DEFINITIONS:
            raise ValueError(f"definition must be one of {', '.join(DEFINITIONS)}, got {self.definition!r}")

    @property
    def variable(self) -> str:
        return VARIABLE[self.definition]


_XX = "Xie & Xiao 2017"


def _rows(case, n, definition, source, table, entries):
    return [PublishedValue(case, n, method, value, definition, source, table, tracker, note)
            for method, value, tracker, note in entries]


PUBLISHED: list = []
PUBLISHED += _rows("rudman-zalesak", 200, "normalised", _XX, "Table 8", [
    ("Youngs (Rudman 1997)", 1.09e-2, "youngs", ""),
    ("FCT-VOF (Rudman 1997)", 3.29e-2, "fct", ""),
    ("SLIC (Rudman 1997)", 8.38e-2, None, ""),
    ("SOLA-VOF, Hirt-Nichols (Rudman 1997)", 9.62e-2, "hirt-nichols", ""),
    ("EMFPA-SIR (Lopez et al. 2004)", 8.74e-3, None, "the lowest found"),
    ("EMFPA/Puckett (Lopez et al. 2004)", 9.73e-3, None, ""),
    ("GPCA (Cervone et al. 2009)", 9.79e-3, None, ""),
    ("ELVIRA (Aulisa et al. 2003)", 1.00e-2, None, "compare youngs normal=elvira"),
    ("Stream/Youngs (Harvie & Fletcher 2000)", 1.07e-2, None, ""),
    ("THINC/SW", 1.34e-2, None, ""),
    ("THINC/QQ, Cartesian", 1.42e-2, None, ""),
    ("CICSAM", 2.02e-2, None, ""),
])
PUBLISHED += _rows("zalesak", 200, "normalised", _XX, "Table 7", [
    ("UMTHINC", 1.33e-2, None, "normalised by magnitude: as an absolute error it would be E = 0.23"),
    ("THINC/QQ", 1.67e-2, None, ""),
])
PUBLISHED += _rows("rudman-shear", 100, "normalised", _XX, "Table 10", [
    ("Youngs (Rudman 1997)", 3.85e-2, "youngs", ""),
    ("FCT-VOF (Rudman 1997)", 1.44e-1, "fct", ""),
    ("Hirt-Nichols (Rudman 1997)", 1.09e-1, "hirt-nichols", ""),
    ("SLIC (Rudman 1997)", 9.02e-2, None, ""),
    ("THINC/WLIC", 4.03e-2, None, ""),
])
for _n, _values in ((32, (4.78e-2, 3.61e-2, 3.72e-2, 3.77e-2, 6.70e-2)),
                    (64, (6.96e-3, 1.00e-2, 6.79e-3, 6.58e-3, 1.52e-2)),
                    (128, (1.44e-3, 2.16e-3, 1.18e-3, 1.07e-3, 3.06e-3))):
    PUBLISHED += _rows("single-vortex", _n, "absolute", _XX, "Table 9", [
        ("Rider-Kothe/Puckett (Rider & Kothe 1998)", _values[0], None, "compare youngs normal=elvira"),
        ("Stream/Youngs (Harvie & Fletcher 2000)", _values[1], "youngs", ""),
        ("Stream/Puckett (Harvie & Fletcher 2000)", _values[2], None, ""),
        ("EMFPA/Puckett (Lopez et al. 2004)", _values[3], None, ""),
        ("THINC/QQ", _values[4], None, ""),
    ])


def _select(rows, **wanted) -> list:
    """The rows whose every named field equals its wanted value (None: any), in table order."""
    return [r for r in rows if all(v is None or getattr(r, k) == v for k, v in wanted.items())]


def published(case: str | None = None, n: int | None = None, tracker: str | None = None) -> list:
    """The rows for ``case`` (and ``n``, and ``tracker``), in table order."""
    return _select(PUBLISHED, case=case, n=n, tracker=tracker)


def published_cases() -> list:
    """Cases with published values, in table order."""
    return list(dict.fromkeys(r.case for r in PUBLISHED))


# ----------------------------------------------------------------------------------------------- 3D
# The 3D cases (:mod:`.presets3d`) are not in PRESETS yet, so their values live in a list of their own.


@dataclass(frozen=True)
class PublishedValue3D(PublishedValue):
    """A published 3D error, with the output time it is taken at and whether it was checked here.

    ``verified`` is True where the figure was read in the source itself (``checked``
    says where) and False where only a second-hand copy was at hand (``checked``
    says what could not be read); wherever a row is shown, an unverified one says so.
    """

    time: float | None = None
    verified: bool = False
    checked: str = ""


_TPF = "DLR-RY/TwoPhaseFlow test suite"
_TPF_FILE = ("DLR-RY/TwoPhaseFlow, testsuite/advection/test-Leveque/expected_results.csv (commit d34095d, 2021-10-04): "
             "err_shape at t = 3, the row written at endTime of volumeFractionError (domainIntegrate "
             "|alpha - alphaExact|, alphaExact by a cut-cell fit of the sphere's level set at the mesh points), "
             "maxAlphaCo 0.5; the 'isoAlpha' reconstruction of isoAdvector, and plicRDF")
_XX_UNREAD = ("second-hand: the figure as quoted for Xie & Xiao 2017's Table 12; the table itself could not be "
              "read when this row was entered")

PUBLISHED_3D: list = []
for _n, _values in ((32, (7.47e-3, 6.92e-3, 7.85e-3, 7.44e-3, 6.22e-3)),
                    (64, (2.77e-3, 2.43e-3, 2.75e-3, 2.79e-3, 1.57e-3)),
                    (128, (8.14e-4, 6.37e-4, 7.41e-4, 7.14e-4, 4.04e-4))):
    for _method, _value, _tracker in zip(("Youngs (Jofre et al. 2014)", "LVIRA (Jofre et al. 2014)",
                                          "RK-3D (Hernandez et al. 2008)", "FMFPA-3D", "THINC/QQ"),
                                         _values, ("youngs", None, None, None, None)):
        PUBLISHED_3D.append(PublishedValue3D("leveque-deformation", _n, _method, _value, "absolute-3d", _XX,
                                             "Table 12", _tracker, time=3.0, verified=False, checked=_XX_UNREAD))
for _n, _iso, _rdf in ((32, 8.636e-3, 7.743e-3), (64, 3.418e-3, 3.079e-3), (128, 5.430e-4, 6.967e-4)):
    PUBLISHED_3D += [
        PublishedValue3D("leveque-deformation", _n, "isoAdvector (isoAlpha)", _iso, "absolute-3d", _TPF,
                         "expected_results.csv", None, time=3.0, verified=True, checked=_TPF_FILE),
        PublishedValue3D("leveque-deformation", _n, "plicRDF", _rdf, "absolute-3d", _TPF,
                         "expected_results.csv", None, time=3.0, verified=True, checked=_TPF_FILE),
    ]


def published_3d(case: str | None = None, n: int | None = None, tracker: str | None = None,
                 verified: bool | None = None) -> list:
    """The 3D rows for ``case`` (and ``n``, ``tracker``, and ``verified``), in table order."""
    return _select(PUBLISHED_3D, case=case, n=n, tracker=tracker, verified=verified)
