"""Scene presets by name: the paper's droplet impact and the verification cases.

* ``droplet-paper`` - Li et al. 2011 sec. 3.1: a 2D drop of radius 5 mm, 556 fluid particles on a
  square lattice, centre 45 mm above a wall of boundary particles at the paper's spacing (239 on
  60 mm; the floor is unbounded, ``wall_length=0.06`` gives the paper's plate), 2.0 m/s downward,
  gravity on, sigma = 7.3e-4 N/m as printed, dt = 1e-5 s.
* ``droplet-water`` - the same with water's sigma = 0.0728 N/m.
* ``droplet-physical`` - the same drop with water's properties and a physical configuration
  (:data:`PHYSICAL`): sigma = 0.0728 N/m as a force (pairwise cohesion, :mod:`sph.cohesion`,
  with neutral wetting: 90-degree contact angle, and the cohesion on the fluid near the wall in the
  wall pressure's force balance, ``wall_cohesion=balance``), mu = 1e-3 Pa s, no artificial
  viscosity, delta-SPH (Antuono et al. 2010), particle shifting (Lind et al. 2012), the generalised
  wall of Adami et al. 2012 on an unbounded floor, adaptive dt, c0 = 40 m/s, and a start from the
  analytic free fall just before contact.
* ``still-tank`` - hydrostatic tank: p = rho g (H - y) once settled.
* ``dam-break`` - column L x 2L (Koshizuka & Oka 1996, Nucl. Sci. Eng. 123:421; Martin & Moyce 1952,
  Phil. Trans. R. Soc. A 244:312).
* ``laplace-drop`` - a static 2D drop without gravity: dp = sigma / R.
* ``sessile-drop`` - a liquid block relaxing on a wall without gravity (physical configuration):
  its contact angle, 90 degrees for the neutral wetting of ``droplet-physical``.
* ``disk`` - a static disk of particles (surface-detection test; no dynamics needed).

``refine`` multiplies the linear resolution (refine = 2 gives about 4x the particles) and, for
fixed-dt scenes, divides dt by the same factor.  For the droplet scenes refine = 1, 2, 4 give
26.6, 53 and 106 particles per diameter.

``still-tank`` and ``dam-break`` use the physical configuration (:data:`PHYSICAL`) by default;
``**PAPER_INGREDIENTS`` as overrides gives the paper's walls and artificial viscosity instead.
"""
from dataclasses import dataclass, field

import numpy as np

from .boundary import Wall, wall_particles
from .eos import tait_b, tait_density
from .params import SPHParams

# Koshizuka & Oka 1996 (T, Z) and Martin & Moyce 1952 (T, Z), from the shared reference file
KOSHIZUKA_OKA = np.array([(0, 1.0), (0.381, 1.111), (0.769, 1.252), (1.153, 1.505), (1.537, 1.892),
                          (1.935, 2.241), (2.323, 2.615), (2.719, 3.003), (3.096, 3.624)])
MARTIN_MOYCE = np.array([(0.849, 1.245), (1.212, 1.443), (1.602, 1.884), (2.283, 2.689),
                         (2.950, 3.728), (3.598, 4.528)])


# the physical configuration: no artificial viscosity (alpha = beta = 0; the AV's equivalent
# viscosity alpha c0 h / 8 would exceed water's 10-100 times at these resolutions), the
# Antuono et al. 2010 density diffusion against pressure noise, Skillen et al. 2013 shifting
# (A = 2) against clumping, and the Adami et al. 2012 wall; dt from the CFL, viscous, force and
# capillary bounds
PHYSICAL = dict(wall_model="adami", alpha=0.0, beta=0.0, delta=0.1, delta_form="antuono", shift=2.0, dt=0.0)
# the paper's ingredients (Lennard-Jones wall + images, Monaghan AV alpha = 1, beta = 2)
PAPER_INGREDIENTS = dict(wall_model="paper", wall_force=True, images=True, alpha=1.0, beta=2.0,
                         delta=0.0, shift=0.0)
