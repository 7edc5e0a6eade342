"""The :class:`ForceSource` base class that every source of contact forces subclasses.

A source turns something (a file, a simulation, an instrument) into the
canonical contact dataset.  The pattern is xarray's ``BackendEntrypoint``:

* class variables describe it: ``name``, ``description``, ``url``,
  ``file_extensions``, ``requires`` (modules it needs, checked with
  :func:`importlib.util.find_spec` without importing them) and
  ``option_help`` (the options users set most, with a line of help each:
  the command line builds its arguments from it);
* ``__init__(self, path=None, *, option=default, ...)`` takes explicit
  keyword options only, validates them, raises :class:`~granstat.InputError`
  naming the bad parameter, and passes them to ``super().__init__`` so they
  are recorded as provenance;
* ``path`` is one file, or, for a source with ``several_paths = True``, a
  list of files read together into one dataset (a CSV run per file, say): the
  base keeps them all in :attr:`paths` (``path`` is the first) and records
  the whole list as the ``path`` of the provenance;
* :meth:`guess_can_open` says cheaply whether a path looks like its input;
* :meth:`_read` returns a dataset, built with
  :func:`granstat.dataset.from_snapshots`.  The public :meth:`read` runs it,
  stamps the provenance attributes and validates the result.

What a scene (:mod:`granstat.scene`) and the command line read of a source
is declared here, with its default, so that a plugin sets only what differs:
``file_options`` and ``option_keywords`` (which options name files),
``list_options`` (which take a list themselves), ``steps_option`` and
:meth:`ForceSource.iter_steps` (a source that runs step by step and resumes:
subclass :class:`SteppedSource`).  :func:`granstat.testing.check_source`
checks a plugin against all of it; ``docs/sources.md`` shows how to write one.
"""

from __future__ import annotations

import inspect
import json
import os
import typing
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar

import xarray as xr

from granstat.dataset import from_snapshots, to_jsonable, validate
from granstat.errors import InputError
from granstat.provenance import platform_json
from granstat.sources.reading import not_a_file, reading

__all__ = ["ForceSource", "SteppedSource"]


#: The UTF-8 byte-order mark.
UTF8_BOM = b"\xef\xbb\xbf"


