"""The step graph of a scene: every step with its parameters, outputs and hash.

:func:`plan` turns a :class:`~granstat.scene._spec.Scene` into a list of
:class:`~granstat.scene._store.Step`, each after its upstream steps.  A step's
hash covers its kind, its parameters (file options by content and relative to
the scene's folder, so that moving a project keeps its cache), its outputs,
the hashes of its upstream steps and the granstat version.
"""

from __future__ import annotations

import glob
import os
import sys

from granstat._version import __version__
from granstat.errors import InputError
from granstat.scene._post import post_steps, relative_path
from granstat.scene._spec import Scene, file_options, is_file_option, label_part
from granstat.scene._store import META_DIR, Step, digest, file_digest

__all__ = ["plan", "check_no_input_overwritten", "source_identity", "fit_params", "figure_params", "figure_hash_params", "portable", "pool_groups"]


def source_identity(scene: Scene) -> dict:
    """The source of ``scene`` as its hash sees it: registered name, class path and its module's ``__version__``."""
    cls = scene.source_class
    module = sys.modules.get(cls.__module__)
    return {
        "source": scene.source_name,
        "class": f"{cls.__module__}.{cls.__qualname__}",
        "class_version": str(getattr(module, "__version__", "")),
    }


def fit_params(fit) -> dict:
    """The fit step's parameters (what its hash covers): ``mean_one`` only where set, so that the
    fits of scenes written before it keep their hashes."""
    options = dict(fit.options)
    if fit.mean_one:
        options["mean_one"] = True
    return {"models": fit.models, "method": fit.method, "options": options}


