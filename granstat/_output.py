"""Every file granstat writes goes through :func:`atomic_output`.

The writer gets a unique temporary file in the target's own folder; once it
has returned, the temporary file is flushed to disk (``fsync``) and renamed
over the target (``os.replace``, atomic on POSIX), so a reader sees either
the old file or the complete new one, never a truncated mix.  On *any*
failure (an error of the writer, a full disk, ``KeyboardInterrupt``) the
temporary file is removed and the old file, if any, is left as it was.

Before anything is written the output path is checked (:func:`check_output`):
an empty path, a folder, a missing folder, an unwritable folder, a path that
is the same file as one of the inputs (after resolving links), or a path that
exists and is not a regular file (a character or block device such as
``/dev/null``, a named pipe, a socket, or a symbolic link to one of them) is a
:class:`granstat.InputError` naming the path and what it is: nothing is ever
renamed over something that is not a regular file.  The path ``-`` is the
standard output (:data:`STDOUT`): the writer writes a temporary file, which is
then copied to ``sys.stdout`` and removed.  A failure of the disk itself
(no space left, a file-size limit, an I/O error) and a refusal of the file
system (a read-only or unwritable folder) is an :class:`OutputError`, an
:class:`OSError` whose message names the path: an environment failure, exit
status 1 on the command line (bad input is status 2; ``docs/errors.md``).
"""

from __future__ import annotations

import contextlib
import errno
import glob
import json
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterable, Iterator

from granstat.errors import InputError, OutputError

__all__ = ["atomic_output", "check_output", "input_files", "same_file", "STDOUT", "is_stdout", "special_file_kind"]

_PREFIX = ".granstat-"

#: The output path that means the standard output (the Unix convention: ``-o -``).
STDOUT = "-"


def is_stdout(path) -> bool:
    """True when ``path`` is :data:`STDOUT` (``"-"``): the output is streamed to ``sys.stdout``."""
    return isinstance(path, str) and path == STDOUT


def special_file_kind(path) -> str | None:
    """What ``path`` is when it exists and is not a regular file (links followed), else None.

    ``"a character device"`` (``/dev/null``, ``/dev/full``), ``"a block device"``,
    ``"a named pipe (FIFO)"``, ``"a socket"``, or ``"not a regular file"``; a
    missing path or a dangling link gives None (a new file will be created).
    """
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _refuse_special(text: str) -> None:
    kind = special_file_kind(text)
    if kind is not None:
        link = f" (a symbolic link to {os.path.realpath(text)})" if os.path.islink(text) else ""
        raise InputError(f"the output path is {kind}{link}, not a regular file: granstat writes regular files "
                         f"only (use -o - to write to the standard output)", file=text)


def _expand(paths: Iterable) -> list[str]:
    out = []
    for item in paths:
        if item is None:
            continue
        if isinstance(item, (list, tuple, set)):
            out.extend(_expand(item))
            continue
        try:
            text = os.fspath(item)
        except TypeError:
            continue
        if not isinstance(text, str) or not text:
            continue
        matches = glob.glob(text) if glob.has_magic(text) else []
        out.extend(matches or [text])
    return out


