"""Column presets of the ``csv`` source for engines whose documented export is a table (``preset=``).

A preset names the columns of a table an engine's users write, so that
``gs.load("contacts.csv", source="csv", preset="pfc")`` needs no column
options; an option given explicitly wins over the preset.

``pfc``: Itasca PFC (6, 7, 9).  PFC has no contact-force file of its own;
its documented route is its Python (or FISH) scripting, which lists the
contacts with their ends, normal force, shear force and position
(``docs/sources_engines.md`` has the script).  The columns are named after
PFC's own contact quantities: ``end1``, ``end2`` (ball ids; a wall facet
written as its canonical wall id, -1 bottom ... -7 back), ``force_normal``
(N, compression positive, PFC's ``F_n``), ``force_shear`` (N, the magnitude
of the shear force) and ``pos_x, pos_y, pos_z`` (the contact position, m).
"""

from __future__ import annotations

from granstat.errors import InputError

__all__ = ["PRESETS", "preset_options"]

PRESETS: dict[str, dict[str, str]] = {
    "pfc": {"force_column": "force_normal", "tangential_column": "force_shear", "particle_i_column": "end1",
            "particle_j_column": "end2", "x_column": "pos_x", "y_column": "pos_y", "z_column": "pos_z"},
}


def preset_options(preset: str | None) -> dict[str, str]:
    """The column options of ``preset`` (empty for None); an unknown preset is an InputError."""
    if preset is None:
        return {}
    if not isinstance(preset, str) or preset not in PRESETS:
        raise InputError(f"unknown csv preset {preset!r}; known: {', '.join(PRESETS)}", parameter="preset")
    return dict(PRESETS[preset])
