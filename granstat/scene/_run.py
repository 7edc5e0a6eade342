"""The step graph of a scene, its hashes, and running it serially or on dask.distributed."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
import time
import uuid
from collections.abc import Callable

from granstat._version import __version__
from granstat.errors import InputError
from granstat.scene._post import PostStepFailed, post_steps, relative_path
from granstat.scene._spec import FILE_OPTIONS, Scene, is_file_option
from granstat.scene._store import META_DIR, Step, Store, digest, file_digest

__all__ = ["plan", "run", "RunSummary"]

#: kinds whose steps are worth a worker of their own (the rest are quick).
HEAVY_KINDS = ("source", "source-step", "fit")


@dataclasses.dataclass
class RunSummary:
    """What a run did: step ids computed and skipped, in order, and where."""

    output_dir: str
    computed: list[str]
    skipped: list[str]
    scheduler: str
    seconds: float
    steps: list[dict] = dataclasses.field(default_factory=list)  # per computed step: seconds, cpu_seconds
    failed: dict[str, str] = dataclasses.field(default_factory=dict)  # post step id -> why it failed

    @property
    def up_to_date(self) -> bool:
        """True when nothing had to be computed."""
        return not self.computed


def _source_identity(scene: Scene) -> dict:
    cls = scene.source_class
    module = sys.modules.get(cls.__module__)
    return {
        "source": scene.source_name,
        "class": f"{cls.__module__}.{cls.__qualname__}",
        "class_version": str(getattr(module, "__version__", "")),
    }


def _fit_params(fit) -> dict:
    """The fit step's parameters (what its hash covers): ``mean_one`` only where set, so that the
    fits of scenes written before it keep their hashes."""
    options = dict(fit.options)
    if fit.mean_one:
        options["mean_one"] = True
    return {"models": fit.models, "method": fit.method, "options": options}


def plan(scene: Scene) -> list[Step]:
    """Every step of ``scene`` in an order where each comes after its upstream steps, hashed."""
    steps: list[Step] = []
    identity = _source_identity(scene)
    source_ids: dict[str, str] = {}
    fit_ids: dict[str, str] = {}
    steps_option = scene.steps_option
    base = os.path.dirname(os.path.abspath(scene.file)) if scene.file else os.getcwd()
    for member in scene.members:
        files = {}
        for key in FILE_OPTIONS + tuple(getattr(scene.source_class, "file_options", ())):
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
                step.hash_params["options"] = _portable(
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
                hash_params={**params, "options": _portable(member.options, base, scene.source_class)},
            ))
        source_ids[label] = f"source/{label}"
        if scene.output.networks:
            fmt = scene.output.figures or "png"
            steps.append(Step(
                id=f"network/{label}", kind="network", deps=(source_ids[label],),
                params=_figure_params(scene, fmt), hash_params=_figure_hash_params(scene, fmt),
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
            fit_params = _fit_params(scene.fit)
            fit_ids[label] = f"fit/{label}"
            steps.append(Step(
                id=f"fit/{label}", kind="fit", deps=(source_ids[label],), params=fit_params,
                outputs=(f"fits/{label}.csv", f"fits/{label}.nc", f"{META_DIR}/objects/fit-{label}.npz"),
                context={"dataset": f"data/{label}.nc"},
            ))
            if scene.output.figures:
                fmt = scene.output.figures
                steps.append(Step(
                    id=f"figure/{label}", kind="figure", deps=(fit_ids[label],),
                    params=_figure_params(scene, fmt), hash_params=_figure_hash_params(scene, fmt),
                    outputs=(f"figures/{label}.{fmt}",),
                    context={"report": f"{META_DIR}/objects/fit-{label}.npz", "dataset": f"data/{label}.nc",
                             "fit_params": fit_params},
                ))
    members = [{"label": m.label, "coords": m.coords, "options": m.options} for m in scene.members]
    groups = _pool_groups(scene) if scene.fit is not None and scene.fit.pool else {}
    pooled_fit_ids = []
    for group, (coords, labels) in groups.items():
        steps.append(Step(
            id=f"pool/{group}", kind="pool", deps=tuple(source_ids[m] for m in labels),
            params={"group": group, "members": labels, "coords": coords, "pooled_over": list(scene.fit.pool),
                    "normalize": scene.fit.pool_normalize,
                    "exclude_walls": bool(scene.fit.options.get("exclude_walls", False))},
            outputs=(f"pooled/{group}.nc",), context={"datasets": [f"data/{m}.nc" for m in labels]},
        ))
        fit_params = _fit_params(scene.fit)
        pooled_fit_ids.append(f"fit/pooled/{group}")
        steps.append(Step(
            id=f"fit/pooled/{group}", kind="fit", deps=(f"pool/{group}",), params=fit_params,
            outputs=(f"fits/pooled/{group}.csv", f"fits/pooled/{group}.nc",
                     f"{META_DIR}/objects/fit-pooled-{group}.npz"),
            context={"dataset": f"pooled/{group}.nc"},
        ))
        if scene.output.figures:
            fmt = scene.output.figures
            steps.append(Step(
                id=f"figure/pooled/{group}", kind="figure", deps=(f"fit/pooled/{group}",),
                params=_figure_params(scene, fmt), hash_params=_figure_hash_params(scene, fmt),
                outputs=(f"figures/pooled/{group}.{fmt}",),
                context={"report": f"{META_DIR}/objects/fit-pooled-{group}.npz",
                         "dataset": f"pooled/{group}.nc", "fit_params": fit_params},
            ))
    if scene.output.dataset:
        params = {"source": scene.source_name, "scene": scene.name, "members": members}
        steps.append(Step(
            id="dataset", kind="dataset", deps=tuple(source_ids.values()), params=params,
            outputs=("dataset.nc",), context={"datasets": [f"data/{m.label}.nc" for m in scene.members]},
            hash_params={**params, "members": [{**m, "options": _portable(m["options"], base, scene.source_class)} for m in members]},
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


def _figure_params(scene: Scene, fmt: str) -> dict:
    """Parameters of a figure or network step: format, dpi and (when given) the style."""
    params = {"format": fmt, "dpi": scene.output.dpi}
    if scene.output.figure_style is not None:
        params["style"] = scene.output.figure_style
    return params


def _figure_hash_params(scene: Scene, fmt: str) -> dict | None:
    """A style file enters the hash by its contents, not by where it lies (None: hash the params)."""
    style = scene.output.figure_style
    if style is None or not os.path.isfile(style):
        return None
    return {**_figure_params(scene, fmt), "style": {"file": os.path.basename(style),
                                                     "sha256": next(iter(file_digest(style).values()))}}


def _portable(options: dict, base: str, cls=None) -> dict:
    """Options with file paths relative to the scene's folder: moving a project keeps its cache."""
    return {k: (relative_path(v, base) if isinstance(v, str) and is_file_option(cls, k, v) else v)
            for k, v in options.items()}


