"""Refusals that name the scene file, the line and the key; paths taken from the scene file's folder."""

from __future__ import annotations

import os

from granstat.errors import InputError
from granstat.scene._toml import LineMap

__all__ = ["Checker", "resolve_path"]


class Checker:
    """Raises :class:`InputError` with the file and the line of a key path.

    Parameters
    ----------
    file : str or None
        The scene file (None for a scene given as text).
    lines : LineMap
        Key path -> line number of the scene's TOML text.
    """

    def __init__(self, file: str | None, lines: LineMap) -> None:
        self.file = file
        self.lines = lines

    def error(self, message: str, path: tuple, *, parameter: str | None = None) -> InputError:
        """The error to raise for the key ``path`` (``("source", "case", 0, "seed")``), with its line."""
        key = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in path).replace(".[", "[")
        return InputError(
            f"{key}: {message}" if key else message,
            file=self.file,
            line=self.lines.line(path),
            parameter=parameter,
        )

    def table(self, data: dict, path: tuple, allowed: tuple[str, ...] | None) -> None:
        """Refuse ``data`` unless it is a table whose keys are all ``allowed`` (any key with None)."""
        if not isinstance(data, dict):
            raise self.error("must be a table", path)
        if allowed is None:
            return
        for key in data:
            if key not in allowed:
                raise self.error(f"unknown key; the keys of [{'.'.join(map(str, path))}] are: {', '.join(allowed)}", path + (key,))

    def typed(self, data: dict, path: tuple, key: str, types, default, what: str):
        """``data[key]`` if it is of ``types`` (a bool only where ``bool`` is named), else refused; ``default`` if absent."""
        if key not in data:
            return default
        value = data[key]
        if isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
            raise self.error(f"must be {what}, got {value!r}", path + (key,))
        if not isinstance(value, types):
            raise self.error(f"must be {what}, got {type(value).__name__} {value!r}", path + (key,))
        return value


def resolve_path(value, base: str):
    """A relative path string taken from the folder ``base`` (normalized); anything else unchanged."""
    if isinstance(value, str) and value and not os.path.isabs(value):
        return os.path.normpath(os.path.join(base, value))
    return value
