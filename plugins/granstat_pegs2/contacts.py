"""One frame of PeGS2 contact forces as a snapshot of the canonical (2D) dataset.

Each adjacency row ``frame, id1, id2, Ft, Fn`` is diskSolve's fit of the
fringe pattern of disc ``id1`` at its contact with ``id2`` (-1: the
boundary): ``Fn = f cos(alpha)``, ``Ft = f sin(alpha)``, in newtons.  A
contact between two discs is usually fitted twice, once on each disc: the
rows (i, j) and (j, i) are two **independent measurements**, not an
equal-and-opposite pair.  ``pairs`` says what the dataset holds:

* ``"both"`` (default): every row is a contact (``particle_i`` the fitted
  disc), the two fits of a pair as two entries; ``fit_disagreement`` (N) is
  this fit's ``Fn`` minus the other fit's (NaN for a wall or a pair fitted
  once).  P(f) then weighs every measurement; the network statistics count
  a pair fitted twice twice (use ``"mean"`` for them);
* ``"mean"``: one contact per pair, the mean of its fits (``Fn`` and
  ``|Ft|``), ``fit_disagreement`` = ``|Fn_ij - Fn_ji|`` and ``fit_count``
  (1 or 2) per contact.

A negative fitted ``Fn`` (PeGS2 keeps fits with ``fmin < |f| < fmax``) goes
through the ``tensile`` policy first, fit by fit.  Positions come from the
centres in pixels, image y pointing down: ``x = x_px s``, ``y = -y_px s``
with ``s`` the metres per pixel, so y points up.  A boundary row becomes the
wall of the disc's ``edge`` flag: -1 left, 1 right, 2 bottom (the image's
bottom rows), -2 top, 0 "other"; its branch vector is the radius towards that
wall (NaN for "other").
"""

from __future__ import annotations

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.errors import InputError
from granstat.sources._pair_kernels import has_repeated_pair_in_frames
from granstat.sources.contacts import apply_tensile, refuse_repeated_pair
from granstat_pegs2._kernels import doubled_wall_rows, frame_partners, frame_rows, pair_partners

__all__ = ["PAIRS_CHOICES", "EDGE_WALLS", "frame_snapshot", "frame_particles", "frames_columns"]

PAIRS_CHOICES = ("both", "mean")
#: PeGS2 edge flag -> (wall id, outward direction (x, y) with y up)
EDGE_WALLS = {-1: (WALL_IDS["left"], (-1.0, 0.0)), 1: (WALL_IDS["right"], (1.0, 0.0)),
              2: (WALL_IDS["bottom"], (0.0, -1.0)), -2: (WALL_IDS["top"], (0.0, 1.0)),
              0: (WALL_IDS["other"], (np.nan, np.nan))}
_EDGE_IDS = np.array([EDGE_WALLS[e][0] for e in (-2, -1, 0, 1, 2)], dtype=np.int64)
_EDGE_OUTWARD = np.array([EDGE_WALLS[e][1] for e in (-2, -1, 0, 1, 2)], dtype=np.float64)
_DISAGREEMENT = {"units": "N", "long_name": "normal force of this fit minus that of the other disc's fit of the pair"}
_DISAGREEMENT_MEAN = {"units": "N", "long_name": "absolute difference of the two fits' normal forces of the pair"}
_FIT_COUNT = {"units": "1", "long_name": "number of PeGS2 fits averaged into the contact (1 or 2)"}


def frame_particles(positions: dict, scale: float, file: str) -> dict:
    """Ids, x, y (m, y up) and radius (m) of one frame's discs, sorted by id; ``file`` the positions' file."""
    order = np.argsort(positions["id"], kind="stable")
    ids = positions["id"][order]
    if np.any(np.diff(ids) == 0):
        k = int(np.flatnonzero(np.diff(ids) == 0)[0])
        raise InputError(f"particle {int(ids[k])} has two centres", file=file,
                         line=int(positions["line"][order][k + 1]), column="id")
    return {"particle_id": ids, "x": positions["x"][order] * scale, "y": -positions["y"][order] * scale,
            "radius": positions["r"][order] * scale, "edge": positions["edge"][order]}