def _pool_groups(scene: Scene) -> dict[str, tuple[dict, list[str]]]:
    """Members that differ only in the pooled coordinates: group label -> (shared coords, member labels)."""
    from granstat.scene._spec import label_part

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


def _default_workers(n_tasks: int) -> int:
    return max(1, min(os.cpu_count() or 1, n_tasks))


class _Printer:
    def __init__(self, out: Callable[[str], None] | None) -> None:
        self.out = out or (lambda text: print(text, flush=True))

    def __call__(self, text: str) -> None:
        self.out(text)


def run(
    scene: Scene,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    force: bool = False,
    dry_run: bool = False,
    out: Callable[[str], None] | None = None,
) -> RunSummary:
    """Compute the steps of ``scene`` that are not up to date; print what was computed and skipped.

    ``scheduler``: ``"serial"`` (in this process), ``"local"`` (a
    :class:`distributed.LocalCluster` of ``workers`` processes), or the
    address of a running dask scheduler (``"tcp://host:8786"``).  Default: the
    scene's ``[run] scheduler``, else a LocalCluster when at least two
    independent source or fit steps are to be computed, else serial.
    ``force`` recomputes every step; ``dry_run`` only prints what would run.
    """
    started = time.perf_counter()
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers must be a whole number >= 1, got {workers!r}", parameter="workers")
    say = _Printer(out)
    root = scene.output.dir
    steps = plan(scene)
    store = Store(root)
    if force:
        stale = {s.id for s in steps}
    else:
        stale = {s.id for s in steps if not store.is_fresh(s)}
        # a post step reads the scene's outputs: it runs again whenever any of them is computed
        stale |= {s.id for s in steps if s.kind == "post" and stale.intersection(s.deps)}
    # a step is computed when it is stale; its outputs must be readable by the steps after it
    to_run = [s for s in steps if s.id in stale]
    skipped = [s.id for s in steps if s.id not in stale]
    for step_id in skipped:
        say(f"skipped   {step_id}  (up to date)")
    scheduler = scheduler if scheduler is not None else scene.run.scheduler
    workers = workers if workers is not None else scene.run.workers
    heavy = [s for s in to_run if s.kind in HEAVY_KINDS]
    if scheduler is None:
        import importlib.util

        independent = len({s.id.split("/")[1] for s in heavy})
        parallel = independent >= 2 and len(scene.members) >= 2
        if parallel and importlib.util.find_spec("distributed") is None:
            say("note: 'distributed' is not installed (pip install granstat[distributed]): running serially")
            parallel = False
        scheduler = "local" if parallel else "serial"
    if not to_run:
        say(f"up to date: nothing to do ({len(skipped)} step(s) skipped) in {root}")
        return RunSummary(root, [], skipped, "none", time.perf_counter() - started)
    if dry_run:
        for step in to_run:
            say(f"would run {step.id}")
        say(f"dry run: {len(to_run)} step(s) to compute, {len(skipped)} up to date")
        return RunSummary(root, [], skipped, scheduler, time.perf_counter() - started)
    post = [s for s in to_run if s.kind == "post"]  # run in this process after the others
    to_run = [s for s in to_run if s.kind != "post"]
    prepared = None
    if to_run and scheduler not in ("serial", "none", "sync", "synchronous"):
        # reach the scheduler before anything is written: a wrong address leaves no empty state folder
        try:
            prepared = _client_for(scheduler, workers, scene, len(heavy))
        except InputError as error:
            line = scene.lines.line(("run", "scheduler")) if scene.run.scheduler == scheduler else None
            if line is not None and scene.file is not None:
                raise InputError(f"run.scheduler: {error.message}", file=scene.file, line=line,
                                 parameter="scheduler") from None
            raise
    os.makedirs(root, exist_ok=True)
    computed: list[str] = []
    records: list[dict] = []
    failed: dict[str, str] = {}

    def done(result) -> None:
        note = f", {result['note']}" if result.get("note") else ""
        say(f"computed  {result['id']}  ({result['seconds']:.2f} s{note})")
        computed.append(result["id"])
        records.append(dict(result))

    with contextlib.ExitStack() as stack:
        if prepared is not None:  # closed however the run ends (closing twice is harmless)
            stack.callback(prepared[0].close)
            if prepared[1] is not None:
                stack.callback(prepared[1].close)
        stack.enter_context(_lock(root))
        if not to_run:
            description = "serial"
        elif scheduler in ("serial", "none", "sync", "synchronous"):
            description = "serial"
            _run_serial(to_run, root, done)
        else:
            description = _run_dask(to_run, root, done, prepared, say)
        _run_post(post, root, done, failed, say)
    seconds = time.perf_counter() - started
    failures = f", {len(failed)} failed" if failed else ""
    say(f"done: {len(computed)} step(s) computed, {len(skipped)} skipped{failures} ({description}, {seconds:.1f} s) "
        f"in {root}")
    summary = RunSummary(root, computed, skipped, description, seconds, records, failed)
    if failed:
        first = next(s for s in post if s.id in failed)
        raise PostStepFailed(f"{len(failed)} post step(s) failed ({', '.join(failed)}); every other result is kept, "
                             f"the scripts' stderr is printed above", failures=failed, summary=summary,
                             file=scene.file, line=first.context.get("line"))
    return summary


