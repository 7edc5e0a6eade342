"""Streaming reader of LAMMPS / LIGGGHTS text dump files (``dump local``, ``dump custom``).

The reader is an item-driven state machine: it reads ``ITEM:`` lines and
acts on what they name, never on fixed line offsets.  A frame (snapshot) is

.. code-block:: text

    ITEM: UNITS                 (optional, dump_modify units yes)
    si
    ITEM: TIME                  (optional, dump_modify time yes)
    0.25
    ITEM: TIMESTEP
    50000
    ITEM: NUMBER OF ENTRIES     (ENTRIES for dump local, ATOMS for dump custom,
    612                          or the dump_modify label)
    ITEM: BOX BOUNDS ff ff pp   (any boundary flags; "xy xz yz" first for a
    0 0.04                       triclinic box, whose lines carry a third
    0 0.07                       number, the tilt factor)
    -0.001 0.001
    ITEM: ENTRIES index c_prop[1] c_prop[2] c_pl[1] ...
    1 4 12 0.00187713 ...        (NUMBER OF rows, trailing blanks allowed)

Files are read as a byte stream through a buffer (gzip ``.gz`` and
Zstandard ``.zst`` are decompressed on the fly, chosen by suffix) and the
numbers of each frame are parsed by a compiled kernel
(:mod:`granstat_lammps._kernels`) into one array: memory is bounded by one
frame, not by the file.  :func:`index_frames` builds the offset index (byte
offset, line, timestep, row count, columns of each frame) without parsing
numbers, and :func:`read_frame_at` reads one frame from its offset, which is
what the lazy (dask) reading uses.

Every problem is a :class:`granstat.InputError` naming the file, the line
(1-based) and the timestep: a row with the wrong number of fields, a value
that is not a number, a NUMBER OF ENTRIES that does not match the rows, a
missing header item, an empty file, a gzip stream cut short.  A truncated
last frame is an error too, unless ``truncated="drop"``: then it is dropped
with a :class:`granstat.errors.GranstatWarning` naming it and the complete
frames are kept.
"""

from __future__ import annotations

import dataclasses
import glob
import io
import mmap
import os
import re
import threading
import warnings
import zlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from granstat.errors import GranstatWarning, InputError

__all__ = [
    "Frame",
    "FrameInfo",
    "open_binary",
    "iter_frames",
    "index_frames",
    "read_frame_at",
    "expand_series",
    "TRUNCATED_CHOICES",
]

TRUNCATED_CHOICES = ("raise", "drop")
_CHUNK = 1 << 22  # 4 MiB reads
#: Frames with at least this many rows are parsed by several numba threads.
PARALLEL_ROWS = 20000
#: Bytes of a frame's block parsed by one task of the threaded kernel (at most 64 tasks a frame).
CHUNK_BYTES = 1 << 19


def _threads_allowed() -> bool:
    """Whether this thread may launch numba's threaded kernel.

    Always from the main thread.  From other threads (dask's workers reading
    lazy chunks side by side) only when numba's threading layer is already
    chosen and is one that allows concurrent launches (tbb, omp): the
    ``workqueue`` layer aborts the process on concurrent parallel calls.
    """
    if threading.current_thread() is threading.main_thread():
        return True
    try:
        import numba

        return numba.threading_layer() in ("tbb", "omp")
    except (ValueError, ImportError):  # no threaded kernel has run yet: do not choose the layer from here
        return False


@dataclasses.dataclass
class Frame:
    """One snapshot of a dump file.

    ``data`` is the ``(count, len(columns))`` float64 array of the rows;
    ``box`` is a ``(3, 2)`` array of lo/hi bounds (``tilt`` the xy, xz, yz
    tilt factors of a triclinic box, else None); ``boundary`` the flags
    (e.g. ``["ff", "ff", "pp"]``); ``label`` the word after ``NUMBER OF``;
    ``line`` the 1-based line of its ``ITEM: TIMESTEP`` and ``data_line``
    that of its first row.
    """

    file: str
    timestep: int
    columns: list[str]
    data: np.ndarray
    label: str = "ENTRIES"
    box: np.ndarray | None = None
    boundary: list[str] | None = None
    tilt: np.ndarray | None = None
    time: float | None = None
    units: str | None = None
    line: int = 0
    data_line: int = 0
    offset: int = 0

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


@dataclasses.dataclass
class FrameInfo:
    """Entry of the offset index: where a frame is and what it holds."""

    file: str
    offset: int
    line: int
    timestep: int
    count: int
    columns: list[str]
    label: str


