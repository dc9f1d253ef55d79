"""The solver's configuration: composed model objects, each contributing its terms.

:class:`SPHParams` holds the run's discretisation and time settings and one object per model:
the :class:`Fluid` (equation of state, viscosities), a wall model (:class:`ImageWall`, the
paper's repulsive and image particles, or :class:`AdamiWall`), a surface-tension model
(:class:`SplineTension`, the paper's; :class:`CSF`; :class:`PairCohesion`; or none),
:class:`DeltaSPH` (or none) and :class:`Shifting` (or none).  A field exists only on the model it
belongs to, so a setting of a model that is not in use cannot be given: it is refused with the
model it belongs to named.

Every field is one flat key, as ``trackbench droplet --set KEY=VALUE`` and the netCDF attributes
write it (the attributes hold the keys of the models in use): :meth:`SPHParams.parameters` gives
each as a :class:`trackbench.parameters.Parameter` with its type, range, description and unit.
``wall_model``, ``st_model`` choose the wall and surface-tension models, ``delta > 0`` and
``shift > 0`` switch delta-SPH and shifting on.
"""
from dataclasses import asdict, dataclass, field, fields, replace as _replace
import math

from trackbench.parameters import Parameter


def _f(default, doc, lo=0.0, hi=None, strict=False, choices=None):
    """A model field: its default, its one-line doc (with its unit in brackets) and its range."""
    return field(default=default, metadata=dict(doc=doc, lo=lo, hi=hi, strict=strict, choices=choices))


_REFLECT = ("mirror a fluid particle that crossed a wall line back and count it (n_wall_reflections): the "
            "Adami wall, and a paper wall of images without the Lennard-Jones force [switch]")


@dataclass(frozen=True)
class Fluid:
    """The weakly compressible liquid: Tait equation of state (Monaghan 1994 eq. 3.3; Li et al. 2011
    eq. 9), Morris et al. 1997 viscosity, Monaghan 1992 artificial viscosity, gravity."""
    rho0: float = _f(1000.0, "reference density [kg m-3]", strict=True)
    gamma: float = _f(7.0, "Tait exponent [1]", strict=True)
    v_max: float = _f(2.01, "expected largest speed, which sets c0 [m s-1]", strict=True)
    compression: float = _f(0.01, "allowed density variation drho / rho, which sets c0 [1]", 0.0, 1.0, True)
    c0: float = _f(0.0, "sound speed; 0: v_max / sqrt(compression) [m s-1]")
    p_atm: float = _f(0.0, "background pressure of the equation of state [Pa]", None)
    mu: float = _f(1.0e-3, "dynamic viscosity (Morris et al. 1997 eq. 8) [Pa s]")
    g: float = _f(9.81, "gravitational acceleration, along -y [m s-2]", None)
    alpha: float = _f(1.0, "artificial viscosity alpha (Monaghan 1992 eq. 4.1) [1]")
    beta: float = _f(2.0, "artificial viscosity beta [1]")
    phi_factor: float = _f(0.1, "artificial viscosity phi / h [1]")
    tensile_eps: float = _f(0.0, "artificial stress epsilon against the tensile instability "
                                 "(Monaghan 2000); 0: off [1]")


@dataclass(frozen=True)
class ImageWall:
    """The paper's wall (Li et al. 2011 sec. 1.5): Lennard-Jones repulsive particles on the wall
    (Monaghan 1994 eq. 4.1) and image particles of the fluid near it."""
    name = "paper"
    wall_force: bool = _f(True, "Lennard-Jones repulsive particles on the wall [switch]")
    images: bool = _f(True, "image particles of the fluid within 2h of the wall [switch]")
    image_velocity: str = _f("opposite", "velocity of an image: opposite (no slip, the paper) or mirror "
                                         "(free slip) [choice]", choices=("opposite", "mirror"))
    wall_d: float = _f(0.0, "Lennard-Jones strength D; 0: v_max^2 [m2 s-2]")
    wall_r0_factor: float = _f(1.0, "Lennard-Jones range r0 / dx [1]", strict=True)
    wall_n1: int = _f(12, "Lennard-Jones repulsive exponent n1 [1]", 1)
    wall_n2: int = _f(4, "Lennard-Jones attractive exponent n2 [1]", 1)
    wall_spacing: float = _f(0.0, "spacing of the wall particles; 0: the scene's [m]")
    wall_reflect: bool = _f(True, _REFLECT)

    @property
    def reflects(self):
        return self.wall_reflect and self.images and not self.wall_force


