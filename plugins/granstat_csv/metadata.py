"""Run metadata of experimental tables: sidecar files and metadata columns.

Keys (the same in sidecars and as column names):

==================  =====================  =============================================
key                 value                  goes to
==================  =====================  =============================================
``applied_load``    number in N, or a      snapshot variable ``applied_load`` (N)
                    string with units
                    (``"0.8 kN"``)
``bead_diameter``   number in m, or a      snapshot variable ``bead_diameter`` (m), and
                    string with units      the attribute ``bead_diameter`` when equal
                    (``"4.76 mm"``)        in every run
``material``        string                 attribute ``material``
``container``       string                 attribute ``container``
any other key       string, number, bool   attribute of the same name
==================  =====================  =============================================

A sidecar is TOML (``<table file>.meta.toml``) or JSON (``<table
file>.meta.json``) next to the table, or any such file given with the source
option ``metadata=``.  Its top-level keys apply to every run of the table; a
table ``[runs.<label>]`` (JSON: ``"runs": {"<label>": {...}}``) applies to
the run with that label only.  A string or number that differs between runs
is stored as ``<key>_per_snapshot`` (a JSON list, one entry per snapshot)
instead of ``<key>``.

Values given twice (a sidecar and ``metadata=``, a column and a sidecar) must
agree (:func:`merge_metadata`, :func:`check_agreement`; floats to 1e-12
relative, so ``"4.76 mm"`` equals ``0.00476``).
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from typing import Any

from ._table import FORCE_UNITS, LENGTH_UNITS
from granstat.errors import InputError
from granstat.sources import reading

__all__ = ["METADATA_KEYS", "RESERVED_ATTRS", "find_sidecar", "read_sidecar", "check_value", "parse_metadata_columns",
           "same_value", "merge_metadata", "check_agreement", "metadata_attrs"]

#: Documented keys and their kinds.
METADATA_KEYS: dict[str, str] = {
    "applied_load": "force",
    "bead_diameter": "length",
    "material": "text",
    "container": "text",
}
#: Attributes a metadata key may not overwrite (provenance and the source's own bookkeeping).
RESERVED_ATTRS = frozenset(
    {
        "Conventions", "title", "source", "source_options", "granstat_version", "created", "history",
        "input_file", "input_files", "force_column", "force_units_in_file", "skipped_rows", "skipped_lines",
        "runs", "run_column", "snapshot_file_index", "metadata_files", "mark_column", "mark_units",
        "measurement", "outside_calibration",
    }
)
#: Attribute prefixes a metadata key may not use.
RESERVED_PREFIXES = ("calibration_", "clipped_", "granstat")
_QUANTITY = re.compile(r"^\s*([-+0-9.eE]+)\s*([A-Za-z]+)?\s*$")


def find_sidecar(path: str) -> str | None:
    """``<path>.meta.toml`` or ``<path>.meta.json`` if one exists (both: an error)."""
    found = [p for p in (path + ".meta.toml", path + ".meta.json") if os.path.exists(p)]
    if len(found) > 1:
        raise InputError("two metadata sidecars (.meta.toml and .meta.json); keep one", file=found[0])
    return found[0] if found else None


def check_value(key: str, value: Any, *, file: str | None, line: int | None = None, column: str | None = None):
    """Validate one metadata value and convert it to SI (N, m); return it."""
    where = {"file": file, "line": line, "column": column}
    kind = METADATA_KEYS.get(key)
    if kind in ("force", "length"):
        units = FORCE_UNITS if kind == "force" else LENGTH_UNITS
        si = "N" if kind == "force" else "m"
        factor = 1.0
        if isinstance(value, str):
            match = _QUANTITY.match(value)
            if not match:
                raise InputError(f"{key} {value!r} is not a number with optional units ({', '.join(units)})", **where)
            number, unit = match.groups()
            try:
                value = float(number)
            except ValueError:
                raise InputError(f"{key} {number!r} is not a number", **where) from None
            if unit is not None:
                if unit not in units:
                    raise InputError(f"unknown units {unit!r} for {key}; use one of {', '.join(units)}", **where)
                factor = units[unit]
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{key} must be a number ({si}) or a string with units, got {value!r}", **where)
        value = float(value) * factor
        if not math.isfinite(value):
            raise InputError(f"{key} {value!r} is not finite", **where)
        if kind == "force" and value < 0:
            raise InputError(f"{key} {value!r} N is negative", **where)
        if kind == "length":
            if value <= 0:
                raise InputError(f"{key} {value!r} m must be positive", **where)
            if value > 0.5:
                raise InputError(
                    f"{key} {value!r} m is larger than 0.5 m: give metres, or units such as '4.76 mm'", **where
                )
        return value
    if kind == "text":
        if not isinstance(value, str):
            raise InputError(f"{key} must be a string, got {value!r}", **where)
        return value
    if key in RESERVED_ATTRS or key.startswith(RESERVED_PREFIXES) or key.endswith("_per_snapshot"):
        raise InputError(f"metadata key {key!r} is reserved (it would overwrite granstat's own attribute)", **where)
    if not re.match(r"^[A-Za-z][A-Za-z0-9_]*$", key):
        raise InputError(f"metadata key {key!r} is not a valid attribute name (letters, digits, _)", **where)
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (str, int, float)):
        return value
    raise InputError(f"metadata {key!r} must be a string, number or boolean, got {type(value).__name__}", **where)


def read_sidecar(path: str) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Read a TOML or JSON sidecar: (keys for every run, {run label: keys for that run})."""
    if not os.path.exists(path):
        raise InputError("metadata file does not exist", file=path, parameter="metadata")
    try:
        with reading(path):
            # utf-8-sig: a byte-order mark at the top (what spreadsheets and some editors save) is read as none,
            # as the tables beside the sidecar are (the csv source's byte_order_mark)
            if path.endswith(".json"):
                with open(path, encoding="utf-8-sig") as handle:
                    content = json.load(handle)
            else:
                with open(path, encoding="utf-8-sig") as handle:
                    content = tomllib.loads(handle.read())
    except json.JSONDecodeError as error:
        raise InputError(f"not valid JSON: {error.msg}", file=path, line=error.lineno) from None
    except UnicodeDecodeError as error:  # a ValueError too: before the branch below
        raise InputError(f"not UTF-8 text: {error}", file=path) from None
    except ValueError as error:  # tomllib.TOMLDecodeError is a ValueError; its message has the line
        line = re.search(r"line (\d+)", str(error))
        kind = "JSON" if path.endswith(".json") else "TOML"  # a JSON number past Python's digit limit, too
        raise InputError(f"not valid {kind}: {error}", file=path, line=int(line.group(1)) if line else None) from None
    if not isinstance(content, dict):
        raise InputError("metadata must be a table of keys (a JSON object)", file=path)
    common: dict[str, Any] = {}
    per_run: dict[str, dict[str, Any]] = {}
    for key, value in content.items():
        if key == "runs":
            if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()):
                raise InputError("'runs' must be a table of tables, one per run label", file=path)
            for label, keys in value.items():
                per_run[str(label)] = {k: check_value(k, v, file=path) for k, v in keys.items()}
            continue
        common[key] = check_value(key, value, file=path)
    return common, per_run


