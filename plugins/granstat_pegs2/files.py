"""PeGS2's text files: adjacency lists, centres, tracked positions, parameter files, and where they lie.

PeGS2 (particleDetect -> particleTrack -> contactDetect -> diskSolve ->
adjacencyMatrix) writes, under its ``topDir``:

* ``Adjacency_list.txt`` (all frames) and ``adjacency/<image>_Adjacency.txt``
  (one frame): CSV without header, ``frame, id1, id2, Ft, Fn`` (N; ``id2 = -1``
  a boundary), written by MATLAB ``writematrix``;
* ``particles/<image>_centers.txt``: ``x, y, r, edge`` in pixels, image y
  down, no ids (detection order); ``edge`` 0 inside, -1 left, 1 right, 2 the
  image's bottom rows (the pack's bottom), -2 its top rows;
* ``particle_positions.txt`` (particleTrack): ``frame, id, x, y, r, edge``,
  the tracked ids the adjacency lists use;
* ``<module>_params.txt``: ``key<TAB>value`` lines; contactDetect's holds
  ``metersperpixel``.
"""

from __future__ import annotations

import glob
import os
import re

import numpy as np

from granstat.errors import InputError
from granstat.sources.ids import integer_ids
from granstat.sources.reading import reading
from granstat.sources.series import expand_pattern as expand
from granstat.sources.tables import read_table
from granstat_pegs2.matfile import read_mat_particles

__all__ = ["ADJACENCY_COLUMNS", "POSITION_COLUMNS", "CENTER_COLUMNS", "read_adjacency", "frame_spans",
           "read_positions", "read_centers", "meters_per_pixel_beside", "find_positions", "expand"]

ADJACENCY_COLUMNS = ("frame", "id1", "id2", "Ft", "Fn")
POSITION_COLUMNS = ("frame", "id", "x", "y", "r", "edge")
CENTER_COLUMNS = ("x", "y", "r", "edge")
_STEM = re.compile(r"^(?P<stem>.+?)_Adjacency\.txt$", re.IGNORECASE)


def read_adjacency(path: str, span: tuple[int, int, int] | None = None) -> dict[str, np.ndarray]:
    """The rows of an adjacency list (or of one frame of it): frame, id1, id2 (int), Ft, Fn (N), line."""
    table = read_table(path, ADJACENCY_COLUMNS, delimiter=",", span=span, line_numbers=True)
    for name in ("frame", "id1", "id2"):
        table[name] = integer_ids(table[name], name, file=path, lines=table["line"], what="an integer")
    bad = (table["id1"] <= 0) | ((table["id2"] <= 0) & (table["id2"] != -1))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError("particle ids are positive, -1 the boundary (as id2)", file=path, line=int(table["line"][k]),
                         column="id1" if table["id1"][k] <= 0 else "id2")
    return table


def frame_spans(path: str, table: dict[str, np.ndarray], *,
                offsets: bool = True) -> list[tuple[int, tuple[int, int, int], tuple[int, int]]]:
    """(frame, (first byte, end byte, first line), (first row, end row)) of each frame of an adjacency list.

    The frames must come in blocks (the master list is written frame by frame).
    ``offsets=False``: the bytes are not looked up (the file is not read
    again; the eager reader has every row already): ``(None, None, first line)``.
    """
    frames = table["frame"]
    if frames.size == 0:
        return []
    if offsets:
        with open(path, "rb") as handle:
            data = np.frombuffer(handle.read(), dtype=np.uint8)
        starts = np.concatenate([[0], np.flatnonzero(data == 10) + 1])
    lines = table["line"]
    change = np.flatnonzero(np.diff(frames)) + 1
    bounds = np.concatenate([[0], change, [frames.size]])
    seen = set()
    spans = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        frame = int(frames[a])
        if frame in seen:
            raise InputError(f"frame {frame} appears in two places: the frames of an adjacency list come in blocks",
                             file=path, line=int(lines[a]), column="frame")
        seen.add(frame)
        first_line, last_line = int(lines[a]), int(lines[b - 1])
        if not offsets:
            spans.append((frame, (None, None, first_line), (int(a), int(b))))
            continue
        end = int(starts[last_line]) if last_line < starts.size else data.size
        spans.append((frame, (int(starts[first_line - 1]), end, first_line), (int(a), int(b))))
    return spans


