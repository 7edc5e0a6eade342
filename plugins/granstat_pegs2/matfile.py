"""PeGS2's MATLAB files, read with :func:`scipy.io.loadmat`.

``<image>_contacts.mat`` (contactDetect) and ``<image>_solved.mat``
(diskSolve) hold a struct array ``particle``, one entry per disc, with the
fields ``id x y r rm ... z forces fitError betas alphas neighbours ... edge``:
``x, y, r`` in pixels, ``rm`` the radius in metres, ``z`` the number of
contacts, ``neighbours`` the partners (-1 the boundary), ``betas`` the
contact azimuths (rad), and, once diskSolve has run, ``forces`` (N) and
``alphas`` (the contact angles, 0 purely normal).  adjacencyMatrix makes
its list from the solved file as ``Fn = f cos(alpha)``, ``Ft = f sin(alpha)``;
so does :func:`read_mat_adjacency`.
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError
from granstat.sources.ids import integer_ids

__all__ = ["read_mat_particles", "read_mat_adjacency"]


def _load(path: str):
    import scipy.io

    try:
        data = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    except (ValueError, TypeError, OSError, NotImplementedError) as error:
        raise InputError(f"not a readable MATLAB file: {' '.join(str(error).split())[:200]}", file=path) from None
    particles = data.get("particle")
    if particles is None:
        raise InputError(f"no PeGS2 struct 'particle' in the file (it holds "
                         f"{', '.join(k for k in data if not k.startswith('__')) or 'nothing'})", file=path)
    return np.atleast_1d(particles)


def _field(path, particle, name, k):
    if not hasattr(particle, name):
        raise InputError(f"particle {k + 1} has no field {name!r} (fields: {', '.join(particle._fieldnames)})",
                         file=path, column=name)
    return getattr(particle, name)


def read_mat_particles(path: str) -> dict[str, np.ndarray]:
    """id, x, y, r (px), edge of each disc, and ``meters_per_pixel`` (from ``rm / r``)."""
    particles = _load(path)
    out = {name: [] for name in ("id", "x", "y", "r", "edge", "rm")}
    for k, p in enumerate(particles):
        for name in out:
            out[name].append(float(np.asarray(_field(path, p, name, k)).reshape(-1)[0]))
    arrays = {name: np.asarray(values) for name, values in out.items()}
    arrays["line"] = np.arange(1, arrays["id"].size + 1)  # a disc's entry in the struct array
    arrays["id"] = integer_ids(arrays["id"], "id", file=path, lines=arrays["line"], what="a particle id")
    arrays["edge"] = integer_ids(arrays["edge"], "edge", file=path, lines=arrays["line"], what="an edge flag")
    scale = arrays.pop("rm") / arrays["r"]
    if scale.size and not np.allclose(scale, scale[0], rtol=1e-9):
        raise InputError("rm / r differs between the discs: no single metres per pixel", file=path, column="rm")
    arrays["meters_per_pixel"] = float(scale[0]) if scale.size else float("nan")
    return arrays


def read_mat_adjacency(path: str, frame: int) -> dict[str, np.ndarray]:
    """The adjacency rows of a diskSolve ``_solved.mat`` (frame, id1, id2, Ft, Fn, line = the disc's entry)."""
    particles = _load(path)
    rows = {name: [] for name in ("id1", "id2", "Ft", "Fn", "line")}
    for k, p in enumerate(particles):
        forces = np.atleast_1d(np.asarray(_field(path, p, "forces", k), dtype=np.float64))
        alphas = np.atleast_1d(np.asarray(_field(path, p, "alphas", k), dtype=np.float64))
        neighbours = np.atleast_1d(np.asarray(_field(path, p, "neighbours", k)))
        z = float(np.asarray(_field(path, p, "z", k)).reshape(-1)[0])
        if z and forces.size == 0:
            raise InputError("the discs have no forces: this is contactDetect's output; read diskSolve's "
                             "<image>_solved.mat (or the adjacency list)", file=path, column="forces")
        if not (forces.size == alphas.size == neighbours.size):
            raise InputError(f"particle {k + 1}: {forces.size} forces, {alphas.size} alphas, {neighbours.size} "
                             f"neighbours", file=path, column="forces")
        pid = float(np.asarray(p.id).reshape(-1)[0])  # made ids below, where a bad one is named
        rows["id1"] += [pid] * forces.size
        rows["id2"] += [float(v) for v in neighbours]
        rows["Ft"] += list(forces * np.sin(alphas))
        rows["Fn"] += list(forces * np.cos(alphas))
        rows["line"] += [k + 1] * forces.size
    out = {name: np.asarray(values) for name, values in rows.items()}
    out["id1"] = integer_ids(out["id1"].astype(np.float64), "id", file=path, lines=out["line"], what="a particle id")
    out["id2"] = integer_ids(out["id2"].astype(np.float64), "neighbours", file=path, lines=out["line"],
                             what="a particle id")
    out["Ft"] = out["Ft"].astype(np.float64)
    out["Fn"] = out["Fn"].astype(np.float64)
    out["frame"] = np.full(out["id1"].size, frame, dtype=np.int64)
    return out
