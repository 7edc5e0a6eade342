"""The ``mercurydpm`` source: contacts of MercuryDPM runs, from ``.fstat`` + ``.data`` or a ``.restart``.

``gs.load("run.restart", source="mercurydpm")`` reads the restart's state (one
snapshot: every interaction with its force, the walls, species and masses;
restart versions 1.0, 0.14 and the old version 3, whose contacts come from the
``.fstat`` written with it); ``gs.load("run.fstat")`` reads every output
time of the ``.fstat`` (one snapshot each) with its ``.data`` found beside it
by name (or ``data=``).  ``gs.load(path)`` recognises both without ``source=``.

The plugin, one job per module: :mod:`granstat_mercurydpm.fstat` and
:mod:`granstat_mercurydpm.datafile` (the frames of the two text files),
over granstat's :mod:`granstat.sources.rows` (rows of numbers, with their errors),
:mod:`granstat_mercurydpm._pairs` (the two rows of each pair, a numba kernel),
:mod:`granstat_mercurydpm.restart` (every restart version),
:mod:`granstat_mercurydpm.contacts` (one snapshot's physics),
:mod:`granstat_mercurydpm.walls` (walls named by their normals),
:mod:`granstat_mercurydpm.reader` (the dataset, in memory) and
:mod:`granstat_mercurydpm.lazy` (the same, dask-backed).  The formats and
MercuryDPM's own conventions are in ``tests/data/mercurydpm/SOURCES.md``.
"""

from __future__ import annotations

import os

from granstat.errors import InputError
from granstat.sources import ForceSource
from granstat.sources.reading import not_a_file
from granstat_mercurydpm.contacts import TENSILE_CHOICES
from granstat_mercurydpm.fstat import looks_like_fstat
from granstat_mercurydpm.lazy import read_lazy
from granstat_mercurydpm.reader import Config, companion, input_kind, read_eager
from granstat_mercurydpm.restart import restart_version

__all__ = ["MercuryDPMSource"]

TRUNCATED_CHOICES = ("raise", "drop")


class MercuryDPMSource(ForceSource):
    """Contacts of a MercuryDPM run (``.fstat`` + ``.data``, or a ``.restart`` of any version).

    Options
    -------
    path : str
        A ``.restart`` (one snapshot) or a ``.fstat`` (one snapshot per output time).
    data : str, optional
        The ``.data`` of a ``.fstat`` (default: the file beside it with the same name).
    fstat : str, optional
        The ``.fstat`` of a version-3 restart, which stores no interactions (default: beside it by name).
    tensile : {"clip", "drop", "raise"}
        Contacts with a negative normal force (viscous damping in a moving pack): the normal force is
        set to 0 (default; the force vector is kept as written), the contact left out, or refused.  The
        attribute ``tensile_contacts`` counts them.
    truncated : {"raise", "drop"}
        A last ``.fstat`` frame cut short (a run still writing): refused (default) or left out with a warning.
    length_unit, force_unit : float
        Metres per MercuryDPM length and newtons per MercuryDPM force (default 1: the numbers are taken as
        SI).  MercuryDPM has no units of its own; the self-tests are non-dimensional.
    chunks : {None, "snapshot"}
        ``"snapshot"``: a dask-backed dataset, one chunk per ``.fstat`` frame, read when computed
        (:mod:`granstat_mercurydpm.lazy`), for series larger than memory.
    """

    name = "mercurydpm"
    description = "MercuryDPM .fstat + .data output and .restart files (versions 3, 0.14, 1.0)"
    url = "https://www.mercurydpm.org"
    file_extensions = (".fstat", ".restart")
    file_options = ("data", "fstat")
    option_help = {
        "data": "the .data of a .fstat (default: beside it, same name)",
        "tensile": "negative normal forces: clip (default), drop or raise",
        "length_unit": "metres per MercuryDPM length unit (default 1)",
        "force_unit": "newtons per MercuryDPM force unit (default 1)",
    }

    def __init__(
        self,
        path=None,
        *,
        data: str | None = None,
        fstat: str | None = None,
        tensile: str = "clip",
        truncated: str = "raise",
        length_unit: float = 1.0,
        force_unit: float = 1.0,
        chunks: str | None = None,
    ) -> None:
        if tensile not in TENSILE_CHOICES:
            raise InputError(f"tensile must be one of {', '.join(TENSILE_CHOICES)}, got {tensile!r}",
                             parameter="tensile")
        if truncated not in TRUNCATED_CHOICES:
            raise InputError(f"truncated must be 'raise' or 'drop', got {truncated!r}", parameter="truncated")
        if chunks not in (None, "snapshot"):
            raise InputError(f"chunks must be None or 'snapshot', got {chunks!r}", parameter="chunks")
        for option, value in (("length_unit", length_unit), ("force_unit", force_unit)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or value == float("inf"):
                raise InputError(f"{option} must be a positive number, got {value!r}", parameter=option)
        super().__init__(path, data=_path(data, "data"), fstat=_path(fstat, "fstat"), tensile=tensile,
                         truncated=truncated, length_unit=float(length_unit), force_unit=float(force_unit),
                         chunks=chunks)
        for option, given in (("path", self.path), ("data", self.options["data"]), ("fstat", self.options["fstat"])):
            problem = None if given is None else not_a_file(given)
            if problem is not None:
                raise InputError(problem if option == "path" else f"{problem} (the {option} option)",
                                 file=given, parameter=None if option == "path" else option)
        kind = input_kind(self.path)
        if kind == "fstat" and data is None and fstat is None and self.path.endswith(".data"):
            raise InputError("give the .fstat (or a .restart) of the run, not its .data", file=self.path)
        fstat_path = self.options["fstat"]
        data_path = self.options["data"]
        if kind == "fstat":
            fstat_path = self.path
            data_path = data_path or companion(self.path, ".data")
            if not os.path.isfile(data_path):
                raise InputError(f"a .fstat is read with its .data (positions and radii), and there is no "
                                 f"{data_path}: pass data=", file=self.path, parameter="data")
        elif kind == "restart3":
            fstat_path = fstat_path or companion(self.path, ".fstat")
            if not os.path.isfile(fstat_path):
                raise InputError(f"a version-3 restart stores no interactions: their forces are in the .fstat "
                                 f"written with it, and there is no {fstat_path}: pass fstat=", file=self.path,
                                 parameter="fstat")
        #: The checked options the readers take (:class:`granstat_mercurydpm.reader.Config`).
        self.config = Config(kind=kind, path=self.path, fstat=fstat_path, data=data_path, tensile=tensile,
                             truncated=truncated, length_unit=float(length_unit), force_unit=float(force_unit))

    @classmethod
    def guess_can_open(cls, path) -> bool:
        text = os.fspath(path)
        if not text.lower().endswith(cls.file_extensions):
            return False
        try:
            with open(text, "rb") as handle:
                head = handle.read(512)
        except OSError:
            return False
        first = head.split(b"\n", 1)[0].decode("ascii", "replace")
        return restart_version(first) is not None or looks_like_fstat(head)

    def _read(self):
        if self.options["chunks"] is not None:
            return read_lazy(self)
        return read_eager(self.config, source=self.name, source_options=self.options)


def _path(value, option):
    if value is None:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise InputError(f"{option} must be the path of a file", parameter=option)
    return os.fspath(value)