def read_positions(path: str) -> dict[int, dict[str, np.ndarray]]:
    """particleTrack's ``particle_positions.txt``: frame -> {id, x, y, r (px), edge, line}."""
    table = read_table(path, POSITION_COLUMNS, delimiter=",", line_numbers=True)
    lines = table["line"]
    frames = integer_ids(table["frame"], "frame", file=path, lines=lines, what="an integer")
    ids = integer_ids(table["id"], "id", file=path, lines=lines, what="an integer")
    edge = integer_ids(table["edge"], "edge", file=path, lines=lines, what="an integer")
    order = np.argsort(frames, kind="stable")
    unique, first = np.unique(frames[order], return_index=True)
    bounds = np.concatenate([first, [frames.size]])
    out = {}
    for k, frame in enumerate(unique):
        rows = order[bounds[k]:bounds[k + 1]]
        out[int(frame)] = {"id": ids[rows], "x": table["x"][rows], "y": table["y"][rows], "r": table["r"][rows],
                           "edge": edge[rows], "line": lines[rows]}
    return out


def read_centers(path: str) -> dict[str, np.ndarray]:
    """particleDetect's ``<image>_centers.txt`` (x, y, r in px, edge); ids are the row numbers 1, 2, ..."""
    if path.lower().endswith(".mat"):
        return read_mat_particles(path)
    table = read_table(path, CENTER_COLUMNS, delimiter=",", line_numbers=True)
    lines = table["line"]
    return {"id": np.arange(1, table["x"].size + 1, dtype=np.int64), "x": table["x"], "y": table["y"],
            "r": table["r"], "edge": integer_ids(table["edge"], "edge", file=path, lines=lines, what="an integer"),
            "line": lines}


def _params(path: str) -> dict[str, list[str]]:
    out = {}
    with reading(path) as where, open(path, encoding="utf-8") as handle:
        for where.line, line in enumerate(handle, start=1):
            fields = [f for f in line.rstrip("\r\n").split("\t") if f != ""]
            if fields:
                out[fields[0]] = fields[1:]
    return out


def meters_per_pixel_beside(path: str) -> tuple[float, str] | None:
    """(metres per pixel, the params file) from a ``*_params.txt`` beside ``path`` or in PeGS2's folders."""
    folder = os.path.dirname(os.path.abspath(path))
    candidates = []
    for where in (folder, os.path.dirname(folder), os.path.join(os.path.dirname(folder), "contacts")):
        candidates += sorted(glob.glob(os.path.join(where, "*_params.txt")))
    for params in candidates:
        values = _params(params).get("metersperpixel")
        if values:
            try:
                value = float(values[0])
            except ValueError:
                raise InputError(f"metersperpixel {values[0]!r} is not a number", file=params) from None
            if not np.isfinite(value) or value <= 0:
                raise InputError(f"metersperpixel {value!r} must be a positive length", file=params)
            return value, params
    return None


def find_positions(path: str) -> str | None:
    """The positions of an adjacency file by PeGS2's layout: ``<image>_centers.txt`` for
    ``<image>_Adjacency.txt`` (beside it or in ``../particles``), else ``particle_positions.txt``."""
    folder, name = os.path.split(os.path.abspath(path))
    parent = os.path.dirname(folder)
    match = _STEM.match(name)
    if match:
        for where in (folder, os.path.join(parent, "particles")):
            candidate = os.path.join(where, f"{match.group('stem')}_centers.txt")
            if os.path.isfile(candidate):
                return candidate
    for where in (folder, parent):
        candidate = os.path.join(where, "particle_positions.txt")
        if os.path.isfile(candidate):
            return candidate
    return None
