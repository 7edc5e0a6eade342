"""What each kind of step does.  Every function runs where the step is scheduled
(in this process, or on a dask worker) and writes its outputs into the output
folder itself, through granstat's public API only.

Kinds (outputs relative to the output folder ``DIR``):

``source``
    ``gs.open_source(name, path, **options).read()`` -> ``data/<member>.nc``.
``source-step``
    one step of a resumable source (see :mod:`granstat.scene`): the state of
    the previous step is read back, ``iter_steps(state)`` yields the next
    snapshot -> ``data/<member>/step-<k>.nc`` and its state
    ``.granstat/state/<member>/step-<k>.npz`` (:mod:`granstat.scene._state`:
    plain arrays, never a pickle).
``assemble``
    the steps of one member concatenated -> ``data/<member>.nc``.
``fit``
    ``gs.fit(ds, models=..., method=..., **options)`` -> ``fits/<member>.csv``,
    ``fits/<member>.nc`` (the report's ``to_csv`` / ``to_netcdf``) and the
    report's numbers for the figure step, ``.granstat/objects/fit-<member>.npz``
    (JSON and arrays: nothing in the results folder is ever unpickled;
    :mod:`granstat.scene._report_state`).
``figure``
    ``report.plot()`` -> ``figures/<member>.<format>``.
``pool``
    the members of a group, snapshot by snapshot, in one dataset ->
    ``pooled/<group>.nc`` (:mod:`granstat.scene._pool_step`).
``dataset``
    every member's dataset combined (:mod:`granstat.scene._combine`) -> ``dataset.nc``.
``network-stats``
    ``granstat.network.summary(ds, zmin=..., threshold=...)`` -> ``network/<member>.nc``,
    ``network/<member>.csv`` and (``roses``) ``figures/roses/<member>.<format>``; with ``chains`` and
    ``fields`` also the force chains and the coarse-grained fields (:mod:`granstat.scene._chain_steps`).
``table``
    every member's goodness-of-fit table, with the member's sweep values as
    columns -> ``gof.csv`` and ``gof.nc``.
``post``
    a ``[[post]]`` script of the scene, run with this Python after every other
    step -> the files it declares (:mod:`granstat.scene._post`).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import time
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from granstat import network
from granstat.dataset import NETCDF_LOCK, load_dataset, n_snapshots, save, write_netcdf
from granstat.errors import InputError, OutputError
from granstat.plot import force_network, rose, save_figure
from granstat.plot.style import style_context
from granstat.scene._chain_steps import chains_and_fields
from granstat.scene._combine import combine_members
from granstat.scene._pool_step import pool
from granstat.scene._post import run_post
from granstat.scene._report_state import fit_report, load_report, report_state
from granstat.scene._state import load_state, save_state
from granstat.scene._store import Step, Store, atomic_path, environment_error
from granstat.sources import open_source

__all__ = ["execute", "StepResult"]


class StepResult(dict):
    """``{"id", "kind", "seconds", "cpu_seconds", "note"}``: what the client prints and records.

    ``cpu_seconds`` is the CPU time of the thread that ran the step: against
    ``seconds`` (wall) it shows the share of a core the step was given.
    """


def execute(step: Step, root: str, *upstream: Any) -> StepResult:
    """Run ``step`` (its upstream steps are finished: ``upstream`` only orders dask tasks)."""
    store = Store(root)
    store.forget(step.id)
    start, cpu_start = time.perf_counter(), time.thread_time()
    try:
        note = _KINDS[step.kind](step, store)
    except OutputError:
        raise
    except OSError as error:  # the file system refused (read-only, permission, a file in the way): exit 1, one line
        raise environment_error(error, store.root, f"step {step.id}") from None
    seconds, cpu_seconds = time.perf_counter() - start, time.thread_time() - cpu_start
    store.record(step, seconds)
    return StepResult(id=step.id, kind=step.kind, seconds=seconds, cpu_seconds=cpu_seconds, note=note or "")


def _open_source(step: Step):
    options = dict(step.params["options"])
    path = options.pop("path", None)
    return open_source(step.context["source_class"], path, **options)


def _check_complete(ds, step: Step) -> None:
    if int(ds.attrs.get("interrupted", 0) or 0):  # a source that kept a partial run
        raise KeyboardInterrupt(f"{step.id}: the source was interrupted; its partial result is not kept")


def _source(step: Step, store: Store) -> str:
    ds = _open_source(step).read()
    _check_complete(ds, step)
    ds.attrs["scene_member"] = step.params["member"]
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save(ds, path)
    return f"{ds.sizes.get('snapshot', 0)} snapshot(s), {ds.sizes.get('contact', 0)} contacts"


def _source_step(step: Step, store: Store) -> str:
    index = step.params["index"]
    previous = step.context.get("previous_state")
    state = None
    if index > 0:
        try:
            state = load_state(store.path(previous))  # arrays only: a planted file cannot run code
        except InputError as error:
            raise InputError(f"{error.message}; the state of step {index - 1} is damaged or was not written by "
                             f"granstat: rerun with --force", file=error.file) from None
    source = _open_source(step)
    iterator = source.iter_steps(state)
    try:
        item = next(iterator)
    except StopIteration:
        raise InputError(
            f"source {step.params['source']!r} yielded no step {index} (its iter_steps ended early)",
            parameter=step.params["steps_option"],
        ) from None
    finally:
        with contextlib.suppress(Exception):
            iterator.close()
    ds, new_state = item
    _check_complete(ds, step)
    data_path, state_path = (store.path(p) for p in step.outputs)
    try:
        save_state(state_path, new_state)
    except TypeError as error:
        raise InputError(f"source {step.params['source']!r}: its iter_steps state cannot be stored without "
                         f"pickling ({error}); a state is a dict of arrays and scalars",
                         parameter=step.params["steps_option"]) from None
    os.makedirs(os.path.dirname(data_path), exist_ok=True)
    save(ds, data_path)
    return f"{step.params['steps_option']}[{index}] = {step.params['step_value']!r}, {ds.sizes.get('contact', 0)} contacts"


def _assemble(step: Step, store: Store) -> str:
    parts = [load_dataset(store.path(p)) for p in step.context["parts"]]
    combined = combine_members(parts, [f"step-{k}" for k in range(len(parts))], [{} for _ in parts],
                               source=parts[0].attrs.get("source", ""), scene=step.params["member"])
    combined = combined.drop_vars(["member", "member_snapshot"])
    attrs = dict(parts[-1].attrs)  # the source's own attributes and options (its full step list)
    attrs["created"] = combined.attrs["created"]
    attrs["history"] = f"{attrs['created']}: assembled by granstat run from {len(parts)} resumable step(s)"
    attrs["scene_member"] = step.params["member"]
    combined.attrs = attrs
    save(combined, store.path(step.outputs[0]))
    return f"{len(parts)} step(s) assembled"


def _fit(step: Step, store: Store) -> str:
    ds = load_dataset(store.path(step.context["dataset"]))
    report = fit_report(ds, step.params)
    csv_path, nc_path, report_path = (store.path(p) for p in step.outputs)
    for path in (csv_path, nc_path, report_path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
    report.to_csv(csv_path)  # each written atomically (granstat._output)
    report.to_netcdf(nc_path)
    save_state(report_path, report_state(report))
    table = getattr(report, "table", None)
    rows = len(table) if table is not None else 0
    return f"{rows} row(s)"



def _figure(step: Step, store: Store) -> str:
    report = load_report(step, store)
    style = step.params.get("style")
    figure = _as_figure(report.plot(style=style))
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save_figure(figure, path, step.params["format"], dpi=step.params["dpi"], style=style)
    return ""


def _network(step: Step, store: Store) -> str:
    """The force network of every snapshot of a member (the paper's Fig. 1), one panel each."""
    import matplotlib as mpl  # matplotlib's drawing modules load with the first figure
    from matplotlib.figure import Figure

    ds = load_dataset(store.path(step.context["dataset"]))
    n = max(n_snapshots(ds), 1)
    style = step.params.get("style")
    with style_context(style):
        width = float(mpl.rcParams["figure.figsize"][0])  # the style's figure width, shared by the panels
        figure = Figure(figsize=(width, 1.15 * width / n + 0.3), layout="constrained")
        axes = figure.subplots(1, n, squeeze=False)[0]
        for k in range(n_snapshots(ds)):
            force_network(ds, k, ax=axes[k], style=style)
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save_figure(figure, path, step.params["format"], dpi=step.params["dpi"], style=style)
    return f"{n_snapshots(ds)} network(s)"


def _network_stats(step: Step, store: Store) -> str:
    """``granstat.network.summary`` of a member -> netCDF + CSV, and the contact roses of each snapshot."""
    ds = load_dataset(store.path(step.context["dataset"]))
    params = step.params
    summary = network.summary(ds, zmin=params["zmin"], threshold=params["threshold"],
                              chains=bool(params.get("chains")))
    summary.attrs["scene_member"] = ds.attrs.get("scene_member", "")
    nc_path, csv_path = (store.path(p) for p in step.outputs[:2])
    os.makedirs(os.path.dirname(nc_path), exist_ok=True)

    write_netcdf(nc_path, summary, parameter=None, makedirs=True)
    with atomic_path(csv_path) as tmp:
        summary.to_dataframe().to_csv(tmp)
    note = f"{summary.sizes['snapshot']} snapshot(s)"
    if params["roses"]:
        from matplotlib.figure import Figure  # matplotlib's drawing modules load with the first figure

        orientation = network.orientation(ds, bins=params["bins"])
        n = max(n_snapshots(ds), 1)
        figure = Figure(figsize=(3.2 * n, 6.4), layout="constrained")
        for k in range(n_snapshots(ds)):
            load = f" ({float(ds['applied_load'].values[k]):g} N)" if "applied_load" in ds else ""
            rose(orientation, k, ax=figure.add_subplot(2, n, k + 1, projection="polar"),
                 title=f"contacts, snapshot {k}{load}")
            rose(orientation, k, variable="mean_normal_force",
                 ax=figure.add_subplot(2, n, n + k + 1, projection="polar"), title="mean normal force [N]")
        path = store.path(step.outputs[2])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        save_figure(figure, path, params["format"], dpi=params["dpi"], style=params.get("style"))
        note += ", roses"
    if params.get("chains") or params.get("fields"):
        note += ", " + chains_and_fields(step, store, ds)
    return note


def _as_figure(result):
    """The Figure a plot returned (granstat's plots return one; a plugin's may return axes)."""
    if hasattr(result, "savefig"):
        return result
    for candidate in (result, *(result if isinstance(result, (list, tuple)) else ())):
        if hasattr(candidate, "savefig"):
            return candidate
        figure = getattr(candidate, "figure", None) or getattr(candidate, "get_figure", lambda: None)()
        if figure is not None and hasattr(figure, "savefig"):
            return figure
    if hasattr(result, "flat"):  # an array of axes
        return result.flat[0].figure
    raise TypeError(f"report.plot() returned {type(result).__name__}, not a matplotlib Figure")


def _dataset(step: Step, store: Store) -> str:
    members = step.params["members"]
    lazy = importlib.util.find_spec("dask") is not None  # dask is optional (granstat[distributed])
    with contextlib.ExitStack() as stack:
        stack.enter_context(NETCDF_LOCK)  # the lazy reads below run inside save(): keep HDF5 to one thread
        if lazy:
            import dask

            # the chunks are computed here, one after the other, never sent from this task to a cluster
            stack.enter_context(dask.config.set(scheduler="synchronous"))
        opened = []
        for path in step.context["datasets"]:
            handle = xr.load_dataset(store.path(path), engine="netcdf4", decode_times=False,
                                     chunks={} if lazy else None)
            stack.callback(handle.close)
            opened.append(handle)
        combined = combine_members(
            opened,
            [m["label"] for m in members],
            [m["coords"] for m in members],
            source=step.params["source"],
            member_options={m["label"]: m["options"] for m in members},
            scene=step.params["scene"],
        )
        save(combined, store.path(step.outputs[0]))
    return f"{len(members)} member(s), {int(combined.sizes.get('snapshot', 0))} snapshots"


def _table(step: Step, store: Store) -> str:
    members = step.params["members"]
    frames = []
    for member, path in zip(members, step.context["tables"]):
        frame = pd.read_csv(store.path(path))
        extra = {"member": member["label"], **{k: v for k, v in member["coords"].items()}}
        for position, (key, value) in enumerate(extra.items()):
            column = key if key not in frame.columns else f"sweep_{key}"
            frame.insert(position, column, value)
        frames.append(frame)
    table = pd.concat(frames, ignore_index=True)
    rows = len(table)
    for fmt, relative in zip(step.params["formats"], step.outputs):
        path = store.path(relative)
        if fmt == "csv":
            with atomic_path(path) as tmp:
                table.to_csv(tmp, index=False)
        else:
            _table_to_netcdf(table, path, step.params)
    return f"{rows} row(s) from {len(members)} member(s)"


def _table_to_netcdf(table, path: str, params: dict) -> None:
    """The combined table as a netCDF file: one variable per column along ``row``."""
    data_vars = {}
    for column in table.columns:
        values = table[column].to_numpy()
        if values.dtype == object:
            values = np.array(["" if v is None or (isinstance(v, float) and np.isnan(v)) else str(v) for v in values],
                              dtype=object)
        elif values.dtype == bool:
            values = values.astype(np.int8)
        data_vars[str(column)] = xr.Variable(("row",), values, {"long_name": str(column)})
    ds = xr.Dataset(data_vars, attrs={
        "title": "granstat goodness-of-fit table",
        "scene": params["scene"],
        "fit_method": params["method"],
        "Conventions": "CF-1.10",
    })
    write_netcdf(path, ds, encoding={name: {"_FillValue": None} for name in ds.variables}, parameter=None,
                 makedirs=True)



_KINDS = {
    "network-stats": _network_stats,
    "pool": pool,
    "source": _source,
    "source-step": _source_step,
    "assemble": _assemble,
    "fit": _fit,
    "figure": _figure,
    "network": _network,
    "dataset": _dataset,
    "table": _table,
    "post": run_post,
}
