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
    ``.granstat/state/<member>/step-<k>.pickle``.
``assemble``
    the steps of one member concatenated -> ``data/<member>.nc``.
``fit``
    ``gs.fit(ds, models=..., method=..., **options)`` -> ``fits/<member>.csv``,
    ``fits/<member>.nc`` (the report's ``to_csv`` / ``to_netcdf``) and the
    report pickled for the figure step, ``.granstat/objects/fit-<member>.pickle``.
``figure``
    ``report.plot()`` -> ``figures/<member>.<format>``.
``dataset``
    every member's dataset combined (:mod:`granstat.scene._combine`) -> ``dataset.nc``.
``network-stats``
    ``granstat.network.summary(ds, zmin=..., threshold=...)`` -> ``network/<member>.nc``,
    ``network/<member>.csv`` and (``roses``) ``figures/roses/<member>.<format>``; with ``chains`` and
    ``fields`` also the force chains and the coarse-grained fields (:mod:`granstat.scene._chain_steps`).
``table``
    every member's goodness-of-fit table, with the member's sweep values as
    columns -> ``gof.csv`` and ``gof.nc``.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import time
from typing import Any

from granstat.errors import InputError
from granstat.scene._store import Step, Store, atomic_path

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
    note = _KINDS[step.kind](step, store)
    seconds, cpu_seconds = time.perf_counter() - start, time.thread_time() - cpu_start
    store.record(step, seconds)
    return StepResult(id=step.id, kind=step.kind, seconds=seconds, cpu_seconds=cpu_seconds, note=note or "")


def _open_source(step: Step):
    from granstat.sources import open_source

    options = dict(step.params["options"])
    path = options.pop("path", None)
    return open_source(step.context["source_class"], path, **options)


def _check_complete(ds, step: Step) -> None:
    if int(ds.attrs.get("interrupted", 0) or 0):  # a source that kept a partial run
        raise KeyboardInterrupt(f"{step.id}: the source was interrupted; its partial result is not kept")


def _source(step: Step, store: Store) -> str:
    from granstat.dataset import save

    ds = _open_source(step).read()
    _check_complete(ds, step)
    ds.attrs["scene_member"] = step.params["member"]
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save(ds, path)
    return f"{ds.sizes.get('snapshot', 0)} snapshot(s), {ds.sizes.get('contact', 0)} contacts"


def _source_step(step: Step, store: Store) -> str:
    from granstat.dataset import save

    index = step.params["index"]
    previous = step.context.get("previous_state")
    state = None
    if index > 0:
        with open(store.path(previous), "rb") as handle:
            state = pickle.load(handle)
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
    os.makedirs(os.path.dirname(state_path), exist_ok=True)
    with atomic_path(state_path) as tmp:
        with open(tmp, "wb") as handle:
            pickle.dump(new_state, handle, protocol=pickle.HIGHEST_PROTOCOL)
    os.makedirs(os.path.dirname(data_path), exist_ok=True)
    save(ds, data_path)
    return f"{step.params['steps_option']}[{index}] = {step.params['step_value']!r}, {ds.sizes.get('contact', 0)} contacts"


def _assemble(step: Step, store: Store) -> str:
    from granstat.dataset import open_dataset, save
    from granstat.scene._combine import combine_members

    parts = [open_dataset(store.path(p)) for p in step.context["parts"]]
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


def _fit_report(ds, params: dict):
    from granstat.fitting import fit

    return fit(ds, models=params["models"], method=params["method"], **params["options"])


def _fit(step: Step, store: Store) -> str:
    from granstat.dataset import open_dataset

    ds = open_dataset(store.path(step.context["dataset"]))
    report = _fit_report(ds, step.params)
    csv_path, nc_path, pickle_path = (store.path(p) for p in step.outputs)
    for path in (csv_path, nc_path, pickle_path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
    with atomic_path(csv_path) as tmp:
        report.to_csv(tmp)
    with atomic_path(nc_path) as tmp:
        report.to_netcdf(tmp)
    with atomic_path(pickle_path) as tmp:
        with open(tmp, "wb") as handle:
            try:
                pickle.dump(report, handle, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception:  # an unpicklable report: the figure step refits instead
                handle.truncate(0)
    table = getattr(report, "table", None)
    rows = len(table) if table is not None else 0
    return f"{rows} row(s)"


def _load_report(step: Step, store: Store):
    """The fit's report from its pickle, or (pickle unusable) fitted again from the dataset."""
    try:
        with open(store.path(step.context["report"]), "rb") as handle:
            return pickle.load(handle)
    except Exception:
        from granstat.dataset import open_dataset

        ds = open_dataset(store.path(step.context["dataset"]))
        return _fit_report(ds, step.context["fit_params"])


def _figure(step: Step, store: Store) -> str:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        with contextlib.suppress(Exception):
            matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    report = _load_report(step, store)
    result = report.plot()
    figure = _as_figure(result)
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fmt = step.params["format"]
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format=fmt, dpi=step.params["dpi"], metadata=_figure_metadata(fmt))
    plt.close(figure)
    return ""


def _network(step: Step, store: Store) -> str:
    """The force network of every snapshot of a member (the paper's Fig. 1), one panel each."""
    from matplotlib.figure import Figure

    from granstat.dataset import open_dataset
    from granstat.plot import force_network

    ds = open_dataset(store.path(step.context["dataset"]))
    n = max(ds.granstat.n_snapshots, 1)
    figure = Figure(figsize=(4.3 * n, 4.6), layout="constrained")
    axes = figure.subplots(1, n, squeeze=False)[0]
    for k in range(ds.granstat.n_snapshots):
        force_network(ds, k, ax=axes[k])
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fmt = step.params["format"]
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format=fmt, dpi=step.params["dpi"], metadata=_figure_metadata(fmt))
    return f"{ds.granstat.n_snapshots} network(s)"


def _network_stats(step: Step, store: Store) -> str:
    """``granstat.network.summary`` of a member -> netCDF + CSV, and the contact roses of each snapshot."""
    from granstat import network
    from granstat.dataset import open_dataset

    ds = open_dataset(store.path(step.context["dataset"]))
    params = step.params
    summary = network.summary(ds, zmin=params["zmin"], threshold=params["threshold"])
    summary.attrs["scene_member"] = ds.attrs.get("scene_member", "")
    nc_path, csv_path = (store.path(p) for p in step.outputs[:2])
    os.makedirs(os.path.dirname(nc_path), exist_ok=True)
    with atomic_path(nc_path) as tmp:
        summary.to_netcdf(tmp, engine="netcdf4")
    with atomic_path(csv_path) as tmp:
        summary.to_dataframe().to_csv(tmp)
    note = f"{summary.sizes['snapshot']} snapshot(s)"
    if params["roses"]:
        from matplotlib.figure import Figure

        from granstat.plot import rose

        orientation = network.orientation(ds, bins=params["bins"])
        n = max(ds.granstat.n_snapshots, 1)
        figure = Figure(figsize=(3.2 * n, 6.4), layout="constrained")
        for k in range(ds.granstat.n_snapshots):
            load = f" ({float(ds['applied_load'].values[k]):g} N)" if "applied_load" in ds else ""
            rose(orientation, k, ax=figure.add_subplot(2, n, k + 1, projection="polar"),
                 title=f"contacts, snapshot {k}{load}")
            rose(orientation, k, variable="mean_normal_force",
                 ax=figure.add_subplot(2, n, n + k + 1, projection="polar"), title="mean normal force [N]")
        path = store.path(step.outputs[2])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        fmt = params["format"]
        with atomic_path(path) as tmp:
            figure.savefig(tmp, format=fmt, dpi=params["dpi"], metadata=_figure_metadata(fmt))
        note += ", roses"
    if params.get("chains") or params.get("fields"):
        from granstat.scene._chain_steps import chains_and_fields

        note += ", " + chains_and_fields(step, store, ds)
    return note


def _as_figure(result):
    import matplotlib.pyplot as plt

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
    return plt.gcf()


def _figure_metadata(fmt: str) -> dict:
    # no creation dates in the files: the same inputs give the same bytes
    if fmt == "png":
        return {"Software": None}
    if fmt == "pdf":
        return {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}
    if fmt == "svg":
        return {"Date": None, "Creator": None}
    return {}


def _dataset(step: Step, store: Store) -> str:
    import importlib.util

    import xarray as xr

    from granstat.dataset import NETCDF_LOCK, save
    from granstat.scene._combine import combine_members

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
            handle = xr.open_dataset(store.path(path), engine="netcdf4", decode_times=False,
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
    import pandas as pd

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
        with atomic_path(path) as tmp:
            if fmt == "csv":
                table.to_csv(tmp, index=False)
            else:
                _table_to_netcdf(table, tmp, step.params)
    return f"{rows} row(s) from {len(members)} member(s)"


def _table_to_netcdf(table, path: str, params: dict) -> None:
    """The combined table as a netCDF file: one variable per column along ``row``."""
    import numpy as np
    import xarray as xr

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
    from granstat.dataset import NETCDF_LOCK

    with NETCDF_LOCK:
        ds.to_netcdf(path, engine="netcdf4", format="NETCDF4",
                 encoding={name: {"_FillValue": None} for name in ds.variables})


def _pool(step: Step, store: Store) -> str:
    """Snapshot k of the group = the contacts of snapshot k of every member, one after the other."""
    import json

    import numpy as np

    from granstat.dataset import CONTACT_VARIABLES, from_snapshots, open_dataset, save

    datasets = [open_dataset(store.path(p)) for p in step.context["datasets"]]
    members = step.params["members"]
    counts = {int(ds.sizes.get("snapshot", 0)) for ds in datasets}
    if len(counts) != 1:
        raise InputError(
            f"cannot pool {', '.join(members)}: they have different numbers of snapshots "
            f"({', '.join(str(int(ds.sizes.get('snapshot', 0))) for ds in datasets)})",
            parameter="pool",
        )
    n_snapshots = counts.pop()
    shared = [name for name in CONTACT_VARIABLES if all(name in ds.variables for ds in datasets)]
    # particle ids made distinct per member (member m's ids + m * stride; walls keep their negative ids),
    # so the pooled contact network is the members' disjoint union (rattlers, coordination stay per pack)
    stride = 1 + max((int(max(ds[n].values.max(initial=0) for n in ("particle_i", "particle_j")))
                      for ds in datasets if "particle_i" in ds.variables), default=0)
    snapshots = []
    for k in range(n_snapshots):
        snapshot = {}
        for name in shared:
            parts = [ds[name].values[ds.granstat.contact_slice(k)] for ds in datasets]
            if name in ("particle_i", "particle_j"):
                parts = [np.where(part > 0, part + m * stride, part) for m, part in enumerate(parts)]
            snapshot[name] = np.concatenate(parts)
        if all("applied_load" in ds.variables for ds in datasets):
            loads = np.array([ds["applied_load"].values[k] for ds in datasets])
            if np.all(loads == loads[0]):
                snapshot["applied_load"] = float(loads[0])
        snapshots.append(snapshot)
    attrs = {
        "scene_group": step.params["group"],
        "pooled_members": json.dumps(members),
        "pooled_over": json.dumps(step.params["pooled_over"]),
        "pooling": "snapshot k holds the contacts of snapshot k of every member (raw forces, N)",
    }
    for key in ("material",):
        values = {ds.attrs.get(key) for ds in datasets}
        if len(values) == 1 and None not in values:
            attrs[key] = values.pop()
    options = {"members": {m: json.loads(ds.attrs.get("source_options", "{}")) for m, ds in zip(members, datasets)}}
    pooled = from_snapshots(snapshots, source=datasets[0].attrs.get("source", ""), source_options=options,
                            attrs=attrs)
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save(pooled, path)
    return f"{len(members)} member(s), {n_snapshots} snapshot(s), {pooled.sizes.get('contact', 0)} contacts"


_KINDS = {
    "network-stats": _network_stats,
    "pool": _pool,
    "source": _source,
    "source-step": _source_step,
    "assemble": _assemble,
    "fit": _fit,
    "figure": _figure,
    "network": _network,
    "dataset": _dataset,
    "table": _table,
}
