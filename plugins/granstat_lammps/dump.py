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

Files are read as a byte stream through a buffer
(:class:`granstat_lammps.stream.ByteStream`: gzip ``.gz`` and Zstandard
``.zst`` are decompressed on the fly, chosen by suffix) and the rows of each
frame are parsed by compiled kernels (:mod:`granstat_lammps.rows`) into one
array: memory is bounded by one frame, not by the file.  This module is the
state machine over the ``ITEM:`` lines.  :func:`index_frames` builds the offset index (byte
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
from collections.abc import Iterator
from typing import Any

import numpy as np

from granstat.errors import InputError
from granstat_lammps import rows as _rows
from granstat_lammps._warnings import warn_user
from granstat_lammps.stream import ByteStream, TruncatedInput, expand_series, open_binary

__all__ = [
    "Frame",
    "FrameInfo",
    "open_binary",
    "iter_frames",
    "iter_frames_between",
    "index_frames",
    "read_frame_at",
    "expand_series",
    "TRUNCATED_CHOICES",
]


TRUNCATED_CHOICES = ("raise", "drop")


@dataclasses.dataclass
class Frame:
    """One snapshot of a dump file.

    ``data`` is the ``(count, len(columns))`` float64 array of the rows;
    ``box`` is a ``(3, 2)`` array of lo/hi bounds (``tilt`` the xy, xz, yz
    tilt factors of a triclinic box, else None); ``boundary`` the flags
    (e.g. ``["ff", "ff", "pp"]``); ``label`` the word after ``NUMBER OF``;
    ``line`` the 1-based line of its ``ITEM: TIMESTEP`` and ``data_line``
    that of its first row; ``finite`` True when the parser saw only finite
    numbers (False: not known, the readers check); ``offset`` the byte offset
    of its first line in the file and ``end`` that just past its rows.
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
    finite: bool = False
    end: int = 0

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


# --------------------------------------------------------------------- parsing
#: The largest timestep or count of a dump: LAMMPS writes them as 64-bit integers (``bigint``).
_LARGEST = 2**63 - 1


def _as_int(text: bytes, what: str, path: str, line: int, timestep=None) -> int:
    """A header's whole number (a timestep, a count): ``int``, or a float that is whole; within 64 bits."""
    word = text.strip()
    try:
        value = int(word)
    except ValueError:
        try:
            number = float(word)
        except ValueError:
            raise InputError(f"{what} must be a whole number, got {word.decode(errors='replace')!r}",
                             file=path, line=line, timestep=timestep) from None
        if not np.isfinite(number) or number != round(number):
            raise InputError(f"{what} must be a whole number, got {word.decode(errors='replace')!r}",
                             file=path, line=line, timestep=timestep)
        value = int(number)
    if abs(value) > _LARGEST:
        raise InputError(f"{what} {word.decode(errors='replace')[:40]} does not fit in 64 bits (LAMMPS writes it "
                         f"as a 64-bit integer)", file=path, line=line, timestep=timestep)
    return value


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


@dataclasses.dataclass
class _Template:
    """The nine header lines of a frame read the long way (``ITEM: TIMESTEP``, its value, ``ITEM: NUMBER OF``,
    its value, ``ITEM: BOX BOUNDS`` and its three lines, the rows' header) and what they said."""

    number: bytes
    box_item: bytes
    box_lines: list[bytes]
    header: bytes
    label: str
    columns: list[str]
    boundary: list[str] | None
    box: np.ndarray

    @classmethod
    def of(cls, text: bytes, label, columns, boundary, box) -> "_Template | None":
        lines = text.split(b"\n")
        if len(lines) != 10 or lines[9] or lines[0] != b"ITEM: TIMESTEP" \
                or not lines[2].startswith(b"ITEM: NUMBER OF") or not lines[4].startswith(b"ITEM: BOX BOUNDS") \
                or not lines[8].startswith(b"ITEM:"):
            return None
        box = box.copy()
        box.flags.writeable = False  # shared by the frames whose bounds are these lines
        return cls(lines[2], lines[4], lines[5:8], lines[8], label, list(columns),
                   None if boundary is None else list(boundary), box)


class _FrameReader:
    """The item-driven state machine over one file."""

    def __init__(self, path: str, *, truncated: str = "raise", offset: int = 0, line: int = 1,
                 parse: bool = True, mapped: bool = True, stop: int | None = None, threads: bool = True):
        if truncated not in TRUNCATED_CHOICES:
            raise InputError(f"truncated must be one of {TRUNCATED_CHOICES}, got {truncated!r}",
                             parameter="truncated")
        self.path = path
        self.truncated = truncated
        self.stream = ByteStream(path, offset=offset, line=line, mapped=mapped, stop=stop)
        self.parse = parse
        self.threads = threads
        self.frames_read = 0
        self.last_timestep = None
        #: (header item, label) -> its column names, checked: a file's frames mostly repeat one header
        self.headers: dict[tuple[bytes, str], list[str]] = {}
        #: the header lines of the last frame read the long way, where it was the usual nine (see _repeat_frame)
        self.template: _Template | None = None

    def close(self):
        self.stream.close()

    def _header_columns(self, item: bytes, label: str, timestep, count, lineno: int) -> list[str]:
        """The column names of the rows' header ``ITEM: ENTRIES c1 c2 ...``, checked (an InputError else)."""
        path = self.path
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
        return columns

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
            warn_user(f"{self.path}: {where} (timestep {timestep}) is truncated ({reason}); "
                      f"dropped it, kept the {self.frames_read} complete frame(s) before it")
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
        except TruncatedInput as reason:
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

    def _repeat_frame(self, state) -> Frame | None:
        """The next frame, where its item lines are the last long-read frame's (the usual nine); else None, the
        stream where it was (the long way then reads the frame, and names any problem).

        Only the values are read anew (the timestep, the row count, and the
        bounds where their lines differ); the rows are parsed as the long way
        parses them, so their errors are its errors.
        """
        s = self.stream
        t = self.template
        mm, pos, line, n = s.mm, s.pos, s.line, s.n
        stop = pos
        for _ in range(9):  # the nine lines: found by the mapping, cut in one slice
            stop = mm.find(b"\n", stop, n) + 1
            if not stop:
                return None
        lines = mm[pos:stop].split(b"\n")
        if lines[0] != b"ITEM: TIMESTEP" or lines[2] != t.number or lines[4] != t.box_item or lines[8] != t.header:
            return None
        s.pos, s.line = stop, line + 9
        path = self.path
        try:
            timestep = _as_int(lines[1], "TIMESTEP", path, line + 1)
            count = _as_int(lines[3], f"NUMBER OF {t.label}", path, line + 3, timestep)
            if count < 0:
                raise InputError("negative count")
            if lines[5:8] == t.box_lines:
                box = t.box
            else:
                box = np.asarray([_floats(text, (2, 3), "a BOX BOUNDS line", path, line + 5 + k, timestep)[:2]
                                  for k, text in enumerate(lines[5:8])], dtype=np.float64)
        except InputError:
            s.pos, s.line = pos, line
            return None
        offset = s.base + pos
        state["line"] = line
        state["timestep"] = timestep
        state["offset"] = offset
        columns = list(t.columns)
        data, finite = _rows.read_rows(s, count, len(columns), timestep, t.label, threads=self.threads)
        self.last_timestep = timestep
        return Frame(path, timestep, columns, data, label=t.label, box=box,
                     boundary=None if t.boundary is None else list(t.boundary), tilt=None, time=None, units=None,
                     line=line, data_line=line + 9, offset=offset, finite=finite, end=s.offset)

    def _read_frame(self, state):
        s = self.stream
        if self.template is not None:
            frame = self._repeat_frame(state)
            if frame is not None:
                return frame
        path = self.path
        first_offset = s.offset
        first_line = s.line
        first_pos = s.pos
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
                    raise TruncatedInput("file ends after ITEM: UNITS")
                units = value.strip().decode(errors="replace")
                state.setdefault("line", lineno)
            elif upper == b"TIME":
                if timestep is not None:
                    raise InputError("ITEM: TIME inside a frame (after its TIMESTEP)", file=path, line=lineno,
                                     timestep=timestep)
                value = s.readline()
                if value is None:
                    raise TruncatedInput("file ends after ITEM: TIME")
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
                    raise TruncatedInput("file ends after ITEM: TIMESTEP")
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
                    raise TruncatedInput(f"file ends after ITEM: NUMBER OF {label}")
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
                        raise TruncatedInput("file ends inside BOX BOUNDS")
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
                if timestep is None or count is None or (item, label) not in self.headers:
                    self.headers[item, label] = self._header_columns(item, label, timestep, count, lineno)
                columns = list(self.headers[item, label])  # every frame its own list (the header, checked once)
                data_line = s.line
                data_pos = s.pos
                if self.parse:
                    data, finite = _rows.read_rows(s, count, len(columns), timestep, label, threads=self.threads)
                else:
                    _rows.skip_rows(s, count, label)
                    data, finite = None, False
                self.last_timestep = timestep
                if data is None:
                    return FrameInfo(path, state.get("offset", first_offset), state.get("line", first_line),
                                     timestep, count, columns, label)
                frame = Frame(path, timestep, columns, data, label=label, box=box, boundary=boundary, tilt=tilt,
                              time=time, units=units, line=state.get("line", first_line), data_line=data_line,
                              offset=state.get("offset", first_offset), finite=finite, end=s.offset)
                if s.mm is not None and data_line - first_line == 9 and units is None and time is None \
                        and tilt is None and box is not None and box.shape == (3, 2):
                    self.template = _Template.of(bytes(s.mm[first_pos:data_pos]), label, columns, boundary, box)
                return frame
            line = self._item_line(state)
            if line is None:
                raise TruncatedInput("file ends before the rows of the frame")


# --------------------------------------------------------------------- public
def iter_frames(path: str, *, truncated: str = "raise") -> Iterator[Frame]:
    """Yield the frames of one dump file (or of a ``*`` series), one at a time."""
    files = expand_series(path)
    for name in files:
        yield from _FrameReader(name, truncated=truncated)


def iter_frames_between(path: str, start: int, stop: int, *, truncated: str = "raise") -> Iterator[Frame]:
    """Yield the frames of the bytes ``[start, stop)`` of one plain (uncompressed) dump file.

    ``start`` must be where a frame begins and ``stop`` where one begins or
    the file ends (:func:`granstat_lammps.parallel.frame_ranges`): the bytes
    are read as if they were the whole file, so line numbers count from the
    range's first line and a problem is reported as in a file of these bytes
    alone (the parallel reader reads the file again serially to name it).
    The rows are parsed by the serial kernel (no numba threads: the caller
    is one of the reader threads of :mod:`granstat_lammps.parallel`).
    """
    yield from _FrameReader(path, truncated=truncated, offset=start, stop=stop, threads=False)


def index_frames(path: str, *, truncated: str = "raise") -> list[FrameInfo]:
    """The offset index of a dump file or series: one :class:`FrameInfo` per frame, numbers not parsed."""
    infos = []
    for name in expand_series(path):
        infos.extend(_FrameReader(name, truncated=truncated, parse=False))
    return infos


def read_frame_at(info: FrameInfo) -> Frame:
    """Read the frame an index entry points to.

    The file is read, not memory-mapped: a lazy chunk is read long after the
    file was indexed, and a file rewritten meanwhile (truncated while a
    sibling chunk reads it) must give an :class:`~granstat.InputError`, not
    a crash.
    """
    reader = _FrameReader(info.file, offset=info.offset, line=info.line, mapped=False)
    try:
        frame = reader._next_frame()
    finally:
        reader.close()
    if frame is None or frame.timestep != info.timestep:
        raise InputError("the file changed since it was indexed", file=info.file, line=info.line,
                         timestep=info.timestep)
    return frame
