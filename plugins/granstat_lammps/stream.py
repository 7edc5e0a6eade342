"""The bytes of dump files: which files a ``*`` series is, and a line-counting buffer over each.

:func:`open_binary` opens a file for reading, decompressing ``.gz`` and
``.zst`` by suffix; :func:`expand_series` lists the files of a ``*`` series in
the order of their numbers; :class:`ByteStream` holds the bytes in a NumPy
``uint8`` array (memory-mapped for plain files, filled with ``readinto`` for
compressed ones) that the numba kernels read in place, and counts lines.
"""

from __future__ import annotations

import glob
import gzip
import io
import mmap
import os
import re
import zlib

import numpy as np

from granstat.errors import InputError
from granstat_lammps._kernels import find_byte

__all__ = ["open_binary", "expand_series", "ByteStream", "TruncatedInput", "READ_CHUNK"]

#: Bytes read from a compressed file at a time (4 MiB).
READ_CHUNK = 1 << 22


def open_binary(path: str):
    """Open ``path`` for binary reading; ``.gz`` and ``.zst`` are decompressed by suffix."""
    lower = path.lower()
    try:
        if lower.endswith(".gz"):
            return gzip.open(path, "rb")
        if lower.endswith((".zst", ".zstd")):
            try:
                import zstandard
            except ImportError:
                try:
                    import pyzstd
                except ImportError:
                    raise InputError(
                        "reading .zst files needs the 'zstandard' (or 'pyzstd') package: pip install zstandard",
                        file=path,
                    ) from None
                return pyzstd.ZstdFile(path, "rb")
            raw = open(path, "rb")
            return io.BufferedReader(zstandard.ZstdDecompressor().stream_reader(raw, closefd=True))
        return open(path, "rb")
    except FileNotFoundError:
        raise InputError("no such file", file=path) from None
    except IsADirectoryError:
        raise InputError("is a folder, not a dump file", file=path) from None
    except PermissionError:
        raise InputError("permission denied", file=path) from None


def expand_series(pattern: str) -> list[str]:
    """The files of a dump series (``dump.*.txt``), in the order of the number the ``*`` stands for.

    A plain path is returned as a one-element list (it must exist).
    """
    if not glob.has_magic(pattern):
        if not os.path.exists(pattern):
            raise InputError("no such file", file=pattern)
        return [pattern]
    files = [f for f in glob.glob(pattern) if os.path.isfile(f)]
    if not files:
        raise InputError("no file matches this pattern", file=pattern)

    def key(name: str):
        parts = re.split(r"(\d+)", os.path.basename(name))
        return [int(p) if p.isdigit() else p for p in parts], name

    return sorted(files, key=key)



