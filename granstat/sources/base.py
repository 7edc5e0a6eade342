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
"""

from __future__ import annotations

import inspect
import json
import os
import typing
from typing import Any, ClassVar

import xarray as xr

from granstat.dataset import to_jsonable, validate
from granstat.errors import InputError
from granstat.provenance import platform_json

__all__ = ["ForceSource"]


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

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        for parameter in inspect.signature(cls.__init__).parameters.values():
            if parameter.kind in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD):
                raise TypeError(
                    f"{cls.__name__}.__init__ must take explicit keyword options, not "
                    f"*args/**kwargs (granstat validates option names)"
                )
        unknown = sorted(set(cls.option_help) - set(cls.option_names()))
        if unknown:
            raise TypeError(f"{cls.__name__}.option_help names {', '.join(unknown)}, which "
                            f"{cls.__name__}.__init__ does not take")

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
