"""What a scene needs to know of a source class: its name's resolution, file options, list options, steps.

A scene names its source by a registered name or as ``"package.module:Class"``
(:func:`resolve_source_class`).  Of the source's options it must know which
name files (:func:`is_file_option`: resolved against the scene file's folder,
and hashed by content), which take a list themselves (:func:`expects_list`:
then only a list of lists is a sweep), and which one, if any, the source
yields step by step (:func:`steps_option`).  Each source declares them on its
class (:class:`granstat.ForceSource`'s ``file_options``, ``option_keywords``,
``list_options``, ``steps_option``); nothing here knows a plugin.
"""

from __future__ import annotations

import importlib
import inspect
import re

from granstat import sources
from granstat.errors import InputError

__all__ = ["file_options", "is_file_option", "expects_list", "steps_option", "resolve_source_class"]

_SEQUENCE_WORDS = re.compile(r"\b(list|List|Sequence|tuple|Tuple|Iterable|Collection)\b")


def file_options(cls) -> tuple[str, ...]:
    """The options of source ``cls`` that may name a file: ``path`` and its declared ``file_options``."""
    return ("path",) + tuple(cls.file_options)


def is_file_option(cls, key: str, value) -> bool:
    """Whether option ``key = value`` of source ``cls`` names a file (resolved, hashed by content)."""
    return cls.is_file_option(key, value)


def steps_option(cls) -> str | None:
    """The option whose values the source yields one step at a time (``iter_steps``), or None."""
    return cls.steps_option


def expects_list(cls, option: str) -> bool:
    """Whether a source option takes a list itself (then a list of lists is a sweep)."""
    if option == steps_option(cls) or option in cls.list_options:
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