@dataclass(frozen=True)
class AdamiWall:
    """The generalised wall of Adami, Hu & Adams 2012 (J. Comput. Phys. 231:7057): dummy particles
    behind the wall line with a state extrapolated from the fluid (:mod:`sph.adami`)."""
    name = "adami"
    wall_layers: int = _f(3, "layers of dummy particles behind the wall line (the support 2h needs 3) [1]", 1, 8)
    wall_reflect: bool = _f(True, _REFLECT)
    wall_cohesion: str = _f("none", "with pair cohesion: none, balance (the near-wall cohesion in the dummies' "
                                    "force balance) or pressure (the dummies' pressure less the cohesive "
                                    "pressure the adhesion leaves unbalanced; 90 degrees only) [choice]",
                            choices=("none", "balance", "pressure"))

    @property
    def reflects(self):
        return self.wall_reflect


@dataclass(frozen=True)
class SplineTension:
    """The paper's surface tension (Li et al. 2011 sec. 1.3, eq. 6): p = p0 + sigma kappa, kappa from a
    cubic spline through the detected surface particles (:mod:`sph.surface`)."""
    name = "paper"
    sigma: float = _f(7.3e-4, "surface tension coefficient [N m-1]")
    st_support: bool = _f(True, "apply sigma kappa within the surface particles' kernel support too, as "
                                "the paper does [switch]")
    st_pressure: str = _f("add", "add sigma kappa to the pressure, or set the surface particles' pressure to "
                                 "p_atm + sigma kappa [choice]", choices=("add", "set"))
    surface_order: str = _f("x", "order of the surface particles along the spline: x (the paper) or angle "
                                 "about their centroid [choice]", choices=("x", "angle"))
    spline_smoothing: float = _f(0.0, "spline smoothing s = n (smoothing dx)^2; 0: interpolating [1]")
    kappa_clip: float = _f(1.0, "|kappa| <= kappa_clip / dx; 0: no cap [1]")
    surface_every: int = _f(1, "steps between surface searches [1]", 1)


@dataclass(frozen=True)
class CSF:
    """Continuum surface force on the detected surface particles (Brackbill, Kothe & Zemach 1992),
    curvature from the same spline (:func:`sph.surface.surface_force`)."""
    name = "csf"
    sigma: float = _f(0.0728, "surface tension coefficient [N m-1]")
    surface_order: str = _f("x", "order of the surface particles along the spline: x or angle [choice]",
                            choices=("x", "angle"))
    spline_smoothing: float = _f(0.0, "spline smoothing s = n (smoothing dx)^2; 0: interpolating [1]")
    kappa_clip: float = _f(1.0, "|kappa| <= kappa_clip / dx; 0: no cap [1]")
    surface_every: int = _f(1, "steps between surface searches [1]", 1)


@dataclass(frozen=True)
class PairCohesion:
    """Surface tension as a pairwise cohesive force with an exact energy (:mod:`sph.cohesion`)."""
    name = "pair"
    sigma: float = _f(0.0728, "surface tension coefficient [N m-1]")
    st_adhesion: float = _f(0.5, "adhesion to an Adami wall, cos(theta) = 2 a - 1; a wall of images is a "
                                 "symmetry plane (90 degrees, a = 0.5) [1]", 0.0, 1.0)


