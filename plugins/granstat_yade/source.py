"""The ``yade`` source: contacts of a YADE scene from the files its users write.

Read:

* the ``O.interactions`` text (``# id1 id2 fn_x fn_y fn_z fs_x ... penetrationDepth``,
  :mod:`granstat_yade.text`) with its bodies table (``bodies=``, found as
  ``<base>-bodies.txt`` beside ``<base>-interactions.txt``) or a ``textExt``
  sphere file;
* ``export.VTKExporter`` files (``exportInteractions`` or
  ``exportContactPoints`` legacy ``.vtk``, with the ``exportSpheres`` file)
  and ``VTKRecorder`` files (``intrs.<iter>.vtp`` with ``spheres.<iter>.vtu``),
  through Kitware's ``vtk`` package (:mod:`granstat_yade.vtkfiles`; an
  optional dependency, ``pip install granstat[yade]``);
* a series: a path with ``*`` (one snapshot per file, in the order of the
  numbers in the names, each with its companion spheres file), lazily with
  ``chunks="snapshot"``.

Inside YADE itself, :func:`granstat_yade.live.from_yade` turns the live
``O`` into the same dataset.  See :mod:`granstat_yade.contacts` for the
conventions (YADE's force is on id2; walls named by their normals).
"""

from __future__ import annotations

import os

import numpy as np

from granstat.dataset import SNAPSHOT_VARIABLES, from_ragged
from granstat.errors import InputError
from granstat.sources import ForceSource
from granstat.sources.boxes import BOX_ATTRIBUTE
from granstat.sources.contacts import check_tensile
from granstat.sources.series import existing_files, file_token, pair_by_step, series_dataset
from granstat_yade.contacts import wall_names
from granstat_yade.files import VTK_EXTENSIONS, expand
from granstat_yade.reader import Snapshot, particles_path, read_particles, read_snapshot
from granstat_yade.text import sniff_text

__all__ = ["YadeSource"]


