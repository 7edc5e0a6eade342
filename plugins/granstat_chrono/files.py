"""What the Chrono sources share: units, series of files, headers, the sphere files.

* **units**: both engines write the numbers in the user's units (DEM-Engine's
  demos use SI; Chrono::GPU's demos work in CGS: cm, g, s, forces in dyn).
  ``units="si"`` or ``"cgs"`` converts to SI.
* **series**: a path with ``*`` is one snapshot per file, in the order of
  the number in the names (``DEMdemo_contact_0007.csv``, ``contact000012.csv``).
* **sphere files**: DEM-Engine's ``WriteSphereFile`` (``X,Y,Z,r`` and
  optional further columns) and Chrono::GPU's ``WriteParticleFile``
  (``x,y,z`` and optional ``vx,vy,vz,absv,fixed,wx,wy,wz,fx,fy,fz``; no radius:
  Chrono::GPU's spheres share one radius, the ``radius`` option).  Row k is
  sphere k: DEM-Engine's geometry id, Chrono::GPU's sphere id.
"""

from __future__ import annotations

import os

import numpy as np

from granstat.errors import InputError
from granstat.sources.ids import integer_ids
from granstat.sources.reading import reading
from granstat.sources.series import expand_pattern as expand
from granstat.sources.series import step_of
from granstat.sources.tables import RowLines, read_table

__all__ = ["ID_OFFSET", "UNITS", "check_units", "expand", "step_of", "header_of", "read_spheres", "body_ids", "first_line_starts"]

#: granstat's particle ids are positive (ids <= 0 are walls): sphere k (0-based, as both engines count) is
#: particle k + 1.
ID_OFFSET = 1
#: unit system -> (metres per length unit, newtons per force unit)
UNITS = {"si": (1.0, 1.0), "cgs": (1e-2, 1e-5)}


def check_units(units, *, required: bool = False) -> str | None:
    """The ``units`` option, checked."""
    if units is None and required:
        raise InputError("Chrono::GPU files carry no units: pass units='cgs' (the demos' cm, g, s) or 'si'",
                         parameter="units")
    if units is not None and (not isinstance(units, str) or units not in UNITS):
        raise InputError(f"units must be one of {', '.join(UNITS)}, got {units!r}", parameter="units")
    return units


def header_of(path: str) -> list[str]:
    """The column names of the first line (split at commas, spaces around them dropped)."""
    with reading(path, line=1), open(path, encoding="utf-8") as handle:
        first = handle.readline()
    if not first.strip():
        raise InputError("the file is empty (no header line)", file=path, line=1)
    return [name.strip() for name in first.rstrip("\r\n").split(",")]


def read_spheres(path: str, *, length: float, radius: float | None = None) -> dict[str, np.ndarray]:
    """Sphere centres (m) and radii (m) of a DEM-Engine sphere CSV or a Chrono::GPU particle CSV.

    With a ``family`` column (DEM-Engine's ``SetOutputContent`` with the family), ``particle_type`` too.

    ``length``: metres per length unit of the file; ``radius``: the common
    radius (file units) where the file has none (Chrono::GPU).
    """
    names = header_of(path)
    lower = {name.lower(): name for name in names}
    missing = [axis for axis in "xyz" if axis not in lower]
    if missing:
        raise InputError(f"a sphere file needs X,Y,Z columns; its header is {','.join(names)}", file=path, line=1)
    radius_name = lower.get("r")
    if radius_name is None and radius is None:
        raise InputError("the sphere file has no radius column r: pass radius= (Chrono::GPU's one sphere radius, in "
                         "the file's units)", file=path, parameter="radius")
    family_name = lower.get("family")  # DEM-Engine's family number of each sphere, where written
    wanted = {lower[a] for a in "xyz"} | ({radius_name} if radius_name else set()) | (
        {family_name} if family_name else set())
    table = read_table(path, names, delimiter=",", skip_lines=1, text_columns=[n for n in names if n not in wanted])
    xyz = np.column_stack([table[lower[a]] for a in "xyz"]) * length
    r = table[radius_name] * length if radius_name else np.full(xyz.shape[0], float(radius) * length)
    if np.any(r <= 0):
        k = int(np.flatnonzero(r <= 0)[0])
        raise InputError(f"sphere {k} has radius {r[k] / length:g} (must be > 0)", file=path,
                         line=int(RowLines(path, r.size, skip_lines=1)[k]),
                         column=radius_name or "radius")
    out = {"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2], "radius": r,
           "particle_id": np.arange(xyz.shape[0], dtype=np.int64) + ID_OFFSET}
    if family_name:
        out["particle_type"] = body_ids(path, table[family_name], family_name)
    return out


def body_ids(path: str, values: np.ndarray, name: str) -> np.ndarray:
    """Non-negative ids of a column of a CSV with one header line."""
    return integer_ids(values, name, file=path, lines=RowLines(path, np.size(values), skip_lines=1), minimum=0)


def first_line_starts(path, prefix: str) -> bool:
    """Whether ``path`` is a ``.csv`` whose first line starts with ``prefix`` (cheap detection)."""
    if isinstance(path, (list, tuple)):
        return False
    text = os.fspath(path)
    if not text.lower().endswith(".csv"):
        return False
    try:
        with open(text, "rb") as handle:
            head = handle.read(len(prefix) + 3)
    except OSError:
        return False
    return head.lstrip(b"\xef\xbb\xbf").startswith(prefix.encode())
