"""What a scene needs to know of a source class: its name's resolution, file options, list options, steps.

A scene names its source by a registered name or as ``"package.module:Class"``
(:func:`resolve_source_class`).  Of the source's options it must know which
name files (:func:`is_file_option`: resolved against the scene file's folder,
and hashed by content), which take a list themselves (:func:`expects_list`:
then only a list of lists is a sweep), and which one, if any, the source
yields step by step (:func:`steps_option`).
"""

from __future__ import annotations

import importlib
import inspect
import re

from granstat import sources
from granstat.errors import InputError

__all__ = ["FILE_OPTIONS", "LIST_OPTIONS", "is_file_option", "expects_list", "steps_option", "resolve_source_class"]

#: Source options that name files: relative values are taken from the scene
#: file's folder and the files' contents enter the step hash.
FILE_OPTIONS = ("path", "calibration", "atoms")
#: A source adds its own in a ``file_options`` class attribute; such an option
#: names a file unless its value is one of the source's ``option_keywords[key]``
#: (the ``dem`` source's ``initial`` is a file, or "lattice" / "poured").

#: Source options that take a list themselves (``loads``); a source adds its
#: own in a ``list_options`` class attribute.  Options whose default is a list
#: or whose annotation names a sequence count too.
LIST_OPTIONS = ("loads",)
_SEQUENCE_WORDS = re.compile(r"\b(list|List|Sequence|tuple|Tuple|Iterable|Collection)\b")


def is_file_option(cls, key: str, value) -> bool:
    """Whether option ``key = value`` of source ``cls`` names a file (resolved, hashed by content)."""
    if key in FILE_OPTIONS:
        return True
    if key not in getattr(cls, "file_options", ()) or not isinstance(value, str):
        return False
    return value not in getattr(cls, "option_keywords", {}).get(key, ())


def steps_option(cls) -> str | None:
    """The option whose values the source yields one step at a time (``iter_steps``), or None."""
    option = getattr(cls, "steps_option", None)
    if isinstance(option, str) and callable(getattr(cls, "iter_steps", None)):
        return option
    return None


def expects_list(cls, option: str) -> bool:
    """Whether a source option takes a list itself (then a list of lists is a sweep)."""
    if option == steps_option(cls) or option in LIST_OPTIONS or option in getattr(cls, "list_options", ()):
        return True
    try:
        parameter = inspect.signature(cls.__init__).parameters.get(option)
    except (TypeError, ValueError):
        return False
    if parameter is None:
        return False
    if isinstance(parameter.default, (list, tuple)):
        return True
    annotation = parameter.annotation
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", repr(annotation))
    if annotation is inspect.Parameter.empty:
        return False
    return bool(_SEQUENCE_WORDS.search(str(text)))


def resolve_source_class(name: str):
    """A registered source name, or ``"package.module:Class"`` for an unregistered class."""
    if ":" in name:
        module_name, _, attribute = name.partition(":")
        if not module_name.strip() or not attribute.strip() or module_name.startswith("."):
            raise InputError(f"a plugin source is 'package.module:Class'; got {name!r}", parameter="source")
        try:
            module = importlib.import_module(module_name)
        except (ImportError, ValueError) as error:
            raise InputError(f"cannot import {module_name!r} ({error})", parameter="source") from None
        cls = getattr(module, attribute, None)
        if cls is None:
            raise InputError(f"module {module_name!r} has no {attribute!r}", parameter="source")
        return sources.get_source(cls)
    return sources.get_source(name)
