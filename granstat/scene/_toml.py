"""TOML with line numbers: parse with :mod:`tomllib`, find each key's line by scanning.

:mod:`tomllib` reports the position of syntax errors but keeps no positions
for the keys it parses.  :func:`key_lines` scans the text once (table
headers, arrays of tables, dotted and quoted keys, multi-line strings and
arrays, inline tables) and maps every key path to the 1-based line where the
key is written, so validation errors can say ``scene.toml:7: ...``.

Key paths are tuples: ``("source", "seed")``; array-of-tables entries carry
their index, ``("source", "case", 1, "loads")``.  Keys inside inline tables
and array elements are not mapped: :meth:`LineMap.line` falls back to the
nearest enclosing key that is.
"""

from __future__ import annotations

import re
import tomllib
from typing import Any

from granstat.errors import InputError

__all__ = ["LineMap", "key_lines", "parse"]

_BARE = re.compile(r"[A-Za-z0-9_-]+")
_ERROR_POSITION = re.compile(r"\(at line (\d+), column (\d+)\)")


class LineMap:
    """Key path -> line number, with fallback to the enclosing key."""

    def __init__(self, lines: dict[tuple, int]) -> None:
        self.lines = lines

    def line(self, path: tuple) -> int | None:
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return None


def parse(text: str, file: str | None = None) -> tuple[dict[str, Any], LineMap]:
    """Parse TOML ``text``; syntax errors become :class:`InputError` with line and column.  A UTF-8 byte-order mark
    at the top (what some Windows editors save) is no part of the scene: tomllib alone reads it as an "Invalid
    statement" at line 1."""
    text = text.removeprefix("\ufeff")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        match = _ERROR_POSITION.search(message)
        line = column = None
        if match:
            line, column = int(match.group(1)), int(match.group(2))
            message = message[: match.start()].rstrip()
        raise InputError(f"not valid TOML: {message}", file=file, line=line, column=column) from None
    return data, LineMap(key_lines(text))


def _read_key(text: str, pos: int) -> tuple[list[str], int]:
    """Read a (dotted, possibly quoted) key starting at ``pos``; return parts and the end."""
    parts: list[str] = []
    n = len(text)
    while True:
        while pos < n and text[pos] in " \t":
            pos += 1
        if pos >= n:
            break
        char = text[pos]
        if char == '"':
            end = pos + 1
            buffer = []
            while end < n and text[end] != '"':
                if text[end] == "\\" and end + 1 < n:
                    buffer.append(text[end : end + 2].encode().decode("unicode_escape"))
                    end += 2
                    continue
                buffer.append(text[end])
                end += 1
            parts.append("".join(buffer))
            pos = end + 1
        elif char == "'":
            end = text.find("'", pos + 1)
            end = n if end < 0 else end
            parts.append(text[pos + 1 : end])
            pos = end + 1
        else:
            match = _BARE.match(text, pos)
            if not match:
                break
            parts.append(match.group(0))
            pos = match.end()
        while pos < n and text[pos] in " \t":
            pos += 1
        if pos < n and text[pos] == ".":
            pos += 1
            continue
        break
    return parts, pos


class _ValueScanner:
    """Track strings, brackets and comments across lines to find where a value ends."""

    def __init__(self) -> None:
        self.depth = 0
        self.string: str | None = None  # the open multi-line delimiter, if any

    @property
    def open(self) -> bool:
        return self.depth > 0 or self.string is not None

    def feed(self, text: str, pos: int = 0) -> None:
        n = len(text)
        while pos < n:
            if self.string is not None:
                end = text.find(self.string, pos)
                if end < 0:
                    return
                if self.string == '"""':  # skip escaped quotes
                    backslashes = 0
                    k = end - 1
                    while k >= pos and text[k] == "\\":
                        backslashes += 1
                        k -= 1
                    if backslashes % 2:
                        pos = end + 1
                        continue
                pos = end + 3
                while pos < n and text[pos] == self.string[0]:  # up to two extra quotes
                    pos += 1
                self.string = None
                continue
            char = text[pos]
            if char == "#":
                return
            if text.startswith('"""', pos) or text.startswith("'''", pos):
                self.string = text[pos : pos + 3]
                pos += 3
                continue
            if char == '"':
                pos += 1
                while pos < n and text[pos] != '"':
                    pos += 2 if text[pos] == "\\" else 1
                pos += 1
                continue
            if char == "'":
                end = text.find("'", pos + 1)
                pos = n if end < 0 else end + 1
                continue
            if char in "[{":
                self.depth += 1
            elif char in "]}":
                self.depth = max(0, self.depth - 1)
            pos += 1


def key_lines(text: str) -> dict[tuple, int]:
    """Map each key path of a TOML document to its 1-based line (see the module docstring)."""
    lines: dict[tuple, int] = {}
    array_index: dict[tuple, int] = {}  # header path (without indices) -> current index
    current: tuple = ()
    scanner = _ValueScanner()

    def resolve(parts: list[str]) -> tuple:
        """Insert the current index of every array-of-tables prefix."""
        path: tuple = ()
        plain: tuple = ()
        for part in parts:
            path += (part,)
            plain += (part,)
            if plain in array_index:
                path += (array_index[plain],)
        return path

    for number, raw in enumerate(text.splitlines(), start=1):
        if scanner.open:  # continuation of a multi-line value
            scanner.feed(raw)
            continue
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if stripped.startswith("[["):
            parts, _ = _read_key(stripped, 2)
            plain = tuple(parts)
            array_index[plain] = array_index.get(plain, -1) + 1
            # forget indices of nested arrays of tables: a new parent element starts afresh
            for key in [k for k in array_index if len(k) > len(plain) and k[: len(plain)] == plain]:
                del array_index[key]
            current = resolve(parts)
            lines.setdefault(current[:-1], number)
            lines[current] = number
            continue
        if stripped.startswith("["):
            parts, _ = _read_key(stripped, 1)
            current = resolve(parts)
            lines.setdefault(current, number)
            continue
        offset = len(raw) - len(raw.lstrip())
        parts, pos = _read_key(raw, offset)
        if not parts or pos >= len(raw) or raw[pos] != "=":
            continue
        path = current
        for part in parts:
            path += (part,)
            lines.setdefault(path, number)
        lines[path] = number
        scanner.feed(raw, pos + 1)
    return lines