def _rows_of(ids: np.ndarray, wanted: np.ndarray, *, file, lines, column, frame, where) -> np.ndarray:
    """The rows of particles ``wanted`` among the sorted ``ids``; one not among them is an InputError."""
    if ids.size and int(ids[-1]) - int(ids[0]) == ids.size - 1:  # ids in a row (PeGS2 numbers discs 1..n)
        rows = wanted - ids[0]
        bad = (rows < 0) | (rows >= ids.size)
        rows = np.where(bad, 0, rows)
    else:
        rows = np.searchsorted(ids, wanted)
        rows = np.minimum(rows, ids.size - 1)
        bad = ids[rows] != wanted
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"particle {int(wanted[k])} of frame {frame} has no centre in {where}", file=file,
                         line=int(lines[k]), column=column)
    return rows


def frame_snapshot(rows: dict, particles: dict, *, pairs: str, tensile: str, file: str, frame: int,
                   where: str) -> dict:
    """The snapshot of one frame's adjacency ``rows`` with the frame's ``particles`` (see the module docstring)."""
    refuse_repeated_pair(rows["id1"], rows["id2"], file=file, lines=rows["line"], what="fit",
                         ordered=True)  # (j, i) is the other fit
    earlier, later = doubled_wall_rows(rows["id1"], rows["id2"], rows["Ft"], rows["Fn"],
                                       np.array([0, rows["id1"].size], dtype=np.int64))
    if later >= 0:
        raise InputError(f"the boundary fit of particle {int(rows['id1'][later])} is written twice (also at line "
                         f"{int(rows['line'][earlier])}: the same Ft and Fn)", file=file, line=int(rows["line"][later]))
    keep, fn, _ = apply_tensile(rows["Fn"], tensile, file=file, lines=rows["line"])
    id1, id2 = rows["id1"][keep], rows["id2"][keep]
    ft = np.abs(rows["Ft"][keep])
    lines = rows["line"][keep]
    ids = particles["particle_id"]
    r1 = _rows_of(ids, id1, file=file, lines=lines, column="id1", frame=frame, where=where)
    wall = id2 == -1
    r2 = np.zeros_like(r1)
    r2[~wall] = _rows_of(ids, id2[~wall], file=file, lines=lines[~wall], column="id2", frame=frame, where=where)
    xy = np.column_stack([particles["x"], particles["y"]])
    edge = particles["edge"][r1]
    known = (edge >= -2) & (edge <= 2) & (edge == np.round(edge))  # EDGE_WALLS' flags: -2 .. 2
    unknown = wall & ~known
    if unknown.any():
        k = int(np.flatnonzero(unknown)[0])
        raise InputError(f"particle {int(id1[k])} has edge flag {int(edge[k])} (PeGS2 writes -2, -1, 0, 1, 2)",
                         file=file, line=int(lines[k]), column="id2")
    index = np.where(known, edge + 2, 2).astype(np.int64)  # edge -2..2 -> 0..4; an unknown flag (a pair row) as 0
    wall_id = _EDGE_IDS[index]
    outward = _EDGE_OUTWARD[index]
    branch = xy[r2] - xy[r1]
    branch[wall] = particles["radius"][r1][wall, None] * outward[wall]
    # the other fit of each pair: row of (id2, id1)
    partner = pair_partners(id1, id2)
    columns, _ = _pair_columns(fn, ft, id1, id2, wall, wall_id, branch[:, 0], branch[:, 1], partner, pairs)
    columns["timestep"] = frame
    return columns


