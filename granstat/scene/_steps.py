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
    (JSON and arrays: nothing in the results folder is ever unpickled).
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
``post``
    a ``[[post]]`` script of the scene, run with this Python after every other
    step -> the files it declares (:mod:`granstat.scene._post`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import time
from typing import Any

from granstat.errors import InputError
from granstat.scene._post import run_post
from granstat.scene._state import load_state, save_state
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
    from granstat.dataset import load_dataset, save
    from granstat.scene._combine import combine_members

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


def _fit_report(ds, params: dict):
    from granstat.fitting import fit

    return fit(ds, models=params["models"], method=params["method"], **params["options"])


def _fit(step: Step, store: Store) -> str:
    from granstat.dataset import load_dataset

    ds = load_dataset(store.path(step.context["dataset"]))
    report = _fit_report(ds, step.params)
    csv_path, nc_path, report_path = (store.path(p) for p in step.outputs)
    for path in (csv_path, nc_path, report_path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
    report.to_csv(csv_path)  # each written atomically (granstat._output)
    report.to_netcdf(nc_path)
    save_state(report_path, _report_state(report))
    table = getattr(report, "table", None)
    rows = len(table) if table is not None else 0
    return f"{rows} row(s)"


def _state_jsonable(value):
    import numpy as np

    if isinstance(value, dict):
        return {str(k): _state_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_state_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return {"__array__": value.tolist()}
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return repr(value)


def _report_state(report) -> dict:
    """A fit report as JSON (results, attrs) and arrays (the fitted data), for :func:`save_state`."""
    import numpy as np

    results = [_state_jsonable(dataclasses.asdict(r)) for r in report.results]
    state = {"results": json.dumps(results), "attrs": json.dumps(_state_jsonable(report.attrs))}
    entries = {}
    for k, entry in report.data.items():
        kinds = {}
        for name, value in entry.items():
            key = f"data-{k}-{name}"
            if isinstance(value, np.ndarray):
                state[key] = value
                kinds[name] = "array"
            else:
                kinds[name] = _state_jsonable(value)
        entries[str(k)] = kinds
    state["data"] = json.dumps(entries)
    return state


def _unjson(value):
    import numpy as np

    if isinstance(value, dict):
        if set(value) == {"__array__"}:
            return np.asarray(value["__array__"], dtype=np.float64)
        return {k: _unjson(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_unjson(v) for v in value]
    return value


def _report_from_state(state: dict):
    from granstat.fitting import FitReport, FitResult

    fields = {f.name for f in dataclasses.fields(FitResult)}
    results = []
    for item in json.loads(state["results"]):
        item = {k: _unjson(v) for k, v in item.items() if k in fields}
        if isinstance(item.get("free"), list):
            item["free"] = tuple(item["free"])
        results.append(FitResult(**item))
    data = {}
    for k, kinds in json.loads(state["data"]).items():
        data[int(k)] = {name: (state[f"data-{k}-{name}"] if kind == "array" else kind) for name, kind in kinds.items()}
    return FitReport(results, data, _unjson(json.loads(state["attrs"])))


def _load_report(step: Step, store: Store):
    """The fit's report from its stored numbers, or (unusable) fitted again from the dataset."""
    try:
        return _report_from_state(load_state(store.path(step.context["report"])))
    except (InputError, KeyError, TypeError, ValueError):
        from granstat.dataset import load_dataset

        ds = load_dataset(store.path(step.context["dataset"]))
        return _fit_report(ds, step.context["fit_params"])


def _figure(step: Step, store: Store) -> str:
    from granstat.plot import save_figure

    report = _load_report(step, store)
    style = step.params.get("style")
    figure = _as_figure(report.plot(style=style))
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save_figure(figure, path, step.params["format"], dpi=step.params["dpi"], style=style)
    return ""


def _network(step: Step, store: Store) -> str:
    """The force network of every snapshot of a member (the paper's Fig. 1), one panel each."""
    from matplotlib.figure import Figure

    from granstat.dataset import load_dataset
    from granstat.plot import force_network, save_figure
    from granstat.plot_style import style_context

    ds = load_dataset(store.path(step.context["dataset"]))
    n = max(ds.granstat.n_snapshots, 1)
    style = step.params.get("style")
    with style_context(style):
        import matplotlib as mpl

        width = float(mpl.rcParams["figure.figsize"][0])  # the style's figure width, shared by the panels
        figure = Figure(figsize=(width, 1.15 * width / n + 0.3), layout="constrained")
        axes = figure.subplots(1, n, squeeze=False)[0]
        for k in range(ds.granstat.n_snapshots):
            force_network(ds, k, ax=axes[k], style=style)
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save_figure(figure, path, step.params["format"], dpi=step.params["dpi"], style=style)
    return f"{ds.granstat.n_snapshots} network(s)"


def _network_stats(step: Step, store: Store) -> str:
    """``granstat.network.summary`` of a member -> netCDF + CSV, and the contact roses of each snapshot."""
    from granstat import network
    from granstat.dataset import load_dataset

    ds = load_dataset(store.path(step.context["dataset"]))
    params = step.params
    summary = network.summary(ds, zmin=params["zmin"], threshold=params["threshold"],
                              chains=bool(params.get("chains")))
    summary.attrs["scene_member"] = ds.attrs.get("scene_member", "")
    nc_path, csv_path = (store.path(p) for p in step.outputs[:2])
    os.makedirs(os.path.dirname(nc_path), exist_ok=True)
    from granstat.dataset import NETCDF_LOCK

    with NETCDF_LOCK, atomic_path(nc_path) as tmp:
        summary.to_netcdf(tmp, engine="netcdf4")
    with atomic_path(csv_path) as tmp:
        summary.to_dataframe().to_csv(tmp)
    note = f"{summary.sizes['snapshot']} snapshot(s)"
    if params["roses"]:
        from matplotlib.figure import Figure

        from granstat.plot import rose, save_figure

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
        save_figure(figure, path, params["format"], dpi=params["dpi"], style=params.get("style"))
        note += ", roses"
    if params.get("chains") or params.get("fields"):
        from granstat.scene._chain_steps import chains_and_fields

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
    import pandas as pd

    members = step.params["members"]
    frames = []
    for member, path in zip(members, step.context["tables"]):
        frame = pd.read_csv(store.path(path))
        if "nfree" in frame.columns and "nvarys" not in frame.columns:  # a member table written before the rename
            frame = frame.rename(columns={"nfree": "nvarys"})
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


#: contact variables that are forces (N): rescaled together by the member normalization
_FORCE_VARIABLES = ("normal_force", "tangential_force", "force_x", "force_y", "force_z")


def _pool(step: Step, store: Store) -> str:
    """Snapshot k of the group = the contacts of snapshot k of every member, one after the other.

    ``normalize = "member"`` (the default, the paper's way): each member's forces of snapshot k
    are multiplied by <F>_pooled / <F>_member, so that the fit's normalization of the pooled
    snapshot by its mean gives every contact f = F / <F>_member, each member normalized by its own
    mean (the pooled mean is unchanged by that rescaling).  The means are those the fit takes
    (wall contacts left out with ``exclude_walls``).  ``"pooled"``: the raw forces, all members
    divided by the pooled mean.
    """
    import json

    import numpy as np

    from granstat.dataset import CONTACT_VARIABLES, from_snapshots, load_dataset, save

    datasets = [load_dataset(store.path(p)) for p in step.context["datasets"]]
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
    normalize = step.params.get("normalize", "pooled")
    exclude_walls = bool(step.params.get("exclude_walls", False))
    snapshots = []
    factors = []
    for k in range(n_snapshots):
        snapshot = {}
        if normalize == "member":
            used = [ds.granstat.normal_forces(k)[~ds.granstat.wall_mask(k)] if exclude_walls
                    else ds.granstat.normal_forces(k) for ds in datasets]
            means = np.array([u.mean() if u.size else np.nan for u in used])
            sizes = np.array([u.size for u in used])
            if np.any(~(means > 0) & (sizes > 0)):
                raise InputError(f"cannot normalize the members of group {step.params['group']!r} at snapshot {k}: "
                                 f"a member's mean normal force is not positive", parameter="pool_normalize")
            pooled_mean = float(np.sum(np.nan_to_num(means) * sizes) / max(sizes.sum(), 1))
            scale = np.where(sizes > 0, pooled_mean / np.where(means > 0, means, 1.0), 1.0)
        else:
            scale = np.ones(len(datasets))
        factors.append([float(v) for v in scale])
        for name in shared:
            parts = [ds[name].values[ds.granstat.contact_slice(k)] for ds in datasets]
            if name in ("particle_i", "particle_j"):
                parts = [np.where(part > 0, part + m * stride, part) for m, part in enumerate(parts)]
            if name in _FORCE_VARIABLES and normalize == "member":
                parts = [part * factor for part, factor in zip(parts, scale)]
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
        "pooling": ("snapshot k holds the contacts of snapshot k of every member; "
                    + ("each member's forces times <F>_pooled / <F>_member (member_scale), so that f = F/<F> "
                       "of the pooled snapshot is each member's own F/<F>_member" if normalize == "member"
                       else "raw forces (N), normalized by the pooled mean")),
        "pool_normalize": normalize,
        "member_scale": json.dumps(factors),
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
    "post": run_post,
}