# a wall of image particles only (pressure and no-slip viscosity mirrored, no Lennard-Jones force);
# with the pair cohesion the images are a symmetry plane of the liquid: the exact 90-degree wall
IMAGE_WALL = dict(wall_model="paper", wall_force=False, images=True, image_velocity="opposite")
# the Adami wall with the dummy pressure lowered by the cohesive pressure the adhesion leaves
# unbalanced (sph.adami.cohesive_pressure_coefficient) instead of the wall cohesion balance: a
# neutral (90-degree) wall on which a liquid at rest feels no wall force
COHESIVE_PRESSURE_WALL = dict(wall_cohesion="pressure")


@dataclass
class Scene:
    name: str
    params: SPHParams
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    m: np.ndarray
    walls: list
    wall_x: np.ndarray      # the walls as drawn in figures (points along them)
    wall_y: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def n_fluid(self):
        return self.x.size


def _at_rest(name, p, x, y, dx, walls, drawn_x, drawn_y, rho=None, **info):
    """A scene of particles at rest on a lattice of spacing ``dx`` (mass rho0 dx^2), at density ``rho``
    (default rho0)."""
    n = x.size
    return Scene(name, p, x, y, np.zeros(n), np.zeros(n), np.full(n, p.rho0) if rho is None else rho,
                 np.full(n, p.rho0 * dx * dx), walls, drawn_x, drawn_y, info=info)


def disk_lattice(radius, n_target=None, dx=None):
    """Square-lattice points (offset by dx/2) inside a circle; with n_target, dx is adjusted
    (bisection near R sqrt(pi/n)) until exactly n_target points fall inside, if possible."""
    def pts(d):
        k = int(np.ceil(radius / d)) + 1
        g = (np.arange(-k, k) + 0.5) * d
        X, Y = np.meshgrid(g, g)
        inside = X**2 + Y**2 <= radius**2
        return X[inside], Y[inside]
    if n_target is None:
        return (*pts(dx), dx)
    d0 = radius * np.sqrt(np.pi / n_target)
    # the spacing nearest d0 among those that put the fewest points off the target
    best = min(np.linspace(0.97 * d0, 1.03 * d0, 601), key=lambda d: (abs(pts(d)[0].size - n_target), abs(d - d0)))
    return (*pts(best), best)


def _droplet(name, sigma, refine=1, base=None, auto_start=False, drawn=0.06, **over):
    R = 5.0e-3
    n_target = int(round(556 * refine**2))
    x, y, dx = disk_lattice(R, n_target=n_target)
    y = y + 45.0e-3
    n = x.size
    m = np.full(n, 1000.0 * np.pi * R**2 / n)        # exact drop mass
    # 239 boundary particles on the paper's 60 mm at refine 1 (spacing 60/238 mm)
    spacing = 0.06 / (238 * refine)
    if not over.get("wall_spacing"):
        over.pop("wall_spacing", None)
    p = SPHParams.compose(dict(dict(dx=dx, sigma=sigma, dt=1.0e-5 / refine, t_end=0.035, wall_spacing=spacing),
                               **(base or {})), over)
    # the floor: unbounded (no edge to run off) unless wall_length is given; its particles on the
    # lattice of the paper's wall (the dummies' that of a 160 mm wall)
    half = 0.5 * p.wall_length if p.wall_length > 0 else np.inf
    anchor = -0.5 * drawn - (p.wall.wall_layers * dx if p.wall_model == "adami" else 0.0)
    walls = [Wall(0, 0.0, -half, half, +1, anchor)]
    shown = 0.5 * (p.wall_length or drawn)
    wx = np.linspace(-shown, shown, int(round(2 * shown / spacing)) + 1)
    if auto_start and "t_start" not in over:
        # free fall until the lowest particle is 2h above the wall: the first interaction
        # (with the wall's first dummy layer at -dx/2, or the LJ range) is still dx/2 away
        gap = y.min() - 2.0 * p.h
        v0 = 2.0
        p = p.replace(t_start=float((-v0 + np.sqrt(v0 * v0 + 2.0 * p.g * gap)) / p.g) if p.g > 0 else gap / v0)
    # free fall (no force acts on an isolated drop at uniform density) up to t_start
    ts = p.t_start
    y = y - 2.0 * ts - 0.5 * p.g * ts * ts
    if y.min() < 2.0 * p.h * (1.0 - 1e-9):
        raise ValueError(f"t_start = {ts} s is too late: the drop would touch the wall")
    return Scene(name, p, x, y, np.zeros(n), np.full(n, -2.0 - p.g * ts), np.full(n, p.rho0), m,
                 walls, wx, np.zeros(wx.size), info=dict(kind="droplet", radius=R, wall_y=0.0, wall_half=half,
                                                         refine=refine))


