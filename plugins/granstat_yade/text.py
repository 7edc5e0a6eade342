"""YADE's text files: the ``O.interactions`` table, the bodies table and ``export.textExt`` sphere files.

* **interactions** (what YADE users write from ``O.interactions``, one real
  interaction a line, the layout of ``tools/make_yade_pack.py``): ``#``
  comment lines, the last of which names the columns
  ``id1 id2 fn_x fn_y fn_z fs_x fs_y fs_z cp_x cp_y cp_z n_x n_y n_z
  penetrationDepth``.  ``fn``/``fs`` (``i.phys.normalForce`` /
  ``shearForce``) are the force **on id2**, ``n`` (``i.geom.normal``) the
  unit vector from id1 to id2, ``cp`` the contact point, all SI.  Without a
  header naming the columns, those 15 are assumed.
* **bodies**: ``id shape x y z radius mass vx vy vz Fx Fy Fz`` (``shape``
  the class name, ``Sphere`` or ``Wall``/``Facet``/``Box``...; walls have
  radius 0), the positions of every body, walls included (a wall's
  ``state.pos`` is its reference point).
* **textExt** (``export.textExt(filename, format=...)``): first line
  ``#format x_y_z_r`` (or ``x_y_z_r_matId``, ``id_x_y_z_r_matId``,
  ``x_y_z_r_attrs``...), comment lines, then tab-separated rows.  A format
  without ``id`` lists the spheres in body order but says nothing of their
  ids (see ``first_id`` of the ``yade`` source).
"""

from __future__ import annotations

import re

import numpy as np

from granstat.errors import InputError
from granstat.sources.contacts import refuse_repeated_pair
from granstat.sources.ids import integer_ids
from granstat.sources.reading import reading
from granstat.sources.tables import RowLines, read_table

__all__ = ["INTERACTION_COLUMNS", "BODY_COLUMNS", "read_interactions", "interactions_table", "interaction_columns",
           "refuse_repeated_interactions", "read_bodies", "read_textext", "sniff_text"]

INTERACTION_COLUMNS = ("id1", "id2", "fn_x", "fn_y", "fn_z", "fs_x", "fs_y", "fs_z", "cp_x", "cp_y", "cp_z",
                       "n_x", "n_y", "n_z", "penetrationDepth")
BODY_COLUMNS = ("id", "shape", "x", "y", "z", "radius", "mass", "vx", "vy", "vz", "Fx", "Fy", "Fz")
_REQUIRED_INTERACTIONS = ("id1", "id2", "fn_x", "fn_y", "fn_z")
_REQUIRED_BODIES = ("id", "x", "y", "z", "radius")
_TEXTEXT_WORDS = {"id", "x", "y", "z", "r", "matId", "attrs"}


def _header(path: str, limit: int = 50) -> tuple[list[str], int]:
    """The ``#`` lines at the top (without the ``#``) and how many there are."""
    lines = []
    with reading(path) as where, open(path, encoding="utf-8") as handle:
        for where.line, raw in enumerate(handle, start=1):
            if not raw.startswith("#") or where.line > limit:
                break
            lines.append(raw[1:].strip())
    return lines, len(lines)


def _named_columns(header: list[str], first: str) -> list[str] | None:
    """The column names of the last header line starting with ``first`` (words, ``(...)`` notes dropped)."""
    for text in reversed(header):
        while True:  # notes in brackets, nested ones too, are not column names
            plain = re.sub(r"\([^()]*\)", "", text)
            if plain == text:
                break
            text = plain
        words = text.split()
        if words and words[0] == first:
            return words
    return None


def sniff_text(path: str) -> str | None:
    """``"interactions"``, ``"bodies"`` or ``"textExt"`` for a YADE text file, from its header; else None."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(1024).decode("utf-8", errors="replace")
    except OSError:
        return None
    lines = [line[1:].strip() for line in head.splitlines() if line.startswith("#")]
    if head.startswith("#format "):
        return "textExt"
    for line in lines:
        words = line.split()
        if words[:3] == ["id1", "id2", "fn_x"]:
            return "interactions"
        if words[:2] == ["id", "shape"]:
            return "bodies"
    return None


def read_interactions(path: str) -> dict[str, np.ndarray]:
    """The columns of an interactions file (ids int64, the rest float64, SI), plus ``line`` (file lines)."""
    return interaction_columns(path, *interactions_table(path))


def interactions_table(path: str) -> tuple[dict[str, np.ndarray], int]:
    """The table of an interactions file as :func:`read_table` gives it (every column float64) and its header
    lines; :func:`interaction_columns` makes :func:`read_interactions`' columns of it."""
    header, skip = _header(path)
    names = _named_columns(header, "id1") or list(INTERACTION_COLUMNS)
    missing = [name for name in _REQUIRED_INTERACTIONS if name not in names]
    if missing:
        raise InputError(f"the interactions header lacks {', '.join(missing)} (columns: {' '.join(names)})",
                         file=path, line=skip or None)
    return read_table(path, names, delimiter=None, comment="#", skip_lines=skip), skip


