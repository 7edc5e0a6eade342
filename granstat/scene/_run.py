"""Running a scene's steps (planned by :mod:`granstat.scene._plan`): serially or on
dask.distributed, one run at a time per output folder."""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import logging
import os
import socket
import time
import uuid
from collections.abc import Callable

from granstat.errors import InputError
from granstat.scene._plan import plan
from granstat.scene._post import PostStepFailed
from granstat.scene._spec import Scene
from granstat.scene._steps import execute
from granstat.scene._store import META_DIR, Step, Store, environment_error

__all__ = ["plan", "run", "RunSummary"]

#: kinds whose steps are worth a worker of their own (the rest are quick).
HEAVY_KINDS = ("source", "source-step", "fit")
#: Schedulers that run the steps in this process, one after the other (no dask).
SERIAL_NAMES = ("serial", "none", "sync", "synchronous")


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
    progress: bool = False,
) -> RunSummary:
    """Compute the steps of ``scene`` that are not up to date; print what was computed and skipped.

    Parameters
    ----------
    scene : Scene
        A scene, as :func:`read_scene` gives.
    scheduler : str, optional
        ``"serial"`` (in this process), ``"local"`` (a
        :class:`distributed.LocalCluster` of ``workers`` processes), or the
        address of a running dask scheduler (``"tcp://host:8786"``).  Default: the
        scene's ``[run] scheduler``, else a LocalCluster when at least two
        independent source or fit steps are to be computed, else serial.
    workers : int, optional
        The number of worker processes of a local cluster.
    force : bool
        Recompute every step (default False: only those not up to date).
    dry_run : bool
        Only print what would run (default False).
    out : callable, optional
        Where the lines are printed (a function of one string; default ``print``).
    progress : bool
        A tqdm bar over the steps to compute (``granstat run`` shows it in a terminal).

    Returns
    -------
    RunSummary
        What was computed and skipped, in order, and where.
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
        independent = len({s.id.split("/")[1] for s in heavy})
        parallel = independent >= 2 and len(scene.members) >= 2
        if parallel and importlib.util.find_spec("distributed") is None:
            say("note: 'distributed' is not installed (pip install granstat[distributed]): running serially")
            parallel = False
        scheduler = "local" if parallel else "serial"
    if not to_run:
        say(f"up to date: nothing to do ({len(skipped)} step(s) skipped) in {root}")
        return RunSummary(root, [], skipped, "none", time.perf_counter() - started)
    if scheduler not in SERIAL_NAMES:
        _scene_line(scene, scheduler, check_scheduler_address)  # a dry run refuses what the run would refuse at once
    if dry_run:
        for step in to_run:
            say(f"would run {step.id}")
        say(f"dry run: {len(to_run)} step(s) to compute, {len(skipped)} up to date")
        return RunSummary(root, [], skipped, scheduler, time.perf_counter() - started)
    post = [s for s in to_run if s.kind == "post"]  # run in this process after the others
    to_run = [s for s in to_run if s.kind != "post"]
    prepared = None
    if to_run and scheduler not in SERIAL_NAMES:
        # reach the scheduler before anything is written: a wrong address leaves no empty state folder
        prepared = _scene_line(scene, scheduler, lambda address: _client_for(address, workers, scene, len(heavy)))
    try:
        os.makedirs(root, exist_ok=True)
    except OSError as error:
        raise environment_error(error, root, "cannot create the output folder") from None
    computed: list[str] = []
    records: list[dict] = []
    failed: dict[str, str] = {}

    bar = None
    if progress:  # a bar over the steps to compute, on stderr (the step lines go to stdout)
        from tqdm.auto import tqdm

        bar = tqdm(total=len(to_run) + len(post), desc=scene.name or "scene", unit="step", mininterval=0.5)

    def done(result) -> None:
        note = f", {result['note']}" if result.get("note") else ""
        say(f"computed  {result['id']}  ({result['seconds']:.2f} s{note})")
        computed.append(result["id"])
        records.append(dict(result))
        if bar is not None:
            bar.update(1)

    with contextlib.ExitStack() as stack:
        if bar is not None:
            stack.callback(bar.close)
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
    folder = os.path.join(root, META_DIR)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:  # a read-only output folder, a .granstat that is a file: the environment's failure
        raise environment_error(error, folder, "cannot create the scene's cache folder") from None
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
        except OSError as error:
            raise environment_error(error, path, "cannot take the scene's lock") from None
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
    for step in to_run:
        done(execute(step, root))


def _run_post(post: list[Step], root: str, done, failed: dict[str, str], say) -> None:
    """Run the post steps in this process, one after the other; a failure is printed and kept in ``failed``."""
    for step in post:
        try:
            done(execute(step, root))
        except PostStepFailed as error:
            failed.update(error.failures)
            say(f"FAILED    {step.id}  ({error.failures[step.id]})")


def _scene_line(scene: Scene, scheduler: str, call):
    """``call(scheduler)``; its InputError names the scene file's ``[run] scheduler`` line where the address is it."""
    try:
        return call(scheduler)
    except InputError as error:
        line = scene.lines.line(("run", "scheduler")) if scene.run.scheduler == scheduler else None
        if line is not None and scene.file is not None:
            raise InputError(f"run.scheduler: {error.message}", file=scene.file, line=line,
                             parameter="scheduler") from None
        raise


def check_scheduler_address(scheduler: str) -> None:
    """Refuse a ``scheduler`` that is no dask address, without connecting: ``"local"``, or ``[scheme://]host:port``.

    The scheme must be one of dask's comm backends (``tcp``, ``tls``, ``ws``,
    ``wss``, ``ucx``, ``inproc``; default ``tcp``) and a network address needs
    its port (``tcp://10.0.0.5:8786``).  Whether anything listens there is only
    known by connecting (:func:`_client_for`).  Without ``distributed`` the
    address is not checked here: the run says the package is missing.
    """
    if scheduler == "local":
        return
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise InputError(f"the scheduler must be 'serial', 'local' or a dask address such as "
                         f"'tcp://host:8786', got {scheduler!r}", parameter="scheduler")
    try:
        from distributed.comm.addressing import parse_address, parse_host_port
        from distributed.comm.registry import backends
    except ImportError:
        return
    try:
        scheme, location = parse_address(scheduler, strict=False)
        if scheme not in backends:
            raise ValueError(f"unknown scheme {scheme!r} (dask's: {', '.join(sorted(backends))})")
        if scheme != "inproc":
            parse_host_port(location)
    except ValueError as error:
        raise InputError(f"{scheduler!r} is not a dask scheduler address ('serial', 'local' or "
                         f"'tcp://host:8786'): {error}", parameter="scheduler") from None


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