def plan(scene: Scene) -> list[Step]:
    """Every step of ``scene`` in an order where each comes after its upstream steps, hashed.

    Parameters
    ----------
    scene : Scene
        A scene, as :func:`read_scene` gives.

    Returns
    -------
    list of Step
    """
    steps: list[Step] = []
    identity = source_identity(scene)
    source_ids: dict[str, str] = {}
    fit_ids: dict[str, str] = {}
    steps_option = scene.steps_option
    base = os.path.dirname(os.path.abspath(scene.file)) if scene.file else os.getcwd()
    for member in scene.members:
        files = {}
        for key in file_options(scene.source_class):
            value = member.options.get(key)
            if isinstance(value, str) and is_file_option(scene.source_class, key, value):
                files[key] = {relative_path(path, base): sha for path, sha in file_digest(value).items()}
        label = member.label
        if steps_option is not None and isinstance(member.options.get(steps_option), list):
            values = member.options[steps_option]
            part_ids, parts = [], []
            for index, value in enumerate(values):
                options = dict(member.options)
                step_id = f"source/{label}/step-{index}"
                step = Step(
                    id=step_id,
                    kind="source-step",
                    deps=(part_ids[-1],) if part_ids else (),
                    params={**identity, "member": label, "options": options, "steps_option": steps_option,
                            "steps_prefix": values[: index + 1], "index": index, "step_value": value,
                            "files": files},
                    outputs=(f"data/{label}/step-{index}.nc", f"{META_DIR}/state/{label}/step-{index}.npz"),
                    context={"source_class": scene.source_class,
                             "previous_state": f"{META_DIR}/state/{label}/step-{index - 1}.npz"},
                )
                # the hash sees only the steps so far: editing a later entry keeps this one
                step.hash_params = {k: v for k, v in step.params.items() if k != "options"}
                step.hash_params["options"] = portable(
                    {k: v for k, v in options.items() if k != steps_option}, base, scene.source_class)
                steps.append(step)
                part_ids.append(step_id)
                parts.append(step.outputs[0])
            steps.append(Step(id=f"source/{label}", kind="assemble", deps=tuple(part_ids),
                              params={"member": label, "steps": len(part_ids)},
                              outputs=(f"data/{label}.nc",), context={"parts": parts}))
        else:
            params = {**identity, "member": label, "options": dict(member.options), "files": files}
            steps.append(Step(
                id=f"source/{label}", kind="source", deps=(), params=params,
                outputs=(f"data/{label}.nc",), context={"source_class": scene.source_class},
                hash_params={**params, "options": portable(member.options, base, scene.source_class)},
            ))
        source_ids[label] = f"source/{label}"
        if scene.output.networks:
            fmt = scene.output.figures or "png"
            steps.append(Step(
                id=f"network/{label}", kind="network", deps=(source_ids[label],),
                params=figure_params(scene, fmt), hash_params=figure_hash_params(scene, fmt),
                outputs=(f"figures/network/{label}.{fmt}",), context={"dataset": f"data/{label}.nc"},
            ))
        if scene.network is not None:
            fmt = scene.output.figures or "png"
            spec = scene.network
            outputs = (f"network/{label}.nc", f"network/{label}.csv")
            if spec.roses:
                outputs += (f"figures/roses/{label}.{fmt}",)
            if spec.chains:
                outputs += (f"network/{label}-chains.nc", f"figures/chains/{label}.{fmt}")
            if spec.fields is not None:
                outputs += (f"network/{label}-fields.nc", f"figures/fields/{label}.{fmt}")
            steps.append(Step(
                id=f"network-stats/{label}", kind="network-stats", deps=(source_ids[label],),
                params={"zmin": spec.zmin, "roses": spec.roses, "bins": spec.bins, "threshold": spec.threshold,
                        "format": fmt, "dpi": scene.output.dpi, "chains": spec.chains,
                        "fields": list(spec.fields) if spec.fields is not None else None},
                outputs=outputs, context={"dataset": f"data/{label}.nc"},
            ))
        if scene.fit is not None:
            fit_step_params = fit_params(scene.fit)
            fit_ids[label] = f"fit/{label}"
            steps.append(Step(
                id=f"fit/{label}", kind="fit", deps=(source_ids[label],), params=fit_step_params,
                outputs=(f"fits/{label}.csv", f"fits/{label}.nc", f"{META_DIR}/objects/fit-{label}.npz"),
                context={"dataset": f"data/{label}.nc"},
            ))
            if scene.output.figures:
                fmt = scene.output.figures
                steps.append(Step(
                    id=f"figure/{label}", kind="figure", deps=(fit_ids[label],),
                    params=figure_params(scene, fmt), hash_params=figure_hash_params(scene, fmt),
                    outputs=(f"figures/{label}.{fmt}",),
                    context={"report": f"{META_DIR}/objects/fit-{label}.npz", "dataset": f"data/{label}.nc",
                             "fit_params": fit_step_params},
                ))
    members = [{"label": m.label, "coords": m.coords, "options": m.options} for m in scene.members]
    groups = pool_groups(scene) if scene.fit is not None and scene.fit.pool else {}
    pooled_fit_ids = []
    for group, (coords, labels) in groups.items():
        steps.append(Step(
            id=f"pool/{group}", kind="pool", deps=tuple(source_ids[m] for m in labels),
            params={"group": group, "members": labels, "coords": coords, "pooled_over": list(scene.fit.pool),
                    "normalize": scene.fit.pool_normalize,
                    "exclude_walls": bool(scene.fit.options.get("exclude_walls", False))},
            outputs=(f"pooled/{group}.nc",), context={"datasets": [f"data/{m}.nc" for m in labels]},
        ))
        fit_step_params = fit_params(scene.fit)
        pooled_fit_ids.append(f"fit/pooled/{group}")
        steps.append(Step(
            id=f"fit/pooled/{group}", kind="fit", deps=(f"pool/{group}",), params=fit_step_params,
            outputs=(f"fits/pooled/{group}.csv", f"fits/pooled/{group}.nc",
                     f"{META_DIR}/objects/fit-pooled-{group}.npz"),
            context={"dataset": f"pooled/{group}.nc"},
        ))
        if scene.output.figures:
            fmt = scene.output.figures
            steps.append(Step(
                id=f"figure/pooled/{group}", kind="figure", deps=(f"fit/pooled/{group}",),
                params=figure_params(scene, fmt), hash_params=figure_hash_params(scene, fmt),
                outputs=(f"figures/pooled/{group}.{fmt}",),
                context={"report": f"{META_DIR}/objects/fit-pooled-{group}.npz",
                         "dataset": f"pooled/{group}.nc", "fit_params": fit_step_params},
            ))
    if scene.output.dataset:
        params = {"source": scene.source_name, "scene": scene.name, "members": members}
        steps.append(Step(
            id="dataset", kind="dataset", deps=tuple(source_ids.values()), params=params,
            outputs=("dataset.nc",), context={"datasets": [f"data/{m.label}.nc" for m in scene.members]},
            hash_params={**params, "members": [{**m, "options": portable(m["options"], base, scene.source_class)} for m in members]},
        ))
    if scene.fit is not None and scene.output.table:
        names = {"csv": "gof.csv", "netcdf": "gof.nc"}
        steps.append(Step(
            id="table", kind="table", deps=tuple(fit_ids.values()),
            params={"scene": scene.name, "method": scene.fit.method, "formats": list(scene.output.table),
                    "members": [{"label": m["label"], "coords": m["coords"]} for m in members]},
            outputs=tuple(names[f] for f in scene.output.table),
            context={"tables": [f"fits/{m.label}.csv" for m in scene.members]},
        ))
    if groups and scene.output.table:
        names = {"csv": "gof_pooled.csv", "netcdf": "gof_pooled.nc"}
        steps.append(Step(
            id="table/pooled", kind="table", deps=tuple(pooled_fit_ids),
            params={"scene": scene.name, "method": scene.fit.method, "formats": list(scene.output.table),
                    "members": [{"label": g, "coords": c} for g, (c, _) in groups.items()]},
            outputs=tuple(names[f] for f in scene.output.table),
            context={"tables": [f"fits/pooled/{g}.csv" for g in groups]},
        ))
    if scene.post:  # the [[post]] scripts: downstream of every other step
        steps += post_steps(scene.post, root=scene.output.dir, base=base, upstream=list(steps))
    check_no_input_overwritten(scene, steps, base)
    by_id: dict[str, Step] = {}
    for step in steps:
        hashed = step.params if step.hash_params is None else step.hash_params
        step.hash = digest({
            "kind": step.kind,
            "params": hashed,
            "outputs": list(step.outputs),
            "upstream": [by_id[d].hash for d in step.deps],
            "granstat_version": __version__,
        })
        by_id[step.id] = step
    return steps