def droplet_paper(refine=1, **over):
    return _droplet("droplet-paper", over.pop("sigma", 7.3e-4), refine, **over)


def droplet_water(refine=1, **over):
    return _droplet("droplet-water", over.pop("sigma", 0.0728), refine, **over)


def droplet_physical(refine=1, **over):
    """Water drop, physical configuration (:data:`PHYSICAL`, module docstring)."""
    base = dict(PHYSICAL, st_model="pair", st_adhesion=0.5, surface_method="marrone",
                mu=1.0e-3, v_max=4.0, cfl=0.125, t_end=0.030, output_every=2.5e-4, wall_cohesion="balance")
    return _droplet("droplet-physical", over.pop("sigma", 0.0728), refine, base=base, auto_start=True, drawn=0.16,
                    **over)


def _tank(name, width, height, tank, wall_height, t_end, refine, over, **info):
    """A water column ``width`` wide and ``height`` high at rest (hydrostatic) in a tank ``tank`` wide, open at the top:
    its side walls have no top (unbounded); drawn ``wall_height`` high."""
    dx = 2.0e-3 / refine if name == "still-tank" else width / 20 / refine
    X, Y = np.meshgrid((np.arange(int(round(width / dx))) + 0.5) * dx, (np.arange(int(round(height / dx))) + 0.5) * dx)
    x, y = X.ravel(), Y.ravel()
    vmax = np.sqrt(2 * 9.81 * height)
    p = SPHParams.compose(dict(PHYSICAL, dx=dx, st_model="none", v_max=vmax, mu=1.0e-3, t_end=float(t_end),
                               output_every=float(t_end / 50),
                               wall_d=vmax**2, wall_r0_factor=0.5, wall_spacing=dx / 2, image_velocity="mirror"),
                          over)
    walls, drawn = ([Wall(0, 0.0, 0.0, tank, +1), Wall(1, 0.0, 0.0, top, +1), Wall(1, tank, 0.0, top, -1)]
                    for top in (np.inf, wall_height))
    wx, wy = wall_particles(drawn, dx / 2)
    rho = tait_density(p.rho0 * p.g * (height - y), p.rho0, tait_b(p.c0, p.rho0, p.gamma), p.gamma)
    return _at_rest(name, p, x, y, dx, walls, wx, wy, rho, **info, wall_y=0.0, wall_half=tank / 2)


def still_tank(refine=1, **over):
    H = W = 0.04
    return _tank("still-tank", W, H, W, 1.5 * H, 0.5, refine, over, kind="tank", H=H, W=W)


def dam_break(refine=1, **over):
    L = 0.1
    return _tank("dam-break", L, 2 * L, 4 * L, 3 * L, 2.5 / np.sqrt(2 * 9.81 / L), refine, over, kind="dam", L=L)


def laplace_drop(refine=1, **over):
    R = 5.0e-3
    x, y, dx = disk_lattice(R, dx=0.4e-3 / refine)
    p = SPHParams.compose(dict(dx=dx, sigma=0.0728, st_model="csf", surface_method="marrone",
                               surface_order="angle", spline_smoothing=0.1, g=0.0, v_max=0.1, mu=0.05,
                               dt=0.0, t_end=0.15, output_every=0.005), over)
    r_eff = np.sqrt(x.size * dx * dx / np.pi)
    return _at_rest("laplace-drop", p, x, y, dx, [], np.zeros(0), np.zeros(0), kind="laplace", radius=float(r_eff))


