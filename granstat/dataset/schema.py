"""The schema of the canonical contact dataset: its variables, units, wall ids and ragged layout.

Each table maps a variable name to ``(dtype kind, units, long_name)``: the
kind is ``"f"`` (stored as float64), ``"i"`` (int64), ``"b"`` (int8 flags) or
``"s"`` (strings).  Contacts of all
snapshots are stacked along ``contact`` in the CF-1.10 contiguous ragged
layout, so the contacts of snapshot ``k`` are
``contact[offset[k]:offset[k + 1]]`` with the offsets of
:func:`snapshot_offsets`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "WALL_IDS",
    "WALL_NAMES",
    "BOX_VARIABLES",
    "BOX_AXES",
    "PARTICLE_ROLES",
    "CONTACT_VARIABLES",
    "CONTACT_VECTORS",
    "SNAPSHOT_VARIABLES",
    "PARTICLE_VARIABLES",
    "REQUIRED_VARIABLES",
    "PROVENANCE_ATTRIBUTES",
    "snapshot_offsets",
]

#: Ids of the boundaries in ``particle_i`` / ``particle_j``.
#: -1 bottom, -2 top (piston), -3 left and -4 right (normal to x), -6 front and -7 back (3D walls
#: normal to y), -5 any other boundary.
WALL_IDS: dict[str, int] = {"bottom": -1, "top": -2, "left": -3, "right": -4, "other": -5, "front": -6,
                            "back": -7}
#: wall id -> name, the inverse of :data:`WALL_IDS`.
WALL_NAMES: dict[int, str] = {wid: name for name, wid in WALL_IDS.items()}
#: The lowest wall id.
LOWEST_WALL_ID = min(WALL_IDS.values())

#: The axes of the box variables (coordinate ``axis``).
BOX_AXES: tuple[str, ...] = ("x", "y", "z")
#: The box of each snapshot (dims ``(snapshot, axis)``): name -> (dtype kind, units, long_name).
#: ``box_periodic`` is int8 with CF flags (``flag_values = 0, 1``, ``flag_meanings = "bounded periodic"``).
BOX_VARIABLES: dict[str, tuple[str, str, str]] = {
    "box_lower": ("f", "m", "lower bound of the box along the axis"),
    "box_upper": ("f", "m", "upper bound of the box along the axis"),
    "box_periodic": ("b", "1", "whether the box is periodic along the axis"),
}
#: The role every source gives a particle that belongs to no named body (``particle_role``).
PARTICLE_ROLES: tuple[str, ...] = ("grain", "piston")

#: Per-contact variables (dimension ``contact``): name -> (dtype kind, units, long_name).
CONTACT_VARIABLES: dict[str, tuple[str, str, str]] = {
    "normal_force": ("f", "N", "normal contact force"),
    "tangential_force": ("f", "N", "tangential contact force"),
    "particle_i": ("i", "1", "id of the first body in contact"),
    "particle_j": ("i", "1", "id of the second body in contact"),
    "contact_x": ("f", "m", "contact point x"),
    "contact_y": ("f", "m", "contact point y"),
    "contact_z": ("f", "m", "contact point z"),
    "overlap": ("f", "m", "normal overlap of the two bodies"),
    "force_x": ("f", "N", "contact force on particle_i, x component"),
    "force_y": ("f", "N", "contact force on particle_i, y component"),
    "force_z": ("f", "N", "contact force on particle_i, z component"),
    "branch_x": ("f", "m", "branch vector from particle_i to particle_j (or the contact point), x"),
    "branch_y": ("f", "m", "branch vector from particle_i to particle_j (or the contact point), y"),
    "branch_z": ("f", "m", "branch vector from particle_i to particle_j (or the contact point), z"),
}
#: The optional per-contact vectors: each comes as its three components or not at all.
CONTACT_VECTORS: dict[str, tuple[str, str, str]] = {
    "force": ("force_x", "force_y", "force_z"),
    "branch": ("branch_x", "branch_y", "branch_z"),
}
#: Per-snapshot variables (dimension ``snapshot``): name -> (dtype kind, units, long_name).
SNAPSHOT_VARIABLES: dict[str, tuple[str, str, str]] = {
    "applied_load": ("f", "N", "external load on the piston"),
    "timestep": ("i", "1", "step counter of the source"),
    "time": ("f", "s", "simulated or experimental time"),
    "piston_position": ("f", "m", "height of the piston"),
    "mean_relative_overlap": ("f", "1", "mean overlap over particle diameter"),
    "max_relative_overlap": ("f", "1", "maximum overlap over particle diameter"),
    "box_volume": ("f", "m^3", "volume of the box holding the pack (its area, units m^2, in 2D)"),
}
#: Particle variables (dimension ``particle``, or ``(snapshot, particle)`` where they change).
PARTICLE_VARIABLES: dict[str, tuple[str, str, str]] = {
    "radius": ("f", "m", "particle radius"),
    "mass": ("f", "kg", "particle mass"),
    "x": ("f", "m", "particle position x"),
    "y": ("f", "m", "particle position y"),
    "z": ("f", "m", "particle position z"),
    "particle_role": ("s", "1", "role of the particle: grain, or the body it belongs to (such as piston)"),
    "particle_type": ("i", "1", "the source's own type of the particle (LAMMPS atom type)"),
}
#: The variables every contact dataset has.
REQUIRED_VARIABLES: tuple[str, ...] = ("normal_force", "contact_count", "snapshot_index")
#: The global attributes every contact dataset has (its provenance).
PROVENANCE_ATTRIBUTES: tuple[str, ...] = (
    "source", "source_options", "granstat_version", "created", "history", "Conventions",
)


def snapshot_offsets(contact_count: np.ndarray) -> np.ndarray:
    """Start index of each snapshot's contacts along ``contact``.

    Parameters
    ----------
    contact_count : array_like of int, shape (n,)
        The number of contacts of each snapshot.

    Returns
    -------
    numpy.ndarray of int64, shape (n + 1,)
        ``offset[k] = sum(contact_count[:k])``; the last entry is the number
        of contacts, so snapshot ``k`` is ``contact[offset[k]:offset[k + 1]]``.
    """
    counts = np.asarray(contact_count, dtype=np.int64)
    offsets = np.zeros(counts.size + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets
