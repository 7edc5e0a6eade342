"""The contacts of every frame straight into whole-file columns: the in-memory read without per-frame snapshots.

:func:`granstat_lammps.contacts.contact_snapshot` makes a dictionary of
arrays per frame and :func:`granstat.dataset.from_snapshots` joins them: on a
file of many small frames (300 x 1 788 contacts) that Python and NumPy work
per frame costs a third of the read.  Here one numba pass per frame
(:func:`granstat_lammps._column_kernels.frame_contacts`, without the GIL) does what
``contact_snapshot`` does to the rows (ids, forces, zero, tensile and repeated
rows, the vectors in SI units) and writes the kept contacts into columns of
the whole file; the dataset is then made of those columns at once
(:func:`granstat.dataset.from_ragged`).

Only for the column layouts whose snapshot depends on nothing but each row
(:func:`column_plan`): ids, a signed normal force, a tangential magnitude,
the total force as a column or as normal + tangential vectors, branch
vectors, overlap, contact point; no atom file.  Anything else is the
per-snapshot reader's.  A frame the kernel declines (a bad id, an atom in
contact with itself, a NaN or infinity anywhere in the frame, a tensile force
with ``tensile="raise"``, ids so large that the per-snapshot pair key would
wrap) is read by ``contact_snapshot`` itself, which raises the error it always
raised or gives the snapshot, appended to the columns
(:meth:`ContactColumns.add_snapshot`).  A frame the columns cannot hold (another
header, a time or a box where the first frame had none: :class:`Fallback`)
turns the frames read so far into their snapshots
(:meth:`ContactColumns.snapshots`) and the reading goes on per snapshot
(:func:`granstat_lammps.reader.read_frames`); no frame is read twice.  The
dataset is the per-snapshot reader's, value for value, and so are the errors
and warnings (``tests/plugins/lammps/test_lammps_columnar.py``).
"""

from __future__ import annotations

import ctypes
import dataclasses
import os
import threading

import numpy as np
import xarray as xr

from granstat.dataset import from_ragged
from granstat_lammps import _column_kernels as _k
from granstat_lammps.contacts import ReadState, box_volume_of, frame_box
from granstat_lammps.dump import Frame

__all__ = ["Fallback", "ColumnPlan", "column_plan", "ContactColumns", "SharedColumns"]

_TENSILE_MODES = {"clip": 0, "drop": 1, "raise": 2}
_XYZ = ("x", "y", "z")


class Fallback(Exception):
    """A frame the columns cannot hold (another header, a time or a box in some frames only): the reading goes on
    per snapshot."""


@dataclasses.dataclass(frozen=True)
class ColumnPlan:
    """Where a header's inputs are and which contact variables a frame of it makes (:func:`column_plan`)."""

    cols: np.ndarray
    slots: np.ndarray
    #: contact variables in the snapshot's order, each with its row of the float columns (-1: the ids' rows)
    names: tuple[tuple[str, int], ...]
    n_float: int


def _vector(mapping: dict[str, int], prefix: str = "", suffix: str = ""):
    names = [prefix + c + suffix for c in _XYZ]
    if not all(n in mapping for n in names):
        return None
    return [mapping[n] for n in names]


