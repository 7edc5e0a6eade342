"""Loading one entry-point group of plugins, politely (shared by the source and model registries).

The pattern of xarray's ``backends/plugins.py``: a plugin that fails to import
becomes a :class:`RuntimeWarning` naming it, never a crash of the host; an
object that is not a subclass of the expected base is refused with a warning;
a name registered twice warns and the first one wins.  This module imports
nothing of granstat, so every layer may use it.

Both registries, :mod:`granstat.sources` and :mod:`granstat.models`, list and
look up their plugins the same way:

=========================================  =================================================
``available()``                            names of the usable plugins (a list of str)
``broken()``                               registered but unusable plugins, name -> reason
``refresh()``                              forget the cached discovery (after a pip install)
``get_source(x)`` / ``get_model(x)``       the class for a name (or a class, or an instance)
``open_source(x, ...)`` / ``get(x, ...)``  a ready instance (the convenience)
=========================================  =================================================
"""

from __future__ import annotations

import importlib.util
import inspect
import warnings
from importlib.metadata import entry_points

__all__ = ["load_group", "missing_modules", "missing_modules_message"]


def missing_modules(modules) -> list[str]:
    """The modules of ``modules`` that are not installed (checked with
    :func:`importlib.util.find_spec`, never imported)."""
    missing = []
    for module in modules:
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(module)
    return missing


def missing_modules_message(kind: str, name: str, missing: list[str]) -> str:
    """The refusal of a plugin whose dependencies are not installed, with the pip command."""
    return (f"{kind} {name!r} is installed but needs {', '.join(missing)}, which "
            f"{'is' if len(missing) == 1 else 'are'} not installed (pip install {' '.join(missing)})")


def load_group(group: str, base: type, kind: str, taken=()) -> tuple[dict[str, type], dict[str, str]]:
    """Load every entry point of ``group``: (name -> class, name -> reason it failed).

    ``kind`` names the plugins in warnings ("source", "model"); ``taken`` are
    names already claimed (built-ins), which an entry point may not shadow.
    """
    found: dict[str, type] = {}
    failures: dict[str, str] = {}
    taken = set(taken)
    for ep in sorted(entry_points(group=group), key=lambda e: e.name):
        if ep.name in found or ep.name in failures or ep.name in taken:
            warnings.warn(
                f"granstat {kind} {ep.name!r} is registered twice; keeping the first, ignoring {ep.value}",
                RuntimeWarning,
                stacklevel=3,
            )
            continue
        try:
            cls = ep.load()
        except Exception as error:  # a broken plugin must not break the host
            failures[ep.name] = f"{ep.value} failed to import: {type(error).__name__}: {error}"
            warnings.warn(
                f"granstat {kind} plugin {ep.name!r} ({ep.value}) could not be loaded: "
                f"{type(error).__name__}: {error}",
                RuntimeWarning,
                stacklevel=3,
            )
            continue
        if not (inspect.isclass(cls) and issubclass(cls, base)):
            failures[ep.name] = f"{ep.value} is not a {base.__module__}.{base.__name__} subclass"
            warnings.warn(
                f"granstat {kind} plugin {ep.name!r} ({ep.value}) is not a {base.__name__} subclass; ignored",
                RuntimeWarning,
                stacklevel=3,
            )
            continue
        found[ep.name] = cls
    return found, failures
