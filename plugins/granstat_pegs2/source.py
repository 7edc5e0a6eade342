"""The ``pegs2`` source: contact forces of photoelastic disc packs solved with PeGS2.

Reads ``Adjacency_list.txt`` (every frame) or ``<image>_Adjacency.txt`` (one
frame; a ``*`` pattern for several), or a diskSolve ``<image>_solved.mat``,
with the discs' positions from ``particle_positions.txt`` (tracked ids, every
frame) or ``<image>_centers.txt`` (one frame; the ids are the row numbers,
which are the tracked ids of the first frame) or a ``.mat`` of the same
image.  See :mod:`granstat_pegs2.files` for the formats and
:mod:`granstat_pegs2.contacts` for the two fits of a pair (``pairs``).

The dataset is 2D (x, y in metres, y up); ``timestep`` is the PeGS2 frame.
PeGS2's data are CC BY-NC-SA 4.0: granstat ships none of them.
"""

from __future__ import annotations

import os

import numpy as np

from granstat.dataset import from_ragged
from granstat.errors import InputError
from granstat.sources import ForceSource
from granstat.sources.contacts import check_tensile
from granstat.sources.boxes import BOX_ATTRIBUTE, grain_roles
from granstat.sources.series import existing_files, file_token, series_dataset
from granstat_pegs2.contacts import PAIRS_CHOICES, frame_particles, frame_snapshot, frames_columns
from granstat_pegs2.files import (expand, find_positions, frame_spans, meters_per_pixel_beside, read_adjacency,
                                  read_centers, read_positions)
from granstat_pegs2.matfile import read_mat_adjacency

__all__ = ["PegsSource"]