def same_file(a: str, b: str) -> bool:
    """True when ``a`` and ``b`` are the same file (links resolved; False if either is missing)."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        try:
            return os.path.realpath(a) == os.path.realpath(b)
        except (OSError, ValueError):
            return False


def input_files(ds) -> list[str]:
    """The files a dataset was read from, as far as it records them.

    ``ds.encoding["source"]`` (a dataset opened from disk), the ``path``,
    ``atoms``, ``calibration`` and ``metadata`` entries of its
    ``source_options`` and its ``input_files`` / ``metadata_files`` attributes.
    """
    found: list = []
    encoding = getattr(ds, "encoding", {}) or {}
    found.append(encoding.get("source"))
    attrs = getattr(ds, "attrs", {}) or {}
    try:
        options = json.loads(attrs.get("source_options", "{}") or "{}")
    except (TypeError, ValueError):
        options = {}
    if isinstance(options, dict):
        for key, value in options.items():
            if key in ("path", "atoms", "calibration", "metadata", "sidecar"):
                found.append(value)
    for key in ("input_files", "metadata_files"):
        try:
            value = json.loads(attrs.get(key, "[]") or "[]")
        except (TypeError, ValueError):
            value = []
        found.append(value if isinstance(value, list) else [])
    return [p for p in _expand(found) if isinstance(p, str)]


def _resolve(path) -> str:
    """The path the output will be written to: links of the last component are followed."""
    text = os.fspath(path)
    if os.path.islink(text):
        return os.path.realpath(text)
    return text


def check_output(path, *, inputs: Iterable = (), parameter: str | None = "output",
                 makedirs: bool = False) -> str:
    """Refuse an output path that cannot be written, or would overwrite an input; return the target.

    The target is ``path`` with a symbolic link followed (the file it points
    to is replaced, the link stays).  ``makedirs`` creates a missing folder
    (the scene's own output tree) instead of refusing it.
    """
    try:
        text = os.fspath(path) if path is not None else ""
    except TypeError:
        raise InputError(f"an output path must be a string, got {path!r}", parameter=parameter) from None
    if not isinstance(text, str):
        text = os.fsdecode(text)
    if not text.strip():
        raise InputError("the output path is empty", parameter=parameter)
    if is_stdout(text):
        return text
    _refuse_special(text)
    if os.path.isdir(text):
        raise InputError("the output path is a folder, not a file", file=text)
    if text.endswith(os.sep):
        raise InputError("the output path ends with a folder separator", file=text)
    for item in _expand(inputs):
        if same_file(text, item):
            raise InputError(f"the output is the input file {item}: refusing to overwrite it", file=text)
    target = _resolve(text)
    folder = os.path.dirname(os.path.abspath(target))
    if not os.path.isdir(folder):
        if makedirs and not os.path.exists(folder):
            try:
                os.makedirs(folder, exist_ok=True)
            except OSError as error:  # the file system refused: an environment failure (exit 1)
                raise OutputError(f"cannot create the output folder: {error.strerror}", file=folder) from None
        elif os.path.exists(folder):
            raise InputError("the output's folder is a file, not a folder", file=folder)
        else:
            raise InputError("the output's folder does not exist", file=folder)
    return target


def _umask() -> int:
    try:  # Linux: read it without changing it
        with open("/proc/self/status", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _is_disk_failure(error: BaseException) -> bool:
    if isinstance(error, OSError) and error.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EIO,
                                                        errno.EROFS):
        return True
    text = str(error)
    # netCDF4/HDF5 report a failed write as RuntimeError/OSError "NetCDF: HDF error" (errno lost)
    return isinstance(error, (OSError, RuntimeError)) and ("HDF error" in text or "No space left" in text
                                                           or "File too large" in text)


@contextlib.contextmanager
def atomic_output(path, *, inputs: Iterable = (), parameter: str | None = "output",
                  makedirs: bool = False) -> Iterator[str]:
    """Yield a temporary path to write; on success it is fsynced and renamed over ``path``.

    The temporary file has the target's suffix (writers that look at it keep
    working) and the permissions a new file would get (or those of the file
    it replaces).  It is removed on every failure, ``KeyboardInterrupt``
    included; the error propagates, a failure of the disk as
    :class:`OutputError` naming ``path``.
    """
    target = check_output(path, inputs=inputs, parameter=parameter, makedirs=makedirs)
    if is_stdout(target):
        with _to_stdout() as tmp:
            yield tmp
        return
    folder = os.path.dirname(os.path.abspath(target))
    suffix = os.path.splitext(target)[1]
    try:
        fd, tmp = tempfile.mkstemp(prefix=_PREFIX, suffix=f".tmp{suffix}", dir=folder)
    except PermissionError:
        raise OutputError("cannot write into this folder (permission denied)", file=folder) from None
    except OSError as error:
        if _is_disk_failure(error):
            raise OutputError(f"cannot write: {error.strerror or error}", file=target) from None
        raise OutputError(f"cannot write into this folder: {error.strerror or error}", file=folder) from None
    try:
        try:
            mode = os.stat(target).st_mode & 0o7777
        except OSError:
            mode = 0o666 & ~_umask()
        os.fchmod(fd, mode)
        os.close(fd)
        fd = -1
        yield tmp
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        _refuse_special(target)  # it may have appeared while the writer ran: never rename over a device
        os.replace(tmp, target)
        tmp = None
        with contextlib.suppress(OSError):  # make the rename itself durable
            dir_fd = os.open(folder, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)
    except InputError:
        raise
    except BaseException as error:
        if isinstance(error, Exception) and _is_disk_failure(error):
            strerror = getattr(error, "strerror", None) or str(error)
            raise OutputError(f"cannot write: {strerror}; the old file, if any, is unchanged",
                              file=target) from error
        if isinstance(error, PermissionError):
            raise OutputError(f"cannot write: {error.strerror} (permission denied)", file=target) from None
        raise
    finally:
        if fd >= 0:
            with contextlib.suppress(OSError):
                os.close(fd)
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


@contextlib.contextmanager
def _to_stdout() -> Iterator[str]:
    """Yield a temporary file (in the temporary folder); on success its bytes are copied to ``sys.stdout``."""
    fd, tmp = tempfile.mkstemp(prefix=_PREFIX, suffix=".tmp")
    os.close(fd)
    try:
        yield tmp
        stream = getattr(sys.stdout, "buffer", None)
        with open(tmp, "rb") as handle:
            if stream is None:  # a text stream (captured output): decode what is text
                sys.stdout.write(handle.read().decode("utf-8", errors="replace"))
            else:
                sys.stdout.flush()
                shutil.copyfileobj(handle, stream)
                stream.flush()
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