# --------------------------------------------------------------------- opening
def open_binary(path: str):
    """Open ``path`` for binary reading; ``.gz`` and ``.zst`` are decompressed by suffix."""
    lower = path.lower()
    try:
        if lower.endswith(".gz"):
            import gzip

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


# --------------------------------------------------------------------- buffer
class _Stream:
    """A byte buffer over a (possibly compressed) file, tracking line numbers.

    The bytes live in a NumPy ``uint8`` array filled with ``readinto`` (one
    copy from the file), so the kernels read them in place; ``n`` bytes are
    valid, ``pos`` is the read position, ``base`` the file offset of
    ``arr[0]``.
    """

    def __init__(self, path: str, offset: int = 0, line: int = 1):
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
        if isinstance(self.handle, io.BufferedReader) and not path.lower().endswith((".gz", ".zst", ".zstd")):
            # a plain file: map it (no copies); pages already parsed are given back as we go
            try:
                size = os.fstat(self.handle.fileno()).st_size
                if size:
                    self.mm = mmap.mmap(self.handle.fileno(), 0, access=mmap.ACCESS_READ)
            except (OSError, ValueError):
                self.mm = None
            if self.mm is not None:
                self.arr = np.frombuffer(self.mm, dtype=np.uint8)
                self.n = self.arr.size
                self.eof = True
                self.pos = min(offset, self.n)
                return
        if offset:
            try:
                self.handle.seek(offset)
            except EOFError as error:
                raise _Truncated(f"the compressed stream ends early ({error})") from None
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
            new = np.empty(max(2 * (kept + size), _CHUNK), dtype=np.uint8)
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
            raise _Truncated(f"the compressed stream ends early ({self.cut})")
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
                    raise _Truncated(f"the compressed stream ends early ({error})") from None
                except (OSError, zlib.error) as error:
                    raise InputError(f"corrupt compressed data ({error})", file=self.path, line=self.line) from None
                except (_Truncated, InputError):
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
        self._room(self.pos, _CHUNK)
        return self._read_into(_CHUNK) > 0

    def grow(self, keep_from: int) -> int:
        """Read more bytes keeping ``arr[keep_from:n]``; returns its new start."""
        if self.eof:
            return keep_from
        size = max(_CHUNK, self.n - keep_from)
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
        from granstat_lammps._kernels import find_byte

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


class _Truncated(Exception):
    """Internal: the file ended inside a frame."""


# --------------------------------------------------------------------- parsing
def _as_int(text: bytes, what: str, path: str, line: int, timestep=None) -> int:
    word = text.strip()
    try:
        return int(word)
    except ValueError:
        pass
    try:
        value = float(word)
    except ValueError:
        raise InputError(f"{what} must be a whole number, got {word.decode(errors='replace')!r}",
                         file=path, line=line, timestep=timestep) from None
    if not np.isfinite(value) or value != round(value):
        raise InputError(f"{what} must be a whole number, got {word.decode(errors='replace')!r}",
                         file=path, line=line, timestep=timestep)
    return int(value)


def _floats(text: bytes, n: tuple[int, ...], what: str, path: str, line: int, timestep) -> list[float]:
    words = text.split()
    if len(words) not in n:
        raise InputError(f"{what} needs {' or '.join(map(str, n))} numbers, got {len(words)}",
                         file=path, line=line, timestep=timestep)
    try:
        return [float(w) for w in words]
    except ValueError:
        raise InputError(f"{what} has a value that is not a number: {text.decode(errors='replace').strip()!r}",
                         file=path, line=line, timestep=timestep) from None