def _pair_columns(fn, ft, id1, id2, wall, wall_id, branch_x, branch_y, partner,
                  pairs: str) -> tuple[dict, np.ndarray | None]:
    """The contact columns of adjacency rows whose other fit is row ``partner`` (-1: none), and the rows kept.

    ``pairs="both"``: every row, with the difference of its two fits
    (``fit_disagreement``), and None for the rows kept (all).  ``"mean"``:
    each pair once, at its first row (particle_i the lower id, the branch
    vector turned with it), the mean of its two fits, their absolute
    difference and their count; returns that first-row mask too.
    """
    if pairs == "both":
        disagreement = np.where(partner >= 0, fn - fn[np.maximum(partner, 0)], np.nan)
        return {"normal_force": fn, "tangential_force": ft, "particle_i": id1,
                "particle_j": np.where(wall, wall_id, id2), "branch_x": branch_x, "branch_y": branch_y,
                "branch_z": np.zeros(id1.size), "fit_disagreement": (disagreement, _DISAGREEMENT)}, None
    first = (partner < 0) | (np.arange(id1.size) < partner)  # each pair once: its first row (a pair is in one frame)
    other = np.maximum(partner, 0)
    two = partner >= 0
    mean_fn = np.where(two, (fn + fn[other]) / 2, fn)
    mean_ft = np.where(two, (ft + ft[other]) / 2, ft)
    gap = np.where(two, np.abs(fn - fn[other]), np.nan)
    low = np.where(wall, id1, np.minimum(id1, id2))
    swap = ~wall & (id1 > id2)
    return {"normal_force": mean_fn[first], "tangential_force": mean_ft[first], "particle_i": low[first],
            "particle_j": np.where(wall, wall_id, np.maximum(id1, id2))[first],
            "branch_x": np.where(swap, -branch_x, branch_x)[first],
            "branch_y": np.where(swap, -branch_y, branch_y)[first], "branch_z": np.zeros(int(first.sum())),
            "fit_disagreement": (gap[first], _DISAGREEMENT_MEAN),
            "fit_count": (np.where(two, 2, 1)[first].astype(np.float64), _FIT_COUNT)}, first


def frames_columns(rows: dict, bounds: np.ndarray, particles: list[dict], *, pairs: str,
                   tensile: str) -> tuple[dict, np.ndarray] | None:
    """The contact columns and counts of every frame at once: :func:`frame_snapshot` of each, concatenated.

    ``rows``: the adjacency rows of all frames, frame after frame (frame
    ``t`` the rows ``bounds[t]:bounds[t + 1]``); ``particles``: each frame's
    :func:`frame_particles`.  The same values, each computed by the same
    operations row by row, in one pass over the whole table (no per-frame
    arrays, no copies to stack).  None where a frame is refused (a tensile
    force under ``"raise"``, an id without a centre, an unknown edge flag):
    the caller then reads frame by frame, which names the first bad row.
    """
    bounds = np.asarray(bounds, dtype=np.int64)
    if has_repeated_pair_in_frames(rows["id1"], rows["id2"], bounds, True) \
            or doubled_wall_rows(rows["id1"], rows["id2"], rows["Ft"], rows["Fn"], bounds)[1] >= 0:
        return None  # a fit written twice in one frame: frame_snapshot names it
    negative = rows["Fn"] < 0
    if tensile == "raise" and negative.any():
        return None
    fn, id1, id2, ft = rows["Fn"], rows["id1"], rows["id2"], np.abs(rows["Ft"])
    if negative.any():
        if tensile == "drop":
            keep = ~negative
            kept = np.concatenate([[0], np.cumsum(keep)])
            bounds = kept[bounds]
            fn, id1, id2, ft = fn[keep], id1[keep], id2[keep], ft[keep]
        else:  # clip
            fn = np.where(negative, 0.0, fn)
    bounds = np.asarray(bounds, dtype=np.int64)
    sizes = [p["particle_id"].size for p in particles]
    particle_bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    ids = np.concatenate([p["particle_id"] for p in particles])
    r1, bad = frame_rows(id1, bounds, ids, particle_bounds, False)
    if bad >= 0:
        return None
    r2, bad = frame_rows(id2, bounds, ids, particle_bounds, True)
    if bad >= 0:
        return None
    wall = id2 == -1
    x = np.concatenate([p["x"] for p in particles])
    y = np.concatenate([p["y"] for p in particles])
    edge = np.concatenate([p["edge"] for p in particles]).take(r1)
    known = (edge >= -2) & (edge <= 2) & (edge == np.round(edge))
    if (wall & ~known).any():
        return None
    index = np.where(known, edge + 2, 2).astype(np.int64)
    wall_id = _EDGE_IDS[index]
    branch_x = x.take(r2) - x.take(r1)
    branch_y = y.take(r2) - y.take(r1)
    if wall.any():
        outward = _EDGE_OUTWARD[index[wall]]
        radius = np.concatenate([p["radius"] for p in particles]).take(r1[wall])
        branch_x[wall] = radius * outward[:, 0]
        branch_y[wall] = radius * outward[:, 1]
    partner = frame_partners(id1, id2, bounds)
    columns, first = _pair_columns(fn, ft, id1, id2, wall, wall_id, branch_x, branch_y, partner, pairs)
    if first is None:
        return columns, np.diff(bounds)
    return columns, np.diff(np.concatenate([[0], np.cumsum(first)])[bounds])