def interaction_columns(path: str, table: dict[str, np.ndarray], skip: int) -> dict[str, np.ndarray]:
    """:func:`read_interactions`' columns of the table :func:`interactions_table` read (ids checked, int64)."""
    out = {name: values for name, values in table.items()}
    out["line"] = RowLines(path, out["id1"].size, skip_lines=skip, comment="#")
    for name in ("id1", "id2"):
        out[name] = integer_ids(out[name], name, file=path, lines=out["line"], what="a body id")
    return out


def refuse_repeated_interactions(path: str, table: dict[str, np.ndarray], skip: int, first=None, second=None,
                                 id_offset: int = 0) -> None:
    """Refuse a table that lists one pair of bodies twice (YADE keeps one interaction per pair, walls included),
    naming both lines; the ids are whole numbers already (:func:`interaction_columns`).  ``first``, ``second``:
    the rows' ids as int64 where the caller has them (the snapshot kernel's, ``id_offset`` above the file's)."""
    if first is None:
        first, second = table["id1"].astype(np.int64), table["id2"].astype(np.int64)
    refuse_repeated_pair(first, second, file=path, id_offset=id_offset,
                         lines=RowLines(path, table["id1"].size, skip_lines=skip, comment="#"), what="interaction")


#: The bodies columns the reader uses; the others (velocities, forces) must be there but are not converted.
_USED_BODY_COLUMNS = frozenset(("id", "shape", "x", "y", "z", "radius", "mass"))


def read_bodies(path: str) -> dict[str, np.ndarray]:
    """The used columns of a bodies file (:data:`_USED_BODY_COLUMNS`); ``is_sphere`` is True where ``shape`` is
    ``Sphere`` (else a boundary).  The other columns (``vx``... ``Fz``) must be in every row, unread."""
    header, skip = _header(path)
    names = _named_columns(header, "id") or list(BODY_COLUMNS)
    missing = [name for name in _REQUIRED_BODIES if name not in names]
    if missing:
        raise InputError(f"the bodies header lacks {', '.join(missing)} (columns: {' '.join(names)})",
                         file=path, line=skip or None)
    table = read_table(path, names, delimiter=None, comment="#", skip_lines=skip,
                       text_columns=("shape",) if "shape" in names else (),
                       skip_columns=[name for name in names if name not in _USED_BODY_COLUMNS])
    table["id"] = integer_ids(table["id"], "id", file=path, what="a body id")
    if "shape" in table:
        table["is_sphere"] = np.asarray(table["shape"] == "Sphere", dtype=bool)  # one C loop, not a Python one
    else:
        table["is_sphere"] = table["radius"] > 0
    return table


def read_textext(path: str) -> dict[str, np.ndarray]:
    """A ``textExt`` sphere file: ``x y z radius`` (m), ``id`` where the format has it, ``matId``."""
    with reading(path, line=1), open(path, encoding="utf-8") as handle:
        first = handle.readline()
    if not first.startswith("#format "):
        raise InputError("a textExt file starts with '#format x_y_z_r...'", file=path, line=1)
    words = first.split(None, 1)[1].strip().split("_")
    unknown = [w for w in words if w not in _TEXTEXT_WORDS]
    if unknown or not {"x", "y", "z", "r"} <= set(words):
        raise InputError(f"unknown textExt format {first.split(None, 1)[1].strip()!r} (words: id x y z r matId attrs)",
                         file=path, line=1)
    if "attrs" in words:  # attrs: any number of trailing columns
        raise InputError("textExt format with 'attrs' is not read: export it with format='x_y_z_r' or "
                         "'id_x_y_z_r_matId'", file=path, line=1)
    header, skip = _header(path)
    table = read_table(path, words, delimiter=None, comment="#", skip_lines=skip)
    out = {"x": table["x"], "y": table["y"], "z": table["z"], "radius": table["r"]}
    if "id" in table:
        out["id"] = integer_ids(table["id"], "id", file=path, what="a body id")
    if "matId" in table:
        out["matId"] = integer_ids(table["matId"], "matId", file=path, what="a material id")
    return out

