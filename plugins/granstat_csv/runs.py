"""Runs into snapshots: the ``csv`` source's assembly of every table's runs, metadata and attributes.

Each run of each table becomes one snapshot, in order (files in the order
given, runs in order of first appearance).  A run's label is its run-column
value; with several files, the file's label (:func:`granstat_csv.files.file_labels`),
or ``<file label>/<run>`` when the files have run columns as well.

A snapshot's metadata is merged from, in order: the ``metadata=`` file's
common keys, the table's sidecar's common keys, the per-run keys of both
(under any of the run's names), and the table's metadata columns; values
given twice must agree.  Forces are converted to N; marks go through the
calibration (:meth:`granstat_csv.calibration.Calibration.force_at`).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np

from granstat.errors import InputError

from ._table import FORCE_UNITS
from .calibration import Calibration, read_calibration
from .files import file_labels
from .metadata import check_agreement, check_value, find_sidecar, merge_metadata, metadata_attrs, read_sidecar
from .rows import read_runs

__all__ = ["read_tables", "run_snapshot", "dataset_attrs"]


def read_tables(files: list[str], options: dict) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Read every table of ``files`` with the ``csv`` source's ``options``: (snapshots, dataset attributes).

    The snapshots are the dicts :func:`granstat.dataset.from_snapshots` takes.
    """
    factor = FORCE_UNITS[options["units"] or "N"]
    calibration = None
    if options["calibration"] is not None:
        calibration = read_calibration(options["calibration"], comment=options["comment"], force_factor=factor)
    explicit_file = options["metadata"]
    explicit = read_sidecar(explicit_file) if explicit_file else ({}, {})
    multi = len(files) > 1
    labels_of_files = file_labels(files)
    skipped: list[tuple[str, int]] = []
    clipped: dict[str, Any] = {"below": 0, "above": 0, "lines": []}
    snapshots: list[dict[str, Any]] = []
    labels: list[str] = []
    snapshot_files: list[int] = []
    metadata_per_snapshot: list[dict[str, Any]] = []
    metadata_files: list[str] = [explicit_file] if explicit_file else []
    infos = []
    all_names: set[str] = set()
    for file_index, path in enumerate(files):
        runs, info = read_runs(path, options, calibration, skipped, clipped)
        if not runs:  # with several files, an empty one would silently lose a run
            raise InputError("no valid force rows" if calibration is None else "no valid mark rows", file=path)
        infos.append(info)
        sidecar_path = find_sidecar(path)
        sidecar = read_sidecar(sidecar_path) if sidecar_path else ({}, {})
        if sidecar_path:
            metadata_files.append(sidecar_path)
        common = merge_metadata([(explicit[0], explicit_file), (sidecar[0], sidecar_path)])
        file_label = labels_of_files[file_index]
        run_names = []
        for run, store in runs:
            label = f"{file_label}/{run}" if multi and info["run_column"] else (file_label if multi else run)
            names = {label, run} | ({file_label} if multi else set())
            run_names.append(names)
            per_run = [
                (entries[name], origin)
                for entries, origin in ((explicit[1], explicit_file), (sidecar[1], sidecar_path))
                for name in sorted(n for n in names if n in entries)
            ]
            meta = {**common, **merge_metadata(per_run)}
            for key, (text, suffix, line, column) in store["metadata"].items():
                value = check_value(key, text + suffix, file=path, line=line, column=column)
                check_agreement(key, meta.get(key), value, path, line, column)
                meta[key] = value
            snap = run_snapshot(path, store, calibration, info, run, options["mark_units"])
            if "applied_load" in snap:
                check_agreement("applied_load", meta.get("applied_load"), snap["applied_load"], path, None,
                                info["load_column"])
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
        _refuse_unknown_runs(sidecar[1], file_names, sidecar_path, "this table has no such run")
    _refuse_unknown_runs(explicit[1], all_names, explicit_file, "no table has such a run")
    attrs = dataset_attrs(files, infos, labels, snapshot_files, skipped, clipped, calibration, options)
    attrs.update(metadata_attrs(metadata_per_snapshot))
    if metadata_files:
        attrs["metadata_files"] = json.dumps([os.path.abspath(p) for p in metadata_files])
    return snapshots, attrs


def _refuse_unknown_runs(per_run: dict, names: set[str], file: str | None, missing: str) -> None:
    """Refuse metadata (of ``file``) for a run label that is none of the runs' ``names``."""
    unknown = sorted(set(per_run) - names)
    if unknown:
        raise InputError(
            f"metadata for run {unknown[0]!r}, but {missing} (runs: {', '.join(sorted(names)) or 'none'})",
            file=file,
        )