class ForceSource:
    """Base class of a source of contact forces (subclass it; see the module docstring)."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    url: ClassVar[str] = ""
    file_extensions: ClassVar[tuple[str, ...]] = ()
    requires: ClassVar[tuple[str, ...]] = ()
    requires_path: ClassVar[bool] = True
    #: Whether ``path`` may be a list of files, read in order into one dataset (see :attr:`paths`).
    several_paths: ClassVar[bool] = False
    #: The options users set most often, each with one line of help (option name -> help text).
    #: ``granstat simulate`` turns each into an argument ``--name`` (underscores written as
    #: hyphens) whose value has the type of the option's annotation in ``__init__``
    #: (:meth:`option_types`); every option stays reachable through ``--option KEY=VALUE``.
    #: The names must be options of ``__init__`` (checked when the class is defined).
    option_help: ClassVar[dict[str, str]] = {}
    #: Options (beyond ``path``) whose string value names a file: a scene resolves a relative
    #: value against the scene file's folder and hashes the file's contents into its cache keys.
    #: ``("atoms",)`` for the ``lammps`` source's companion atom dump, ``()`` for none.
    file_options: ClassVar[tuple[str, ...]] = ()
    #: For a file option that also takes keywords, the values that are keywords, not files
    #: (option name -> keywords): the ``dem`` source's ``initial`` is a file, or "lattice" / "poured".
    option_keywords: ClassVar[Mapping[str, tuple[str, ...]]] = {}
    #: Options that take a list themselves (the ``dem`` source's ``loads``): in a scene a list of
    #: them is one value and only a list of lists is a sweep.  Options whose default is a list or
    #: whose annotation names a sequence count as well, without being listed.
    list_options: ClassVar[tuple[str, ...]] = ()
    #: The list option whose entries the source runs one at a time through :meth:`iter_steps`
    #: (a scene stores each step and resumes an interrupted run from the last one), or None: the
    #: source makes its whole dataset in one :meth:`read`.  Set by :class:`SteppedSource`.
    steps_option: ClassVar[str | None] = None
    #: Whether the source reads a file that starts with a UTF-8 byte-order mark (the bytes EF BB BF, which
    #: spreadsheets and some Windows editors write at the top of a text file) as the same file without it.
    #: False (the engines' readers: no engine writes one): the base refuses such a ``path``, or an option naming
    #: such a file, before reading it, with one line naming the file; True: the source skips the mark itself.
    byte_order_mark: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("_base_of_sources", False):  # SteppedSource itself: its subclasses are checked
            return
        for parameter in inspect.signature(cls.__init__).parameters.values():
            if parameter.kind in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD):
                raise TypeError(
                    f"{cls.__name__}.__init__ must take explicit keyword options, not "
                    f"*args/**kwargs (granstat validates option names)"
                )
        options = set(cls.option_names())
        for attribute in ("option_help", "file_options", "option_keywords", "list_options"):
            unknown = sorted(set(getattr(cls, attribute)) - options)
            if unknown:
                raise TypeError(f"{cls.__name__}.{attribute} names {', '.join(unknown)}, which "
                                f"{cls.__name__}.__init__ does not take")
        for key in cls.option_keywords:
            if key not in cls.file_options:
                raise TypeError(f"{cls.__name__}.option_keywords names {key}, which is not one of its file_options")
        if isinstance(cls.file_options, str) or isinstance(cls.list_options, str):
            raise TypeError(f"{cls.__name__}.file_options and list_options are tuples of names, not a string")
        if cls.steps_option is not None:
            if cls.steps_option not in options:
                raise TypeError(f"{cls.__name__}.steps_option names {cls.steps_option}, which "
                                f"{cls.__name__}.__init__ does not take")
            if cls.iter_steps is ForceSource.iter_steps:
                raise TypeError(f"{cls.__name__} sets steps_option but does not implement iter_steps "
                                f"(subclass granstat.SteppedSource)")

    def __init__(self, path: str | os.PathLike | list | tuple | None = None, **options: Any) -> None:
        if self.requires_path and path is None:
            raise InputError(f"source {self.name!r} needs a path to read", parameter="path")
        if not self.requires_path and path is not None:
            raise InputError(f"source {self.name!r} reads no file; got path {path!r}", parameter="path")
        self._several = isinstance(path, (list, tuple))
        if self._several:
            if not self.several_paths:
                raise InputError(f"source {self.name!r} reads one file at a time; got a list of {len(path)}",
                                 parameter="path")
            if not path:
                raise InputError("an empty list of files", parameter="path")
            self.paths: tuple[str, ...] = tuple(_fspath(p) for p in path)
        else:
            self.paths = () if path is None else (_fspath(path),)
        self.path = self.paths[0] if self.paths else None
        self.options = dict(options)
        refuse_unreadable_files(self.paths, {key: value for key, value in self.options.items()
                                             if key != "path" and self.is_file_option(key, value)},
                                byte_order_mark=self.byte_order_mark)

    @classmethod
    def option_names(cls) -> list[str]:
        """The keyword options ``__init__`` accepts."""
        return [
            p.name
            for p in inspect.signature(cls.__init__).parameters.values()
            if p.name not in ("self", "path")
        ]

    @classmethod
    def option_types(cls) -> dict[str, Any]:
        """The type of each keyword option (name -> type), from the annotations of ``__init__``.

        ``Optional`` is dropped (``float | None`` gives ``float``); an option
        without an annotation takes the type of its default, and an option
        with neither (or whose annotation cannot be resolved) is ``None``:
        of no declared type.
        """
        try:
            hints = typing.get_type_hints(cls.__init__)
        except Exception:  # an annotation naming what the module imports only for type checkers
            hints = {}
        types: dict[str, Any] = {}
        for parameter in inspect.signature(cls.__init__).parameters.values():
            if parameter.name in ("self", "path"):
                continue
            hint = hints.get(parameter.name)
            if hint is not None:
                members = [arg for arg in typing.get_args(hint) if arg is not type(None)]
                if type(None) in typing.get_args(hint) and len(members) == 1:
                    hint = members[0]
            elif parameter.default is not parameter.empty and parameter.default is not None:
                hint = type(parameter.default)
            types[parameter.name] = hint
        return types

    @classmethod
    def guess_can_open(cls, path: str | os.PathLike | list | tuple) -> bool:
        """Whether ``path`` looks like this source's input (default: extension match).

        A list of paths is this source's input when the source reads several
        files (``several_paths``) and each of them looks like its input.
        """
        if isinstance(path, (list, tuple)):
            return cls.several_paths and bool(path) and all(cls.guess_can_open(p) for p in path)
        text = os.fspath(path).lower()
        return bool(cls.file_extensions) and any(text.endswith(ext.lower()) for ext in cls.file_extensions)

    @classmethod
    def is_file_option(cls, key: str, value: Any) -> bool:
        """Whether option ``key = value`` names a file (``path``, or one of :attr:`file_options` whose
        value is not one of its :attr:`option_keywords`)."""
        if key == "path":
            return True
        if key not in cls.file_options or not isinstance(value, (str, os.PathLike)):
            return False
        return os.fspath(value) not in cls.option_keywords.get(key, ())

    def iter_steps(self, state: Mapping[str, Any] | None = None) -> Iterator[tuple[xr.Dataset, dict]]:
        """Yield ``(one-snapshot dataset, state)`` per entry of :attr:`steps_option`, for a stepped source.

        ``iter_steps()`` starts at the first step; ``iter_steps(state)``, with a state it yielded,
        continues after that step, as one uninterrupted run would.  A state is a flat mapping of
        numpy arrays and scalars (no pickled objects: scenes store it as ``.npz``).  Sources that
        read a file have no steps; :class:`SteppedSource` implements it from three hooks.
        """
        raise NotImplementedError(f"source {self.name!r} does not run step by step (steps_option is None)")

    def _read(self) -> xr.Dataset:
        raise NotImplementedError(f"{type(self).__name__} must implement _read()")

    def read(self) -> xr.Dataset:
        """Read (or simulate) and return the validated canonical contact dataset."""
        ds = self._read()
        ds.attrs["source"] = self.name
        options = dict(self.options)
        if self.path is not None:
            options = {"path": list(self.paths) if self._several else self.path, **options}
        ds.attrs["source_options"] = json.dumps(to_jsonable(options), sort_keys=True)
        ds.attrs["platform"] = platform_json()  # CPU, its features, numpy/numba versions (granstat.provenance)
        return validate(ds, file=self.path)

    def __repr__(self) -> str:
        options = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
        shown = list(self.paths) if self._several else self.path
        path = f"{shown!r}, " if shown is not None else ""
        return f"{type(self).__name__}({path}{options})"


def _fspath(value) -> str:
    try:
        return os.fspath(value)
    except TypeError:
        raise InputError(f"a path must be a string or path-like, got {value!r}", parameter="path") from None


class SteppedSource(ForceSource):
    """Base of a source that simulates step by step (one snapshot per entry of ``steps_option``) and resumes.

    The pattern of the ``dem`` source: a *simulator* object holds the evolving state and can
    give it out and take it back as a flat mapping of arrays (``get_state()`` /
    ``set_state(state)``).  A subclass sets :attr:`steps_option` (a list option of
    ``__init__``) and implements

    * :meth:`simulator`: a new simulator, before any step;
    * :meth:`begin`: prepare it for the first step (settle a pack, say; default nothing) and
      return the snapshots it took, if any (the settled pack's, say): they lead the first
      step's dataset;
    * :meth:`advance`: run one step to the value of the option and return the snapshot (the
      mapping :func:`granstat.dataset.from_snapshots` takes);

    and may override :meth:`dataset` (default: ``from_snapshots(snapshots)`` with the
    provenance).  :meth:`iter_steps` and :meth:`_read` follow from them: a resumed run sets
    the stored state on a new simulator (``set_state``) and continues with the next step,
    so that a scene can cache each step and resume an interrupted run bit for bit.
    """

    _base_of_sources: ClassVar[bool] = True
    #: The key of the step index in a state (the index of the last finished step).
    state_index_key: ClassVar[str] = "step_index"

    def __init_subclass__(cls, **kwargs) -> None:
        cls._base_of_sources = False
        if cls.steps_option is None:
            raise TypeError(f"{cls.__name__} subclasses SteppedSource but sets no steps_option")
        super().__init_subclass__(**kwargs)

    def step_values(self) -> list:
        """The entries of :attr:`steps_option`, in order."""
        values = self.options[self.steps_option]
        return list(values) if isinstance(values, (list, tuple)) else [values]

    def simulator(self):
        """A new simulator (an object with ``get_state()`` and ``set_state(state)``), before any step."""
        raise NotImplementedError(f"{type(self).__name__} must implement simulator()")

    def begin(self, simulator) -> list | None:
        """Prepare a new simulator for the first step; the snapshots it took lead the first step's (default: none)."""

    def advance(self, simulator, value) -> Mapping[str, Any]:
        """Run one step to ``value`` (an entry of :attr:`steps_option`) and return its snapshot."""
        raise NotImplementedError(f"{type(self).__name__} must implement advance()")

    def dataset(self, simulator, snapshots: list) -> xr.Dataset:
        """The dataset of ``snapshots``, the last ones the simulator ran (default: no particle data)."""
        return from_snapshots(snapshots, source=self.name, source_options=self.options, check=False)

    def iter_steps(self, state: Mapping[str, Any] | None = None) -> Iterator[tuple[xr.Dataset, dict]]:
        values = self.step_values()
        simulator = self.simulator()
        lead = []
        if state is None:
            lead = list(self.begin(simulator) or [])
            start = 0
        else:
            state = dict(state)
            try:
                start = int(state.pop(self.state_index_key)) + 1
            except (KeyError, TypeError, ValueError):
                raise InputError(f"the stored state of source {self.name!r} has no {self.state_index_key}",
                                 parameter=self.steps_option) from None
            simulator.set_state(state)
        for index in range(start, len(values)):
            snapshots = lead + [self.advance(simulator, values[index])]
            lead = []
            ds = self.dataset(simulator, snapshots)
            ds.attrs["platform"] = platform_json()  # each step records where it ran, as read() does
            yield ds, {**simulator.get_state(), self.state_index_key: index}

    def _read(self) -> xr.Dataset:
        simulator = self.simulator()
        snapshots = list(self.begin(simulator) or [])
        snapshots += [self.advance(simulator, value) for value in self.step_values()]
        return self.dataset(simulator, snapshots)


def refuse_unreadable_files(paths, file_options, *, byte_order_mark: bool = True) -> None:
    """Refuse, before any reader opens it, a path (or a file option's file: ``file_options``, name -> value) that is
    a device, a named pipe or a socket (readers map and seek their files, and a pipe that no one writes to would
    hold them for ever), or, unless ``byte_order_mark``, a file that starts with a UTF-8 byte-order mark.  Folders,
    missing files and ``*`` patterns are each source's to word."""
    named = [("path", p) for p in paths] + list(file_options.items())
    for key, value in named:
        text = os.fspath(value)
        if not os.path.exists(text) or os.path.isdir(text):
            continue
        parameter = None if key == "path" else key
        problem = not_a_file(text)
        if problem is not None:
            raise InputError(f"{problem}: granstat reads files it can seek in; write the data to a file first",
                             file=text, parameter=parameter)
        if not byte_order_mark:
            with reading(text, line=1), open(text, "rb") as handle:
                start = handle.read(3)
            if start == UTF8_BOM:
                raise InputError("the file starts with a UTF-8 byte-order mark (bytes EF BB BF, which spreadsheets "
                                 "and some editors write): save it as UTF-8 without the mark, as the engine wrote it",
                                 file=text, line=1, parameter=parameter)
