"""Discovery of sources through the ``granstat.sources`` entry-point group.

Modelled on xarray's ``backends/plugins.py``: entry points are loaded once and
cached (:func:`refresh` clears the cache); a plugin that fails to import
becomes a :class:`RuntimeWarning` naming it, never a crash of the host; a
duplicate name warns and the first one wins; errors list the available names
and say whether a name is unknown or known but missing a dependency.
"""

from __future__ import annotations

import functools
import glob
import inspect
import os
import warnings
from typing import Any

import xarray as xr

from granstat._plugins import load_group, missing_modules, missing_modules_message
from granstat.dataset import load_dataset
from granstat.errors import InputError, close_match
from granstat.sources.base import ForceSource, refuse_unreadable_files

__all__ = ["available", "refresh", "get_source", "open_source", "load", "broken"]

GROUP = "granstat.sources"


@functools.lru_cache(maxsize=1)
def _discover() -> tuple[dict[str, type[ForceSource]], dict[str, str]]:
    return load_group(GROUP, ForceSource, "source")


def refresh() -> None:
    """Forget the discovered sources (after installing a plugin in a running session)."""
    _discover.cache_clear()


def available() -> list[str]:
    """Names of the usable sources, sorted (the listing both registries share: :mod:`granstat._plugins`)."""
    return sorted(_discover()[0])


def broken() -> dict[str, str]:
    """Registered sources that failed to load, name -> reason."""
    return dict(_discover()[1])


def get_source(source: str | type[ForceSource] | ForceSource) -> type[ForceSource]:
    """The source class for a registered name, or ``source`` itself if it is a class (the class of
    an instance); :func:`open_source` makes the instance."""
    if isinstance(source, ForceSource):
        source = type(source)
    if inspect.isclass(source):
        if not issubclass(source, ForceSource):
            raise InputError(f"{source!r} is not a ForceSource subclass", parameter="source")
        cls = source
    else:
        sources, failures = _discover()
        if source in failures:
            raise InputError(
                f"source {source!r} is installed but cannot be used: {failures[source]}",
                parameter="source",
            )
        if source not in sources:
            raise InputError(
                f"unknown source {source!r}{close_match(source, sources)}; available: "
                f"{', '.join(sorted(sources)) or 'none'}",
                parameter="source",
            )
        cls = sources[source]
    missing = missing_modules(cls.requires)
    if missing:
        raise InputError(missing_modules_message("source", cls.name, missing), parameter="source")
    return cls


def open_source(
    source: str | type[ForceSource], path: str | os.PathLike | None = None, **options: Any
) -> ForceSource:
    """Construct a source by name (or class) with validated keyword options.

    Parameters
    ----------
    source : str or ForceSource subclass
        A registered name or a class.
    path : str or os.PathLike, optional
        What the source reads (none for a simulator such as ``dem``).
    **options
        Its keyword options; an unknown one is an :class:`~granstat.InputError` that names the
        nearest option and lists them all.

    Returns
    -------
    ForceSource
        The source; ``.read()`` gives the contact dataset.
    """
    cls = get_source(source)
    accepted = cls.option_names()
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise InputError(
            f"source {cls.name!r} has no option{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(map(repr, unknown))}{close_match(unknown[0], accepted)}; its options are: "
            f"{', '.join(accepted) or 'none'}",
            parameter=unknown[0],
        )
    return cls(path, **options) if path is not None or cls.requires_path else cls(**options)


def guess_source(path: str | os.PathLike) -> type[ForceSource]:
    """The first source (by name) whose ``guess_can_open`` accepts ``path``; sources that look at the
    content (their own ``guess_can_open``) come before those that match the extension alone."""
    sources, _ = _discover()
    matches = []
    for name in sorted(sources):
        cls = sources[name]
        if not cls.requires_path:
            continue
        try:
            if cls.guess_can_open(path):
                matches.append(cls)
        except Exception as error:  # a plugin's sniffing must not break guessing
            warnings.warn(f"source {name!r} failed in guess_can_open({path!r}): {error}", RuntimeWarning, stacklevel=2)
    if not matches:
        # sources that sniff the content turned it down; one whose extension it has can say what is wrong
        owners = [name for name in sorted(sources) if sources[name].requires_path
                  and ForceSource.guess_can_open.__func__(sources[name], path)]
        available = ", ".join(sorted(sources))
        if len(owners) == 1:
            text = (f"no source recognises this file by its content; source {owners[0]!r} reads files of its extension: "
                    f"pass source='{owners[0]}' to see what that reader finds wrong (available: {available})")
        elif owners:
            text = (f"no source recognises this file by its content; sources {' and '.join(map(repr, owners))} "
                    f"read files of its extension: pass source= one of them to see what its reader finds wrong "
                    f"(available: {available})")
        else:
            text = f"no source recognises this file; pass source= (available: {available})"
        raise InputError(text, file=os.fspath(path))
    # a source that recognised the file by its content (its own guess_can_open) wins over one that
    # accepts any file of the extension (the default): a DEM-Engine contact CSV is not a generic table
    return sorted(matches, key=_by_extension_only)[0]


def _by_extension_only(cls: type[ForceSource]) -> bool:
    return getattr(cls.guess_can_open, "__func__", None) is ForceSource.guess_can_open.__func__


def load(path: str | os.PathLike, source: str | type[ForceSource] | None = None, **options: Any) -> xr.Dataset:
    """Read contact forces from ``path`` into the canonical dataset.

    Parameters
    ----------
    path : str, os.PathLike or list of them
        The file (a glob pattern for file series), or a list of files for sources that read
        several (``csv``).  The netCDF files written by :func:`granstat.save` open directly.
    source : str or ForceSource subclass, optional
        A registered name (``granstat sources``) or a class; default: guessed from the file, as
        xarray guesses engines.
    **options
        The source's keyword options (``granstat sources -v`` lists them).

    Returns
    -------
    xarray.Dataset
        The canonical contact dataset (:mod:`granstat.dataset`).
    """
    if isinstance(path, (list, tuple)):  # several files, for sources that read a list (csv)
        if not path:
            raise InputError("an empty list of files", parameter="path")
        cls = guess_source(path[0]) if source is None else get_source(source)
        return open_source(cls, [os.fspath(p) for p in path], **options).read()
    text = os.fspath(path)
    if not glob.has_magic(text) and not os.path.exists(text):
        raise InputError("no such file", file=text)
    refuse_unreadable_files((text,), {})  # before a source's sniffing opens it (a pipe would hold it)
    if source is None and text.endswith(".nc"):
        if options:
            raise InputError(f"a granstat netCDF dataset is read as it is: source options "
                             f"({', '.join(sorted(options))}) are for the raw inputs a source reads; leave them out "
                             f"(its units are read from the file)", file=text, parameter=next(iter(sorted(options))))
        return load_dataset(text)
    if source is None:
        try:
            cls = guess_source(text)
        except InputError:
            refuse_unreadable_files((text,), {}, byte_order_mark=False)  # a byte-order mark, where it is the reason
            raise
    else:
        cls = get_source(source)
    return open_source(cls, text, **options).read()
