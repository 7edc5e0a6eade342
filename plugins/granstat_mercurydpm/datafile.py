"""The ``.data`` file of MercuryDPM: its frames (one per output time) found, and one frame's particles parsed.

Each frame is a header line and one line per particle, in the order of the
ParticleHandler's index, which is what the ``.fstat``'s ``i`` and ``j`` refer to
(``DPMBase::writeDataFile``)::

    N t xmin ymin zmin xmax ymax zmax              (3D; 2D: N t xmin ymin xmax ymax)
    x y z vx vy vz r alpha beta gamma omx omy omz info     (3D, 14 fields)
    x y vx vy r angleZ -omegaZ info                        (2D, 8 fields)

``info`` is the species index by default.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granstat.errors import InputError
from granstat.sources import _row_kernels as K
from granstat.sources.rows import PARALLEL_BYTES, block_rows, chunks_of, line_of, open_bytes, threads_allowed

__all__ = ["DataFrameInfo", "index_data", "data_rows", "particle_columns"]


@dataclass(frozen=True)
class DataFrameInfo:
    """Where one frame of a ``.data`` file is: time, particles, dimension, box, the bytes of its rows."""

    file: str
    time: float
    particles: int
    dimension: int
    box: tuple[float, ...]  # xmin ymin zmin xmax ymax zmax (z 0 0 in 2D)
    start: int
    end: int
    line: int


def particle_columns(dimension: int) -> dict[str, int]:
    """Where position, radius and species are in a particle row of a ``dimension``-D file."""
    if dimension == 2:
        return {"x": 0, "y": 1, "radius": 4, "species": 7, "width": 8}
    return {"x": 0, "y": 1, "z": 2, "radius": 6, "species": 13, "width": 14}


def index_data(path: str, buf: np.ndarray | None = None) -> list[DataFrameInfo]:
    """The frames of a ``.data`` file in order (headers parsed, particle rows skipped, not parsed)."""
    buf = open_bytes(path) if buf is None else buf
    frames = []
    pos, line, size = 0, 1, buf.size
    while pos < size:
        while pos < size and buf[pos] <= 32:  # blank lines between frames
            if buf[pos] == 10:
                line += 1
            pos += 1
        if pos >= size:
            break
        eol = pos
        while eol < size and buf[eol] != 10:
            eol += 1
        words = bytes(buf[pos:eol]).decode("ascii", "replace").split()
        if len(words) not in (6, 8):
            raise InputError(f"a .data frame starts with 'N t xmin ymin (zmin) xmax ymax (zmax)', 6 (2D) or 8 "
                             f"(3D) fields; this line has {len(words)}", file=path, line=line)
        try:
            count = int(words[0])
            values = [float(w) for w in words[1:]]
        except ValueError:
            raise InputError(f"a .data frame header is numbers: {' '.join(words)!r}", file=path,
                             line=line) from None
        if count < 0:
            raise InputError(f"a negative number of particles ({count})", file=path, line=line, column=1)
        dimension = 2 if len(words) == 6 else 3
        box = (values[1], values[2], 0.0, values[3], values[4], 0.0) if dimension == 2 else tuple(values[1:7])
        start = min(eol + 1, size)
        end, done = K.skip_lines(buf, start, size, count)
        if done < count:
            raise InputError(f"the file ends after {done} of the {count} particle rows of the frame at "
                             f"t = {values[0]:g} (a file cut short?)", file=path,
                             line=line_of(buf, pos, line, size))
        frames.append(DataFrameInfo(path, values[0], count, dimension, box, start, int(end), line + 1))
        line = line_of(buf, pos, line, int(end))
        pos = int(end)
    if not frames:
        raise InputError("the file has no frames", file=path)
    return frames


def data_rows(frame: DataFrameInfo, buf: np.ndarray | None = None) -> np.ndarray:
    """The particle rows of one frame, ``(particles, 8 or 14)``."""
    buf = open_bytes(frame.file) if buf is None else buf
    width = particle_columns(frame.dimension)["width"]
    if frame.end - frame.start >= PARALLEL_BYTES and threads_allowed():  # numba's threads; an error: named below
        values, rows, status, *_ = K.parse_block_parallel(buf, frame.start, frame.end, width,
                                                          chunks_of(frame.end - frame.start))
        if status == K.OK and rows == frame.particles:
            return values
    return block_rows(buf, frame.start, frame.end, frame.particles, width, file=frame.file, first_line=frame.line,
                      what=f"{frame.dimension}D .data")
