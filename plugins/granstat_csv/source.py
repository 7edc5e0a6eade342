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

The plugin, one job per module: :mod:`granstat_csv.source` (this class: the
options and their checks), :mod:`granstat_csv.files` (paths and patterns to
files), :mod:`granstat_csv._table` (lines to fields),
:mod:`granstat_csv.columns` (which column holds what),
:mod:`granstat_csv.rows` (one table's rows checked and gathered by run),
:mod:`granstat_csv.runs` (runs to snapshots, metadata and attributes),
:mod:`granstat_csv.metadata` and :mod:`granstat_csv.calibration`.
"""

from __future__ import annotations

import os

from granstat.dataset import from_snapshots
from granstat.errors import InputError
from granstat.sources import ForceSource

from ._table import FORCE_UNITS
from .files import expand_paths
from .metadata import parse_metadata_columns
from .presets import preset_options
from .runs import read_tables

__all__ = ["CSVSource", "FORCE_UNITS"]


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
    preset : str, optional
        Column names of an engine's table export (:data:`granstat_csv.presets.PRESETS`:
        ``"pfc"``); a column option given wins.
    """

    name = "csv"
    description = "Tables of measured contact forces (CSV, TSV, whitespace), one row a contact"
    url = "https://granstat.readthedocs.io/en/latest/sources.html#csv"
    file_extensions = (".csv", ".tsv", ".csv.gz", ".tsv.gz")
    several_paths = True
    file_options = ("calibration", "metadata")
    #: Spreadsheets save CSV with a byte-order mark ("CSV UTF-8"): the tables are read with or without one.
    byte_order_mark = True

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
        preset: str | None = None,
    ) -> None:
        recipe = preset_options(preset)  # a column option given wins over the preset's
        force_column = recipe.get("force_column") if force_column is None else force_column
        tangential_column = recipe.get("tangential_column") if tangential_column is None else tangential_column
        particle_i_column = recipe.get("particle_i_column") if particle_i_column is None else particle_i_column
        particle_j_column = recipe.get("particle_j_column") if particle_j_column is None else particle_j_column
        x_column = recipe.get("x_column") if x_column is None else x_column
        y_column = recipe.get("y_column") if y_column is None else y_column
        z_column = recipe.get("z_column") if z_column is None else z_column
        if units is not None and (not isinstance(units, str) or units not in FORCE_UNITS):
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
        metadata_columns = parse_metadata_columns(metadata_columns)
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
            calibration=calibration,
            mark_column=mark_column,
            outside_calibration=outside_calibration,
            mark_units=mark_units,
            metadata=metadata,
            metadata_columns=metadata_columns or None,
            preset=preset,
        )
        self.files = expand_paths(self.paths)

    def _read(self):
        snapshots, attrs = read_tables(self.files, self.options)
        # validated once by ForceSource.read, which names the file in what it refuses
        return from_snapshots(snapshots, source=self.name, source_options=self.options, attrs=attrs, check=False)
