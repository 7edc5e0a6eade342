"""Which column of a table holds what: the force (or mark measure), ids, positions, runs, metadata, the unit.

:func:`resolve_columns` reads a table's header (and a sample of its first
rows) with the source's options into a :class:`TableColumns`: every column
index the row parser needs, each refusal an :class:`~granstat.InputError`
naming the file and the option (``parameter``) at fault.

How a column is found:

* an option names it (``force_column="F"``, or a 1-based number: ``2`` or
  ``"2"`` where no column is called ``"2"``);
* else by name (case-insensitive): the force column is the one named like a
  force (``normal_force``, ``force``, ``F``, ``Fn``; ``tangential_*`` never),
  else the only numeric column; a mark column the calibration's measure
  column name, else the only column named like a mark measure (``area``,
  ``mark_area``, ``darkness``, ...); the optional columns by their usual names
  (``tangential_force``/``ft``, ``particle_i``/``id_i``, ``applied_load``,
  ``x``, ``y``, ``z``; the vectors ``force_x/y/z`` or ``fx fy fz`` and
  ``branch_x/y/z``, all three or none);
* the force unit is the ``units`` option, else the one the force column's
  header names (``force (kN)``, ``F [mN]``), else N.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np

from granstat.errors import GranstatWarning, InputError

from ._table import FORCE_UNITS
from .calibration import Calibration, measure_kind

__all__ = ["TableColumns", "resolve_columns", "column_index"]

_FORCE_NAME = re.compile(r"(^|[_\s])(normal[_\s]?force|force|fn|f_n|f)([_\s(\[]|$)", re.IGNORECASE)
#: A unit at the end of a column name: ``force (kN)``, ``F [mN]``.
_HEADER_UNIT = re.compile(r"[(\[]\s*([A-Za-zµμ]+)\s*[)\]]\s*$")
_UNIT_ALIASES = {**{u: u for u in FORCE_UNITS}, "n": "N", "KN": "kN", "kn": "kN", "µN": "uN", "μN": "uN",
                 "LBF": "lbf", "Lbf": "lbf"}
_MARK_NAMES = ("mark_area", "area", "mark_darkness", "darkness", "mark_intensity", "intensity")
#: Metadata columns found by name: column name -> (key, units appended to the text).
_METADATA_COLUMNS = {
    "material": ("material", ""),
    "container": ("container", ""),
    "bead_diameter": ("bead_diameter", ""),
    "bead_diameter_mm": ("bead_diameter", " mm"),
}
#: Optional columns: dataset variable -> (option naming the column, column names used without asking).
_OPTIONAL_COLUMNS = {
    "tangential_force": ("tangential_column", ("tangential_force", "ft", "f_t")),
    "particle_i": ("particle_i_column", ("particle_i", "id_i", "id1")),
    "particle_j": ("particle_j_column", ("particle_j", "id_j", "id2")),
    "applied_load": ("load_column", ("applied_load", "load")),
    "contact_x": ("x_column", ("x",)),
    "contact_y": ("y_column", ("y",)),
    "contact_z": ("z_column", ("z",)),
}
#: Per-contact vectors, found by name only: force_x/y/z (or fx fy fz; the force on particle_i, in
#: ``units``) and branch_x/y/z (m, from particle_i to particle_j or the contact point).
_VECTOR_COLUMNS = (("force", ("force_{}", "f{}")), ("branch", ("branch_{}",)))


@dataclasses.dataclass(frozen=True)
class TableColumns:
    """The columns of one table (0-based indices into a row's fields).

    Attributes
    ----------
    header : list of str
        The column names (``"1"``, ``"2"``, ... for a table without a header row).
    value : int
        The force column (or, with a calibration, the mark-measure column).
    optional : dict of str to int or None
        Dataset variable (``tangential_force``, ``particle_i``, ``contact_x``,
        ``force_x``, ``branch_x``, ...) -> its column, None where absent.
    run : int or None
        The run-label column.
    metadata : dict of int to (str, str)
        Column -> (metadata key, units suffix appended to its text).
    unit : str
        The force unit of the table (a key of :data:`FORCE_UNITS`).
    """

    header: list[str]
    value: int
    optional: dict[str, int | None]
    run: int | None
    metadata: dict[int, tuple[str, str]]
    unit: str

    @property
    def factor(self) -> float:
        """Newtons per unit of the table's forces."""
        return FORCE_UNITS[self.unit]


def resolve_columns(path: str, header: list[str], sample: list[list[str]], options: dict,
                    calibration: Calibration | None, line: int) -> TableColumns:
    """The columns of the table ``path`` from its ``header``, its first rows (``sample``) and the source ``options``.

    Parameters
    ----------
    path : str
        The table (named in every error).
    header : list of str
        The column names.
    sample : list of list of str
        The first rows (up to 50), to find the only numeric column.
    options : dict
        The ``csv`` source's options (:class:`granstat_csv.source.CSVSource`).
    calibration : Calibration or None
        With a calibration the value column is a mark measure, not a force.
    line : int
        The header's line (1-based), named in the errors about it.
    """
    if calibration is None:
        value = _force_index(path, header, sample, options["force_column"])
    else:
        value = _mark_index(path, header, calibration, options["mark_column"])
    optional = {key: _optional_index(path, header, options[option], option, names)
                for key, (option, names) in _OPTIONAL_COLUMNS.items()}
    if (optional["particle_i"] is None) != (optional["particle_j"] is None):
        raise InputError("particle ids need both particle_i and particle_j columns", file=path)
    lowered = [h.lower() for h in header]
    for vector, aliases in _VECTOR_COLUMNS:
        found = {}
        for c in "xyz":
            names = [alias.format(c) for alias in aliases]
            found[c] = next((lowered.index(n) for n in names if n in lowered), None)
        present = [c for c, index in found.items() if index is not None]
        if present and len(present) != 3:
            raise InputError(f"the {vector} vector needs the columns {vector}_x, {vector}_y and {vector}_z; "
                             f"the table has only {', '.join(vector + '_' + c for c in present)}",
                             file=path, line=line)
        for c, index in found.items():
            optional[f"{vector}_{c}"] = index
    run = None
    if options["run_column"] is not None:
        run = column_index(path, header, options["run_column"], "run_column")
    metadata = {
        i: v for i, v in _metadata_indices(path, header, options["metadata_columns"]).items()
        if i not in (value, run) and i not in optional.values()
    }
    unit = _force_unit(path, header, value, optional["tangential_force"], line, calibration, options["units"])
    return TableColumns(header=header, value=value, optional=optional, run=run, metadata=metadata, unit=unit)


def column_index(path, header: list[str], wanted, key: str) -> int:
    """The index of the column ``wanted`` (a name, or a 1-based number) that option ``key`` names."""
    if isinstance(wanted, (int, np.integer)) and not isinstance(wanted, bool):
        if not 1 <= wanted <= len(header):
            raise InputError(
                f"column number {wanted} out of range: the table has {len(header)} columns",
                file=path, parameter=key,
            )
        return int(wanted) - 1
    if isinstance(wanted, str) and wanted.isdigit() and wanted not in header:
        return column_index(path, header, int(wanted), key)
    if wanted not in header:
        raise InputError(
            f"no column {wanted!r}; the columns are: {', '.join(header)}", file=path, parameter=key
        )
    return header.index(wanted)


def _optional_index(path, header: list[str], wanted, key: str, default_names: tuple[str, ...]) -> int | None:
    if wanted is None:
        lowered = [h.lower() for h in header]
        for name in default_names:
            if name in lowered:
                return lowered.index(name)
        return None
    return column_index(path, header, wanted, key)


def _force_index(path, header: list[str], sample: list[list[str]], wanted) -> int:
    if wanted is not None:
        return column_index(path, header, wanted, "force_column")
    named = [i for i, h in enumerate(header) if _FORCE_NAME.search(h) and "tang" not in h.lower()]
    if len(named) == 1:
        return named[0]
    for preferred in ("normal_force", "fn", "f_n", "force", "f"):
        exact = [i for i in named if header[i].lower() == preferred]
        if len(exact) == 1:
            return exact[0]

    def numeric(i):
        try:
            return all(math.isfinite(float(row[i])) for row in sample if i < len(row))
        except ValueError:
            return False

    numeric_columns = [i for i in range(len(header)) if numeric(i)]
    if len(numeric_columns) == 1:
        return numeric_columns[0]
    raise InputError(
        f"cannot tell which column holds the force (columns: {', '.join(header)}); pass force_column=",
        file=path, parameter="force_column",
    )


def _mark_index(path, header: list[str], calibration: Calibration, wanted) -> int:
    if wanted is not None:
        index = column_index(path, header, wanted, "mark_column")
    else:
        lowered = [h.lower() for h in header]
        name = (calibration.measure_name or "").lower()
        if name and name in lowered:
            index = lowered.index(name)
        else:
            candidates = [i for i, h in enumerate(lowered) if h in _MARK_NAMES]
            if len(candidates) != 1:
                raise InputError(
                    f"cannot tell which column holds the mark measure (columns: {', '.join(header)}); "
                    "pass mark_column=",
                    file=path, parameter="mark_column",
                )
            index = candidates[0]
    mark_kind, calibration_kind = measure_kind(header[index]), measure_kind(calibration.measure_name or "")
    if mark_kind and calibration_kind and mark_kind != calibration_kind:
        raise InputError(
            f"mark column {header[index]!r} is a {mark_kind} but the calibration's measure column "
            f"{calibration.measure_name!r} is a {calibration_kind}; calibrate the measure you convert",
            file=calibration.path, parameter="mark_column",
        )
    return index


def _metadata_indices(path, header: list[str], named: dict | None) -> dict[int, tuple[str, str]]:
    """Column index -> (metadata key, units suffix) of the metadata columns."""
    found: dict[int, tuple[str, str]] = {}
    lowered = [h.lower() for h in header]
    for name, (key, suffix) in _METADATA_COLUMNS.items():
        if name in lowered:
            found[lowered.index(name)] = (key, suffix)
    for key, wanted in (named or {}).items():
        index = column_index(path, header, wanted, "metadata_columns")
        found = {i: v for i, v in found.items() if v[0] != key}
        found[index] = (key, "")
    keys = [key for key, _ in found.values()]
    duplicated = sorted({k for k in keys if keys.count(k) > 1})
    if duplicated:
        raise InputError(
            f"several columns give the metadata {duplicated[0]!r}; keep one or pass metadata_columns=",
            file=path, parameter="metadata_columns",
        )
    return found


def _force_unit(path, header, value_index, tangential_index, line, calibration, given) -> str:
    """The force unit: the option, else the one the force column's header names, else N."""
    if calibration is not None:
        return given or "N"
    named = {}
    for index in (value_index, tangential_index):
        if index is None:
            continue
        match = _HEADER_UNIT.search(header[index])
        if match:
            unit = _UNIT_ALIASES.get(match.group(1))
            if unit is None:
                raise InputError(f"the header names the unit {match.group(1)!r}, which granstat does not know "
                                 f"({', '.join(FORCE_UNITS)}); give units=", file=path, line=line,
                                 column=header[index], parameter="units")
            named[header[index]] = unit
    if len(set(named.values())) > 1:
        raise InputError(f"the force columns name different units ({named}); give units= and one unit",
                         file=path, line=line, parameter="units")
    header_unit = next(iter(named.values()), None)
    if given is not None:
        if header_unit is not None and header_unit != given:
            # stack: _force_unit, resolve_columns, read_runs, read_tables, CSVSource._read, ForceSource.read,
            # and the caller of read(), whose line the warning names
            warnings.warn(f"{path}:{line}: the header says {header_unit} ({header[value_index]!r}) but "
                          f"units={given!r} was given: the option wins", GranstatWarning, stacklevel=7)
        return given
    return header_unit or "N"
