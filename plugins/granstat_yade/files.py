"""Which YADE file is which, their companions found by name, and a series of them.

YADE's exporters name their files after a base name:

* ``export.VTKExporter(base)``: ``base-spheres-00000000.vtk``,
  ``base-intrs-00000000.vtk``, ``base-cps-00000000.vtk`` (a counter);
* the ``VTKRecorder`` engine (``fileName=base``): ``baseintrs.<iter>.vtp``,
  ``basespheres.<iter>.vtu`` (the iteration);
* the interactions text of ``tools/make_yade_pack.py``:
  ``base-interactions.txt`` with ``base-bodies.txt``.

A path with ``*`` or ``?`` is a series, sorted by the number in the names.
"""

from __future__ import annotations

import glob
import os
import re

from granstat.errors import InputError

__all__ = ["expand", "companion", "step_of", "VTK_EXTENSIONS"]

VTK_EXTENSIONS = (".vtk", ".vtp", ".vtu")
_NUMBER = re.compile(r"(\d+)(?!.*\d)")
_COMPANIONS = (("-interactions.txt", "-bodies.txt"), ("-intrs-", "-spheres-"), ("-cps-", "-spheres-"),
               ("intrs.", "spheres."))


def step_of(path: str) -> int | None:
    """The last number in the file's name (VTKRecorder's iteration, VTKExporter's counter), or None."""
    match = _NUMBER.search(os.path.basename(path))
    return int(match.group(1)) if match else None


def expand(path: str, *, parameter: str = "path") -> list[str]:
    """The files of ``path``: itself, or the files a ``*``/``?`` pattern matches, in the order of their numbers."""
    path = os.fspath(path)
    if not glob.has_magic(path):
        return [path]
    files = glob.glob(path)
    if not files:
        raise InputError("no file matches the pattern", file=path, parameter=parameter)
    return sorted(files, key=lambda f: (step_of(f) is None, step_of(f) or 0, f))


def companion(path: str) -> str | None:
    """The bodies/spheres file written beside an interactions file, found by name, or None."""
    folder, name = os.path.split(path)
    for contacts, particles in _COMPANIONS:
        if contacts in name:
            candidate = name.replace(contacts, particles)
            if candidate.endswith(".vtp"):
                candidate = candidate[:-4] + ".vtu"
            full = os.path.join(folder, candidate)
            if os.path.isfile(full):
                return full
    return None