class PegsSource(ForceSource):
    """PeGS2 photoelastic contact forces (see the module docstring).

    Options
    -------
    centers : str, optional
        ``particle_positions.txt`` or ``<image>_centers.txt`` (or a ``.mat``
        of the image); default found by PeGS2's layout beside the adjacency file.
    meters_per_pixel : float, optional
        The image scale; default contactDetect's ``metersperpixel`` from a
        ``*_params.txt`` beside the files (or ``rm / r`` of a ``.mat``).
    pairs : {"both", "mean"}
        Keep the two fits of a pair as two measurements (default), or one
        contact with their mean; ``fit_disagreement`` reports their difference.
    tensile : {"clip", "drop", "raise"}
        Negative fitted normal forces: set to 0 and counted, dropped, or an error.
    frame : int, optional
        The frame of a ``.mat`` file (default the number in its name).
    chunks : {None, "snapshot"}
        A lazy dataset, one dask chunk per frame.
    """

    name = "pegs2"
    description = "PeGS2 photoelastic contact forces (Adjacency_list.txt, *_Adjacency.txt, *_solved.mat)"
    url = "https://github.com/DanielsNonlinearLab/PeGS2"
    file_extensions = (".txt", ".mat")
    file_options = ("centers",)
    option_help = {"centers": "particle_positions.txt or <image>_centers.txt (default: found beside)",
                   "meters_per_pixel": "the image scale (default: metersperpixel of a *_params.txt beside)",
                   "pairs": "both fits of a pair as two measurements (both) or their mean (mean)"}

    def __init__(self, path=None, *, centers: str | None = None, meters_per_pixel: float | None = None,
                 pairs: str = "both", tensile: str = "clip", frame: int | None = None,
                 chunks: str | None = None) -> None:
        if pairs not in PAIRS_CHOICES:
            raise InputError(f"pairs must be 'both' or 'mean', got {pairs!r}", parameter="pairs")
        if meters_per_pixel is not None:
            try:
                scale = float(meters_per_pixel)
            except (TypeError, ValueError):
                raise InputError(f"meters_per_pixel must be a number, got {meters_per_pixel!r}",
                                 parameter="meters_per_pixel") from None
            if not np.isfinite(scale) or scale <= 0:
                raise InputError(f"meters_per_pixel must be a positive length, got {meters_per_pixel!r}",
                                 parameter="meters_per_pixel")
        if chunks not in (None, "snapshot"):
            raise InputError(f"chunks must be None or 'snapshot', got {chunks!r}", parameter="chunks")
        super().__init__(path, centers=centers, meters_per_pixel=meters_per_pixel, pairs=pairs,
                         tensile=check_tensile(tensile), frame=frame, chunks=chunks)
        self._files = expand(self.path)
        if centers is not None:
            existing_files(centers, "centers")

    @classmethod
    def guess_can_open(cls, path) -> bool:
        if isinstance(path, (list, tuple)):
            return False
        name = os.path.basename(os.fspath(path)).lower()
        return name.endswith(("_adjacency.txt", "_solved.mat")) or name == "adjacency_list.txt"

    # ------------------------------------------------------------------ what to read
    def _positions(self):
        """(frame -> positions, the file, metres per pixel, single frame?)."""
        given = self.options["centers"]
        path = os.fspath(given) if given is not None else find_positions(self._files[0])
        if path is None:
            raise InputError("no positions: pass centers= (particle_positions.txt or <image>_centers.txt); none was "
                             "found beside the adjacency file", file=self._files[0], parameter="centers")
        name = os.path.basename(path).lower()
        scale = self.options["meters_per_pixel"]
        if name.endswith(".mat") or name.endswith("_centers.txt") or not _is_positions(path):
            centers = read_centers(path)
            scale = scale if scale is not None else centers.pop("meters_per_pixel", None)
            by_frame, single = {None: centers}, True
        else:
            by_frame, single = read_positions(path), False
        if not any(positions["id"].size for positions in by_frame.values()):
            raise InputError("the positions file holds no centres", file=path, parameter="centers")
        if scale is None or not np.isfinite(scale):
            found = meters_per_pixel_beside(path) or meters_per_pixel_beside(self._files[0])
            if found is None:
                raise InputError("the metres per pixel are unknown: pass meters_per_pixel= (contactDetect's "
                                 "metersperpixel); no *_params.txt beside the files gives metersperpixel",
                                 file=path, parameter="meters_per_pixel")
            scale = found[0]
        return by_frame, path, float(scale), single

    def _frames(self, offsets: bool = True):
        """[(file, frame, span or None)] of every frame, in order, the rows of the eager read, and the tables
        read (path -> rows; the frames of a file are its rows' blocks, in order).  ``offsets=False`` (the eager
        read): the spans have no byte offsets, only their first line."""
        frames, cache, tables = [], {}, {}
        for path in self._files:
            if path.lower().endswith(".mat"):
                frame = self.options["frame"]
                if frame is None:
                    digits = "".join(c if c.isdigit() else " " for c in os.path.basename(path)).split()
                    frame = int(digits[-1]) if digits else 1
                frames.append((path, int(frame), None))
                continue
            table = read_adjacency(path)
            tables[path] = table
            for frame, span, (a, b) in frame_spans(path, table, offsets=offsets):
                frames.append((path, frame, span))
                cache[(path, frame)] = {k: v[a:b] for k, v in table.items()}
        seen = set()
        for path, frame, span in frames:
            if frame in seen:
                raise InputError(f"frame {frame} is in two files", file=path, line=span[2] if span else None)
            seen.add(frame)
        return frames, cache, tables

    def _read(self):
        by_frame, where, scale, single = self._positions()
        lazy = self.options["chunks"] == "snapshot"
        frames, cache, tables = self._frames(offsets=lazy)
        if not frames:
            raise InputError("no adjacency rows in the file", file=self._files[0])
        if single and len(frames) > 1:
            path, frame, span = frames[1]
            raise InputError(f"frame {frame} has no centres: {os.path.basename(where)} holds one frame; pass "
                             f"particle_positions.txt (every frame) as centers=", file=path,
                             line=span[2] if span else None, parameter="centers")
        for path, frame, span in frames:
            if not single and frame not in by_frame:
                raise InputError(f"frame {frame} has no centres in {where}", file=path, line=span[2] if span else None,
                                 column="frame")
        particles = {frame: frame_particles(by_frame[None if single else frame], scale, where)
                     for _, frame, _ in frames}

        def read_one(item):
            path, frame, span = item
            rows = cache.get((path, frame)) if not lazy else None
            if rows is None:
                rows = read_mat_adjacency(path, frame) if span is None else read_adjacency(path, span)
            return frame_snapshot(rows, particles[frame], pairs=self.options["pairs"], tensile=self.options["tensile"],
                                  file=path, frame=frame, where=where)

        attrs = {"spatial_axes": "x y", "pegs2_pairs": self.options["pairs"], "pegs2_meters_per_pixel": scale, "pegs2_positions": where,
                 "pegs2_note": "2D; y up (image y reversed); the (i, j) and (j, i) rows are independent fits",
                 BOX_ATTRIBUTE: "none: PeGS2's files carry no box (the image's frame is not one)"}
        order = [f for _, f, _ in frames]
        if not lazy and len(tables) == len(self._files):  # every frame from text: all frames at once
            rows = next(iter(tables.values())) if len(tables) == 1 else {
                name: np.concatenate([t[name] for t in tables.values()]) for name in ("id1", "id2", "Ft", "Fn")}
            sizes = [cache[(path, frame)]["frame"].size for path, frame, _ in frames]  # the blocks of the tables
            bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
            if int(bounds[-1]) == sum(table["frame"].size for table in tables.values()):
                done = frames_columns(rows, bounds, [particles[f] for f in order], pairs=self.options["pairs"],
                                      tensile=self.options["tensile"])
                if done is not None:  # else a frame is refused: frame by frame below names its first bad row
                    columns, counts = done
                    return from_ragged(columns, counts, scalars={"timestep": np.asarray(order, dtype=np.int64)},
                                       particles=_stack(particles, order), source=self.name,
                                       source_options=self.options, attrs=attrs, check=False)
        return series_dataset(frames, read_one, source=self.name, source_options=self.options,
                              particles=_stack(particles, order), attrs=attrs, lazy=lazy,
                              token=file_token(list(self._files) + [where]))


def _is_positions(path: str) -> bool:
    """Whether a text file has particle_positions' six columns (else the four of a centers file)."""
    with open(path, encoding="utf-8", errors="replace") as handle:
        first = handle.readline()
    return len(first.split(",")) == 6


def _stack(particles: dict, order: list) -> dict:
    """The discs of every frame: ids of all, radius of their first appearance, x, y per (snapshot, particle)."""
    ids = np.unique(np.concatenate([particles[f]["particle_id"] for f in order]))
    radius = np.full(ids.size, np.nan)
    x = np.full((len(order), ids.size), np.nan)
    y = np.full((len(order), ids.size), np.nan)
    for k, frame in enumerate(order):
        p = particles[frame]
        rows = np.searchsorted(ids, p["particle_id"])
        unset = np.isnan(radius[rows])
        radius[rows[unset]] = p["radius"][unset]
        x[k, rows], y[k, rows] = p["x"], p["y"]
    roles = grain_roles(ids.size)
    if len(order) == 1:
        return {"particle_id": ids, "radius": radius, "x": x[0], "y": y[0], "z": np.zeros(ids.size), **roles}
    return {"particle_id": ids, "radius": radius, "x": x, "y": y, "z": np.zeros_like(x), **roles}
