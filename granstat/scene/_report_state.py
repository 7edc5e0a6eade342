"""A fit report stored as plain numbers, and read back for the figure step.

The fit step writes its report to ``.granstat/objects/fit-<member>.npz`` through
:func:`granstat.scene._state.save_state`: the results and attributes as JSON
strings, the fitted data as arrays; nothing in the results folder is ever
unpickled.  The figure step reads it back with :func:`load_report`, and fits
the dataset again when the stored numbers are missing or unreadable.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from granstat.dataset import load_dataset
from granstat.errors import InputError
from granstat.fitting import FitReport, FitResult, fit
from granstat.network import backbone
from granstat.scene._state import load_state
from granstat.scene._store import Step, Store

__all__ = ["fit_report", "state_jsonable", "report_state", "unjson", "report_from_state", "load_report"]


def fit_report(ds, params: dict):
    """``granstat.fit`` of ``ds`` with a fit step's parameters (``models``, ``method``, ``options``).

    ``exclude_rattlers`` (with ``zmin``) fits the backbone, :func:`granstat.network.backbone`.
    """
    options = dict(params["options"])
    exclude_rattlers, zmin = options.pop("exclude_rattlers", False), options.pop("zmin", None)
    if exclude_rattlers:
        ds = backbone(ds, zmin)
    return fit(ds, models=params["models"], method=params["method"], **options)


def state_jsonable(value):
    """``value`` as JSON types: arrays as ``{"__array__": list}``, NumPy scalars as Python ones, others by repr."""
    if isinstance(value, dict):
        return {str(k): state_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [state_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return {"__array__": value.tolist()}
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return repr(value)


def report_state(report) -> dict:
    """A fit report as JSON (results, attrs) and arrays (the fitted data), for :func:`save_state`."""
    results = [state_jsonable(dataclasses.asdict(r)) for r in report.results]
    state = {"results": json.dumps(results), "attrs": json.dumps(state_jsonable(report.attrs))}
    entries = {}
    for k, entry in report.data.items():
        kinds = {}
        for name, value in entry.items():
            key = f"data-{k}-{name}"
            if isinstance(value, np.ndarray):
                state[key] = value
                kinds[name] = "array"
            else:
                kinds[name] = state_jsonable(value)
        entries[str(k)] = kinds
    state["data"] = json.dumps(entries)
    return state


def unjson(value):
    """The inverse of :func:`state_jsonable` for what it can invert: ``{"__array__": list}`` -> float64 array."""
    if isinstance(value, dict):
        if set(value) == {"__array__"}:
            return np.asarray(value["__array__"], dtype=np.float64)
        return {k: unjson(v) for k, v in value.items()}
    if isinstance(value, list):
        return [unjson(v) for v in value]
    return value


def report_from_state(state: dict):
    """The :class:`~granstat.fitting.FitReport` that :func:`report_state` stored (unknown result fields dropped)."""
    fields = {f.name for f in dataclasses.fields(FitResult)}
    results = []
    for item in json.loads(state["results"]):
        item = {k: unjson(v) for k, v in item.items() if k in fields}
        if isinstance(item.get("free"), list):
            item["free"] = tuple(item["free"])
        results.append(FitResult(**item))
    data = {}
    for k, kinds in json.loads(state["data"]).items():
        data[int(k)] = {name: (state[f"data-{k}-{name}"] if kind == "array" else kind) for name, kind in kinds.items()}
    return FitReport(results, data, unjson(json.loads(state["attrs"])))


def load_report(step: Step, store: Store):
    """The fit's report from its stored numbers, or (unusable) fitted again from the dataset."""
    try:
        return report_from_state(load_state(store.path(step.context["report"])))
    except (InputError, KeyError, TypeError, ValueError):
        ds = load_dataset(store.path(step.context["dataset"]))
        return fit_report(ds, step.context["fit_params"])
