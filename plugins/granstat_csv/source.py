"""The ``csv`` source: tables of measured contact forces or marks, one row a contact.

A header row names the columns (a file whose first row is all numbers has
none: its columns are then called ``1``, ``2``, ... and are chosen by number).
Lines starting with the comment character (``#``) and blank lines are skipped.
The delimiter is sniffed among ``, ; tab |`` and whitespace unless given.

Forces are converted to newtons from ``units`` (N, kN, mN, uN, lbf).  A row
whose force is missing, non-numeric, negative or non-finite, or whose number
of fields differs from the header, is an :class:`~granstat.InputError` naming
the file, line and column; with ``on_bad_row="skip"`` it is skipped and
counted in the dataset attributes ``skipped_rows`` and ``skipped_lines``
(never silently).

Experimental extensions (see ``docs/sources_csv.md``):

* **marks + calibration** -- a column of mark measures (area or darkness of
  the marks a bead leaves on carbon paper) converted to forces through a
  calibration curve (:mod:`granstat_csv.calibration`): monotone PCHIP
  interpolation, never extrapolated; marks outside the calibrated range are
  an error, or with ``outside_calibration="clip"`` clipped and counted;
* **several runs** -- a run column, several files (a list of paths or a glob
  pattern as the path), or both: each run becomes one snapshot, so that
  ``ds.granstat.normalized_forces(k)`` normalizes by that run's mean and
  :func:`granstat.stats.pooled_force_distribution` averages the runs;
* **metadata** -- columns or sidecar files (:mod:`granstat_csv.metadata`)
  with the applied load, material, bead diameter and container.
"""

from __future__ import annotations

import glob
import json
import math
import os
import re
from typing import Any

import numpy as np

from granstat.dataset import to_jsonable, from_snapshots
from granstat.errors import InputError
from granstat.sources import ForceSource

from ._table import FORCE_UNITS, is_number, iter_rows
from .calibration import Calibration, measure_kind, read_calibration
from .metadata import METADATA_KEYS, check_value, find_sidecar, read_sidecar

__all__ = ["CSVSource", "FORCE_UNITS"]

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