@contextlib.contextmanager
def _lock(root: str):
    """One ``granstat run`` at a time per output folder (``DIR/.granstat/lock`` holds host and pid)."""
    import socket

    folder = os.path.join(root, META_DIR)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, "lock")
    me = f"{socket.gethostname()} {os.getpid()}"
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                with open(path, encoding="utf-8") as handle:
                    host, _, pid = handle.read().strip().partition(" ")
            except OSError:
                continue
            if host == socket.gethostname() and pid.isdigit() and not _alive(int(pid)):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(path)  # left behind by a run that was killed
                continue
            raise InputError(f"another granstat run ({host}, pid {pid}) is working in this folder; "
                             f"wait for it, or remove {path} if it is gone", file=root) from None
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(me)
        break
    else:
        raise InputError(f"cannot take the lock {path}", file=root)
    try:
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _run_serial(to_run: list[Step], root: str, done) -> None:
    from granstat.scene._steps import execute

    for step in to_run:
        done(execute(step, root))


def _run_post(post: list[Step], root: str, done, failed: dict[str, str], say) -> None:
    """Run the post steps in this process, one after the other; a failure is printed and kept in ``failed``."""
    from granstat.scene._steps import execute

    for step in post:
        try:
            done(execute(step, root))
        except PostStepFailed as error:
            failed.update(error.failures)
            say(f"FAILED    {step.id}  ({error.failures[step.id]})")


def _client_for(scheduler: str, workers: int | None, scene: Scene, n_tasks: int):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "running on dask needs the 'distributed' package (pip install granstat[distributed]); "
            "or use --scheduler serial",
            parameter="scheduler",
        ) from None
    if scheduler == "local":
        import logging

        n_workers = workers or _default_workers(n_tasks)
        cluster = LocalCluster(
            n_workers=n_workers,
            threads_per_worker=scene.run.threads_per_worker,
            processes=scene.run.processes,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        kind = "processes" if scene.run.processes else "threads"
        return Client(cluster), cluster, f"LocalCluster, {n_workers} worker {kind}"
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(f"cannot reach the dask scheduler {scheduler!r}: {error}", parameter="scheduler") from None
    return client, None, f"dask scheduler {scheduler}"


def _run_dask(to_run: list[Step], root: str, done, prepared, say) -> str:
    """Run the steps on the client of :func:`_client_for` (``prepared``), which it closes."""
    from distributed import as_completed

    from granstat.scene._steps import execute

    client, cluster, description = prepared
    say(f"running on {description}")
    token = uuid.uuid4().hex[:8]
    futures = {}
    try:
        for step in to_run:
            upstream = [futures[d] for d in step.deps if d in futures]
            futures[step.id] = client.submit(
                execute, step, os.path.abspath(root), *upstream,
                key=f"granstat-{step.id.replace('/', '-')}-{token}", pure=False,
            )
        for future in as_completed(list(futures.values())):
            done(future.result())
    except BaseException:
        for future in futures.values():
            future.cancel()
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return description