class ByteStream:
    """A byte buffer over a (possibly compressed) file, tracking line numbers.

    The bytes live in a NumPy ``uint8`` array, so the kernels read them in
    place: a plain file is memory-mapped (``mapped=True``, no copy), a
    compressed one (or any file with ``mapped=False``) filled with
    ``readinto``; ``n`` bytes are valid, ``pos`` is the read position,
    ``base`` the file offset of ``arr[0]``.

    A mapped file that another process truncates while it is read kills the
    reader (SIGBUS), where a read just ends early; the lazy chunks, read
    while the user may rewrite the file, are therefore not mapped.

    ``stop`` (a mapped file only) ends the stream at that file offset, as if
    the file ended there: a reader thread of :mod:`granstat_lammps.parallel` reads
    its byte range of whole frames so (a reader thread).
    """

    def __init__(self, path: str, offset: int = 0, line: int = 1, *, mapped: bool = True,
                 stop: int | None = None):
        self.path = path
        self.handle = open_binary(path)
        self.arr = np.empty(0, dtype=np.uint8)
        self.n = 0
        self.pos = 0
        self.base = 0  # file offset of arr[0]
        self.eof = False
        self.line = line  # line number of the line starting at self.pos
        self.cut = None  # the EOFError of a compressed stream cut short, once seen
        self.mm = None
        self.released = 0
        if mapped and isinstance(self.handle, io.BufferedReader) \
                and not path.lower().endswith((".gz", ".zst", ".zstd")):
            # a plain file: map it (no copies); pages already parsed are given back as we go
            try:
                size = os.fstat(self.handle.fileno()).st_size
                if size:
                    self.mm = mmap.mmap(self.handle.fileno(), 0, access=mmap.ACCESS_READ)
            except (OSError, ValueError):
                self.mm = None
            if self.mm is not None:
                self.arr = np.frombuffer(self.mm, dtype=np.uint8)
                if stop is not None:
                    self.arr = self.arr[:stop]
                self.n = self.arr.size
                self.eof = True
                self.pos = min(offset, self.n)
                return
        if stop is not None:
            raise ValueError("stop= needs a memory-mapped plain file")
        if offset:
            try:
                self.handle.seek(offset)
            except EOFError as error:
                raise TruncatedInput(f"the compressed stream ends early ({error})") from None
            except (OSError, zlib.error) as error:
                raise InputError(f"cannot read the file ({error})", file=self.path, line=self.line) from None
            self.base = offset

    def close(self):
        if self.mm is not None:
            self.arr = np.empty(0, dtype=np.uint8)
            try:
                self.mm.close()
            except BufferError:  # a view is still alive somewhere; the mapping goes with it
                pass
            self.mm = None
        self.handle.close()

    def release(self):
        """Give the mapped pages before ``pos`` back to the system (keeps memory to about one frame)."""
        if self.mm is None or not hasattr(self.mm, "madvise"):
            return
        page = mmap.PAGESIZE
        upto = (self.pos // page) * page
        if upto - self.released >= (1 << 24):
            try:
                self.mm.madvise(mmap.MADV_DONTNEED, self.released, upto - self.released)
            except (OSError, ValueError, AttributeError):
                return
            self.released = upto

    def _room(self, keep_from: int, size: int) -> int:
        """Make room for ``size`` more bytes, keeping ``arr[keep_from:n]``; returns how far it moved."""
        if self.n + size <= self.arr.size:
            return 0
        kept = self.n - keep_from
        if kept + size <= self.arr.size:  # slide the kept bytes to the front (numpy handles the overlap)
            self.arr[:kept] = self.arr[keep_from:self.n]
        else:
            new = np.empty(max(2 * (kept + size), READ_CHUNK), dtype=np.uint8)
            new[:kept] = self.arr[keep_from:self.n]
            self.arr = new
        self.n = kept
        self.base += keep_from
        self.pos -= keep_from
        return keep_from

    def _read_into(self, size: int) -> int:
        """Append up to ``size`` bytes; a compressed stream cut short keeps what it decoded before the cut."""
        if self.cut is not None:
            self.eof = True
            raise TruncatedInput(f"the compressed stream ends early ({self.cut})")
        readinto = getattr(self.handle, "readinto1", None) or self.handle.readinto
        view = memoryview(self.arr)[self.n:self.n + size]
        got = 0
        try:
            while got < size:
                try:
                    k = readinto(view[got:])
                except EOFError as error:  # gzip/zstd stream cut short
                    if got:
                        self.cut = error
                        break
                    self.eof = True
                    raise TruncatedInput(f"the compressed stream ends early ({error})") from None
                except (OSError, zlib.error) as error:
                    raise InputError(f"corrupt compressed data ({error})", file=self.path, line=self.line) from None
                except (TruncatedInput, InputError):
                    raise
                except Exception as error:  # zstandard raises its own ZstdError
                    raise InputError(f"corrupt compressed data ({type(error).__name__}: {error})",
                                     file=self.path, line=self.line) from None
                if not k:
                    break
                got += k
        finally:
            view.release()
        self.n += got
        if not got:
            self.eof = True
        return got

    def fill(self) -> bool:
        """Read more bytes (the consumed part may be dropped); False at end of file."""
        if self.eof:
            return False
        self._room(self.pos, READ_CHUNK)
        return self._read_into(READ_CHUNK) > 0

    def grow(self, keep_from: int) -> int:
        """Read more bytes keeping ``arr[keep_from:n]``; returns its new start."""
        if self.eof:
            return keep_from
        size = max(READ_CHUNK, self.n - keep_from)
        moved = self._room(keep_from, size)
        self._read_into(size)
        return keep_from - moved

    def tail_bytes(self, start: int, stop: int | None = None) -> bytes:
        return self.arr[start:self.n if stop is None else stop].tobytes()

    @property
    def offset(self) -> int:
        return self.base + self.pos

    def readline(self) -> bytes | None:
        """The next line without its newline, or None at end of file."""
        if self.mm is not None:  # a mapped file: the mapping's own search and slice (no kernel call, no copy
            pos, n = self.pos, self.n  # through NumPy): the ITEM: lines of every frame come this way
            nl = self.mm.find(b"\n", pos, n)
            if nl >= 0:
                self.pos = nl + 1
                self.line += 1
                return self.mm[pos:nl]
            if pos < n:
                self.pos = n
                self.line += 1
                return self.mm[pos:n]
            return None
        while True:
            nl = find_byte(self.arr, self.pos, self.n, 10)
            if nl >= 0:
                line = self.arr[self.pos:nl].tobytes()
                self.pos = nl + 1
                self.line += 1
                return line
            if not self.fill():
                if self.pos < self.n:
                    line = self.arr[self.pos:self.n].tobytes()
                    self.pos = self.n
                    self.line += 1
                    return line
                return None


class TruncatedInput(Exception):
    """The file ended inside a frame (the frame reader turns it into an error or a dropped frame)."""

