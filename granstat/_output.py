"""Every file granstat writes goes through :func:`atomic_output`.

The writer gets a unique temporary file in the target's own folder; once it
has returned, the temporary file is flushed to disk (``fsync``) and renamed
over the target (``os.replace``, atomic on POSIX), so a reader sees either
the old file or the complete new one, never a truncated mix.  On *any*
failure (an error of the writer, a full disk, ``KeyboardInterrupt``) the
temporary file is removed and the old file, if any, is left as it was.

Before anything is written the output path is checked (:func:`check_output`):
an empty path, a folder, a missing folder, an unwritable folder or a path
that is the same file as one of the inputs (after resolving links) is a
:class:`granstat.InputError` naming the path.  A failure of the disk itself
(no space left, a file-size limit, an I/O error) is an :class:`OutputError`,
an :class:`OSError` whose message names the path.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import json
import os
import tempfile
from collections.abc import Iterable, Iterator

from granstat.errors import InputError, OutputError

__all__ = ["atomic_output", "check_output", "input_files", "same_file"]

_PREFIX = ".granstat-"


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
            except OSError as error:
                raise InputError(f"cannot create the output folder: {error.strerror}", file=folder) from None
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
    folder = os.path.dirname(os.path.abspath(target))
    suffix = os.path.splitext(target)[1]
    try:
        fd, tmp = tempfile.mkstemp(prefix=_PREFIX, suffix=f".tmp{suffix}", dir=folder)
    except PermissionError:
        raise InputError("cannot write into this folder (permission denied)", file=folder) from None
    except OSError as error:
        if _is_disk_failure(error):
            raise OutputError(f"cannot write: {error.strerror or error}", file=target) from None
        raise InputError(f"cannot write into this folder: {error.strerror or error}", file=folder) from None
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
            raise InputError(f"cannot write: {error.strerror}", file=target) from None
        raise
    finally:
        if fd >= 0:
            with contextlib.suppress(OSError):
                os.close(fd)
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
