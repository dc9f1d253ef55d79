"""The tracker registry: one discovery path, the entry-point group ``trackbench.trackers``.

The built-in trackers are declared as entry points of trackbench itself (``pyproject.toml``), so a
plugin is found exactly the way they are::

    [project.entry-points."trackbench.trackers"]
    mytracker = "mypkg.tracker:MyTracker"

A class may also be registered in-process with :func:`register` (a decorator), which is how a
notebook or a test adds a tracker without packaging it. Duplicates and broken plugins give a
:class:`TrackerWarning`, never a crash (the rule of xarray's backend plugins).
"""
from __future__ import annotations

import warnings
from typing import Any

from ..names import lookup
from .base import Tracker

ENTRY_POINT_GROUP = "trackbench.trackers"

_REGISTRY: dict[str, type[Tracker]] = {}
_ORIGIN: dict[str, str] = {}  # name -> the package (distribution) whose entry point registered it
_discovered = False
_loaded: set = set()  # (name, value) of the entry points already loaded
#: The distribution whose entry points are the built-in trackers.
BUILTIN_PACKAGE = "trackbench"


class TrackerWarning(UserWarning):
    """A plugin could not be loaded, or duplicates a registered name."""


def _check(klass, key):
    if not key:
        raise ValueError(f"{getattr(klass, '__name__', klass)!r} needs a name to be registered")
    if not (isinstance(klass, type) and issubclass(klass, Tracker)):
        raise TypeError(f"{klass!r} is not a Tracker subclass")


def register(cls: type[Tracker] | None = None, *, name: str | None = None) -> Any:
    """Class decorator that registers a :class:`Tracker` under ``name`` (default ``cls.name``).

    A name that is taken by another class keeps the first and warns; a built-in's name is always
    the built-in's (it is loaded first if need be), so a plugin cannot replace ``youngs``.
    """

    def deco(klass):
        key = name or getattr(klass, "name", "")
        _check(klass, key)
        if key not in _REGISTRY and not _is_builtin_class(klass):
            # A built-in name is the built-in's: load it first, so that the conflict is named below
            # and the built-in kept, whichever was imported first.
            _load([ep for ep in _entry_points(key) if _is_builtin(ep)])
        if key in _REGISTRY and _REGISTRY[key] is not klass:
            kept = _REGISTRY[key]
            what = "the built-in tracker " if _is_builtin_class(kept) else ""
            warnings.warn(f"tracker name {key!r} is registered twice ({what}{kept.__module__}.{kept.__qualname__} "
                          f"and {klass.__module__}.{klass.__qualname__}); keeping the first", TrackerWarning,
                          stacklevel=2)
            return klass
        klass.name = key
        _REGISTRY[key] = klass
        return klass

    return deco(cls) if cls is not None else deco


def _package(ep) -> str:
    """The distribution that declares the entry point ``ep`` (its module's top package if unknown)."""
    dist = getattr(ep, "dist", None)
    name = getattr(dist, "name", None) if dist is not None else None
    return name or ep.value.split(":", 1)[0].split(".", 1)[0]


def _is_builtin(ep) -> bool:
    return _package(ep) == BUILTIN_PACKAGE and ep.value.startswith(BUILTIN_PACKAGE + ".")


def _is_builtin_class(klass) -> bool:
    return getattr(klass, "__module__", "").startswith(BUILTIN_PACKAGE + ".")


def _entry_points(name: str | None = None) -> list:
    """The group's entry points (of ``name``), the built-ins first: a plugin cannot take a built-in's name."""
    from importlib.metadata import entry_points

    eps = sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: (not _is_builtin(e), e.name))
    return [ep for ep in eps if name is None or ep.name == name]


def origin(cls) -> str:
    """The package a tracker class comes from: the distribution of its entry point, or its module's top package."""
    name = getattr(cls, "name", None)
    if name in _ORIGIN and _REGISTRY.get(name) is cls:
        return _ORIGIN[name]
    return (getattr(cls, "__module__", "") or "?").split(".", 1)[0]


def _load(eps) -> None:
    for ep in eps:
        key = (ep.name, ep.value)
        if key in _loaded:
            continue
        _loaded.add(key)
        try:
            klass = ep.load()
        except Exception as exc:  # a broken plugin must not take the suite down
            warnings.warn(f"tracker plugin {ep.name!r} ({ep.value}) failed to load: {exc}", TrackerWarning)
            continue
        if ep.name in _REGISTRY and _REGISTRY[ep.name] is not klass:
            kept = _REGISTRY[ep.name]
            what = "the built-in tracker" if _is_builtin_class(kept) else "the tracker"
            warnings.warn(f"tracker plugin {ep.name!r} ({ep.value}, from package {_package(ep)}) duplicates the "
                          f"name of {what} {kept.__module__}.{kept.__qualname__}; the plugin is ignored "
                          "(rename its entry point)", TrackerWarning)
            continue
        try:
            register(klass, name=ep.name)
        except (TypeError, ValueError) as exc:
            warnings.warn(f"tracker plugin {ep.name!r} is not usable: {exc}", TrackerWarning)
            continue
        if _REGISTRY.get(ep.name) is klass:
            _ORIGIN[ep.name] = _package(ep)


def _discover() -> None:
    global _discovered
    if _discovered:
        return
    _discovered = True
    _load(_entry_points())


def refresh() -> dict[str, type[Tracker]]:
    """Forget every registration and discover the entry points again.

    For tests and for a process that installed a plugin after the first lookup. Classes
    registered in-process with :func:`register` must be registered again after it.
    """
    global _discovered
    _REGISTRY.clear()
    _ORIGIN.clear()
    _loaded.clear()
    _discovered = False
    return available()


def available() -> dict[str, type[Tracker]]:
    """Registered trackers, name -> class, sorted by name."""
    _discover()
    return dict(sorted(_REGISTRY.items()))


def tracker_names() -> list[str]:
    """The registered trackers' names, sorted."""
    return list(available())


def get_tracker(name: str) -> type[Tracker]:
    """Look a tracker up by name, with a "did you mean" hint.

    Only the entry points of that name are loaded (importing every tracker's module
    costs a command that needs one about 0.1 s); an unknown name discovers them all.
    """
    if not _discovered and name not in _REGISTRY:
        _load(_entry_points(name))
    if name in _REGISTRY:
        return _REGISTRY[name]
    return lookup(available(), name, "tracker")
