"""MercuryDPM's walls named as granstat names them: by their outward normals.

A MercuryDPM wall is an index (``.fstat``: ``j = -(index + 1)``) or an id
(``.restart``).  granstat's ids say which side of the box a wall is
(:data:`granstat.dataset.WALL_IDS`): the outward normal (from the particles
into the wall) along -z is the bottom (-1), +z the top (-2), -x left (-3),
+x right (-4), -y front (-6), +y back (-7); in 2D (x, y) the bottom is -y
and the top +y.  A wall whose contacts do not all share one axis-aligned
normal (a cylinder, a hopper's inclined plane, an intersection of walls) is
"other" (-5).  :class:`WallNames` collects the normals of every contact of
every wall and then names each wall once for the whole file.
"""

from __future__ import annotations

import numpy as np

from granstat.dataset import WALL_IDS

__all__ = ["WallNames", "wall_name"]

#: The tolerance on a unit normal's deviation from an axis (a flat wall's normals agree to 1e-12).
TOLERANCE = 1e-6


def wall_name(normal, dimension: int) -> str:
    """The name of a wall whose outward normal is ``normal`` (3 components), in a ``dimension``-D box."""
    normal = np.asarray(normal, dtype=float)
    axis = int(np.argmax(np.abs(normal)))
    if abs(abs(normal[axis]) - 1.0) > TOLERANCE:
        return "other"
    positive = normal[axis] > 0
    up = 1 if dimension == 2 else 2
    if axis == up:
        return "top" if positive else "bottom"
    if axis == 0:
        return "right" if positive else "left"
    if axis == 1 and dimension == 3:
        return "back" if positive else "front"
    return "other"


class WallNames:
    """The normals of each wall's contacts, gathered frame by frame, then one name per wall."""

    def __init__(self, dimension: int) -> None:
        self.dimension = dimension
        self.first: dict[int, np.ndarray] = {}
        self.agree: dict[int, bool] = {}

    def add(self, wall: np.ndarray, normal: np.ndarray) -> None:
        """Record contacts with walls ``wall`` (indices or ids) and their outward unit normals ``(n, 3)``."""
        for w in np.unique(wall):
            these = normal[wall == w]
            w = int(w)
            reference = self.first.setdefault(w, these[0])
            spread = float(np.abs(these - reference).max()) if these.size else 0.0
            self.agree[w] = self.agree.get(w, True) and spread <= TOLERANCE

    def names(self) -> dict[int, str]:
        """Wall -> name (a wall whose normals differ is "other")."""
        return {w: (wall_name(self.first[w], self.dimension) if self.agree[w] else "other") for w in self.first}

    def ids(self, wall: np.ndarray) -> np.ndarray:
        """granstat's wall ids for walls ``wall``."""
        table = {w: WALL_IDS[name] for w, name in self.names().items()}
        return np.array([table.get(int(w), WALL_IDS["other"]) for w in wall], dtype=np.int64)
