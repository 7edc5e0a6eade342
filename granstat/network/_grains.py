"""Grains only by default: the network functions take the grains, and say what they left out.

:func:`takes_grains` wraps a public network function ``f(ds, ...)``: with
``grains_only=True`` (the default) a dataset whose ``particle_role`` names
particles that are not grains (a piston made of spheres, a rigid body) is
replaced by :func:`granstat.dataset.grains_only` (the body's contacts with
grains become wall contacts, the body's particles leave), a
:class:`~granstat.errors.GranstatWarning` says what was left out, and an
xarray result carries the attribute ``left_out_particles`` (the count) and
``left_out_roles``.  ``grains_only=False`` keeps every particle as a particle.
"""

from __future__ import annotations

import functools
import inspect
import warnings

import xarray as xr

from granstat.dataset import grains_only as _grains_only
from granstat.dataset.bodies import LEFT_OUT_ATTRIBUTE, describe
from granstat.errors import GranstatWarning

__all__ = ["takes_grains"]


def takes_grains(func):
    """``func(ds, ...)`` with the keyword ``grains_only=True`` (module docstring)."""

    @functools.wraps(func)
    def wrapper(ds, *args, grains_only: bool = True, **kwargs):
        record = None
        if grains_only and isinstance(ds, xr.Dataset) and LEFT_OUT_ATTRIBUTE not in ds.attrs:
            ds, record = _grains_only(ds)
            if record is not None:
                warnings.warn(f"{func.__name__}: {describe(record)}", GranstatWarning, stacklevel=2)
        elif isinstance(ds, xr.Dataset) and LEFT_OUT_ATTRIBUTE in ds.attrs:
            record = {"left_out_particles": ds.attrs[LEFT_OUT_ATTRIBUTE], "left_out_roles": None}
        result = func(ds, *args, **kwargs)
        if record is not None and isinstance(result, (xr.Dataset, xr.DataArray)):
            result.attrs[LEFT_OUT_ATTRIBUTE] = int(record["left_out_particles"])
            if ds.attrs.get("left_out_roles") is not None:
                result.attrs["left_out_roles"] = ds.attrs["left_out_roles"]
        return result

    signature = inspect.signature(func)
    parameters = list(signature.parameters.values())
    extra = inspect.Parameter("grains_only", inspect.Parameter.KEYWORD_ONLY, default=True, annotation=bool)
    if parameters and parameters[-1].kind == inspect.Parameter.VAR_KEYWORD:
        parameters.insert(len(parameters) - 1, extra)
    else:
        parameters.append(extra)
    wrapper.__signature__ = signature.replace(parameters=parameters)
    wrapper.__doc__ = _with_grains_only(func.__doc__ or "")
    return wrapper



_GRAINS_ONLY = (
    "grains_only : bool, keyword",
    "    Take the grains alone (default): particles whose ``particle_role`` is not",
    "    \"grain\" (a piston of spheres) are left out, their contacts with grains",
    "    counted as wall contacts (:func:`granstat.dataset.grains_only`), with a",
    "    warning; the result's attribute ``left_out_particles`` is their count.",
)


def _with_grains_only(doc: str) -> str:
    """``doc`` with ``grains_only`` as the last entry of its numpydoc Parameters section (made if it has none)."""
    lines = doc.splitlines()

    def header(n: int) -> bool:  # a section title: a line underlined by dashes of its length
        return (n + 1 < len(lines) and lines[n].strip() != "" and set(lines[n + 1].strip()) == {"-"}
                and len(lines[n + 1].strip()) == len(lines[n].strip()))

    start = next((n for n in range(len(lines)) if lines[n].strip() == "Parameters" and header(n)), None)
    if start is None:
        indent = next((line[:len(line) - len(line.lstrip())] for line in lines[1:] if line.strip()), "    ")
        body = [indent + "Parameters", indent + "----------"] + [indent + line for line in _GRAINS_ONLY]
        return doc.rstrip() + "\n\n" + "\n".join(body) + "\n"
    indent = lines[start][:len(lines[start]) - len(lines[start].lstrip())]
    end = next((n for n in range(start + 2, len(lines)) if header(n)), len(lines))
    while end > start + 2 and not lines[end - 1].strip():
        end -= 1
    entry = [indent + line for line in _GRAINS_ONLY]
    return "\n".join(lines[:end] + entry + lines[end:]) + ("\n" if doc.endswith("\n") else "")
