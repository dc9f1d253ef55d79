"""A 2D weakly compressible SPH solver with free-surface tracking.

Reproduces the droplet-impact computation of Li et al. 2011 (J. Hydrodynamics 23(4):447-456,
section 3) and adds verification scenes and physics options beyond the paper.  Entry point:
:func:`sph.solver.run_scene`; command line ``trackbench droplet`` / ``python -m trackbench.sph``.
"""

__all__ = ["run_scene", "get_scene", "SCENES"]


def __getattr__(name):  # lazy, so that ``import sph`` stays cheap
    if name not in __all__:
        raise AttributeError(name)
    from importlib import import_module
    return getattr(import_module(".solver" if name == "run_scene" else ".scenes", __name__), name)