class CSVSource(ForceSource):
    """Contact forces from CSV tables (one row a contact), optionally from marks + calibration.

    Options
    -------
    path : str, path-like, list of them, or a glob pattern
        One table, several tables (each one run, in the order given), or a
        pattern such as ``"marks_run*.csv"`` (matches sorted by name).
    force_column : str or int, optional
        The column of normal forces (name, or 1-based number).  Default: a
        column named like a force (``normal_force``, ``force``, ``F``, ``Fn``),
        else the only numeric column.  Not with ``calibration``.
    units : {"N", "kN", "mN", "uN", "lbf"}
        Units of the force column, or of the calibration's force column (converted to N).  Default:
        the unit the column's header names (``force (kN)``, ``F [mN]``), else N.  Given and different
        from the header's, the option wins, with a warning.
    run_column : str, optional
        Column whose value labels the run: each run becomes a snapshot, in
        order of first appearance (per file, files in order).
    delimiter : str, optional
        Field separator; sniffed when omitted (``"whitespace"`` for runs of blanks).
    comment : str
        Lines starting with it are skipped.  Default ``"#"``.
    tangential_column, particle_i_column, particle_j_column, load_column : str, optional
        Optional columns (tangential force in ``units``; ids; applied load in
        N, constant within a run).  Columns named ``tangential_force``,
        ``particle_i``, ``particle_j`` and ``applied_load`` are used without asking.
    x_column, y_column, z_column : str, optional
        Contact (or mark) position columns in metres (``x``, ``y``, ``z`` by default
        when present).
    on_bad_row : {"raise", "skip"}
        What to do with a bad row.  Default ``"raise"``.
    calibration : str or path-like, optional
        Calibration table: first column the mark measure, second the known
        force (in ``units``, default N); rows with equal force are repeats
        (averaged; their spread gives ``normal_force_uncertainty``).
    mark_column : str or int, optional
        The column of mark measures to convert (e.g. ``"area"`` or
        ``"darkness"``).  Default: the column named like the calibration's
        measure column, else the only column named like a mark measure
        (``area``, ``mark_area``, ``darkness``, ``mark_darkness``, ...).
    outside_calibration : {"raise", "clip"}
        A mark outside the calibrated measure range is an error (default), or
        is clipped to the nearest end of the range and counted in the
        attributes ``clipped_marks``, ``clipped_below``, ``clipped_above``,
        ``clipped_lines``.  Never extrapolated.
    mark_units : str
        Units of the mark measure, recorded on ``mark_measure`` (default ``"1"``).
    metadata : str or path-like, optional
        A TOML or JSON file of run metadata applied to every file (see
        :mod:`granstat_csv.metadata`); ``<file>.meta.toml`` / ``.meta.json``
        sidecars next to each table are read as well.
    metadata_columns : dict or str, optional
        Metadata columns beyond those found by name (``material``,
        ``container``, ``bead_diameter`` in m, ``bead_diameter_mm``):
        ``{"material": "Mat"}`` or ``"material=Mat,container=Cyl"``.
    """

    name = "csv"
    description = "Tables of measured contact forces (CSV, TSV, whitespace), one row a contact"
    url = "https://granstat.readthedocs.io/en/latest/sources.html#csv"
    file_extensions = (".csv", ".tsv", ".csv.gz", ".tsv.gz")

    def __init__(
        self,
        path=None,
        *,
        force_column: str | int | None = None,
        units: str | None = None,
        run_column: str | None = None,
        delimiter: str | None = None,
        comment: str = "#",
        tangential_column: str | None = None,
        particle_i_column: str | None = None,
        particle_j_column: str | None = None,
        load_column: str | None = None,
        x_column: str | None = None,
        y_column: str | None = None,
        z_column: str | None = None,
        on_bad_row: str = "raise",
        calibration=None,
        mark_column: str | int | None = None,
        outside_calibration: str = "raise",
        mark_units: str = "1",
        metadata=None,
        metadata_columns=None,
    ) -> None:
        if units is not None and units not in FORCE_UNITS:
            raise InputError(
                f"unknown force units {units!r}; use one of {', '.join(FORCE_UNITS)}", parameter="units"
            )
        if on_bad_row not in ("raise", "skip"):
            raise InputError(f"on_bad_row must be 'raise' or 'skip', got {on_bad_row!r}", parameter="on_bad_row")
        if delimiter is not None and not isinstance(delimiter, str):
            raise InputError("delimiter must be a string", parameter="delimiter")
        if delimiter in ("\\t", "tab"):
            delimiter = "\t"
        if delimiter is not None and delimiter != "whitespace" and len(delimiter) != 1:
            raise InputError(f"delimiter must be one character (or 'whitespace', 'tab'), got {delimiter!r}",
                             parameter="delimiter")
        if delimiter is not None and delimiter.strip() == "" and delimiter != "\t" and delimiter != "whitespace":
            delimiter = "whitespace"
        if not isinstance(comment, str) or len(comment) != 1:
            raise InputError("comment must be a single character", parameter="comment")
        if outside_calibration not in ("raise", "clip"):
            raise InputError(
                f"outside_calibration must be 'raise' or 'clip', got {outside_calibration!r}",
                parameter="outside_calibration",
            )
        if calibration is not None:
            if not isinstance(calibration, (str, os.PathLike)):
                raise InputError("calibration must be the path of a calibration table", parameter="calibration")
            calibration = os.fspath(calibration)
            if not os.path.exists(calibration):
                raise InputError("calibration file does not exist", file=calibration, parameter="calibration")
            if force_column is not None:
                raise InputError(
                    "give either force_column (forces in the table) or calibration (forces from marks), not both",
                    parameter="force_column",
                )
        elif mark_column is not None:
            raise InputError("mark_column needs a calibration table (calibration=...)", parameter="mark_column")
        if not isinstance(mark_units, str) or not mark_units:
            raise InputError("mark_units must be a non-empty string", parameter="mark_units")
        if metadata is not None:
            if not isinstance(metadata, (str, os.PathLike)):
                raise InputError("metadata must be the path of a TOML or JSON file", parameter="metadata")
            metadata = os.fspath(metadata)
            if not os.path.exists(metadata):
                raise InputError("metadata file does not exist", file=metadata, parameter="metadata")
        metadata_columns = _parse_metadata_columns(metadata_columns)
        path_list = None
        if isinstance(path, (list, tuple)):
            path_list = [_fspath(p) for p in path]
            if not path_list:
                raise InputError("an empty list of files", parameter="path")
        super().__init__(
            path_list[0] if path_list else path,
            force_column=force_column,
            units=units,
            run_column=run_column,
            delimiter=delimiter,
            comment=comment,
            tangential_column=tangential_column,
            particle_i_column=particle_i_column,
            particle_j_column=particle_j_column,
            load_column=load_column,
            x_column=x_column,
            y_column=y_column,
            z_column=z_column,
            on_bad_row=on_bad_row,
            calibration=calibration,
            mark_column=mark_column,
            outside_calibration=outside_calibration,
            mark_units=mark_units,
            metadata=metadata,
            metadata_columns=metadata_columns or None,
        )
        self._path_list = path_list
        self.files = _expand(path_list if path_list else [self.path])

    @classmethod
    def guess_can_open(cls, path) -> bool:
        if isinstance(path, (list, tuple)):
            return bool(path) and all(super(CSVSource, cls).guess_can_open(p) for p in path)
        return super().guess_can_open(path)

    def read(self):
        ds = super().read()
        if self._path_list is not None:  # record every file given, not only the first
            options = json.loads(ds.attrs["source_options"])
            options["path"] = self._path_list
            ds.attrs["source_options"] = json.dumps(to_jsonable(options), sort_keys=True)
        return ds

    # -- columns -------------------------------------------------------
    def _resolve(self, path, header: list[str], key: str, default_names: tuple[str, ...]) -> int | None:
        wanted = self.options[key]
        if wanted is None:
            lowered = [h.lower() for h in header]
            for name in default_names:
                if name in lowered:
                    return lowered.index(name)
            return None
        return self._column_index(path, header, wanted, key)

    @staticmethod
    def _column_index(path, header: list[str], wanted, key: str) -> int:
        if isinstance(wanted, (int, np.integer)) and not isinstance(wanted, bool):
            if not 1 <= wanted <= len(header):
                raise InputError(
                    f"column number {wanted} out of range: the table has {len(header)} columns",
                    file=path, parameter=key,
                )
            return int(wanted) - 1
        if isinstance(wanted, str) and wanted.isdigit() and wanted not in header:
            return CSVSource._column_index(path, header, int(wanted), key)
        if wanted not in header:
            raise InputError(
                f"no column {wanted!r}; the columns are: {', '.join(header)}", file=path, parameter=key
            )
        return header.index(wanted)

    def _force_index(self, path, header: list[str], sample: list[list[str]]) -> int:
        if self.options["force_column"] is not None:
            return self._column_index(path, header, self.options["force_column"], "force_column")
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

    def _mark_index(self, path, header: list[str], calibration: Calibration) -> int:
        wanted = self.options["mark_column"]
        if wanted is not None:
            index = self._column_index(path, header, wanted, "mark_column")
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

    def _metadata_indices(self, path, header: list[str]) -> dict[int, tuple[str, str]]:
        """Column index -> (metadata key, units suffix) of the metadata columns."""
        found: dict[int, tuple[str, str]] = {}
        lowered = [h.lower() for h in header]
        for name, (key, suffix) in _METADATA_COLUMNS.items():
            if name in lowered:
                found[lowered.index(name)] = (key, suffix)
        for key, wanted in (self.options["metadata_columns"] or {}).items():
            index = self._column_index(path, header, wanted, "metadata_columns")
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

    # -- one file ------------------------------------------------------
    def _read_file(self, path: str, calibration: Calibration | None, skipped: list, clipped: dict) -> tuple[list, dict]:
        """Parse one table into runs: [(run value, store)], and per-file info."""
        rows = iter_rows(path, delimiter=self.options["delimiter"], comment=self.options["comment"])
        first_line, first = next(rows)
        header_present = not all(is_number(field) for field in first)
        if header_present:
            header = first
            buffered = []
        else:
            header = [str(i + 1) for i in range(len(first))]
            buffered = [(first_line, first)]
        if len(set(header)) != len(header):
            raise InputError("the header repeats a column name", file=path, line=first_line)
        rows_iter = _chain(buffered, rows)
        sample: list[list[str]] = []
        pending: list[tuple[int, list[str]]] = []
        for item in rows_iter:
            pending.append(item)
            sample.append(item[1])
            if len(sample) >= 50:
                break
        if calibration is None:
            value_index = self._force_index(path, header, sample)
        else:
            value_index = self._mark_index(path, header, calibration)
        optional = {
            "tangential_force": self._resolve(path, header, "tangential_column", ("tangential_force", "ft", "f_t")),
            "particle_i": self._resolve(path, header, "particle_i_column", ("particle_i", "id_i", "id1")),
            "particle_j": self._resolve(path, header, "particle_j_column", ("particle_j", "id_j", "id2")),
            "applied_load": self._resolve(path, header, "load_column", ("applied_load", "load")),
            "contact_x": self._resolve(path, header, "x_column", ("x",)),
            "contact_y": self._resolve(path, header, "y_column", ("y",)),
            "contact_z": self._resolve(path, header, "z_column", ("z",)),
        }
        if (optional["particle_i"] is None) != (optional["particle_j"] is None):
            raise InputError("particle ids need both particle_i and particle_j columns", file=path)
        # the per-contact vectors, found by name only: force_x/y/z (or fx fy fz; the force on
        # particle_i, in `units`) and branch_x/y/z (m, from particle_i to particle_j or the contact point)
        lowered = [h.lower() for h in header]
        for vector, aliases in (("force", ("force_{}", "f{}")), ("branch", ("branch_{}",))):
            found = {}
            for c in "xyz":
                names = [alias.format(c) for alias in aliases]
                found[c] = next((lowered.index(n) for n in names if n in lowered), None)
            present = [c for c, index in found.items() if index is not None]
            if present and len(present) != 3:
                raise InputError(f"the {vector} vector needs the columns {vector}_x, {vector}_y and {vector}_z; "
                                 f"the table has only {', '.join(vector + '_' + c for c in present)}",
                                 file=path, line=first_line)
            for c, index in found.items():
                optional[f"{vector}_{c}"] = index
        run_index = None
        if self.options["run_column"] is not None:
            run_index = self._column_index(path, header, self.options["run_column"], "run_column")
        metadata_columns = {
            i: v for i, v in self._metadata_indices(path, header).items()
            if i not in (value_index, run_index) and i not in optional.values()
        }
        unit = self._unit(path, header, value_index, optional["tangential_force"], first_line, calibration)
        factor = FORCE_UNITS[unit]
        skip = self.options["on_bad_row"] == "skip"
        clip = self.options["outside_calibration"] == "clip"
        runs: dict[str, dict[str, Any]] = {}
        n_fields = len(header)
        value_name = header[value_index]
        low, high = calibration.measure_range if calibration is not None else (None, None)

        def bad(line, message, column=None):
            if skip:
                skipped.append((path, line))
                return
            raise InputError(message, file=path, line=line, column=column)

        for line, fields in _chain(pending, rows_iter):
            if len(fields) != n_fields:
                bad(line, f"expected {n_fields} fields, found {len(fields)}")
                continue
            text = fields[value_index]
            what = "force" if calibration is None else "mark measure"
            if text == "":
                bad(line, f"missing {what} value", value_name)
                continue
            try:
                value = float(text)
            except ValueError:
                bad(line, f"{what} {text!r} is not a number", value_name)
                continue
            if not math.isfinite(value):
                bad(line, f"{what} {text!r} is not finite", value_name)
                continue
            if calibration is None and value < 0:
                bad(line, f"force {text!r} is negative", value_name)
                continue
            values: dict[str, Any] = {}
            failed = False
            for key, index in optional.items():
                if index is None:
                    continue
                try:
                    values[key] = float(fields[index])
                except ValueError:
                    bad(line, f"{fields[index]!r} is not a number", header[index])
                    failed = True
                    break
                if key.startswith("particle") and values[key] != round(values[key]):
                    bad(line, f"id {fields[index]!r} is not a whole number", header[index])
                    failed = True
                    break
                if key == "tangential_force" and not (values[key] >= 0 and math.isfinite(values[key])):
                    bad(line, f"tangential force {fields[index]!r} must be finite and >= 0", header[index])
                    failed = True
                    break
            if failed:
                continue
            if calibration is not None and not low <= value <= high:
                if not clip:
                    raise InputError(
                        f"mark measure {text} is outside the calibrated range [{low:g}, {high:g}] of "
                        f"{calibration.path}; marks are never extrapolated (pass outside_calibration='clip' "
                        "to clip them to the range and count them)",
                        file=path, line=line, column=value_name,
                    )
                side = "below" if value < low else "above"
                clipped[side] += 1
                clipped["lines"].append((path, line))
                value = min(max(value, low), high)
            run = fields[run_index] if run_index is not None else ""
            if run_index is not None and run == "":
                bad(line, "empty run label (every row of a run names it)", header[run_index])
                continue
            store = runs.get(run)
            if store is None:
                store = runs[run] = {"value": [], "lines": [], "metadata": {}, **{k: [] for k in values}}
            store["value"].append(value)
            store["lines"].append(line)
            for key, v in values.items():
                store[key].append(v)
            for index, (key, suffix) in metadata_columns.items():
                seen = store["metadata"].get(key)
                if seen is None:
                    store["metadata"][key] = (fields[index], suffix, line, header[index])
                elif seen[0] != fields[index]:
                    raise InputError(
                        f"metadata {key!r} varies within run {run!r}: {fields[index]!r} here, "
                        f"{seen[0]!r} on line {seen[2]}",
                        file=path, line=line, column=header[index],
                    )
        info = {
            "value_name": value_name,
            "run_column": header[run_index] if run_index is not None else None,
            "load_column": header[optional["applied_load"]] if optional["applied_load"] is not None else None,
            "factor": factor,
            "unit": unit,
        }
        return list(runs.items()), info

    def _unit(self, path, header, value_index, tangential_index, line, calibration) -> str:
        """The force unit: the option, else the one the force column's header names, else N."""
        given = self.options["units"]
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
                import warnings

                from granstat.errors import GranstatWarning

                warnings.warn(f"{path}:{line}: the header says {header_unit} ({header[value_index]!r}) but "
                              f"units={given!r} was given: the option wins", GranstatWarning, stacklevel=5)
            return given
        return header_unit or "N"

    # -- all files -----------------------------------------------------
    def _read(self):
        factor = FORCE_UNITS[self.options["units"] or "N"]
        calibration = None
        if self.options["calibration"] is not None:
            calibration = read_calibration(
                self.options["calibration"], comment=self.options["comment"], force_factor=factor
            )
        explicit = read_sidecar(self.options["metadata"]) if self.options["metadata"] else ({}, {})
        multi = len(self.files) > 1
        labels_of_files = _file_labels(self.files)
        skipped: list[tuple[str, int]] = []
        clipped: dict[str, Any] = {"below": 0, "above": 0, "lines": []}
        snapshots: list[dict[str, Any]] = []
        labels: list[str] = []
        snapshot_files: list[int] = []
        metadata_per_snapshot: list[dict[str, Any]] = []
        metadata_files: list[str] = [self.options["metadata"]] if self.options["metadata"] else []
        infos = []
        all_names: set[str] = set()
        for file_index, path in enumerate(self.files):
            runs, info = self._read_file(path, calibration, skipped, clipped)
            if not runs:  # with several files, an empty one would silently lose a run
                raise InputError("no valid force rows" if calibration is None else "no valid mark rows", file=path)
            infos.append(info)
            sidecar_path = find_sidecar(path)
            sidecar = read_sidecar(sidecar_path) if sidecar_path else ({}, {})
            if sidecar_path:
                metadata_files.append(sidecar_path)
            common = _merge([(explicit[0], self.options["metadata"]), (sidecar[0], sidecar_path)])
            file_label = labels_of_files[file_index]
            run_names = []
            for run, store in runs:
                label = f"{file_label}/{run}" if multi and info["run_column"] else (file_label if multi else run)
                names = {label, run} | ({file_label} if multi else set())
                run_names.append(names)
                per_run = [
                    (entries[name], origin)
                    for entries, origin in ((explicit[1], self.options["metadata"]), (sidecar[1], sidecar_path))
                    for name in sorted(n for n in names if n in entries)
                ]
                meta = {**common, **_merge(per_run)}
                for key, (text, suffix, line, column) in store["metadata"].items():
                    value = check_value(key, text + suffix, file=path, line=line, column=column)
                    _agree(key, meta.get(key), value, path, line, column)
                    meta[key] = value
                snap = self._snapshot(path, store, calibration, info, run)
                if "applied_load" in snap:
                    _agree("applied_load", meta.get("applied_load"), snap["applied_load"], path, None, info["load_column"])
                elif "applied_load" in meta:
                    snap["applied_load"] = meta["applied_load"]
                if "bead_diameter" in meta:
                    snap["bead_diameter"] = (meta["bead_diameter"], {"units": "m", "long_name": "bead diameter"})
                snapshots.append(snap)
                labels.append(label)
                snapshot_files.append(file_index)
                metadata_per_snapshot.append(meta)
            file_names = set().union(*run_names) if run_names else set()
            all_names |= file_names
            unknown = sorted(set(sidecar[1]) - file_names)
            if unknown:
                raise InputError(
                    f"metadata for run {unknown[0]!r}, but this table has no such run "
                    f"(runs: {', '.join(sorted(file_names)) or 'none'})",
                    file=sidecar_path,
                )
        unknown = sorted(set(explicit[1]) - all_names)
        if unknown:
            raise InputError(
                f"metadata for run {unknown[0]!r}, but no table has such a run "
                f"(runs: {', '.join(sorted(all_names)) or 'none'})",
                file=self.options["metadata"],
            )
        attrs = self._attrs(infos, labels, snapshot_files, skipped, clipped, calibration, multi)
        attrs.update(_metadata_attrs(metadata_per_snapshot))
        if metadata_files:
            attrs["metadata_files"] = json.dumps([os.path.abspath(p) for p in metadata_files])
        # validated once by ForceSource.read, which names the file in what it refuses
        return from_snapshots(snapshots, source=self.name, source_options=self.options, attrs=attrs, check=False)

    def _snapshot(self, path, store, calibration, info, run) -> dict[str, Any]:
        factor = info["factor"]
        values = np.asarray(store["value"], dtype=np.float64)
        snap: dict[str, Any] = {}
        if calibration is None:
            snap["normal_force"] = values * factor
        else:
            force = calibration.force_at(values)
            if not np.all(np.isfinite(force)):  # cannot happen after the range check; never pass NaN on
                raise InputError("calibration returned a non-finite force", file=path)
            snap["normal_force"] = np.maximum(force, 0.0)
            snap["mark_measure"] = (
                values,
                {"units": self.options["mark_units"], "long_name": f"mark {info['value_name']}"},
            )
            if calibration.has_repeats:
                snap["normal_force_uncertainty"] = (
                    calibration.force_uncertainty(values),
                    {"units": "N", "long_name": "one-sigma uncertainty of the force read from one mark"},
                )
                snap["normal_force_calibration_error"] = (
                    calibration.curve_uncertainty(values),
                    {"units": "N", "long_name": "one-sigma uncertainty of the calibration curve at the mark"},
                )
        if "tangential_force" in store:
            snap["tangential_force"] = np.asarray(store["tangential_force"]) * factor
        if "particle_i" in store:
            snap["particle_i"] = np.asarray(store["particle_i"]).astype(np.int64)
            snap["particle_j"] = np.asarray(store["particle_j"]).astype(np.int64)
        for axis in ("contact_x", "contact_y", "contact_z", "branch_x", "branch_y", "branch_z"):
            if axis in store:
                snap[axis] = np.asarray(store[axis], dtype=np.float64)
        for axis in ("force_x", "force_y", "force_z"):
            if axis in store:
                snap[axis] = np.asarray(store[axis], dtype=np.float64) * factor
        if "applied_load" in store:
            loads = np.unique(store["applied_load"])
            if loads.size > 1:
                raise InputError(
                    f"applied load varies within run {run!r} ({loads.min()} to {loads.max()})",
                    file=path, column=info["load_column"],
                )
            if not (math.isfinite(loads[0]) and loads[0] >= 0):
                raise InputError(f"applied load {loads[0]!r} must be finite and >= 0", file=path, column=info["load_column"])
            snap["applied_load"] = float(loads[0])
        return snap

    def _attrs(self, infos, labels, snapshot_files, skipped, clipped, calibration, multi) -> dict[str, Any]:
        value_names = sorted({info["value_name"] for info in infos})
        attrs: dict[str, Any] = {}
        if multi:
            attrs["input_files"] = json.dumps([os.path.abspath(p) for p in self.files])
            attrs["snapshot_file_index"] = np.asarray(snapshot_files, dtype=np.int64)
            skipped_text = [f"{os.path.basename(p)}:{line}" for p, line in skipped]
        else:
            attrs["input_file"] = os.path.abspath(self.files[0])
            skipped_text = [str(line) for _, line in skipped]
        if calibration is None:
            attrs["force_column"] = ",".join(value_names)
        else:
            attrs["measurement"] = "marks converted to forces through a calibration curve"
            attrs["mark_column"] = ",".join(value_names)
            attrs["mark_units"] = self.options["mark_units"]
            attrs["outside_calibration"] = self.options["outside_calibration"]
            attrs.update(calibration.attrs())
            if self.options["outside_calibration"] == "clip":
                lines = clipped["lines"]
                attrs["clipped_marks"] = clipped["below"] + clipped["above"]
                attrs["clipped_below"] = clipped["below"]
                attrs["clipped_above"] = clipped["above"]
                attrs["clipped_lines"] = ",".join(
                    (f"{os.path.basename(p)}:{n}" if multi else str(n)) for p, n in lines[:1000]
                )
        attrs["force_units_in_file"] = ",".join(sorted({info.get("unit", "N") for info in infos}))
        attrs["skipped_rows"] = len(skipped)
        attrs["skipped_lines"] = ",".join(skipped_text[:1000])
        run_columns = sorted({info["run_column"] for info in infos if info["run_column"]})
        if run_columns or multi:
            attrs["runs"] = ",".join(labels)
        if run_columns:
            attrs["run_column"] = ",".join(run_columns)
        return attrs


