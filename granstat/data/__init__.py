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
============================  ===============================================================

The LAMMPS and LIGGGHTS files are copies of the test fixtures of
``tests/data/lammps`` and ``tests/data/liggghts`` (made by the real engines;
``regenerate.sh`` there); the test suite checks that the copies are the
same bytes.

>>> import granstat as gs
>>> ds = gs.load(gs.data.synthetic_forces(), run_column="run")   # doctest: +SKIP
"""

from __future__ import annotations

import pathlib

from granstat.errors import InputError

__all__ = ["data_dir", "file", "names", "synthetic_forces", "carbon_paper", "lammps_pack", "liggghts_pack"]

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