@dataclass(frozen=True)
class DeltaSPH:
    """delta-SPH density diffusion (:func:`sph.terms.density_diffusion`)."""
    delta: float = _f(0.0, "delta-SPH coefficient, 0.1 typical; 0: off [1]")
    delta_form: str = _f("molteni", "molteni (Molteni & Colagrossi 2009) or antuono (Antuono et al. 2010, "
                                    "renormalised) [choice]", choices=("molteni", "antuono"))


@dataclass(frozen=True)
class Shifting:
    """Particle shifting (Lind et al. 2012, Skillen et al. 2013; :mod:`sph.shifting`)."""
    shift: float = _f(0.0, "shifting coefficient A of D = A h |u| dt, 1-6 typical; 0: off [1]", 0.0, 10.0)
    shift_max: float = _f(0.1, "largest shift of one step / dx [1]", 0.0, 0.5, True)
    shift_surface: float = _f(0.95, "summation density / rho0 below which a particle counts as near the free "
                                    "surface (shifted tangentially only) [1]", 0.0, 1.0, True)


WALLS = {"paper": ImageWall, "adami": AdamiWall}
SURFACE_TENSION = {"paper": SplineTension, "csf": CSF, "pair": PairCohesion, "none": None}
#: The model slots of :class:`SPHParams` and how each is chosen from the flat keys.
SLOTS = ("fluid", "wall", "surface_tension", "density_diffusion", "shifting")
_MODELS = (Fluid, ImageWall, AdamiWall, SplineTension, CSF, PairCohesion, DeltaSPH, Shifting)
#: Fields a scene sets from its own geometry: not settable from the command line.
NOT_SETTABLE = {"dx": "the particle spacing follows the scene's resolution; use --refine"}
_SELECT = {"wall_model": _f("paper", "wall model: paper (Lennard-Jones and image particles) or adami "
                                     "(Adami et al. 2012 dummy particles) [choice]", choices=tuple(WALLS)),
           "st_model": _f("paper", "surface tension: paper (spline curvature pressure), csf, pair (pair "
                                   "cohesion) or none [choice]", choices=tuple(SURFACE_TENSION))}