class _FrameReader:
    """The item-driven state machine over one file."""

    def __init__(self, path: str, *, truncated: str = "raise", offset: int = 0, line: int = 1,
                 parse: bool = True):
        if truncated not in TRUNCATED_CHOICES:
            raise InputError(f"truncated must be one of {TRUNCATED_CHOICES}, got {truncated!r}",
                             parameter="truncated")
        self.path = path
        self.truncated = truncated
        self.stream = _Stream(path, offset=offset, line=line)
        self.parse = parse
        self.frames_read = 0
        self.last_timestep = None

    def close(self):
        self.stream.close()

    # each frame ------------------------------------------------------
    def __iter__(self) -> Iterator[Frame | FrameInfo]:
        try:
            while True:
                frame = self._next_frame()
                if frame is None:
                    break
                self.frames_read += 1
                yield frame
        finally:
            self.close()

    def _truncated(self, frame_state: dict, reason: str):
        timestep = frame_state.get("timestep")
        where = f"frame starting at line {frame_state.get('line')}" if frame_state.get("line") else "last frame"
        if self.truncated == "drop":
            warnings.warn(
                f"{self.path}: {where} (timestep {timestep}) is truncated ({reason}); "
                f"dropped it, kept the {self.frames_read} complete frame(s) before it",
                GranstatWarning,
                stacklevel=4,
            )
            return None
        raise InputError(
            f"truncated file: {reason} in the {where}; pass truncated='drop' to keep the "
            f"{self.frames_read} complete frame(s) before it",
            file=self.path,
            line=self.stream.line - 1 if self.stream.eof and self.stream.line > 1 else self.stream.line,
            timestep=timestep,
        )

    def _next_frame(self):
        state: dict[str, Any] = {}
        try:
            return self._read_frame(state)
        except _Truncated as reason:
            return self._truncated(state, str(reason))

    def _item_line(self, state) -> bytes | None:
        """Next non-blank line (None at EOF)."""
        s = self.stream
        while True:
            line = s.readline()
            if line is None:
                return None
            if line.strip():
                return line

    def _read_frame(self, state):
        s = self.stream
        path = self.path
        first_offset = s.offset
        first_line = s.line
        line = self._item_line(state)
        if line is None:
            if self.frames_read == 0:
                raise InputError("empty file: no ITEM: TIMESTEP found", file=path, line=s.line - 1 or 1)
            return None
        units = time = None
        timestep = None
        count = None
        label = None
        box = boundary = tilt = None
        while True:
            lineno = s.line - 1
            text = line.strip()
            if not text.startswith(b"ITEM:"):
                where = "before its ITEM: TIMESTEP" if timestep is None else "where an ITEM: line was expected"
                hint = ""
                if timestep is not None and count is not None and label is not None:
                    hint = f" (the frame has more rows than its NUMBER OF {label} = {count}?)"
                if timestep is None and self.frames_read:
                    hint = " (the previous frame has more rows than its NUMBER OF line says?)"
                if self.frames_read == 0 and timestep is None:
                    raise InputError(
                        f"not a LAMMPS dump file: line {lineno} is {text[:60].decode(errors='replace')!r}, "
                        "not an ITEM: line", file=path, line=lineno)
                raise InputError(f"unexpected line {text[:60].decode(errors='replace')!r} {where}{hint}",
                                 file=path, line=lineno, timestep=timestep if timestep is not None else self.last_timestep)
            item = text[5:].strip()
            upper = item.upper()
            if upper == b"UNITS":
                if timestep is not None:
                    raise InputError("ITEM: UNITS inside a frame (after its TIMESTEP)", file=path, line=lineno,
                                     timestep=timestep)
                value = s.readline()
                if value is None:
                    raise _Truncated("file ends after ITEM: UNITS")
                units = value.strip().decode(errors="replace")
                state.setdefault("line", lineno)
            elif upper == b"TIME":
                if timestep is not None:
                    raise InputError("ITEM: TIME inside a frame (after its TIMESTEP)", file=path, line=lineno,
                                     timestep=timestep)
                value = s.readline()
                if value is None:
                    raise _Truncated("file ends after ITEM: TIME")
                try:
                    time = float(value)
                except ValueError:
                    raise InputError(f"ITEM: TIME value is not a number: {value.strip().decode(errors='replace')!r}",
                                     file=path, line=s.line - 1) from None
                state.setdefault("line", lineno)
            elif upper == b"TIMESTEP":
                if timestep is not None:
                    raise InputError(
                        f"a new ITEM: TIMESTEP before the rows of timestep {timestep} "
                        f"(missing ITEM: {label or 'ENTRIES'} header?)", file=path, line=lineno, timestep=timestep)
                value = s.readline()
                if value is None:
                    state.setdefault("line", lineno)
                    raise _Truncated("file ends after ITEM: TIMESTEP")
                timestep = _as_int(value, "TIMESTEP", path, s.line - 1)
                state.setdefault("line", lineno)
                state["timestep"] = timestep
                state["offset"] = first_offset if "offset" not in state else state["offset"]
            elif upper.startswith(b"NUMBER OF"):
                if timestep is None:
                    raise InputError("ITEM: NUMBER OF before ITEM: TIMESTEP", file=path, line=lineno)
                label = item[len(b"NUMBER OF"):].strip().decode(errors="replace") or "ENTRIES"
                value = s.readline()
                if value is None:
                    raise _Truncated(f"file ends after ITEM: NUMBER OF {label}")
                count = _as_int(value, f"NUMBER OF {label}", path, s.line - 1, timestep)
                if count < 0:
                    raise InputError(f"NUMBER OF {label} is negative ({count})", file=path, line=s.line - 1,
                                     timestep=timestep)
            elif upper.startswith(b"BOX BOUNDS"):
                if timestep is None:
                    raise InputError("ITEM: BOX BOUNDS before ITEM: TIMESTEP", file=path, line=lineno)
                words = item.split()[2:]
                flags = [w.decode(errors="replace") for w in words]
                triclinic = len(flags) >= 3 and [f.lower() for f in flags[:3]] == ["xy", "xz", "yz"]
                general = len(flags) >= 2 and [f.lower() for f in flags[:2]] == ["abc", "origin"]
                boundary = flags[3:] if triclinic else flags[2:] if general else flags
                rows = []
                for axis in range(3):
                    value = s.readline()
                    if value is None:
                        raise _Truncated("file ends inside BOX BOUNDS")
                    rows.append(_floats(value, (4,) if general else (3,) if triclinic else (2, 3),
                                        "a BOX BOUNDS line", path, s.line - 1, timestep))
                if general:
                    box = np.asarray(rows, dtype=np.float64)
                else:
                    box = np.asarray([r[:2] for r in rows], dtype=np.float64)
                    if triclinic:
                        tilt = np.asarray([r[2] for r in rows], dtype=np.float64)
            else:
                # the header of the rows: "ITEM: ENTRIES c1 c2 ..." / "ITEM: ATOMS id ..."
                words = item.split()
                name = words[0].decode(errors="replace") if words else ""
                if timestep is None:
                    raise InputError(f"ITEM: {name} before ITEM: TIMESTEP", file=path, line=lineno)
                if count is None:
                    raise InputError(f"ITEM: {name} header without a preceding ITEM: NUMBER OF line",
                                     file=path, line=lineno, timestep=timestep)
                expected = {label.upper(), "ENTRIES", "ATOMS"}
                if name.upper() not in expected:
                    raise InputError(
                        f"unknown item ITEM: {name!r} (expected ITEM: {label}, the header of the rows)",
                        file=path, line=lineno, timestep=timestep)
                columns = [w.decode(errors="replace") for w in words[1:]]
                if not columns:
                    raise InputError(f"ITEM: {name} header names no columns", file=path, line=lineno,
                                     timestep=timestep)
                if len(set(columns)) != len(columns):
                    dup = sorted({c for c in columns if columns.count(c) > 1})
                    raise InputError(f"ITEM: {name} header repeats column(s) {', '.join(dup)}", file=path,
                                     line=lineno, timestep=timestep)
                data_line = s.line
                if self.parse:
                    data = self._read_rows(count, len(columns), timestep, label)
                else:
                    self._skip_rows(count, timestep, label)
                    data = None
                self.last_timestep = timestep
                if data is None:
                    return FrameInfo(path, state.get("offset", first_offset), state.get("line", first_line),
                                     timestep, count, columns, label)
                return Frame(path, timestep, columns, data, label=label, box=box, boundary=boundary, tilt=tilt,
                             time=time, units=units, line=state.get("line", first_line), data_line=data_line,
                             offset=state.get("offset", first_offset))
            line = self._item_line(state)
            if line is None:
                raise _Truncated("file ends before the rows of the frame")

    # rows --------------------------------------------------------------
    def _read_rows(self, count: int, n_cols: int, timestep: int, label: str) -> np.ndarray:
        """Parse the ``count`` rows of a frame: find the line ends, then parse the lines (in parallel)."""
        from granstat_lammps import _kernels

        s = self.stream
        if count == 0:
            return np.empty((0, n_cols), dtype=np.float64, order="F")
        # Nothing of the size of ``count`` is allocated before ``count`` rows were found: a header that
        # claims 10^12 entries is a truncated frame, not a MemoryError.
        found = 0
        block_start = s.pos
        scan = s.pos
        while True:
            more, scan = _kernels.find_line_ends_count(s.arr, scan, s.n, count - found)
            found += more
            if found == count:
                end = scan - 1  # the newline of the last row
                break
            if s.eof:
                if scan < s.n and s.tail_bytes(scan).strip():  # a last line without a newline
                    found += 1
                    if found == count:
                        end = s.n
                        break
                s.line += found
                raise _Truncated(f"the file ends after {found} of the {count} rows of {label}")
            old = block_start
            block_start = s.grow(block_start)
            scan -= old - block_start
        view = s.arr
        out = np.empty((count, n_cols), dtype=np.float64, order="F")  # columns contiguous: read by column after
        status = np.empty(count, dtype=np.int8)
        cols = np.empty(count, dtype=np.int64)
        exact = np.empty(count, dtype=np.int8)
        ends = np.empty(count, dtype=np.int64)
        if count >= PARALLEL_ROWS and _threads_allowed():
            chunks = max(1, min(count, (end - block_start) // CHUNK_BYTES + 1, 64))
            _kernels.parse_block_parallel(view, block_start, end, out, status, cols, exact, ends, chunks,
                                          _kernels.POW10)
        else:
            _kernels.parse_block_serial(view, block_start, end, out, status, cols, exact, ends, 1, _kernels.POW10)
        bad = np.flatnonzero(status)
        if bad.size:
            row = int(bad[0])
            start = block_start if row == 0 else int(ends[row - 1]) + 1
            self._row_error(int(status[row]), int(cols[row]), row, s.tail_bytes(start, int(ends[row])), s.line + row,
                            count, n_cols, timestep, label)
        last = int(ends[-1])
        s.pos = last + 1 if last < s.n else last
        s.line += count
        s.release()
        if not exact.all():  # a token off the fast path: re-parse with strtod (correctly rounded)
            values = np.fromstring(s.tail_bytes(block_start, s.pos), sep=" ")
            if values.size == count * n_cols:
                out[...] = values.reshape(count, n_cols)
        return out

    def _row_error(self, status, col, row, text, line_no, count, n_cols, timestep, label):
        shown = text.strip()[:80].decode(errors="replace")
        if status == 2:
            raise InputError(f"row has {col} fields, the header names {n_cols}: {shown!r}",
                             file=self.path, line=line_no, timestep=timestep)
        if status == 3:
            raise InputError(f"row has more than the {n_cols} fields the header names: {shown!r}",
                             file=self.path, line=line_no, timestep=timestep)
        if status == 4:
            words = text.split()
            bad = words[col].decode(errors="replace") if col < len(words) else "?"
            raise InputError(f"value {bad!r} is not a number (field {col + 1} of {n_cols})",
                             file=self.path, line=line_no, column=col + 1, timestep=timestep)
        if status == 5:
            raise InputError(
                f"NUMBER OF {label} says {count} rows but the frame has only {row} "
                f"(an ITEM: line comes after row {row})",
                file=self.path, line=line_no, timestep=timestep)
        raise AssertionError(f"unknown parser status {status}")

    def _skip_rows(self, count: int, timestep: int, label: str):
        from granstat_lammps._kernels import find_line_ends_count

        s = self.stream
        left = count
        while left:
            done, pos = find_line_ends_count(s.arr, s.pos, s.n, left)
            s.pos = pos
            s.line += done
            left -= done
            if left and not s.fill():
                if left == 1 and s.n and s.arr[s.n - 1] != 10:  # last line without a newline
                    s.line += 1
                    s.pos = s.n
                    return
                raise _Truncated(f"the file ends after {count - left} of the {count} rows of {label}")


# --------------------------------------------------------------------- public
def iter_frames(path: str, *, truncated: str = "raise") -> Iterator[Frame]:
    """Yield the frames of one dump file (or of a ``*`` series), one at a time."""
    files = expand_series(path)
    for name in files:
        yield from _FrameReader(name, truncated=truncated)


def index_frames(path: str, *, truncated: str = "raise") -> list[FrameInfo]:
    """The offset index of a dump file or series: one :class:`FrameInfo` per frame, numbers not parsed."""
    infos = []
    for name in expand_series(path):
        infos.extend(_FrameReader(name, truncated=truncated, parse=False))
    return infos


def read_frame_at(info: FrameInfo) -> Frame:
    """Read the frame an index entry points to."""
    reader = _FrameReader(info.file, offset=info.offset, line=info.line)
    try:
        frame = reader._next_frame()
    finally:
        reader.close()
    if frame is None or frame.timestep != info.timestep:
        raise InputError("the file changed since it was indexed", file=info.file, line=info.line,
                         timestep=info.timestep)
    return frame
