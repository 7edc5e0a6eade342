"""Small example files that ship with granstat, as scikit-image's ``data`` module ships images.

The gallery and the quickstart read these; each function returns the path of
a file or a folder inside the installed package, so an example runs the same
from a source checkout, an installed wheel or a notebook anywhere.

============================  ===============================================================
function                      what it is
============================  ===============================================================
:func:`synthetic_forces`      a SYNTHETIC table of contact forces (q-model k = 3 samples, three
                              runs; ``tools/make_synthetic_csv.py``)
:func:`carbon_paper`          a SYNTHETIC carbon-paper experiment: three runs of marks, two
                              calibration curves, run metadata and the true forces
                              (``tools/make_carbon_paper_example.py``, docs/sources_csv.md)
:func:`lammps_pack`           a 2D pack of 320 steel spheres run by LAMMPS: ``dump local`` files
                              of ``pair_style granular`` and ``gran/hooke/history`` with their
                              atom companions, and the input script ``in.pack``
:func:`liggghts_pack`         the same pack run by LIGGGHTS (Hertz contacts): ``dump local`` of
                              ``compute pair/gran/local``, its atom companion and ``in.pack``
:func:`mercurydpm_run`        two MercuryDPM self-tests (BSD-3, notice beside them): a 2D
                              ``.fstat`` + ``.data`` series and its ``.restart``, and the
                              restart of a static 3D cubic pack
:func:`yade_pack`             400 spheres settled by YADE in a box with five walls: the
                              ``O.interactions`` text, the bodies table and YADE's own numbers
:func:`deme_contact_pairs`    DEM-Engine's own example contact file (two contacts, BSD-3)
============================  ===============================================================

The LAMMPS and LIGGGHTS files are copies of the test fixtures of
``tests/data/lammps`` and ``tests/data/liggghts`` (made by the real engines;
``regenerate.sh`` there), the MercuryDPM files of ``tests/data/mercurydpm``, the
YADE and DEM-Engine files copies of those of ``tests/data/yade`` and
``tests/data/deme`` (their origins and licences in the ``NOTICE.md`` beside
them); the test suite checks that the copies are the same bytes.

>>> import granstat as gs
>>> ds = gs.load(gs.data.synthetic_forces(), run_column="run")   # doctest: +SKIP
"""

from __future__ import annotations

import pathlib

from granstat.errors import InputError

__all__ = ["data_dir", "file", "names", "synthetic_forces", "carbon_paper", "lammps_pack", "liggghts_pack",
           "mercurydpm_run", "yade_pack", "deme_contact_pairs"]

_HERE = pathlib.Path(__file__).resolve().parent


def data_dir() -> pathlib.Path:
    """The folder that holds the shipped files (the installed ``granstat/data``)."""
    return _HERE


def names() -> list[str]:
    """Every shipped file, as a path relative to :func:`data_dir` (``/``-separated), sorted."""
    return sorted(p.relative_to(_HERE).as_posix() for p in _HERE.rglob("*")
                  if p.is_file() and p.suffix not in (".py", ".pyc"))


def file(name: str) -> pathlib.Path:
    """The shipped file ``name`` (as :func:`names` lists it, e.g. ``"lammps/in.pack"``).

    Raises
    ------
    granstat.InputError
        ``name`` is not one of the shipped files (the message lists them).
    """
    if name not in names():
        raise InputError(f"granstat ships no file {name!r}; it ships: {', '.join(names())}", parameter="name")
    return _HERE / name


def synthetic_forces() -> pathlib.Path:
    """A SYNTHETIC CSV table of normal forces (N): columns ``run``, ``x``, ``y``, ``normal_force``.

    Three runs of q-model (k = 3) samples with mean 12 N (seed 2003);
    ``gs.load(path, run_column="run")`` makes one snapshot per run.
    """
    return file("synthetic_forces.csv")


