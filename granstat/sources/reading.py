"""One guarded reading layer: the errors of reading a file become one-line InputErrors naming it.

Every reader (CSV tables, calibrations, sidecars, scenes; third-party sources
too) wraps its reading in :func:`reading`::

    with reading(path) as where:
        for where.line, text in enumerate(handle, start=1):
            ...

An OS error (a folder, no permission, an I/O error), a decoding error (a
binary file, Latin-1 or UTF-16 text read as UTF-8), a compressed stream cut
short or not compressed at all, or a malformed CSV record (a field longer
than the limit, a NUL byte) is raised as :class:`granstat.InputError` with
the file and, where the reader keeps ``where.line``, the line.
"""

from __future__ import annotations

import contextlib
import csv
import gzip
import os
import zlib
from collections.abc import Iterator

from granstat.errors import InputError

__all__ = ["reading", "Where", "not_a_file"]


class Where:
    """Where a reader is: ``line`` (1-based) as far as it keeps it."""

    __slots__ = ("file", "line")

    def __init__(self, file: str, line: int | None = None) -> None:
        self.file = file
        self.line = line


def not_a_file(path) -> str | None:
    """Why ``path`` is not a file a reader can read, in words (None where it is one): the words of an
    :class:`InputError` naming it, before anything is opened.  A device, a pipe or a socket is refused too: a named
    pipe would hold the reader until something writes to it."""
    path = os.fspath(path)
    if os.path.isfile(path):
        return None
    if os.path.isdir(path):
        return "is a folder, not a file"
    if os.path.exists(path):
        return "is not a regular file (a device, a pipe or a socket)"
    return "no such file"


def _one_line(text) -> str:
    return " ".join(str(text).split())


def describe(error: BaseException) -> str | None:
    """The words for a reading error, or None when it is not one."""
    if isinstance(error, IsADirectoryError):
        return "is a folder, not a file"
    if isinstance(error, PermissionError):
        return "cannot read the file (permission denied)"
    if isinstance(error, FileNotFoundError):
        return "no such file"
    if isinstance(error, UnicodeDecodeError):
        return (f"not UTF-8 text (byte 0x{error.object[error.start]:02x} at byte {error.start}): a binary file, "
                f"or text in another encoding (Latin-1, UTF-16): save it as UTF-8")
    if isinstance(error, gzip.BadGzipFile):
        return f"not a gzip file although its name ends in .gz ({_one_line(error)})"
    if isinstance(error, EOFError):
        return f"the compressed stream ends early (a file cut short?): {_one_line(error)}"
    if isinstance(error, zlib.error):
        return f"the compressed data is corrupt: {_one_line(error)}"
    if isinstance(error, csv.Error):
        return f"malformed table line: {_one_line(error)}"
    if isinstance(error, OSError):
        return f"cannot read the file: {_one_line(error.strerror or error)}"
    return None


@contextlib.contextmanager
def reading(path, *, line: int | None = None) -> Iterator[Where]:
    """Run a reader of ``path``; its reading errors become an :class:`InputError` naming the file (and line)."""
    where = Where(os.fspath(path), line)
    try:
        yield where
    except InputError:
        raise
    except (OSError, UnicodeDecodeError, EOFError, zlib.error, csv.Error) as error:
        raise InputError(describe(error), file=where.file, line=where.line) from None
