"""The ``csv`` source: tables of measured contact forces, one row a contact.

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
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from typing import Any

import numpy as np

from granstat.dataset import from_snapshots
from granstat.errors import InputError
from granstat.sources import ForceSource

__all__ = ["CSVSource", "FORCE_UNITS"]

#: Newtons per unit.
FORCE_UNITS: dict[str, float] = {
    "N": 1.0,
    "kN": 1.0e3,
    "mN": 1.0e-3,
    "uN": 1.0e-6,
    "lbf": 4.4482216152605,
}
_FORCE_NAME = re.compile(r"(^|[_\s])(normal[_\s]?force|force|fn|f_n|f)([_\s(\[]|$)", re.IGNORECASE)
_DELIMITERS = [",", ";", "\t", "|"]


def _open_text(path: str):
    if path.endswith(".gz"):
        import gzip

        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8-sig", newline="")
    return open(path, encoding="utf-8-sig", newline="")


def _parse_float(text: str) -> float:
    return float(text.strip())


class CSVSource(ForceSource):
    """Contact forces from a CSV table (one row a contact).

    Options
    -------
    force_column : str or int, optional
        The column of normal forces (name, or 1-based number).  Default: a
        column named like a force (``normal_force``, ``force``, ``F``, ``Fn``),
        else the only numeric column.
    units : {"N", "kN", "mN", "uN", "lbf"}
        Units of the force column (converted to N).  Default N.
    run_column : str, optional
        Column whose value labels the run: each run becomes a snapshot, in
        order of first appearance.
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
        units: str = "N",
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
    ) -> None:
        if units not in FORCE_UNITS:
            raise InputError(
                f"unknown force units {units!r}; use one of {', '.join(FORCE_UNITS)}", parameter="units"
            )
        if on_bad_row not in ("raise", "skip"):
            raise InputError(f"on_bad_row must be 'raise' or 'skip', got {on_bad_row!r}", parameter="on_bad_row")
        if delimiter is not None and not isinstance(delimiter, str):
            raise InputError("delimiter must be a string", parameter="delimiter")
        if delimiter in ("\\t", "tab"):
            delimiter = "\t"
        if not isinstance(comment, str) or len(comment) != 1:
            raise InputError("comment must be a single character", parameter="comment")
        super().__init__(
            path,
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
        )
        if not os.path.exists(self.path):
            raise InputError("no such file", file=self.path)

    @classmethod
    def guess_can_open(cls, path) -> bool:
        return super().guess_can_open(path)

    # -- parsing -------------------------------------------------------
    def _rows(self):
        """Yield (line_number, fields) of the non-comment, non-blank lines."""
        comment = self.options["comment"]
        delimiter = self.options["delimiter"]
        with _open_text(self.path) as handle:
            lines = ((n, line) for n, line in enumerate(handle, start=1))
            content = ((n, line) for n, line in lines if line.strip() and not line.lstrip().startswith(comment))
            first = next(content, None)
            if first is None:
                raise InputError("the file holds no table (only blank or comment lines)", file=self.path)
            if delimiter is None:
                delimiter = self._sniff(first[1])
            yield from self._split(first, delimiter)
            for item in content:
                yield from self._split(item, delimiter)

    @staticmethod
    def _sniff(line: str) -> str:
        counts = {d: line.count(d) for d in _DELIMITERS}
        best = max(counts, key=counts.get)
        return best if counts[best] > 0 else "whitespace"

    @staticmethod
    def _split(item, delimiter):
        number, line = item
        text = line.rstrip("\r\n")
        if delimiter == "whitespace":
            yield number, text.split()
        else:
            yield number, [field.strip() for field in next(csv.reader([text], delimiter=delimiter))]

    def _resolve(self, header: list[str], key: str, default_names: tuple[str, ...]) -> int | None:
        wanted = self.options[key]
        if wanted is None:
            lowered = [h.lower() for h in header]
            for name in default_names:
                if name in lowered:
                    return lowered.index(name)
            return None
        return self._column_index(header, wanted, key)

    def _column_index(self, header: list[str], wanted, key: str) -> int:
        if isinstance(wanted, (int, np.integer)) and not isinstance(wanted, bool):
            if not 1 <= wanted <= len(header):
                raise InputError(
                    f"column number {wanted} out of range: the table has {len(header)} columns",
                    file=self.path, parameter=key,
                )
            return int(wanted) - 1
        if isinstance(wanted, str) and wanted.isdigit() and wanted not in header:
            return self._column_index(header, int(wanted), key)
        if wanted not in header:
            raise InputError(
                f"no column {wanted!r}; the columns are: {', '.join(header)}", file=self.path, parameter=key
            )
        return header.index(wanted)

    def _force_index(self, header: list[str], sample: list[list[str]]) -> int:
        if self.options["force_column"] is not None:
            return self._column_index(header, self.options["force_column"], "force_column")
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
            file=self.path, parameter="force_column",
        )

    def _read(self):
        rows = self._rows()
        first_line, first = next(rows)
        header_present = not all(_is_number(field) for field in first)
        if header_present:
            header = first
            buffered = []
        else:
            header = [str(i + 1) for i in range(len(first))]
            buffered = [(first_line, first)]
        if len(set(header)) != len(header):
            raise InputError("the header repeats a column name", file=self.path, line=first_line)
        rows_iter = _chain(buffered, rows)
        sample: list[list[str]] = []
        pending: list[tuple[int, list[str]]] = []
        for item in rows_iter:
            pending.append(item)
            sample.append(item[1])
            if len(sample) >= 50:
                break
        force_index = self._force_index(header, sample)
        optional = {
            "tangential_force": self._resolve(header, "tangential_column", ("tangential_force", "ft", "f_t")),
            "particle_i": self._resolve(header, "particle_i_column", ("particle_i", "id_i", "id1")),
            "particle_j": self._resolve(header, "particle_j_column", ("particle_j", "id_j", "id2")),
            "applied_load": self._resolve(header, "load_column", ("applied_load", "load")),
            "contact_x": self._resolve(header, "x_column", ("x",)),
            "contact_y": self._resolve(header, "y_column", ("y",)),
            "contact_z": self._resolve(header, "z_column", ("z",)),
        }
        if (optional["particle_i"] is None) != (optional["particle_j"] is None):
            raise InputError("particle ids need both particle_i and particle_j columns", file=self.path)
        run_index = None
        if self.options["run_column"] is not None:
            run_index = self._column_index(header, self.options["run_column"], "run_column")
        factor = FORCE_UNITS[self.options["units"]]
        skip = self.options["on_bad_row"] == "skip"
        runs: dict[str, dict[str, list]] = {}
        skipped: list[int] = []
        n_fields = len(header)
        force_name = header[force_index]

        def bad(line, message, column=None):
            if skip:
                skipped.append(line)
                return
            raise InputError(message, file=self.path, line=line, column=column)

        for line, fields in _chain(pending, rows_iter):
            if len(fields) != n_fields:
                bad(line, f"expected {n_fields} fields, found {len(fields)}")
                continue
            text = fields[force_index]
            if text == "":
                bad(line, "missing force value", force_name)
                continue
            try:
                force = float(text)
            except ValueError:
                bad(line, f"force {text!r} is not a number", force_name)
                continue
            if not math.isfinite(force):
                bad(line, f"force {text!r} is not finite", force_name)
                continue
            if force < 0:
                bad(line, f"force {text!r} is negative", force_name)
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
            run = fields[run_index] if run_index is not None else ""
            store = runs.setdefault(run, {"normal_force": [], "lines": [], **{k: [] for k in values}})
            store["normal_force"].append(force * factor)
            store["lines"].append(line)
            for key, value in values.items():
                store[key].append(value)

        if not runs:
            raise InputError("no valid force rows", file=self.path)
        snapshots = []
        for run, store in runs.items():
            snap: dict[str, Any] = {"normal_force": np.asarray(store["normal_force"])}
            if "tangential_force" in store:
                snap["tangential_force"] = np.asarray(store["tangential_force"]) * factor
            if "particle_i" in store:
                snap["particle_i"] = np.asarray(store["particle_i"]).astype(np.int64)
                snap["particle_j"] = np.asarray(store["particle_j"]).astype(np.int64)
            for axis in ("contact_x", "contact_y", "contact_z"):
                if axis in store:
                    snap[axis] = np.asarray(store[axis])
            if "applied_load" in store:
                loads = np.unique(store["applied_load"])
                if loads.size > 1:
                    raise InputError(
                        f"applied load varies within run {run!r} ({loads.min()} to {loads.max()})",
                        file=self.path, column=header[optional["applied_load"]],
                    )
                snap["applied_load"] = float(loads[0])
            snapshots.append(snap)
        attrs = {
            "input_file": os.path.abspath(self.path),
            "force_column": force_name,
            "force_units_in_file": self.options["units"],
            "skipped_rows": len(skipped),
            "skipped_lines": ",".join(map(str, skipped[:1000])),
        }
        if run_index is not None:
            attrs["runs"] = ",".join(runs)
            attrs["run_column"] = header[run_index]
        return from_snapshots(snapshots, source=self.name, source_options=self.options, attrs=attrs)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _chain(first, rest):
    yield from first
    yield from rest