def carbon_paper() -> pathlib.Path:
    """The folder of a SYNTHETIC carbon-paper experiment (steel beads, 800 N).

    ``marks_run1.csv`` .. ``marks_run3.csv`` (mark areas in mm^2 with
    ``.meta.toml`` run metadata), ``calibration_area.csv`` and
    ``calibration_darkness.csv`` (mark measure against force in N) and
    ``true_forces.csv`` (the forces the marks were made from); read them with
    ``gs.load(str(folder / "marks_run*.csv"), source="csv",
    calibration=folder / "calibration_area.csv", mark_units="mm2")``.
    """
    return file("carbon_paper/marks_run1.csv").parent


def lammps_pack() -> pathlib.Path:
    """The folder of the LAMMPS run of a 2D pack of 320 steel spheres (piston loads 0.05, 0.15, 0.40 N).

    ``contacts.granular.dump.gz`` / ``atoms.granular.dump.gz``
    (``pair_style granular``: ``preset="lammps-granular"``),
    ``contacts.hooke.dump.gz`` / ``atoms.hooke.dump.gz``
    (``gran/hooke/history``: ``preset="lammps-gran-history"``) and the input
    script ``in.pack``; the options are on the docs/sources_lammps.md page.
    """
    return file("lammps/in.pack").parent


def liggghts_pack() -> pathlib.Path:
    """The folder of the LIGGGHTS run of the same pack (Hertz contacts).

    ``contacts.dump.gz`` (``compute pair/gran/local``: ``pair_gran_local="pos
    id force delta"``), ``atoms.dump.gz`` (the atom companion) and the input
    script ``in.pack``.
    """
    return file("liggghts/in.pack").parent


def mercurydpm_run() -> pathlib.Path:
    """The folder of two MercuryDPM self-tests' outputs (MercuryDPM's BSD-3 licence: ``LICENSE.MercuryDPM.txt``).

    ``PolydisperseInsertionBoundarySelfTest.fstat`` with its ``.data`` (127
    bidisperse discs inserted into a 2D box of 4 walls, 26 output times: a
    dense gas, not a static pack) and its ``.restart`` (t = 0.5), and
    ``CubicPackingSelfTest.restart`` (a static simple-cubic pack of 125
    spheres on a bottom wall under gravity); docs/sources_mercurydpm.md.
    """
    return file("mercurydpm/CubicPackingSelfTest.restart").parent


def yade_pack() -> pathlib.Path:
    """The folder of a static pack made by YADE (Debian's yade 2023.02a): 400 spheres settled by gravity.

    A 40 mm box with five walls (bodies 0-4: bottom, left, right, front, back).
    ``yade_settled_s1-interactions.txt`` (``O.interactions``: the force on
    ``id2``) with ``yade_settled_s1-bodies.txt`` (read them with
    ``gs.load(folder / "yade_settled_s1-interactions.txt", source="yade",
    bodies=folder / "yade_settled_s1-bodies.txt")``), and
    ``yade_settled_s1-yade_reference.json``: YADE's own ``getStress``,
    ``fabricTensor``, ``avgNumInteractions`` and wall forces on the same state.
    The script that made them is ``tests/data/yade/make_yade_pack.py``; the
    ``yade`` source is on the docs/sources_engines.md page.
    """
    return file("yade/yade_settled_s1-interactions.txt").parent


def deme_contact_pairs() -> pathlib.Path:
    """DEM-Engine's own example contact CSV (``data/sim_data/example_cnt_pairs.csv``, BSD-3; ``deme/NOTICE.md``).

    Two contacts in DEM-Engine's 2022 column set (``contact_type, geoA, geoB,
    f_x, f_y, f_z, X, Y, Z, ...``; no owner ids, no normals): sphere 0 on
    sphere 1 and sphere 0 on an analytical plane.  The ``deme`` source needs
    the sphere positions beside it (``spheres=``).
    """
    return file("deme/example_cnt_pairs.csv")
