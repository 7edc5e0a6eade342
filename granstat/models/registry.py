"""The model registry: built-in models plus the ``granstat.models`` entry-point group.

Built-ins are listed here as name -> (module, class), checked with
:func:`importlib.util.find_spec` and imported only when used (the
``xarray.namedarray.utils.module_available`` pattern).  Third-party models
register a :class:`~granstat.models.ForceModel` subclass in their own
package::

    [project.entry-points."granstat.models"]
    lognormal = "mypkg.models:LogNormal"

Entry points are read once and cached (:func:`refresh` clears the cache); a
plugin that fails to import becomes a :class:`RuntimeWarning` naming it,
never a crash of the host; a name registered twice (or shadowing a built-in)
warns and the first one wins.

The listing follows the pattern of :mod:`granstat.sources` (see
:mod:`granstat._plugins`): :func:`available` lists the names, :func:`broken`
the unusable ones, :func:`get_model` gives the class and :func:`get` an
instance.  :func:`names` is :func:`available` under the name scripts have
used from the start.
"""

from __future__ import annotations

import functools
import importlib
import inspect
from typing import Any

from granstat._plugins import load_group, missing_modules, missing_modules_message
from granstat.errors import InputError, close_match
from granstat.models.base import ForceModel

__all__ = ["GROUP", "BUILTIN_MODELS", "PAPER_MODELS", "available", "names", "get", "get_model",
           "broken", "refresh"]

GROUP = "granstat.models"

#: name -> (module, class), in the order they are listed.
BUILTIN_MODELS: dict[str, tuple[str, str]] = {
    "gaussian": ("granstat.models.gaussian", "GaussianModel"),
    "time-fractional": ("granstat.models.fractional", "TimeFractionalModel"),
    "neutral-fractional": ("granstat.models.fractional", "NeutralFractionalModel"),
    "space-time-fractional": ("granstat.models.fractional", "SpaceTimeFractionalModel"),
    "q": ("granstat.models.q", "QModel"),
    "q-k3": ("granstat.models.q", "QModelK3"),
    "mueth": ("granstat.models.mueth", "MuethModel"),
    "mueth-generalized": ("granstat.models.mueth", "MuethGeneralizedModel"),
    "exponential": ("granstat.models.exponential", "ExponentialModel"),
    "stretched-exponential": ("granstat.models.exponential", "StretchedExponentialModel"),
}

#: The six models the paper compares (Figs. 2-5).
PAPER_MODELS = ("gaussian", "time-fractional", "neutral-fractional", "q", "mueth", "mueth-generalized")

#: Functions of granstat.special a built-in needs (granstat's own numerics, so importing it to check is cheap).
_BUILTIN_REQUIRES = {
    "time-fractional": ("granstat.special:mwright", "granstat.special:log_mwright"),
    "neutral-fractional": ("granstat.special:neutral_density", "granstat.special:log_neutral_density",
                           "granstat.special:neutral_cdf", "granstat.special:neutral_sf",
                           "granstat.special:neutral_ppf"),
    "space-time-fractional": ("granstat.special:stfd_green",),
}


def _requirement_available(requirement: str) -> bool:
    module, _, attr = requirement.partition(":")
    if missing_modules([module]):
        return False
    if not attr:
        return True
    try:
        return hasattr(importlib.import_module(module), attr)
    except Exception:  # a broken numerics module makes the model unusable, not the registry
        return False


@functools.lru_cache(maxsize=1)
def _discover() -> tuple[dict[str, object], dict[str, str]]:
    """name -> class (or (module, class) for unimported built-ins); name -> failure reason."""
    found: dict[str, object] = {}
    failures: dict[str, str] = {}
    for name, target in BUILTIN_MODELS.items():
        missing = [m for m in _BUILTIN_REQUIRES.get(name, ()) if not _requirement_available(m)]
        if missing:
            failures[name] = f"needs {', '.join(missing)}, which is not available"
        else:
            found[name] = target
    plugins, plugin_failures = load_group(GROUP, ForceModel, "model", taken=set(found) | set(failures))
    found.update(plugins)
    failures.update(plugin_failures)
    return found, failures


def refresh() -> None:
    """Forget the discovered models (after installing a plugin in a running session)."""
    _discover.cache_clear()
    _load_class.cache_clear()


def available() -> list[str]:
    """Names of the usable models: the built-ins in their listed order, then plugins sorted.

    Returns
    -------
    list of str
        The names :func:`get` and :func:`get_model` accept.
    """
    found, _ = _discover()
    builtin = [n for n in BUILTIN_MODELS if n in found]
    return builtin + sorted(n for n in found if n not in BUILTIN_MODELS)


def names() -> list[str]:
    """The same list as :func:`available` (``gs.models.names()``, the name scripts use)."""
    return available()


def broken() -> dict[str, str]:
    """Registered models that cannot be used, name -> reason."""
    return dict(_discover()[1])


@functools.lru_cache(maxsize=None)
def _load_class(name: str) -> type[ForceModel]:
    found, failures = _discover()
    if name in failures:
        raise InputError(f"model {name!r} is installed but cannot be used: {failures[name]}", parameter="model")
    if name not in found:
        raise InputError(f"unknown model {name!r}{close_match(name, available())}; available: "
                         f"{', '.join(available()) or 'none'}", parameter="model")
    target = found[name]
    if isinstance(target, tuple):
        module, attr = target
        target = getattr(importlib.import_module(module), attr)
    missing = missing_modules(target.requires)
    if missing:
        raise InputError(missing_modules_message("model", name, missing), parameter="model")
    return target


def get_model(model: str | type[ForceModel] | ForceModel) -> type[ForceModel]:
    """The model class for a registered name (or the class of an instance, or a class itself)."""
    if isinstance(model, ForceModel):
        return type(model)
    if inspect.isclass(model):
        if not issubclass(model, ForceModel):
            raise InputError(f"{model!r} is not a ForceModel subclass", parameter="model")
        return model
    if not isinstance(model, str):
        raise InputError(f"a model is a name or a ForceModel, got {model!r}", parameter="model")
    return _load_class(model)


def get(model: str | type[ForceModel] | ForceModel, **options: Any) -> ForceModel:
    """A ready-to-use model instance: ``gs.models.get("neutral-fractional").pdf(f, alpha=1.7, scale=1.0)``.

    Parameters
    ----------
    model : str, ForceModel subclass or ForceModel
        A registered name (:func:`available`), a class, or an instance (returned as it is).
    **options
        Passed to the class (lmfit's ``prefix``, ``nan_policy``); not with an instance.

    Returns
    -------
    ForceModel
    """
    if isinstance(model, ForceModel):
        if options:
            raise InputError(f"options {', '.join(sorted(options))} were given with a model instance; pass a "
                             f"name or a class", parameter=sorted(options)[0])
        return model
    return get_model(model)(**options)