@dataclass(frozen=True)
class SPHParams:
    """A run's configuration: discretisation, time, output settings, and the models (module doc)."""
    dx: float = _f(3.76e-4, "initial particle spacing [m]", strict=True)
    h_factor: float = _f(1.5, "smoothing length h / dx (Li et al. 2011 sec. 3.1) [1]", 0.0, 10.0, True)
    dt: float = _f(1.0e-5, "fixed time step; 0: adaptive (sph.integrate.step_bounds) [s]")
    cfl: float = _f(0.25, "factor of the adaptive step's bounds (Monaghan 1992) [1]", 0.0, 1.0, True)
    t_end: float = _f(0.035, "end time [s]", strict=True)
    t_start: float = _f(0.0, "start time; droplet scenes start from the analytic free fall there [s]")
    output_every: float = _f(5.0e-4, "time between output frames [s]", strict=True)
    surface_method: str = _f("column", "free-surface detection: column (the paper), marrone or koshizuka "
                                       "[choice]", choices=("column", "marrone", "koshizuka"))
    wall_length: float = _f(0.0, "droplet scenes: length of the floor; 0: unbounded [m]")
    reorder_every: int = _f(50, "steps between cell sorts of the particle arrays; 0: never (results change "
                                "by round-off only) [1]")
    neighbour_skin: float = _f(0.5, "Verlet list skin / h; 0: a cell list at every evaluation (results "
                                    "change by round-off only) [1]", 0.0, 2.0)
    fluid: Fluid = field(default_factory=Fluid)
    wall: object = field(default_factory=ImageWall)
    surface_tension: object = field(default_factory=SplineTension)
    density_diffusion: object = None
    shifting: object = None

    @property
    def h(self):
        return self.h_factor * self.dx

    @property
    def wall_model(self):
        return self.wall.name

    @property
    def st_model(self):
        return self.surface_tension.name if self.surface_tension else "none"

    def __post_init__(self):
        object.__setattr__(self, "_fields", {k: v for slot in reversed(SLOTS) if getattr(self, slot) is not None
                                             for k, v in asdict(getattr(self, slot)).items()})

    def __getattr__(self, name):
        # a model's field read through the configuration (p.c0, p.wall_layers, p.delta ...)
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._fields[name]
        except KeyError:
            if name in ("delta", "shift", "sigma"):  # the models that are off
                return 0.0
            raise AttributeError(f"{name!r} is not a setting of this run's models") from None

    # ---------------------------------------------------------------- the flat keys
    @classmethod
    def parameters(cls) -> dict:
        """Every flat key as a :class:`~trackbench.parameters.Parameter` (type, default, choices,
        range, and a doc that names its model and ends with its unit)."""
        metas = dict(_SELECT, **{f.name: f for f in fields(cls) if f.name not in SLOTS})
        for m in _MODELS:
            for f in fields(m):
                metas.setdefault(f.name, f)
        out = {}
        for k, f in metas.items():
            md, typ, owners = f.metadata, type(f.default), _owners(k)
            doc = md["doc"]
            if owners and owners[0] is not Fluid:
                doc = f"({' / '.join(sorted({_model_label(m) for m in owners}))}) {doc}"
            lo = md["lo"] if typ in (int, float) else None
            out[k] = Parameter(f.default, doc, typ, md["choices"], lo, md["hi"], md["strict"])
        return out

    @classmethod
    def coerce(cls, key, text):
        """Convert a command-line 'key=value' string to the key's type and check it."""
        params = cls.parameters()
        if key in NOT_SETTABLE:
            raise ValueError(f"{key} is not settable: {NOT_SETTABLE[key]}")
        if key not in params:
            import difflib

            close = difflib.get_close_matches(key, params, n=1)
            raise ValueError(f"unknown parameter {key!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
                             + "; see trackbench list --params droplet")
        return params[key].coerce(key, text)

    @classmethod
    def compose(cls, defaults=None, over=None):
        """The configuration from flat keys: ``defaults`` (a scene's; keys of models it does not use
        are ignored) and ``over`` (a user's: a key of a model not in use is refused).

        The models are chosen by ``wall_model``, ``st_model``, ``delta > 0`` and ``shift > 0``;
        each takes its fields from the keys, every value checked; derived values (c0, the
        Lennard-Jones D) are filled in.  A one-line ValueError for anything wrong.
        """
        params = cls.parameters()
        keys = dict(defaults or {})
        over = dict(over or {})
        for k in [*keys, *over]:
            if k not in params:
                raise ValueError(f"unknown parameter {k!r}")
        keys.update(over)
        vals = {}
        for k, v in keys.items():
            try:
                vals[k] = params[k].coerce(k, v)
            except ValueError as exc:
                raise ValueError(str(exc).replace("parameter ", "", 1)) from None
        wall_cls = WALLS[vals.get("wall_model", "paper")]
        st_cls = SURFACE_TENSION[vals.get("st_model", "paper")]
        chosen = {"fluid": Fluid, "wall": wall_cls, "surface_tension": st_cls,
                  "density_diffusion": DeltaSPH if vals.get("delta", 0.0) > 0 else None,
                  "shifting": Shifting if vals.get("shift", 0.0) > 0 else None}
        models = {slot: m and m(**{f.name: vals[f.name] for f in fields(m) if f.name in vals})
                  for slot, m in chosen.items()}
        run = {f.name: vals[f.name] for f in fields(cls) if f.name not in SLOTS and f.name in vals}
        used = {*_SELECT, "delta", "shift", *run, *(f.name for m in chosen.values() if m for f in fields(m))}
        unused = [k for k in over if k not in used]
        if unused:
            k = unused[0]
            raise ValueError(f"{k} is a setting of the {' or the '.join(map(_model_label, _owners(k)))} model, "
                             f"which this run does not use ({_in_use(chosen)})")
        p = cls(**run, **models)
        return p._derived()._check()

    def _derived(self):
        f = self.fluid
        if f.c0 == 0.0:
            f = _replace(f, c0=float(f.v_max / math.sqrt(f.compression)))
        w = self.wall
        if isinstance(w, ImageWall) and w.wall_d == 0.0:
            w = _replace(w, wall_d=float(f.v_max ** 2))
        return _replace(self, fluid=f, wall=w)

    def _check(self):
        """The settings' consistency across fields (each field's range is checked on its own)."""
        run = self.t_end - self.t_start
        if self.t_start < 0 or not run > 0:
            raise ValueError(f"t_end ({self.t_end:g}) must be after t_start ({self.t_start:g}), and t_start >= 0")
        if self.output_every > run:
            raise ValueError(f"output_every ({self.output_every:g} s) is longer than the run "
                             f"(t_end - t_start = {run:g} s): there would be no output")
        if self.dt > run:
            raise ValueError(f"dt ({self.dt:g} s) is longer than the run ({run:g} s)")
        if self.shifting and not self.shifting.shift_surface < 1.0:
            # a colour sum of 1 is interior: every particle would count as near the surface
            raise ValueError(f"shift_surface must be in (0, 1), got {self.shifting.shift_surface:g}")
        st, w = self.surface_tension, self.wall
        if isinstance(w, AdamiWall) and w.wall_cohesion != "none" and not isinstance(st, PairCohesion):
            raise ValueError(f"wall_cohesion={w.wall_cohesion} corrects the Adami wall for the pair cohesion: "
                             f"it needs st_model=pair (got {self.st_model})")
        if isinstance(st, PairCohesion) and st.st_adhesion != 0.5 and (
                isinstance(w, ImageWall) or w.wall_cohesion == "pressure"):
            why = ("a wall of images is a symmetry plane of the liquid" if isinstance(w, ImageWall) else
                   "wall_cohesion=pressure makes every fluid-dummy pair act as a fluid pair")
            raise ValueError(f"{why} (90 degrees), so it needs st_adhesion = 0.5 (got {st.st_adhesion:g})")
        return self

    def replace(self, **over):
        """A copy with the flat keys ``over`` changed (checked as a user's keys are)."""
        return SPHParams.compose(self.flat(), over)

    def to_attrs(self) -> dict:
        """:meth:`flat` for netCDF attributes (bools as 0/1)."""
        return {k: int(v) if isinstance(v, bool) else v for k, v in self.flat().items()}

    def flat(self) -> dict:
        """The flat keys of the run's settings and the models in use."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in SLOTS}
        out.update(wall_model=self.wall_model, st_model=self.st_model)
        for slot in SLOTS:
            if getattr(self, slot) is not None:
                out.update(asdict(getattr(self, slot)))
        out.setdefault("delta", 0.0)
        out.setdefault("shift", 0.0)
        return out


def _owners(key):
    """The models that have the field ``key``, in the order of :data:`_MODELS`."""
    return [m for m in _MODELS if key in {f.name for f in fields(m)}]


def _model_label(m):
    return {ImageWall: "paper wall", AdamiWall: "Adami wall", SplineTension: "paper surface tension",
            CSF: "CSF surface tension", PairCohesion: "pair cohesion", DeltaSPH: "delta-SPH",
            Shifting: "shifting", Fluid: "fluid"}[m]


def _in_use(chosen):
    st = chosen["surface_tension"]
    return (f"wall_model={chosen['wall'].name}, st_model={st.name if st else 'none'}, "
            f"delta-SPH {'on' if chosen['density_diffusion'] else 'off (delta = 0)'}, "
            f"shifting {'on' if chosen['shifting'] else 'off (shift = 0)'}")