def figure_params(scene: Scene, fmt: str) -> dict:
    """Parameters of a figure or network step: format, dpi and (when given) the style."""
    params = {"format": fmt, "dpi": scene.output.dpi}
    if scene.output.figure_style is not None:
        params["style"] = scene.output.figure_style
    return params


def figure_hash_params(scene: Scene, fmt: str) -> dict | None:
    """A style file enters the hash by its contents, not by where it lies (None: hash the params)."""
    style = scene.output.figure_style
    if style is None or not os.path.isfile(style):
        return None
    return {**figure_params(scene, fmt), "style": {"file": os.path.basename(style),
                                                     "sha256": next(iter(file_digest(style).values()))}}


def portable(options: dict, base: str, cls=None) -> dict:
    """Options with file paths relative to the scene's folder: moving a project keeps its cache."""
    return {k: (relative_path(v, base) if isinstance(v, str) and is_file_option(cls, k, v) else v)
            for k, v in options.items()}


def pool_groups(scene: Scene) -> dict[str, tuple[dict, list[str]]]:
    """Members that differ only in the pooled coordinates: group label -> (shared coords, member labels)."""
    groups: dict[str, tuple[dict, list[str]]] = {}
    for member in scene.members:
        coords = {k: v for k, v in member.coords.items() if k not in scene.fit.pool}
        parts = []
        for key, value in coords.items():
            if value is None or (key != "case" and "case" in coords and key in scene.varying_case_keys):
                continue
            parts.append(str(value) if key == "case" else label_part(key, value))
        label = "_".join(parts) or "all"
        groups.setdefault(label, (coords, []))[1].append(member.label)
    return groups


def _scene_inputs(scene: Scene, base: str) -> list[tuple[str, str, tuple]]:
    """Every file the scene reads: ``(path, what, key path for the line)`` (patterns expanded)."""
    found: list[tuple[str, str, tuple]] = []
    if scene.file:
        found.append((os.path.abspath(scene.file), "the scene file", ()))
    for member in scene.members:
        for key, value in member.options.items():
            values = value if isinstance(value, list) else [value]
            for item in values:
                if isinstance(item, str) and item and is_file_option(scene.source_class, key, item):
                    matches = glob.glob(item) if glob.has_magic(item) else [item]
                    for path in matches or [item]:
                        found.append((os.path.abspath(path), f"the input {key} = {item!r} of member "
                                      f"{member.label!r}", ("source", key)))
    style = scene.output.figure_style
    if isinstance(style, str) and os.path.isfile(style):
        found.append((os.path.abspath(style), "the figure style", ("output", "figure_style")))
    for spec in scene.post:
        for item in (spec.script, *spec.inputs):
            found.append((os.path.abspath(item), f"an input of post step {spec.name!r}", ()))
    return found


def _same(a: str, b: str) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_no_input_overwritten(scene: Scene, steps: list[Step], base: str) -> None:
    """Refuse, before anything is computed, a scene whose steps would write over one of its own inputs.

    Every output of every step (under ``[output] dir``, the ``.granstat`` cache
    included, and the ``[[post]]`` outputs) is compared with every file the
    scene reads: the scene file, each member's file options (``path``,
    ``calibration``, ``atoms``, ``initial``, ...; patterns expanded), the
    figure style and the post scripts and their ``inputs``.  Links are resolved.
    """
    root = scene.output.dir
    inputs = _scene_inputs(scene, base)
    if not inputs:
        return
    by_real = {}
    for path, what, key in inputs:
        by_real.setdefault(os.path.realpath(path), (path, what, key))
    for step in steps:
        for relative in step.outputs:
            target = os.path.normpath(os.path.join(root, relative))
            real = os.path.realpath(target)
            hit = by_real.get(real)
            if hit is None and os.path.exists(target):
                hit = next((item for item in inputs if _same(target, item[0])), None)
            if hit is not None:
                path, what, key = hit
                line = scene.lines.line(key) if key else None
                raise InputError(f"step {step.id} would write {target}, which is {what}: refusing to overwrite "
                                 f"an input (choose another [output] dir, or move the input)",
                                 file=scene.file, line=line)
