"""Warnings of the reader, attributed to the user's code whatever path led to them."""

from __future__ import annotations

import inspect
import os
import warnings

import granstat
from granstat.errors import GranstatWarning

__all__ = ["warn_user"]

_PLUGIN = os.path.dirname(os.path.abspath(__file__))


def _inside_granstat(filename: str) -> bool:
    """Whether a stack frame's file is granstat's or this plugin's (the code a warning should not name)."""
    core = os.path.dirname(os.path.abspath(granstat.__file__))
    path = os.path.abspath(filename)
    return path.startswith(_PLUGIN + os.sep) or path.startswith(core + os.sep)


def warn_user(message: str, category: type[Warning] = GranstatWarning) -> None:
    """``warnings.warn`` with the stack level of the first caller outside granstat and this plugin.

    The eager reader, the lazy one and the command line reach the same
    warning through different call depths; counting frames here keeps the
    warning's location (and the ``module`` of a warnings filter) the user's.
    """
    frame = inspect.currentframe()
    level = 2  # warnings.warn's level of the caller of warn_user
    try:
        frame = frame.f_back
        while frame is not None and _inside_granstat(frame.f_code.co_filename):
            frame = frame.f_back
            level += 1
    finally:
        del frame
    warnings.warn(message, category, stacklevel=level)