def run_snapshot(path: str, store: dict, calibration: Calibration | None, info: dict, run: str,
                 mark_units: str) -> dict[str, Any]:
    """One run's snapshot: forces in N (from the file's unit, or from marks through the calibration), the
    optional per-contact variables, and the run's applied load (constant within the run, finite, >= 0)."""
    factor = info["factor"]
    values = np.asarray(store["value"], dtype=np.float64)
    snap: dict[str, Any] = {}
    if calibration is None:
        snap["normal_force"] = _in_newtons(values, factor, info, path, "normal_force")
    else:
        force = calibration.force_at(values)
        if not np.all(np.isfinite(force)):  # cannot happen after the range check; never pass NaN on
            raise InputError("calibration returned a non-finite force", file=path)
        snap["normal_force"] = np.maximum(force, 0.0)
        snap["mark_measure"] = (values, {"units": mark_units, "long_name": f"mark {info['value_name']}"})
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
        snap["tangential_force"] = _in_newtons(np.asarray(store["tangential_force"], dtype=np.float64), factor,
                                               info, path, "tangential_force")
    if "particle_i" in store:
        snap["particle_i"] = _ids(store["particle_i"], path, "particle_i")
        snap["particle_j"] = _ids(store["particle_j"], path, "particle_j")
    for axis in ("contact_x", "contact_y", "contact_z", "branch_x", "branch_y", "branch_z"):
        if axis in store:
            snap[axis] = np.asarray(store[axis], dtype=np.float64)
    for axis in ("force_x", "force_y", "force_z"):
        if axis in store:
            snap[axis] = _in_newtons(np.asarray(store[axis], dtype=np.float64), factor, info, path, axis)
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


def dataset_attrs(files: list[str], infos: list[dict], labels: list[str], snapshot_files: list[int],
                  skipped: list, clipped: dict, calibration: Calibration | None, options: dict) -> dict[str, Any]:
    """The dataset attributes: input file(s), the force or mark column, units, skipped rows and clipped
    marks (their lines, ``file:line`` with several files, at most 1000), run labels and columns."""
    multi = len(files) > 1
    value_names = sorted({info["value_name"] for info in infos})
    attrs: dict[str, Any] = {}
    if multi:
        attrs["input_files"] = json.dumps([os.path.abspath(p) for p in files])
        attrs["snapshot_file_index"] = np.asarray(snapshot_files, dtype=np.int64)
        skipped_text = [f"{os.path.basename(p)}:{line}" for p, line in skipped]
    else:
        attrs["input_file"] = os.path.abspath(files[0])
        skipped_text = [str(line) for _, line in skipped]
    if calibration is None:
        attrs["force_column"] = ",".join(value_names)
    else:
        attrs["measurement"] = "marks converted to forces through a calibration curve"
        attrs["mark_column"] = ",".join(value_names)
        attrs["mark_units"] = options["mark_units"]
        attrs["outside_calibration"] = options["outside_calibration"]
        attrs.update(calibration.attrs())
        if options["outside_calibration"] == "clip":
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


def _in_newtons(values: np.ndarray, factor: float, info: dict, path: str, name: str) -> np.ndarray:
    """``values * factor`` (N); a value that is finite in the file but overflows in newtons is refused as such."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = values * factor
    overflow = np.isfinite(values) & ~np.isfinite(out)
    if overflow.any():
        first = int(np.argmax(overflow))
        raise InputError(f"{int(overflow.sum())} {name} value(s) overflow when converted from "
                         f"{info.get('unit', 'the file unit')} to N (the first: {float(values[first]):g}, row {first + 1} "
                         f"of the run)", file=path, parameter=name)
    return out


def _ids(values, path: str, name: str) -> np.ndarray:
    """Particle ids as int64; an id that does not fit in int64 is refused naming it (never wrapped round)."""
    array = np.asarray(values)
    if array.dtype.kind in "iu" and array.dtype.itemsize <= 8 and array.dtype != np.uint64:
        return array.astype(np.int64)
    if array.dtype.kind == "O":  # Python ints of any size
        big = [v for v in array.tolist() if not (-2**63 <= int(v) < 2**63)]
        if big:
            raise InputError(f"{name}: the id {big[0]} does not fit in a 64-bit integer", file=path, parameter=name)
        return array.astype(np.int64)
    limit = float(2**63)
    floats = array.astype(np.float64)
    bad = ~np.isfinite(floats) | (floats >= limit) | (floats < -limit)
    if bad.any():
        raise InputError(f"{name}: the id {float(floats[int(np.argmax(bad))]):g} does not fit in a 64-bit integer",
                         file=path, parameter=name)
    return array.astype(np.int64)