def parse_metadata_columns(value) -> dict[str, str | int]:
    """The ``metadata_columns`` option as {key: column}: from a dict, ``"key=column,..."`` or a list of such items."""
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


def same_value(a, b) -> bool:
    """Equal metadata values (floats to 1e-12 relative, so 4.76 mm equals 0.00476 m)."""
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12)
    return a == b


def check_agreement(key, old, new, file, line, column) -> None:
    """Refuse a value ``new`` of ``key`` (from a table's column or row) that differs from the metadata file's ``old``."""
    if old is None:
        return
    if not same_value(old, new):
        raise InputError(
            f"metadata {key!r} is {new!r} here but {old!r} in the metadata file; they must agree",
            file=file, line=line, column=column,
        )


def merge_metadata(sources: list[tuple[dict[str, Any], str | None]]) -> dict[str, Any]:
    """Merge (entries, file) pairs in order; a key given twice with different values is refused naming both files."""
    merged: dict[str, Any] = {}
    origin: dict[str, str | None] = {}
    for entries, path in sources:
        for key, value in entries.items():
            if key in merged:
                old = merged[key]
                if not same_value(old, value):
                    raise InputError(
                        f"metadata {key!r} is {value!r} here but {old!r} in {origin[key]}; they must agree",
                        file=path,
                    )
            merged[key] = value
            origin[key] = path
    return merged


def metadata_attrs(per_snapshot: list[dict[str, Any]]) -> dict[str, Any]:
    """Attributes from per-snapshot metadata: ``key`` when equal everywhere, else ``key_per_snapshot``."""
    attrs: dict[str, Any] = {}
    keys = sorted({k for meta in per_snapshot for k in meta} - {"applied_load"})
    for key in keys:
        values = [meta.get(key) for meta in per_snapshot]
        if all(v is not None for v in values) and all(same_value(v, values[0]) for v in values):
            attrs[key] = values[0]
        else:
            attrs[f"{key}_per_snapshot"] = json.dumps(values)
    return attrs