def column_plan(mapping: dict[str, int]) -> ColumnPlan | None:
    """The plan of a frame header's column map, or None where ``contact_snapshot``'s answer is not row by row.

    Mirrors ``contact_snapshot`` without an atom file: covered are frames with
    ids and a signed normal force (``force``), where the total force is a
    column triple (``force_x/y/z``) or the sum of the normal and tangential
    vectors, or is not made; not covered: the atom types (``ptype1 ptype2``),
    positions instead of branch vectors, a normal force from vectors, a
    tangential magnitude made from a vector, and the layouts where a frame's
    total force depends on whether all its tangential forces are zero.
    """
    if "particle_i" not in mapping or "particle_j" not in mapping or "normal_force" not in mapping:
        return None
    if "type_i" in mapping and "type_j" in mapping:
        return None
    branch = _vector(mapping, "branch_")
    if branch is None and _vector(mapping, suffix="_i") is not None and _vector(mapping, suffix="_j") is not None:
        return None
    fn_vec = _vector(mapping, "normal_force_")
    f_total = _vector(mapping, "force_")
    ft_vec = _vector(mapping, "tangential_force_")
    ft_mag = mapping.get("tangential_force")
    if fn_vec is None and ft_vec is not None and branch is not None:
        return None  # the normal vector from the branch vector
    if ft_mag is None and ft_vec is not None:
        return None  # |F_t| from a vector
    if f_total is None:
        if fn_vec is None and branch is not None and ft_mag is not None:
            return None  # the total force where a frame's tangential forces are all zero
        if fn_vec is not None and ft_vec is None and ft_mag is not None:
            return None  # likewise
    cols = np.full(17, -1, dtype=np.int64)
    cols[_k.COL_I] = mapping["particle_i"]
    cols[_k.COL_J] = mapping["particle_j"]
    cols[_k.COL_NORMAL] = mapping["normal_force"]
    slots = np.full(6, -1, dtype=np.int64)
    names: list[tuple[str, int]] = [("normal_force", 0), ("particle_i", -1), ("particle_j", -1)]
    rows = 1
    slots[_k.SLOT_NORMAL] = 0
    if ft_mag is not None:
        cols[_k.COL_TANGENTIAL] = ft_mag
        slots[_k.SLOT_TANGENTIAL] = rows
        names.append(("tangential_force", rows))
        rows += 1
    if "overlap" in mapping:
        cols[_k.COL_OVERLAP] = mapping["overlap"]
        slots[_k.SLOT_OVERLAP] = rows
        names.append(("overlap", rows))
        rows += 1
    force = f_total if f_total is not None else fn_vec if (fn_vec is not None and ft_vec is not None) else None
    if force is not None:
        cols[_k.COL_FORCE_A:_k.COL_FORCE_A + 3] = force
        if f_total is None:
            cols[_k.COL_FORCE_B:_k.COL_FORCE_B + 3] = ft_vec
        slots[_k.SLOT_FORCE] = rows
        names.extend((f"force_{c}", rows + axis) for axis, c in enumerate(_XYZ))
        rows += 3
    point = _vector(mapping, "contact_")
    if point is not None:
        cols[_k.COL_CONTACT:_k.COL_CONTACT + 3] = point
        slots[_k.SLOT_CONTACT] = rows
        names.extend((f"contact_{c}", rows + axis) for axis, c in enumerate(_XYZ))
        rows += 3
    if branch is not None:
        cols[_k.COL_BRANCH:_k.COL_BRANCH + 3] = branch
        slots[_k.SLOT_BRANCH] = rows
        names.extend((f"branch_{c}", rows + axis) for axis, c in enumerate(_XYZ))
        rows += 3
    return ColumnPlan(cols, slots, tuple(names), rows)


def _stack(arrays: list[np.ndarray]) -> np.ndarray:
    """``np.stack(arrays)``, each distinct array stacked once (the frames of one box share its arrays)."""
    first: dict[int, int] = {}
    index = [first.setdefault(id(a), len(first)) for a in arrays]
    if len(first) == len(arrays):
        return np.stack(arrays)
    distinct = [None] * len(first)
    for a in arrays:
        distinct[first[id(a)]] = a
    return np.stack(distinct)[np.asarray(index, dtype=np.intp)]


def _force_attrs(c: str) -> dict:
    return {"units": "N", "long_name": f"contact force on particle_i, {c} component"}


class SharedColumns:
    """Whole-file columns that several readers (the threads of :mod:`granstat_lammps.parallel`) write into.

    Reader ``k`` of byte range ``k`` (``range_bytes[k]`` bytes of text) is
    given the same arrays as the others and a start of its own: the rows
    guessed for the ranges before it (rows per byte of its first frame, times
    their bytes, with 2 % to spare).  It writes its contacts from there
    (:class:`ContactColumns` with ``shared=``) and takes arrays of its own
    only where its contacts outgrow the room before the next reader's start.
    The merge then moves each reader's block down to the end of the one
    before, in place (:meth:`ContactColumns.extend`): no columns of the
    second range written twice into fresh memory, and no pages touched that
    the dataset does not keep.
    """

    def __init__(self, range_bytes: list[int]):
        self.range_bytes = [max(0, int(b)) for b in range_bytes]
        self.fout: np.ndarray | None = None
        self.iout: np.ndarray | None = None
        self.starts: list[int] = []
        self.n_float = -1
        self._claimed: set[int] = set()
        self._lock = threading.Lock()

    def claim(self, slot: int, n_float: int, rows_per_byte: float, rows: int):
        """``(fout, iout, start, limit)`` for reader ``slot`` (its contacts go to ``start`` .. ``limit``), or None
        (arrays of its own: another layout than the first claim's, or a slot claimed twice)."""
        with self._lock:
            if slot in self._claimed or not 0 <= slot < len(self.range_bytes):
                return None
            if self.fout is None:
                starts = [0]
                for size in self.range_bytes:  # each range's guess, plus one frame of room
                    starts.append(starts[-1] + int(rows_per_byte * size * 1.02) + rows)
                try:
                    fout = np.empty((n_float, starts[-1]))
                    iout = np.empty((2, starts[-1]), dtype=np.int64)
                except MemoryError:
                    return None
                self.fout, self.iout, self.starts, self.n_float = fout, iout, starts, n_float
            elif n_float != self.n_float:
                return None
            self._claimed.add(slot)
            return self.fout, self.iout, self.starts[slot], self.starts[slot + 1]


