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

import os

from granstat.sources.series import expand_pattern as expand
from granstat.sources.series import step_of

__all__ = ["expand", "companion", "step_of", "VTK_EXTENSIONS"]

VTK_EXTENSIONS = (".vtk", ".vtp", ".vtu")
_COMPANIONS = (("-interactions.txt", "-bodies.txt"), ("-intrs-", "-spheres-"), ("-cps-", "-spheres-"),
               ("intrs.", "spheres."))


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