# -- helpers ----------------------------------------------------------------
def _fspath(value) -> str:
    try:
        return os.fspath(value)
    except TypeError:
        raise InputError(f"a path must be a string or path-like, got {value!r}", parameter="path") from None


def _expand(paths: list[str]) -> list[str]:
    """Existing files for each path or glob pattern (matches sorted); duplicates refused."""
    files: list[str] = []
    for path in paths:
        if os.path.exists(path):
            files.append(path)
        elif glob.has_magic(path):
            matches = sorted(p for p in glob.glob(path) if os.path.isfile(p))
            if not matches:
                raise InputError("no file matches the pattern", file=path)
            files.extend(matches)
        else:
            raise InputError("no such file", file=path)
    real = [os.path.realpath(p) for p in files]
    for i, p in enumerate(real):
        if p in real[:i]:
            raise InputError("the same file is given twice (its contacts would count twice)", file=files[i])
    return files


def _file_labels(files: list[str]) -> list[str]:
    """Run labels of files: the base name without its extension(s); the path if names repeat."""

    def stem(path):
        name = os.path.basename(path)
        if name.endswith(".gz"):
            name = name[:-3]
        return os.path.splitext(name)[0]

    stems = [stem(p) for p in files]
    if len(set(stems)) == len(stems):
        return stems
    return [os.path.splitext(p)[0] for p in files]


