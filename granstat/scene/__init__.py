"""Scenes: a whole study in one TOML file, cached step by step, sweeps on dask.distributed.

``granstat run scene.toml`` (or :func:`run_scene`) reads a scene, validates
all of it up front, builds a graph of steps, and computes only the steps
whose inputs changed since the last run.  The full guide, with a complete
example, is ``docs/scenes.md``.

.. rubric:: Keys

``[scene]`` (optional)
    ``name`` (string, default: the file's stem): the study's name, the label of
    a single-member run and the ``scene`` attribute of the outputs.
    ``description`` (string): free text.

``[source]`` (required)
    ``name`` (string, required): a registered source (``granstat sources``),
    or ``"package.module:Class"`` for a :class:`~granstat.ForceSource`
    subclass that is not registered.
    ``path`` (string): the input file (or file pattern) of a file source,
    relative to the scene file's folder.  The options a source declares in
    its ``file_options`` (the ``csv`` source's ``calibration`` and
    ``metadata``, the ``lammps`` source's ``atoms``, the ``dem`` source's
    ``initial``) are resolved the same way unless the value is one of the
    source's ``option_keywords`` (``"lattice"``, ``"poured"``); the contents of
    these files enter the hash.
    Every other key is an option of the source, named and typed as in
    Python (``gs.open_source(name, **options)``; list them with
    ``granstat sources -v``).  A **list where the option takes a single
    value is a sweep**: ``seed = [1, 2, 3, 4]`` makes four members.  For an
    option that takes a list itself (``loads``, options whose default is a
    list or whose annotation is a sequence, or those a source lists in its
    ``list_options`` class attribute) a list of lists is a sweep.
    ``[[source.case]]`` (array of tables, optional): each case overrides
    options of ``[source]`` (e.g. ``material`` and ``loads``) and may set
    ``label`` (string); every case is swept over the sweep axes.

``[sweep]`` (optional)
    ``mode``: ``"product"`` (default: every combination of the sweep axes) or
    ``"zip"`` (the axes taken together, all of the same length).
    Any source option with a non-empty list is a sweep axis, the same as the
    list written in ``[source]`` (give it in one place only).
    ``scheduler``, ``workers``, ``threads_per_worker``, ``processes``: as in
    ``[run]`` (give each in one table only).

``[run]`` (optional)
    ``scheduler`` (string): ``"serial"`` (this process), ``"local"`` (a
    :class:`distributed.LocalCluster`), or the address of a running dask
    scheduler, ``"tcp://host:8786"``.  Default: a LocalCluster when at least
    two members have source or fit steps to compute, else serial.  The command
    line's ``--scheduler`` wins.  Steps write their outputs themselves, so the
    workers of a remote cluster must see the output folder at the same path
    (a shared file system); a LocalCluster always does.
    ``workers`` (int, default: the CPU count, at most one per member): the
    LocalCluster's workers.  ``threads_per_worker`` (int, default 1).
    ``processes`` (bool, default true): worker processes (false: threads of
    this process).

``[fit]`` (optional; without it nothing is fitted)
    ``models``: ``"all"``, a name, a comma list or a list of names
    (``gs.models.names()``).  ``method``: ``"mle"`` (default) or ``"binned"``.
    ``[fit.options]``: further keyword arguments of :func:`granstat.fitting`.
    ``pool`` (list of swept option names, e.g. ``["seed"]``): also fit the
    members that differ only in these options pooled together: step
    ``pool/<group>`` -> ``pooled/<group>.nc`` (snapshot k = the contacts of
    snapshot k of every member of the group), then ``fit/pooled/<group>``,
    ``figure/pooled/<group>`` and ``table/pooled`` -> ``gof_pooled.csv``, ``.nc``.

``[output]``
    ``dir`` (string, default ``"results"``, relative to the scene file): where
    everything goes.  ``dataset`` (bool, default true): the combined dataset
    ``dataset.nc``.  ``table`` (list of ``"csv"``, ``"netcdf"``; default both
    when there is a ``[fit]``): the goodness-of-fit table of all members,
    ``gof.csv`` / ``gof.nc``.  ``figures`` (``true``, ``false``, ``"png"``,
    ``"pdf"``, ``"svg"``, or a table ``{ format = "pdf", style = "paper" }``;
    default ``"png"`` when there is a ``[fit]``): ``report.plot()`` of each
    member's fit, in that format and style (``"paper"``, ``"talk"``, a
    matplotlib style name or a ``.mplstyle`` file relative to the scene file).  ``dpi`` (int, default 150).
    ``networks`` (bool, default false): the force network of every snapshot
    of each member (the paper's Fig. 1), ``figures/network/<member>.png``.

``[[post]]`` (optional, array of tables)
    scripts run with this Python after every other step, to regenerate
    documents from the results: ``script`` (relative to the scene file),
    ``name``, ``args`` (``{output}``, ``{scene_dir}`` substituted),
    ``outputs`` and ``inputs`` (relative to the scene file); see
    :mod:`granstat.scene._post`.  A failed script is reported with its stderr
    and the run ends with :class:`PostStepFailed` after every other step.

.. rubric:: Steps and what is stored

Per member (its label is made of the swept values, e.g. ``steel_seed-2``):
``source/<member>`` -> ``data/<member>.nc``; ``fit/<member>`` ->
``fits/<member>.csv``, ``fits/<member>.nc``; ``figure/<member>`` ->
``figures/<member>.png``; ``network/<member>`` ->
``figures/network/<member>.png``.  For the whole scene: ``dataset`` ->
``dataset.nc`` and ``table`` -> ``gof.csv``, ``gof.nc``.  Each step's hash is
the SHA-256 of its kind, parameters (source name, class, options, input file
contents; models, method; formats), the hashes of its upstream steps and
the granstat version; its manifest ``DIR/.granstat/steps/<step>.json``
records the hash and the size and modification time of its outputs.  A step
whose hash and outputs are unchanged is skipped; a changed option changes the
hashes of exactly the steps downstream of it.

.. rubric:: Resuming

Every finished step is kept: an interrupted run resumes with the first
unfinished step.  A source that yields its snapshots one at a time resumes
*within* a member, from its last finished snapshot: it declares the option
that lists its steps and a generator over them::

    class MySource(SteppedSource):         # granstat.SteppedSource
        steps_option = "loads"             # the list option whose entries are steps
        def simulator(self): ...           # an object with get_state() / set_state(state)
        def advance(self, simulator, load): ...   # one step: its snapshot

(``docs/sources.md`` has the whole example).  :class:`~granstat.SteppedSource`
turns the hooks into ``iter_steps(state=None)``, which yields
``(one-snapshot dataset, state)``.

``iter_steps(None)`` starts at the first step; ``iter_steps(state)`` with a
state it yielded continues with the step after the one that yielded it.
A state is a dict of NumPy arrays and scalars (strings, None and lists of
arrays too): it is stored as ``.npz`` without pickles
(:mod:`granstat.scene._state`), since nothing in the results folder is ever
unpickled.  Such a member runs as steps ``source/<member>/step-<k>``
(``data/<member>/step-<k>.nc``, state ``.granstat/state/<member>/step-<k>.npz``)
chained by their states, then ``source/<member>`` assembles them; the hash of
step ``k`` sees the step list only up to entry ``k``, so editing the last load
reruns only the last step.  The ``dem`` source does this (its state is the
simulation's arrays and counters, :meth:`Simulation.get_state`), so an interrupted DEM member resumes from its last
finished load.  A source without ``iter_steps`` runs a member's steps in one
go: an interrupted member restarts from its first step, every finished
member, fit and output is kept, and a partial result (``interrupted``
attribute) is never stored.

.. rubric:: Sweeps

Members are independent: on dask, every step is a task depending on its
upstream tasks, so the members' sources and fits run in parallel and the
outputs wait for what they gather.  The combined ``dataset.nc`` is one
canonical contact dataset of all members' snapshots with ``member``,
``member_snapshot`` and one coordinate per swept option (``seed``,
``material``, ...) along ``snapshot`` (layout: :mod:`granstat.scene._combine`);
``gof.csv`` has the same values as columns.  :func:`select` picks snapshots by
coordinate (``select(ds, material="steel", seed=[1, 2])``) and keeps the
result a valid contact dataset.  :func:`open_results` opens it
lazily (dask-backed arrays) for sweeps larger than memory.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os

import xarray as xr

from granstat.dataset import load_dataset
from granstat.errors import InputError
from granstat.scene._combine import select
from granstat.scene._post import PostStepFailed
from granstat.scene._run import RunSummary, plan, run
from granstat.scene._spec import Member, Scene, read_scene

__all__ = ["Member", "PostStepFailed", "RunSummary", "Scene", "open_results", "plan", "read_scene",
           "run", "run_scene", "select"]


def run_scene(
    path: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    force: bool = False,
    dry_run: bool = False,
    out=None,
    results: str | os.PathLike | None = None,
    progress: bool = False,
) -> RunSummary:
    """Read, validate and run the scene file ``path`` (see the module docstring and :func:`run`).

    Parameters
    ----------
    path : str or os.PathLike
        The scene file (TOML, docs/scenes.md).
    scheduler, workers, force, dry_run, out
        As in :func:`run`.
    results : str or os.PathLike, optional
        The folder of the outputs instead of the scene's ``[output] dir`` (which is relative to
        the scene file, ``results/<name>`` by default, a folder git ignores in granstat's checkout).
    progress : bool
        A tqdm bar over the steps to compute (``granstat run`` shows it in a terminal).

    Returns
    -------
    RunSummary
        What was computed and skipped, and where.
    """
    scene = read_scene(path)
    if results is not None:
        scene.output = dataclasses.replace(scene.output, dir=os.path.abspath(os.fspath(results)))
    return run(scene, scheduler=scheduler, workers=workers, force=force, dry_run=dry_run, out=out,
               progress=progress)


def open_results(where: str | os.PathLike | Scene, *, chunks: dict | str | None = "auto"):
    """The combined ``dataset.nc`` of a scene.

    Parameters
    ----------
    where : str, os.PathLike or Scene
        A :class:`Scene`, a scene file (``.toml``) or its output folder.
    chunks : dict, str or None
        With ``chunks`` (default ``"auto"``) the arrays are dask-backed and read on
        demand, so a sweep larger than memory can be analysed piece by piece;
        ``chunks=None`` loads it into memory (like :func:`granstat.load_dataset`).

    Returns
    -------
    xarray.Dataset
        The contact dataset of every member, with the sweep's coordinates.
    """
    if isinstance(where, Scene):
        folder = where.output.dir
    else:
        where = os.fspath(where)
        folder = read_scene(where).output.dir if where.endswith(".toml") else where
    path = os.path.join(folder, "dataset.nc")
    if chunks is None:
        return load_dataset(path)

    if not os.path.exists(path):
        raise InputError("no combined dataset: run the scene first (granstat run)", file=path)
    if importlib.util.find_spec("dask") is None:
        raise InputError("lazy loading needs dask (pip install granstat[distributed]); or pass chunks=None",
                         parameter="chunks")
    return xr.open_dataset(path, engine="netcdf4", decode_times=False, chunks=chunks)