def _move(array: np.ndarray, dst: int, src: int, count: int) -> None:
    """``array[:, dst:dst + count] = array[:, src:src + count]`` in place, row by row (``memmove``: the two may
    overlap; no temporary copy)."""
    if count <= 0 or dst == src:
        return
    assert array.flags.c_contiguous
    item = array.itemsize
    address = array.ctypes.data
    for row in range(array.shape[0]):
        origin = address + row * array.strides[0]
        ctypes.memmove(origin + dst * item, origin + src * item, count * item)


class ContactColumns:
    """The contacts of the frames of one header layout, in whole-file columns (see the module docstring).

    Parameters
    ----------
    plan : ColumnPlan
        The layout's plan (:func:`column_plan`).
    total_bytes : int
        The bytes of text to be read (for the guess of the columns' length).
    tensile : {"clip", "drop", "raise"}
        As for the source.
    start : int
        The offset in the first file where the reading starts.
    mapping : dict, optional
        The header's column map the plan is of (kept to compare readers' columns).
    shared : (SharedColumns, int), optional
        Whole-file columns shared with other readers and this reader's slot in them: its contacts are
        written there, from the slot's start, while they fit.
    """

    def __init__(self, plan: ColumnPlan, total_bytes: int, tensile: str, start: int = 0, *,
                 mapping: dict | None = None, shared: tuple[SharedColumns, int] | None = None):
        self.plan = plan
        #: the column map of the frames' header
        self.mapping = mapping
        self.total_bytes = max(1, int(total_bytes))
        self.tensile = tensile
        self._mode = _TENSILE_MODES[tensile]
        self.n = 0
        #: the position of the first contact in ``fout`` / ``iout`` (nonzero in shared columns)
        self.base = 0
        self.capacity = 0  # contacts that fit from ``base``
        self._shared = shared
        self.fout = np.empty((plan.n_float, 0))
        self.iout = np.empty((2, 0), dtype=np.int64)
        self.counts: list[int] = []
        self.timesteps: list[int] = []
        self.times: list[float] = []
        self.volumes: list[float] = []
        self.volume_attrs: list[dict] = []
        self.lower: list[np.ndarray] = []
        self.upper: list[np.ndarray] = []
        self.periodic: list[np.ndarray] = []
        self.kind: tuple[bool, bool] | None = None  # (has a time, has a box), the first frame's
        self.rows_read = 0
        self.bytes_before = 0  # the bytes of the files before the current one
        self._file: str | None = None
        self._start = start  # the file offset the reading starts at (a byte range of the parallel reader)
        self._stats = np.zeros(6, dtype=np.int64)
        self._table = np.empty((2, 2), dtype=np.int64)
        self._boxes: dict = {}

    # ------------------------------------------------------------------ room
    def _reserve(self, frame: Frame, rows: int) -> None:
        """Room for ``rows`` more contacts: a guess of the whole reading's from the bytes read so far."""
        need = self.n + rows
        if need <= self.capacity:
            return
        if frame.file != self._file:
            if self._file is not None:
                self.bytes_before += max(0, os.path.getsize(self._file) - self._start)
                self._start = 0
            self._file = frame.file
        done = self.bytes_before + max(frame.end, frame.offset) - self._start  # the bytes up to this frame's end
        if self._shared is not None:
            shared, slot = self._shared
            self._shared = None  # claimed once: outgrown, the contacts move to arrays of their own
            if done > 0 and not self.n:
                got = shared.claim(slot, self.plan.n_float, (self.rows_read + rows) / done, rows)
                if got is not None:
                    self.fout, self.iout, self.base, limit = got
                    self.capacity = limit - self.base
                    if need <= self.capacity:
                        return
        if done > 0:  # rows per byte so far, times the bytes of the reading (pages never written cost nothing)
            guess = int((self.rows_read + rows) * self.total_bytes / done * 1.02)
        else:
            guess = 4 * rows
        capacity = max(need, guess, int(self.capacity * 1.5))
        try:
            fout = np.empty((self.plan.n_float, capacity))
            iout = np.empty((2, capacity), dtype=np.int64)
        except MemoryError:  # a guess far too large (a small first frame of a huge file): grow as we go
            capacity = max(need, int(self.capacity * 1.5), 2 * need)
            fout = np.empty((self.plan.n_float, capacity))
            iout = np.empty((2, capacity), dtype=np.int64)
        if self.n:
            b = self.base
            fout[:, :self.n] = self.fout[:, b:b + self.n]
            iout[:, :self.n] = self.iout[:, b:b + self.n]
        self.fout, self.iout, self.capacity, self.base = fout, iout, capacity, 0

    def _scratch(self, rows: int) -> None:
        if self._table.shape[1] < 2 * rows or self._table.shape[1] > 4 * rows + 4:
            self._table = np.empty((2, 1 << max(1, (2 * rows - 1).bit_length())), dtype=np.int64)

    # ------------------------------------------------------------------ frames
    def _scalars(self, frame: Frame, units, z_nonzero: bool, rows: int) -> None:
        """The frame's timestep, time and box (as ``contact_snapshot`` makes them), appended."""
        length, _force, _mass, time_unit = units
        kind = (frame.time is not None, frame.box is not None)
        if self.kind is None:
            self.kind = kind
        elif kind != self.kind:
            raise Fallback("frames with and without a time or a box")
        self.timesteps.append(frame.timestep)
        if frame.time is not None:
            self.times.append(frame.time * time_unit)
        if frame.box is not None:
            two_d = self.plan.slots[_k.SLOT_BRANCH] >= 0 and rows > 0 and not z_nonzero
            key = (frame.box.tobytes(), None if frame.boundary is None else tuple(frame.boundary),
                   None if frame.tilt is None else frame.tilt.tobytes(), length, two_d)
            made = self._boxes.get(key)
            if made is None:  # frame_box raises where contact_snapshot does (a tilted box, ...)
                made = self._boxes[key] = (frame_box(frame, length), box_volume_of(frame, two_d, length))
            box, (volume, attrs) = made
            self.volumes.append(volume)
            self.volume_attrs.append(attrs)
            self.lower.append(box["box_lower"])
            self.upper.append(box["box_upper"])
            self.periodic.append(box["box_periodic"])

    def add_frame(self, frame: Frame, units, state: ReadState) -> bool:
        """Append the frame's kept contacts and scalars; False where the kernel declines it (see the module)."""
        data = frame.data
        rows = data.shape[0]
        if not frame.finite:  # a NaN or an infinity somewhere: contact_snapshot says what it is
            return False
        stats = self._stats
        if rows:
            self._reserve(frame, rows)
            self._scratch(rows)
            _k.frame_contacts(data, self.plan.cols, self.plan.slots, float(units[0]), float(units[1]), self._mode,
                              self.fout, self.iout, self.base + self.n, self._table, stats)
            status, kept, zeros, tensile, dups, z_nonzero = stats.tolist()
            if status:
                return False
        else:
            kept = zeros = tensile = dups = z_nonzero = 0
        self._scalars(frame, units, bool(z_nonzero), rows)
        state.zero += zeros
        state.tensile += tensile
        state.duplicates += dups
        self.rows_read += rows
        self.n += kept
        self.counts.append(kept)
        return True

    def add_snapshot(self, snap: dict, frame: Frame) -> None:
        """Append a frame ``contact_snapshot`` read (one the kernel declined)."""
        names = self.plan.names
        want = {name for name, _ in names} | {"timestep"}
        if frame.time is not None:
            want.add("time")
        if frame.box is not None:
            want |= {"box_volume", "box_lower", "box_upper", "box_periodic"}
        if set(snap) != want:
            raise Fallback("a snapshot of other variables")
        kind = (frame.time is not None, frame.box is not None)
        if self.kind is None:
            self.kind = kind
        elif kind != self.kind:
            raise Fallback("frames with and without a time or a box")
        rows = int(np.asarray(snap["normal_force"]).size)
        self._reserve(frame, rows)
        at = self.base + self.n
        for name, row in names:
            value = snap[name]
            values = value[0] if isinstance(value, tuple) else value
            if row < 0:
                self.iout[0 if name == "particle_i" else 1, at:at + rows] = values
            else:
                self.fout[row, at:at + rows] = values
        self.timesteps.append(snap["timestep"])
        if "time" in snap:
            self.times.append(snap["time"])
        if "box_volume" in snap:
            volume, attrs = snap["box_volume"]
            self.volumes.append(volume)
            self.volume_attrs.append(attrs)
            self.lower.append(snap["box_lower"])
            self.upper.append(snap["box_upper"])
            self.periodic.append(snap["box_periodic"])
        self.rows_read += frame.data.shape[0]
        self.n += rows
        self.counts.append(rows)

    def snapshots(self) -> list[dict]:
        """The frames as ``contact_snapshot`` gives them (same keys, order and values): the per-snapshot reading
        takes over from here."""
        names = dict(self.plan.names)
        out = []
        start = self.base
        for k, count in enumerate(self.counts):
            stop = start + count

            def values(name):
                row = names[name]
                if row < 0:
                    return self.iout[0 if name == "particle_i" else 1, start:stop].copy()
                return self.fout[row, start:stop].copy()

            snap = {"normal_force": values("normal_force"), "particle_i": values("particle_i"),
                    "particle_j": values("particle_j"), "timestep": self.timesteps[k]}
            if "tangential_force" in names:
                snap["tangential_force"] = values("tangential_force")
            if self.kind[0]:
                snap["time"] = self.times[k]
            if "overlap" in names:
                snap["overlap"] = values("overlap")
            for key in ("force", "contact", "branch"):
                for c in _XYZ:
                    name = f"{key}_{c}"
                    if name in names:
                        snap[name] = (values(name), _force_attrs(c)) if key == "force" else values(name)
            if self.kind[1]:
                snap["box_volume"] = (self.volumes[k], self.volume_attrs[k])
                snap["box_lower"] = self.lower[k]
                snap["box_upper"] = self.upper[k]
                snap["box_periodic"] = self.periodic[k]
            out.append(snap)
            start = stop
        return out

    # ------------------------------------------------------------------ the dataset
    def columns(self) -> tuple[dict, dict]:
        """``(contact columns, snapshot columns)`` for :func:`granstat.dataset.from_ragged`."""
        b, n = self.base, self.base + self.n
        fout, iout = self.fout, self.iout  # views: the pages past ``n`` were never written, never resident
        contacts: dict = {}
        for name, row in self.plan.names:
            if row < 0:
                contacts[name] = iout[0 if name == "particle_i" else 1, b:n]
            elif name.startswith("force_"):
                contacts[name] = (fout[row, b:n], _force_attrs(name[-1]))
            else:
                contacts[name] = fout[row, b:n]
        snapshots: dict = {"timestep": np.asarray(self.timesteps)}
        if self.kind is not None and self.kind[0]:
            snapshots["time"] = np.asarray(self.times, dtype=np.float64)
        if self.kind is not None and self.kind[1]:
            snapshots["box_volume"] = (np.asarray(self.volumes, dtype=np.float64), self.volume_attrs[-1])
            snapshots["box_lower"] = _stack(self.lower)
            snapshots["box_upper"] = _stack(self.upper)
            snapshots["box_periodic"] = _stack(self.periodic)
        return contacts, snapshots

    def dataset(self, particles, *, source: str, source_options: dict, attrs: dict) -> xr.Dataset:
        """The canonical dataset of the columns (not validated: the source's ``read`` validates it)."""
        contacts, snapshots = self.columns()
        return from_ragged(contacts, np.asarray(self.counts, dtype=np.int64), scalars=snapshots,
                           particles=particles, source=source, source_options=source_options, attrs=attrs,
                           check=False)

    def extend(self, other: "ContactColumns") -> None:
        """Append the frames of another reader of the same plan (the next byte range of the file)."""
        if other.kind is not None and self.kind is not None and other.kind != self.kind:
            raise Fallback("frames with and without a time or a box")
        need = self.n + other.n
        at = self.base + self.n
        if other.fout is self.fout and other.iout is self.iout and other.base >= at and other.fout.size:
            # the same shared columns, the other's block after this one's: moved down in place
            _move(self.fout, at, other.base, other.n)
            _move(self.iout, at, other.base, other.n)
            self.capacity = self.fout.shape[1] - self.base
        else:
            if need > self.capacity:
                fout = np.empty((self.plan.n_float, need))
                iout = np.empty((2, need), dtype=np.int64)
                fout[:, :self.n] = self.fout[:, self.base:at]
                iout[:, :self.n] = self.iout[:, self.base:at]
                self.fout, self.iout, self.capacity, self.base = fout, iout, need, 0
                at = self.n
            self.fout[:, at:at + other.n] = other.fout[:, other.base:other.base + other.n]
            self.iout[:, at:at + other.n] = other.iout[:, other.base:other.base + other.n]
        self.n = need
        self.kind = self.kind if self.kind is not None else other.kind
        self.counts += other.counts
        self.timesteps += other.timesteps
        self.times += other.times
        self.volumes += other.volumes
        self.volume_attrs += other.volume_attrs
        self.lower += other.lower
        self.upper += other.upper
        self.periodic += other.periodic
        self.rows_read += other.rows_read