def sessile_drop(refine=1, **over):
    """A liquid block 4 mm wide and 2 mm high at rest on a 16 mm wall, without gravity, in the
    droplet-physical configuration (pair cohesion at adhesion 0.5 with the Adami wall, the wall
    cohesion balance, delta-SPH, shifting) with mu = 0.2 Pa s to damp its capillary oscillation
    (Ohnesorge number about 0.5).  It relaxes towards a circular cap of the same area whose
    contact angle is the wall's: 90 degrees by Young's law for adhesion 0.5
    (:func:`sph.cohesion.contact_angle_deg`), i.e. a half disk of radius sqrt(2 W H / pi) = 2.26 mm.
    dx = 0.2 mm / refine (200 particles at refine 1)."""
    dx = 0.2e-3 / refine
    W, H = 4.0e-3, 2.0e-3
    gx = (np.arange(int(round(W / dx))) + 0.5) * dx - 0.5 * W
    gy = (np.arange(int(round(H / dx))) + 0.5) * dx
    x, y = (a.ravel() for a in np.meshgrid(gx, gy))
    base = dict(PHYSICAL, st_model="pair", st_adhesion=0.5, surface_method="marrone", sigma=0.0728,
                mu=0.2, g=0.0, v_max=0.5, cfl=0.125, t_end=0.1, output_every=2.0e-3,
                wall_cohesion="balance", dx=dx)
    p = SPHParams.compose(base, over)
    half = 8.0e-3
    return _at_rest("sessile-drop", p, x, y, dx, [Wall(0, 0.0, -half, half, +1)], np.zeros(0),
                    np.zeros(0), kind="sessile", area=W * H, wall_y=0.0, wall_half=half)


def disk(refine=1, **over):
    R = 5.0e-3
    x, y, dx = disk_lattice(R, dx=0.4e-3 / refine)
    p = SPHParams.compose(dict(dx=dx, st_model="none", g=0.0), over)
    return _at_rest("disk", p, x, y, dx, [], np.zeros(0), np.zeros(0), kind="disk", radius=R)


SCENES = {"droplet-paper": droplet_paper, "droplet-water": droplet_water,
          "droplet-physical": droplet_physical,
          "still-tank": still_tank, "dam-break": dam_break, "laplace-drop": laplace_drop,
          "sessile-drop": sessile_drop, "disk": disk}


#: fluid particles of each scene at refine 1 (about; refine multiplies them by refine^2)
PARTICLES = {"droplet-paper": 556, "droplet-water": 556, "droplet-physical": 556, "still-tank": 400,
             "dam-break": 800, "laplace-drop": 489, "sessile-drop": 200, "disk": 489}


def get_scene(name, refine=1, **over):
    """Build a scene preset by name; ``over`` overrides settings (flat keys of :class:`SPHParams`).

    A resolution whose particles would not fit in the available memory is refused before any
    array is made (:class:`trackbench.budget.BudgetExceeded`)."""
    from trackbench.budget import BudgetExceeded, available_memory

    from .solver import BYTES_PER_PARTICLE
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; choose from {', '.join(SCENES)}")
    if not (isinstance(refine, (int, np.integer)) and refine >= 1):
        raise ValueError(f"refine must be an integer >= 1, got {refine!r}")
    n = PARTICLES[name] * float(refine) ** 2
    have = available_memory()
    if have is not None and n * BYTES_PER_PARTICLE > have:
        raise BudgetExceeded(f"{name} at refine {refine} has about {n:.3g} particles, which need about "
                             f"{n * BYTES_PER_PARTICLE / 1e9:.3g} GB of memory; {have / 1e9:.3g} GB is available")
    return SCENES[name](refine=refine, **over)