class YadeSource(ForceSource):
    """Contact forces of a YADE scene (see the module docstring).

    Options
    -------
    bodies : str, optional
        The bodies table (``id shape x y z radius mass ...``), a ``textExt``
        sphere file or a VTK spheres file (``.vtk``/``.vtu``), or a ``*``
        pattern matching one per interactions file.  Default: the file
        YADE's naming puts beside the interactions file.
    spheres : str, optional
        The same as ``bodies`` (the name VTK users expect); give one of the two.
    first_id : int, optional
        The body id of the first sphere of a spheres file without ids
        (``textExt`` ``x_y_z_r``: the spheres in body order).
    walls : dict or str, optional
        Boundary body id -> wall name (``"0=bottom 1=left"``); default named
        by their normals.
    tensile : {"clip", "drop", "raise"}
        Interactions whose normal force is attractive (cohesive laws): set to
        0 and counted, dropped, or an error.
    chunks : {None, "snapshot"}
        ``"snapshot"``: a lazy dataset, one dask chunk per file of a series.
    """

    name = "yade"
    description = "YADE O.interactions text, export.VTKExporter and VTKRecorder files, textExt spheres"
    url = "https://yade-dem.org/doc/yade.export.html"
    file_extensions = (".txt", ".vtk", ".vtp")
    requires = ()
    file_options = ("bodies", "spheres")
    option_help = {
        "bodies": "the bodies table or spheres file (default: the one beside the interactions file)",
        "tensile": "attractive normal forces: clip (to 0), drop or raise",
    }

    def __init__(self, path=None, *, bodies: str | None = None, spheres: str | None = None,
                 first_id: int | None = None, walls=None, tensile: str = "clip", chunks: str | None = None) -> None:
        if bodies is not None and spheres is not None:
            raise InputError("give bodies= or spheres=, not both (they name the same file)", parameter="spheres")
        if first_id is not None and not _is_body_id(first_id):
            raise InputError(f"first_id must be a body id (an integer >= 0), got {first_id!r}", parameter="first_id")
        if chunks not in (None, "snapshot"):
            raise InputError(f"chunks must be None or 'snapshot', got {chunks!r}", parameter="chunks")
        super().__init__(path, bodies=bodies, spheres=spheres, first_id=first_id, walls=walls,
                         tensile=check_tensile(tensile), chunks=chunks)
        self._walls = wall_names(walls)
        self._files = expand(self.path)
        given = bodies if bodies is not None else spheres
        parameter = "bodies" if bodies is not None else "spheres"
        if given is not None:
            existing_files(given, parameter)
        if given is not None and any(c in os.fspath(given) for c in "*?["):
            particles = expand(os.fspath(given), parameter=parameter)
            if len(particles) == 1 and len(self._files) > 1:  # one bodies file for many frames: not YADE's output
                raise InputError(f"1 {parameter} file for {len(self._files)} interactions files", parameter=parameter)
            self._frames = pair_by_step(self._files, particles, parameter=parameter, what="interactions files")
        else:
            self._frames = [(f, particles_path(f, given)) for f in self._files]
        #: Tensile contacts met (clipped or dropped), per snapshot read.
        self.tensile_counts: list[int] = []

    @classmethod
    def guess_can_open(cls, path) -> bool:
        if isinstance(path, (list, tuple)):
            return False
        text = os.fspath(path)
        lower = os.path.basename(text).lower()
        if lower.endswith(".txt"):
            return sniff_text(text) == "interactions"
        if lower.endswith(VTK_EXTENSIONS[:2]):  # .vtk, .vtp: YADE's interactions names
            return any(word in lower for word in ("-intrs-", "-cps-", "intrs.")) or _yade_comment(text)
        return False

    def _read_one(self, frame):
        first = self.__dict__.pop("_first", None)
        if first is not None and first[0] == frame:  # the snapshot _read has just read for the bodies
            return first[1]
        path, particles = frame
        snap, _ = read_snapshot(path, particles, first_id=self.options["first_id"], tensile=self.options["tensile"],
                                walls=self._walls, tensile_count=self.tensile_counts)
        return snap

    def _read(self):
        path, particles = self._frames[0]
        lazy = self.options["chunks"] == "snapshot"
        snap, bodies = read_snapshot(path, particles, first_id=self.options["first_id"],
                                     tensile=self.options["tensile"], walls=self._walls,
                                     tensile_count=self.tensile_counts)
        if not lazy and len(self._frames) > 1:
            self._first = (self._frames[0], snap)
        attrs = {"yade_force_convention": "YADE's i.phys forces are on id2; particle_i is id2 (or id1 when id2 is a "
                                          "boundary, the force then reversed)",
                 "particle_id_offset": 1, "particle_id_note": "particle_id = YADE body id + 1",
                 BOX_ATTRIBUTE: YADE_BOX if "box_lower" in snap else YADE_NO_BOX}
        if not lazy and len(self._frames) == 1:  # one file: the snapshot's columns are the dataset's
            if not isinstance(snap, Snapshot):  # arrays that may share memory with the table's: copied
                return series_dataset(self._frames, lambda _: snap, source=self.name, source_options=self.options,
                                      particles=self._particles(bodies), attrs=attrs)
            scalars = {name: np.asarray([snap.pop(name)]) for name in list(snap)
                       if name in SNAPSHOT_VARIABLES or name.startswith("box_")}
            return from_ragged(snap, [snap["normal_force"].size], scalars=scalars, source=self.name,
                               source_options=self.options, particles=self._particles(bodies), attrs=attrs,
                               check=False)
        return series_dataset(self._frames, self._read_one, source=self.name, source_options=self.options,
                              particles=self._particles(bodies), attrs=attrs,
                              lazy=lazy, token=file_token([f for pair in self._frames for f in pair if f]))

    def _particles(self, first) -> dict:
        """The spheres: ids, radii and masses of the first snapshot, positions of each (snapshot, particle)."""
        out = first.particles()
        if len(self._frames) == 1:
            return out
        ids = out["particle_id"]
        positions = {axis: [out[axis]] for axis in "xyz"}
        for path, particles in self._frames[1:]:
            bodies = read_particles(particles, first_id=self.options["first_id"] if self.options["first_id"]
                                    is not None else int(ids[0]) if ids.size else 0)
            spheres = bodies.particles()
            if spheres["particle_id"].shape != ids.shape or np.any(spheres["particle_id"] != ids):
                raise InputError("the spheres differ from those of the first file of the series (granstat keeps one "
                                 "set of particles)", file=particles)
            for axis in "xyz":
                positions[axis].append(spheres[axis])
        for axis in "xyz":
            out[axis] = np.vstack(positions[axis])
        return out


YADE_BOX = ("the positions of the plane boundaries the contacts touch (Wall, Facet bodies: state.pos lies on the "
            "plane; a Box body's is its centre and is passed over), not periodic (YADE's files carry no cell); an "
            "axis without a boundary unknown (NaN)")
YADE_NO_BOX = ("none: the files give no position of a plane boundary the contacts touch (none touched, or a textExt "
               "or VTK spheres file, which lists the spheres only), and YADE's files carry no periodic cell "
               "(box_lower/box_upper/box_periodic left out)")


def _yade_comment(path: str) -> bool:
    try:
        with open(path, "rb") as handle:
            head = handle.read(200)
    except OSError:
        return False
    return head.startswith(b"# vtk DataFile") and b"YADE" in head.split(b"\n", 2)[1] if b"\n" in head else False


def _is_body_id(value) -> bool:
    """Whether ``value`` is a whole number >= 0 (not a bool): ``first_id``'s values; anything else, a word or NaN
    included, is not."""
    if isinstance(value, bool):
        return False
    try:
        return int(value) == value and value >= 0
    except (TypeError, ValueError, OverflowError):
        return False