def _parse_metadata_columns(value) -> dict[str, str | int]:
    if value is None:
        return {}
    if isinstance(value, str):
        value = [part for part in value.split(",") if part.strip()]
    if isinstance(value, (list, tuple)):
        mapping = {}
        for item in value:
            key, sep, column = str(item).partition("=")
            if not sep or not key.strip() or not column.strip():
                raise InputError(f"metadata_columns expects KEY=COLUMN items, got {item!r}", parameter="metadata_columns")
            mapping[key.strip()] = column.strip()
        value = mapping
    if not isinstance(value, dict):
        raise InputError("metadata_columns must be a dict or 'key=column,...'", parameter="metadata_columns")
    for key in value:
        if key not in METADATA_KEYS:
            check_value(key, "", file=None)  # refuses reserved or malformed names
    return dict(value)


def _same(a, b) -> bool:
    """Equal metadata values (floats to 1e-12 relative, so 4.76 mm equals 0.00476 m)."""
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12)
    return a == b


def _agree(key, old, new, file, line, column) -> None:
    if old is None:
        return
    if not _same(old, new):
        raise InputError(
            f"metadata {key!r} is {new!r} here but {old!r} in the metadata file; they must agree",
            file=file, line=line, column=column,
        )


def _merge(sources: list[tuple[dict[str, Any], str | None]]) -> dict[str, Any]:
    merged: dict[str, Any] = {}
    origin: dict[str, str | None] = {}
    for entries, path in sources:
        for key, value in entries.items():
            if key in merged:
                old = merged[key]
                if not _same(old, value):
                    raise InputError(
                        f"metadata {key!r} is {value!r} here but {old!r} in {origin[key]}; they must agree",
                        file=path,
                    )
            merged[key] = value
            origin[key] = path
    return merged


def _metadata_attrs(per_snapshot: list[dict[str, Any]]) -> dict[str, Any]:
    """Attributes from per-snapshot metadata: ``key`` when equal everywhere, else ``key_per_snapshot``."""
    attrs: dict[str, Any] = {}
    keys = sorted({k for meta in per_snapshot for k in meta} - {"applied_load"})
    for key in keys:
        values = [meta.get(key) for meta in per_snapshot]
        if all(v is not None for v in values) and all(_same(v, values[0]) for v in values):
            attrs[key] = values[0]
        else:
            attrs[f"{key}_per_snapshot"] = json.dumps(values)
    return attrs


def _chain(first, rest):
    yield from first
    yield from rest
