"""The options of the ``lammps`` source: presets, keyword lists, walls, units, checked once.

Both readers (the eager :class:`~granstat_lammps.source.LammpsSource` and the
raw-row view :func:`granstat_lammps.lazy.open_dask`) resolve a preset and the
keyword lists with the same function, :func:`column_recipe`, so a preset
means the same in both: it fills in the options the user did **not** give,
and every option the user gave wins over it.

``property_local`` has a default (``"patom1 patom2"``, what most input
scripts use) that a preset may replace, and ``None`` means "no ``compute
property/local`` in the file" (the ids come from ``columns=``).  To tell the
default from the same words typed by the user, the default is the
:class:`PresetDefault` string :data:`DEFAULT_PROPERTY_LOCAL`.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Mapping

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.dataset.schema import LOWEST_WALL_ID
from granstat.errors import InputError
from granstat_lammps import columns as _columns
from granstat_lammps.dump import TRUNCATED_CHOICES

__all__ = [
    "UNIT_SYSTEMS",
    "TENSILE_CHOICES",
    "CHUNKS_CHOICES",
    "PresetDefault",
    "DEFAULT_PROPERTY_LOCAL",
    "ColumnRecipe",
    "column_recipe",
    "parse_walls",
    "parse_roles",
    "ReaderConfig",
    "reader_config",
]

#: LAMMPS unit systems -> (metres per length unit, newtons per force unit, kg per mass unit, s per time unit).
UNIT_SYSTEMS: dict[str, tuple[float, float, float, float]] = {
    "si": (1.0, 1.0, 1.0, 1.0),
    "cgs": (1.0e-2, 1.0e-5, 1.0e-3, 1.0),
    "micro": (1.0e-6, 1.0e-9, 1.0e-15, 1.0e-6),
    "nano": (1.0e-9, 1.0e-12, 1.0e-21, 1.0e-9),
}
#: What to do with a negative (tensile) normal force: set it to 0, drop the contact, or refuse the file.
TENSILE_CHOICES = ("clip", "drop", "raise")
#: ``chunks``: None (read into memory) or "snapshot" (lazy, one dask chunk per snapshot).
CHUNKS_CHOICES = (None, "snapshot")
#: Wall names accepted by ``walls=`` -> wall id of the canonical dataset.
WALL_NAMES = {**WALL_IDS, "piston": -2}


class PresetDefault(str):
    """A default option value that a preset may replace (a user-given value of the same text may not)."""

    __slots__ = ()


#: The default of ``property_local``: ``compute property/local patom1 patom2``.
DEFAULT_PROPERTY_LOCAL = PresetDefault("patom1 patom2")


@dataclasses.dataclass(frozen=True)
class ColumnRecipe:
    """What the columns of a ``dump local`` file are, as the user (or a preset) said.

    The ``*_local`` fields are the options as given (strings or lists, for
    provenance); :attr:`pair_local_words` etc. are the checked keyword lists
    that :func:`granstat_lammps.columns.resolve_columns` takes.
    """

    pair_local: str | list | None
    property_local: str | list | None
    pair_gran_local: str | list | None
    pair_style: str
    pair_local_words: list[str] | None
    property_local_words: list[str] | None
    pair_gran_local_words: list[str] | None


def _given_or_preset(value, recipe: Mapping, key: str):
    """The user's value, or the preset's where the user gave none.

    "None given" is ``None`` for the options whose default is None, and the
    :class:`PresetDefault` for ``property_local`` (whose None the user types
    to say "no compute property/local").
    """
    unset = isinstance(value, PresetDefault) if key == "property_local" else value is None
    return recipe.get(key, value) if unset else value


def column_recipe(
    *,
    pair_local=None,
    property_local=DEFAULT_PROPERTY_LOCAL,
    pair_gran_local=None,
    preset: str | None = None,
    pair_style: str | None = None,
) -> ColumnRecipe:
    """Resolve a preset and check the keyword lists (one function for every reader).

    Parameters
    ----------
    pair_local, property_local, pair_gran_local : str or list of str, optional
        The keyword lists of ``compute pair/local``, ``compute property/local``
        and the LIGGGHTS ``compute pair/gran/local`` groups.
        ``property_local=None`` says there is no ``compute property/local``.
    preset : str, optional
        A name of :data:`granstat_lammps.columns.PRESETS`; it sets the options
        the user did not give (``None``, or ``property_local`` left at its
        default), never one the user gave (``property_local=None`` included).
    pair_style : str, optional
        Which pair style wrote the file (the meaning of ``pN``); default
        ``"granular"``.

    Returns
    -------
    ColumnRecipe

    Raises
    ------
    InputError
        Naming the parameter: an unknown preset, pair style, keyword or group,
        or both ``pair_local`` and ``pair_gran_local``.
    """
    if preset is not None:
        if not isinstance(preset, str) or preset not in _columns.PRESETS:
            raise InputError(f"unknown preset {preset!r}; known: {', '.join(_columns.PRESETS)}",
                             parameter="preset")
        recipe = _columns.PRESETS[preset]
        pair_local = _given_or_preset(pair_local, recipe, "pair_local")
        property_local = _given_or_preset(property_local, recipe, "property_local")
        pair_gran_local = _given_or_preset(pair_gran_local, recipe, "pair_gran_local")
        pair_style = _given_or_preset(pair_style, recipe, "pair_style")
    if pair_style is None:
        pair_style = "granular"
    if not isinstance(pair_style, str) or pair_style not in _columns.PAIR_STYLE_EXTRAS:
        raise InputError(f"unknown pair_style {pair_style!r}; known: {', '.join(_columns.PAIR_STYLE_EXTRAS)}",
                         parameter="pair_style")
    pair_words = _columns.split_keywords(pair_local, "pair_local") if pair_local is not None else None
    property_words = (_columns.split_keywords(property_local, "property_local")
                      if property_local is not None else None)
    gran_words = (_columns.split_keywords(pair_gran_local, "pair_gran_local")
                  if pair_gran_local is not None else None)
    if pair_words:
        _columns.pair_local_fields(pair_words, pair_style)
    if property_words:
        _columns.property_local_fields(property_words)
    if gran_words:
        bad = [w for w in gran_words if w not in _columns.PAIR_GRAN_LOCAL_GROUPS]
        if bad:
            raise InputError(f"unknown compute pair/gran/local group(s) {', '.join(bad)}; known: "
                             f"{', '.join(_columns.PAIR_GRAN_LOCAL_GROUPS)}", parameter="pair_gran_local")
    if pair_words and gran_words:
        raise InputError("give pair_local (LAMMPS) or pair_gran_local (LIGGGHTS), not both",
                         parameter="pair_gran_local")
    if isinstance(property_local, PresetDefault):  # from here on a plain value (provenance, JSON)
        property_local = str(property_local)
    return ColumnRecipe(pair_local, property_local, pair_gran_local, pair_style, pair_words, property_words,
                        gran_words)


def parse_walls(value) -> dict[str, int]:
    """The ``walls`` option -> {fix id: wall id}.

    Parameters
    ----------
    value : str or mapping or None
        ``"wb=bottom wt=top"`` (pairs separated by blanks or commas), or
        ``{"wb": "bottom", "wt": -2}``; a ``f_`` prefix of a fix id is dropped.
        Walls are named (bottom, top, piston, left, right, front, back, other)
        or numbered (-1 .. -7, the wall ids of the canonical dataset).

    Returns
    -------
    dict
        Fix id -> wall id (empty for None).
    """
    if value is None:
        return {}
    if isinstance(value, str):
        pairs = [p for p in re.split(r"[\s,]+", value.strip()) if p]
        items = []
        for pair in pairs:
            key, sep, name = pair.partition("=")
            if not sep:
                raise InputError(f"walls: expected FIX=WALL pairs (e.g. 'wb=bottom wt=top'), got {pair!r}",
                                 parameter="walls")
            items.append((key, name))
    elif isinstance(value, Mapping):
        items = list(value.items())
    else:
        raise InputError("walls must be a mapping or a 'FIX=WALL ...' string", parameter="walls")
    out = {}
    for key, name in items:
        key = str(key)
        key = key[2:] if key.startswith("f_") else key
        if isinstance(name, (int, np.integer)) or (isinstance(name, str) and re.fullmatch(r"-?\d+", name)):
            wall = int(name)
        elif str(name).lower() in WALL_NAMES:
            wall = WALL_NAMES[str(name).lower()]
        else:
            raise InputError(f"walls: unknown wall {name!r}; use {', '.join(WALL_NAMES)} or -1..{LOWEST_WALL_ID}",
                             parameter="walls")
        if not LOWEST_WALL_ID <= wall <= -1:
            raise InputError(f"walls: wall ids are -1..{LOWEST_WALL_ID}, got {wall}", parameter="walls")
        out[key] = wall
    return out


def parse_roles(value) -> dict[int, str]:
    """The ``roles`` option -> {atom type: role}.

    Parameters
    ----------
    value : str or mapping or None
        ``"piston=2"`` or ``"piston=2,3 lid=4"`` (ROLE=TYPE[,TYPE...] pairs
        separated by blanks), or ``{"piston": [2, 3]}`` / ``{"piston": 2}``.
        Atom types not named are grains.

    Returns
    -------
    dict
        Atom type -> role (empty for None: every particle a grain).
    """
    if value is None:
        return {}
    if isinstance(value, str):
        items = []
        for pair in (p for p in value.split() if p):
            role, sep, types = pair.partition("=")
            if not sep or not role or not types:
                raise InputError(f"roles: expected ROLE=TYPE[,TYPE...] pairs (e.g. 'piston=2'), got {pair!r}",
                                 parameter="roles")
            items.append((role, types.split(",")))
    elif isinstance(value, Mapping):
        items = [(role, types if isinstance(types, (list, tuple, np.ndarray)) else [types])
                 for role, types in value.items()]
    else:
        raise InputError("roles must be a mapping {role: atom type(s)} or a 'ROLE=TYPE,...' string",
                         parameter="roles")
    out: dict[int, str] = {}
    for role, types in items:
        role = str(role)
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]*", role):
            raise InputError(f"roles: a role is a name (such as piston), got {role!r}", parameter="roles")
        for t in types:
            if isinstance(t, str) and not re.fullmatch(r"\d+", t.strip()):
                raise InputError(f"roles: atom types are whole numbers >= 1, got {t!r} for {role!r}",
                                 parameter="roles")
            kind = int(t)
            if kind < 1 or kind != float(t):
                raise InputError(f"roles: atom types are whole numbers >= 1, got {t!r} for {role!r}",
                                 parameter="roles")
            if kind in out and out[kind] != role:
                raise InputError(f"roles: atom type {kind} is given two roles ({out[kind]}, {role})",
                                 parameter="roles")
            out[kind] = role
    return out


@dataclasses.dataclass(frozen=True)
class ReaderConfig:
    """Everything a reader needs to turn the files into snapshots, checked.

    Attributes
    ----------
    path : str
        The ``dump local`` file or ``*`` series.
    recipe : ColumnRecipe
        What the columns are.
    columns : dict or None
        The explicit ``columns=`` map (header name or 1-based number -> keyword or field).
    atoms : str or None
        The companion ``dump custom`` file or series.
    walls : dict
        Fix id -> wall id, from :func:`parse_walls`.
    units : str or None
        The unit system the user gave (None: the file's ``ITEM: UNITS``, else si).
    truncated : {"raise", "drop"}
        What a truncated last frame is.
    tensile : {"clip", "drop", "raise"}
        What a negative normal force is.
    roles : dict
        Atom type -> role, from :func:`parse_roles` (types not named: grains).
    """

    path: str
    recipe: ColumnRecipe
    columns: dict | None
    atoms: str | None
    walls: dict
    units: str | None
    truncated: str
    tensile: str
    roles: dict = dataclasses.field(default_factory=dict)


def reader_config(
    path: str | None,
    *,
    pair_local=None,
    property_local=DEFAULT_PROPERTY_LOCAL,
    pair_gran_local=None,
    columns=None,
    preset: str | None = None,
    pair_style: str | None = None,
    atoms: str | None = None,
    walls=None,
    units: str | None = None,
    truncated: str = "raise",
    tensile: str = "clip",
    roles=None,
) -> ReaderConfig:
    """Every option of a reader checked, in one place: the list of options the ``lammps`` source and
    :func:`granstat_lammps.lazy.open_dask` take (their meanings: :class:`~granstat_lammps.source.LammpsSource`).
    ``path`` (the file or series) may be None while the source has not resolved it yet.

    Raises
    ------
    InputError
        Naming the parameter (see :func:`column_recipe`, :func:`parse_walls` and :func:`parse_roles`).
    """
    recipe = column_recipe(pair_local=pair_local, property_local=property_local,
                           pair_gran_local=pair_gran_local, preset=preset, pair_style=pair_style)
    if columns is not None and not isinstance(columns, Mapping):
        raise InputError("columns must be a mapping {header name or number: keyword or field}",
                         parameter="columns")
    walls_by_fix = parse_walls(walls)
    roles_by_type = parse_roles(roles)
    if units is not None and (not isinstance(units, str) or units not in UNIT_SYSTEMS):
        raise InputError(f"unknown units {units!r}; known: {', '.join(UNIT_SYSTEMS)}", parameter="units")
    if truncated not in TRUNCATED_CHOICES:
        raise InputError(f"truncated must be one of {', '.join(TRUNCATED_CHOICES)}, got {truncated!r}",
                         parameter="truncated")
    if tensile not in TENSILE_CHOICES:
        raise InputError(f"tensile must be 'clip', 'drop' or 'raise', got {tensile!r}", parameter="tensile")
    if atoms is not None and not isinstance(atoms, (str, os.PathLike)):
        raise InputError(f"atoms must be the path of a LAMMPS atom dump (or a '*' pattern), got {atoms!r}",
                         parameter="atoms")
    return ReaderConfig(path=path, recipe=recipe, columns=dict(columns) if columns is not None else None,
                        atoms=os.fspath(atoms) if atoms is not None else None, walls=walls_by_fix, units=units,
                        truncated=truncated, tensile=tensile, roles=roles_by_type)
