"""What the columns of a LAMMPS / LIGGGHTS ``dump local`` mean.

``dump local`` headers do not describe themselves: a column is ``c_pl[3]``,
the third value of compute ``pl``.  This module turns a header into *fields*
(the words granstat uses) from one of:

* the keyword list of ``compute pair/local`` (``pair_local="dist force fx fy
  fz p1 ... p12"``) and of ``compute property/local`` (``property_local``,
  default ``"patom1 patom2"``): the compute whose column count matches each
  list is the one meant;
* the output groups of LIGGGHTS ``compute pair/gran/local``
  (``pair_gran_local="pos id force delta"``), which the compute always writes
  in its own fixed order (pos, vel, id, force, force_normal,
  force_tangential, torque, history, contactArea, delta, contactPoint,
  heatFlux; checked on a LIGGGHTS 3.8 dump of every group), whatever
  order the keywords were typed in; ``history`` has as many columns as the
  pair style keeps, found from the column count;
* column names that already say what they are (``dump_modify colname``, or
  files written by other tools): a keyword (``patom1``, ``force``, ``fx``,
  ``p4``, ...) or a field name (``normal_force``, ``particle_i``, ...);
* an explicit ``columns={"c_pl[2]": "force", "c_prop[1]": "patom1", ...}`` map
  (header name, or 1-based column number, to a keyword or a field), which
  wins over everything else.

Fields and their meaning (vectors are the force exerted **on particle i**):

==========================  =====================================================
``particle_i/j``            ids of the two particles (``patom1/2``; LIGGGHTS ``id``)
``distance``                centre distance (m) (``dist``)
``normal_force``            signed normal force, repulsive > 0 (N) (``force``)
``normal_force_x/y/z``      normal force vector on i (N) (``fx fy fz``; LIGGGHTS
                            ``force_normal``)
``force_x/y/z``             total contact force on i, normal + tangential (N)
                            (LIGGGHTS ``force``)
``tangential_force_x/y/z``  tangential force vector on i (N) (``p1 p2 p3``;
                            LIGGGHTS ``force_tangential``)
``tangential_force``        its magnitude (N) (``p4``)
``branch_x/y/z``            x_i - x_j (m) (``p10 p11 p12`` of pair_style granular)
``x_i .. z_j``              positions of i and j (m) (LIGGGHTS ``pos``)
``overlap``                 r_i + r_j - distance (m) (LIGGGHTS ``delta``)
==========================  =====================================================

What ``compute pair/local`` writes for the granular pair styles
(``pair->single()``), checked on real LAMMPS 29 Sep 2021 output with the
force-balance test of ``tests/plugins/lammps/test_lammps_source.py``:

* ``force`` is the normal force only (``Fntot``, repulsive positive, damping
  included) and ``fx fy fz`` the normal force vector on atom i
  (``del * force / r`` with ``del = x_i - x_j``): the tangential force is
  **not** in them;
* ``pair_style granular`` (12 extra values): ``p1 p2 p3`` tangential force
  on i, ``p4`` its magnitude, ``p5 p6 p7`` rolling torque on i, ``p8`` its
  magnitude, ``p9`` magnitude of the twisting torque, ``p10 p11 p12`` the
  branch vector ``x_i - x_j``.  (p1-p3 are easily taken for the normal
  force vector; the real output shows they are the tangential force: the normal force vector is ``fx fy fz``, and the force balance only
  closes with p1-p3 added as the tangential part.)
* ``gran/hooke``, ``gran/hooke/history``, ``gran/hertz/history`` (10 extra
  values): ``p1 p2 p3`` tangential force on i, ``p4`` its magnitude; ``p5 ..
  p7`` and ``p8 .. p10`` are, per the LAMMPS docs, the relative normal and
  tangential velocities (not used by granstat, not verified).

LIGGGHTS 3.8 ``compute pair/gran/local``: ``force`` is the total contact
force on particle i (normal + tangential; verified by the force balance),
``force_normal`` / ``force_tangential`` its parts, ``pos`` the two centres,
``id`` the ids and a periodic-image flag, ``delta`` the overlap.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from granstat.errors import InputError

__all__ = [
    "FIELDS",
    "PAIR_LOCAL_KEYWORDS",
    "PAIR_STYLE_EXTRAS",
    "PAIR_GRAN_LOCAL_GROUPS",
    "PRESETS",
    "split_keywords",
    "pair_local_fields",
    "pair_gran_local_fields",
    "resolve_columns",
]

_VEC = ("x", "y", "z")

#: Every field granstat understands, with its meaning (units).
FIELDS: dict[str, str] = {
    "particle_i": "id of particle i",
    "particle_j": "id of particle j",
    "distance": "centre distance (m)",
    "normal_force": "signed normal force, repulsive positive (N)",
    "tangential_force": "magnitude of the tangential force (N)",
    "overlap": "r_i + r_j - distance (m)",
    "contact_area": "contact area (m^2)",
    "periodic": "1 if the pair crosses a periodic boundary",
    "energy": "pair energy (J)",
    "heat_flux": "conductive heat flux (W)",
    "index": "row counter of dump local",
}
for _prefix, _meaning in [
    ("normal_force_", "normal force vector on i (N)"),
    ("force_", "total contact force on i (N)"),
    ("tangential_force_", "tangential force vector on i (N)"),
    ("branch_", "x_i - x_j (m)"),
    ("contact_", "contact point (m)"),
    ("rolling_torque_", "rolling torque on i (N m)"),
    ("torque_", "torque on i over diameter (N)"),
]:
    for _c in _VEC:
        FIELDS[_prefix + _c] = _meaning
for _c in _VEC:
    FIELDS[f"{_c}_i"] = "position of i (m)"
    FIELDS[f"{_c}_j"] = "position of j (m)"
    FIELDS[f"v{_c}_i"] = "velocity of i (m/s)"
    FIELDS[f"v{_c}_j"] = "velocity of j (m/s)"
FIELDS["rolling_torque"] = "magnitude of the rolling torque (N m)"
FIELDS["twisting_torque"] = "magnitude of the twisting torque (N m)"

#: ``compute pair/local`` keywords (style-independent ones).
PAIR_LOCAL_KEYWORDS: dict[str, str] = {
    "dist": "distance",
    "eng": "energy",
    "force": "normal_force",
    "fx": "normal_force_x",
    "fy": "normal_force_y",
    "fz": "normal_force_z",
}

#: ``pN`` meaning per pair style (1-based N).
PAIR_STYLE_EXTRAS: dict[str, dict[int, str]] = {
    "granular": {
        1: "tangential_force_x", 2: "tangential_force_y", 3: "tangential_force_z", 4: "tangential_force",
        5: "rolling_torque_x", 6: "rolling_torque_y", 7: "rolling_torque_z", 8: "rolling_torque",
        9: "twisting_torque", 10: "branch_x", 11: "branch_y", 12: "branch_z",
    },
    "gran/hooke/history": {
        1: "tangential_force_x", 2: "tangential_force_y", 3: "tangential_force_z", 4: "tangential_force",
        5: "relative_normal_velocity_x", 6: "relative_normal_velocity_y", 7: "relative_normal_velocity_z",
        8: "relative_tangential_velocity_x", 9: "relative_tangential_velocity_y",
        10: "relative_tangential_velocity_z",
    },
}
PAIR_STYLE_EXTRAS["gran/hooke"] = PAIR_STYLE_EXTRAS["gran/hooke/history"]
PAIR_STYLE_EXTRAS["gran/hertz/history"] = PAIR_STYLE_EXTRAS["gran/hooke/history"]
for _extras in PAIR_STYLE_EXTRAS.values():
    for _name in _extras.values():
        FIELDS.setdefault(_name, "pair-style specific value")

PROPERTY_LOCAL_KEYWORDS: dict[str, str] = {
    "patom1": "particle_i", "patom2": "particle_j", "natom1": "particle_i", "natom2": "particle_j",
    "ptype1": "type_i", "ptype2": "type_j", "ntype1": "type_i", "ntype2": "type_j",
}
FIELDS["type_i"] = "type of particle i"
FIELDS["type_j"] = "type of particle j"

#: LIGGGHTS ``compute pair/gran/local`` groups, in the order the compute writes them.
PAIR_GRAN_LOCAL_GROUPS: dict[str, tuple[str, ...] | None] = {
    "pos": ("x_i", "y_i", "z_i", "x_j", "y_j", "z_j"),
    "vel": ("vx_i", "vy_i", "vz_i", "vx_j", "vy_j", "vz_j"),
    "id": ("particle_i", "particle_j", "periodic"),
    "force": ("force_x", "force_y", "force_z"),
    "force_normal": ("normal_force_x", "normal_force_y", "normal_force_z"),
    "force_tangential": ("tangential_force_x", "tangential_force_y", "tangential_force_z"),
    "torque": ("torque_x", "torque_y", "torque_z"),
    "history": None,  # as many columns as the pair style keeps
    "contactArea": ("contact_area",),
    "delta": ("overlap",),
    "contactPoint": ("contact_x", "contact_y", "contact_z"),  # LIGGGHTS 3.8 (checked on a real dump)
    "heatFlux": ("heat_flux",),  # the compute writes it last
}
_LIGGGHTS_DEFAULT = ("pos", "vel", "id", "force", "torque", "history", "contactArea")

#: Named recipes: option values for the usual dump commands.
PRESETS: dict[str, dict[str, str]] = {
    # compute pl all pair/local dist force fx fy fz p1 ... p12 cutoff radius
    # compute prop all property/local patom1 patom2 cutoff radius
    "lammps-granular": {
        "pair_local": "dist force fx fy fz " + " ".join(f"p{k}" for k in range(1, 13)),
        "property_local": "patom1 patom2",
        "pair_style": "granular",
    },
    # the same for gran/hooke/history and gran/hertz/history (10 extra values)
    "lammps-gran-history": {
        "pair_local": "dist force fx fy fz " + " ".join(f"p{k}" for k in range(1, 11)),
        "property_local": "patom1 patom2",
        "pair_style": "gran/hooke/history",
    },
    # the least that gives forces and ids: compute pair/local force p4 + property/local patom1 patom2
    "lammps-minimal": {"pair_local": "force p4", "property_local": "patom1 patom2", "pair_style": "granular"},
    # LIGGGHTS: compute cpgl all pair/gran/local pos id force delta
    "liggghts-pos-id-force-delta": {"pair_gran_local": "pos id force delta"},
    # LIGGGHTS: compute cpgl all pair/gran/local (no keywords: its default groups)
    "liggghts-default": {"pair_gran_local": " ".join(_LIGGGHTS_DEFAULT)},
}

_COMPUTE_COLUMN = re.compile(r"^([cfv])_([^\[\]]+)(?:\[(\d+)\])?$")


def split_keywords(value, parameter: str) -> list[str]:
    """A keyword list given as a string ("dist force p1") or a sequence of strings."""
    if value is None:
        return []
    if isinstance(value, str):
        words = value.replace(",", " ").split()
    elif isinstance(value, Sequence):
        words = [str(v) for v in value]
    else:
        raise InputError(f"expected a keyword list (string or list), got {type(value).__name__}",
                         parameter=parameter)
    if not words:
        raise InputError("the keyword list is empty", parameter=parameter)
    return words


def keyword_field(word: str, pair_style: str) -> str | None:
    """The field a single ``compute pair/local`` or ``property/local`` keyword stands for."""
    if word in PAIR_LOCAL_KEYWORDS:
        return PAIR_LOCAL_KEYWORDS[word]
    if word in PROPERTY_LOCAL_KEYWORDS:
        return PROPERTY_LOCAL_KEYWORDS[word]
    match = re.fullmatch(r"p(\d+)", word)
    if match:
        n = int(match.group(1))
        extras = PAIR_STYLE_EXTRAS.get(pair_style, {})
        return extras.get(n, f"p{n}")
    return None


def pair_local_fields(words: list[str], pair_style: str, parameter: str = "pair_local") -> list[str]:
    fields = []
    for word in words:
        field = keyword_field(word, pair_style)
        if field is None or word in PROPERTY_LOCAL_KEYWORDS and parameter == "pair_local":
            raise InputError(
                f"{word!r} is not a compute pair/local keyword (dist, eng, force, fx, fy, fz, pN)",
                parameter=parameter)
        fields.append(field)
    return fields


def property_local_fields(words: list[str]) -> list[str]:
    fields = []
    for word in words:
        if word not in PROPERTY_LOCAL_KEYWORDS:
            raise InputError(f"{word!r} is not a compute property/local pair keyword "
                             f"({', '.join(PROPERTY_LOCAL_KEYWORDS)})", parameter="property_local")
        fields.append(PROPERTY_LOCAL_KEYWORDS[word])
    return fields


def pair_gran_local_fields(words: list[str], n_columns: int, file: str | None = None) -> list[str]:
    """Fields of a LIGGGHTS ``compute pair/gran/local`` with the groups ``words`` and ``n_columns`` columns (the
    refusals name ``file``, the dump whose header has those columns)."""
    unknown = [w for w in words if w not in PAIR_GRAN_LOCAL_GROUPS]
    if unknown:
        raise InputError(
            f"unknown compute pair/gran/local group(s) {', '.join(map(repr, unknown))}; "
            f"known: {', '.join(PAIR_GRAN_LOCAL_GROUPS)}", file=file, parameter="pair_gran_local")
    chosen = set(words)
    fixed = sum(len(PAIR_GRAN_LOCAL_GROUPS[g]) for g in chosen if PAIR_GRAN_LOCAL_GROUPS[g] is not None)
    fields: list[str] = []
    for group, names in PAIR_GRAN_LOCAL_GROUPS.items():  # the compute's own order
        if group not in chosen:
            continue
        if names is None:
            n_history = n_columns - fixed
            if n_history < 1:
                raise InputError(
                    f"the groups {' '.join(words)} need at least {fixed + 1} columns with 'history', "
                    f"the compute has {n_columns}", file=file, parameter="pair_gran_local")
            fields.extend(f"history_{k}" for k in range(1, n_history + 1))
        else:
            fields.extend(names)
    if len(fields) != n_columns:
        raise InputError(
            f"the groups {' '.join(words)} make {len(fields)} columns but the compute has {n_columns} "
            f"(groups are written in the order {', '.join(PAIR_GRAN_LOCAL_GROUPS)})",
            file=file, parameter="pair_gran_local")
    return fields


def _compute_groups(columns: list[str]) -> dict[str, list[tuple[int, int]]]:
    """Header columns grouped by compute/fix id: id -> [(column position, value index)]."""
    groups: dict[str, list[tuple[int, int]]] = {}
    for position, name in enumerate(columns):
        match = _COMPUTE_COLUMN.match(name)
        if match:
            key = f"{match.group(1)}_{match.group(2)}"
            groups.setdefault(key, []).append((position, int(match.group(3) or 1)))
    return groups


def _pick_group(groups, n: int, taken: set[str], what: str, parameter: str, file: str | None):
    candidates = [g for g, cols in groups.items() if len(cols) == n and g not in taken]
    if len(candidates) == 1:
        return candidates[0]
    listing = ", ".join(f"{g} ({len(c)} columns)" for g, c in groups.items()) or "none"
    if not candidates:
        raise InputError(
            f"no compute in the header has the {n} columns of the {what} keyword list; "
            f"computes in the header: {listing}; give columns= to map them", file=file, parameter=parameter)
    raise InputError(
        f"several computes in the header have {n} columns ({', '.join(candidates)}); "
        f"give columns= to say which is the {what}", file=file, parameter=parameter)


def resolve_columns(
    columns: list[str],
    *,
    pair_local: list[str] | None = None,
    property_local: list[str] | None = None,
    pair_gran_local: list[str] | None = None,
    explicit: Mapping | None = None,
    pair_style: str = "granular",
    file: str | None = None,
) -> dict[str, int]:
    """Map fields to column positions (0-based) for a ``dump local`` header."""
    mapping: dict[str, int] = {}
    taken_columns: set[int] = set()

    def put(field: str, position: int):
        if field in mapping and mapping[field] != position:
            raise InputError(
                f"columns {columns[mapping[field]]!r} and {columns[position]!r} both give {field!r}",
                file=file, parameter="columns")
        mapping[field] = position
        taken_columns.add(position)

    # 1. explicit map
    for key, target in dict(explicit or {}).items():
        if isinstance(key, int) or (isinstance(key, str) and key.isdigit()):
            position = int(key) - 1
            if not 0 <= position < len(columns):
                raise InputError(f"column number {key} is outside 1..{len(columns)}", file=file,
                                 parameter="columns")
        elif key in columns:
            position = columns.index(key)
        else:
            raise InputError(f"column {key!r} is not in the header ({' '.join(columns)})", file=file,
                             parameter="columns")
        target = str(target)
        field = target if target in FIELDS else keyword_field(target, pair_style)
        if field is None:
            raise InputError(
                f"columns: {target!r} is neither a field ({', '.join(sorted(FIELDS)[:8])}, ...) nor a "
                f"compute pair/local or property/local keyword", file=file, parameter="columns")
        put(field, position)

    groups = {g: cols for g, cols in _compute_groups(columns).items()
              if not any(p in taken_columns for p, _ in cols)}
    taken_groups: set[str] = set()

    def assign(words_fields: list[str], group: str):
        cols = sorted(groups[group], key=lambda pc: pc[1])
        indices = [i for _, i in cols]
        if indices != list(range(1, len(cols) + 1)):
            raise InputError(f"compute {group} columns are not numbered 1..{len(cols)}", file=file,
                             parameter="columns")
        for field, (position, _) in zip(words_fields, cols):
            if field not in mapping:
                put(field, position)
        taken_groups.add(group)

    # 2. LIGGGHTS pair/gran/local
    if pair_gran_local:
        candidates = [g for g in groups if g not in taken_groups]
        if len(candidates) != 1:
            big = [g for g in candidates if len(groups[g]) >= 3]
            if len(big) != 1:
                raise InputError(
                    f"cannot tell which compute is the pair/gran/local one among "
                    f"{', '.join(candidates) or 'none'}; give columns=", file=file, parameter="pair_gran_local")
            candidates = big
        group = candidates[0]
        assign(pair_gran_local_fields(pair_gran_local, len(groups[group]), file), group)
    # 3. LAMMPS pair/local + property/local: property/local first when the counts differ
    prop_fields = property_local_fields(property_local) if property_local else None
    pair_fields = pair_local_fields(pair_local, pair_style) if pair_local else None
    if prop_fields and pair_fields and len(prop_fields) == len(pair_fields):
        same = [g for g, c in groups.items() if len(c) == len(pair_fields) and g not in taken_groups]
        if same:
            raise InputError(
                f"pair_local and property_local both have {len(pair_fields)} keywords, so the header cannot "
                f"say which compute is which ({', '.join(same)}); give columns=", file=file, parameter="columns")
    if prop_fields:
        remaining = {g: c for g, c in groups.items() if g not in taken_groups}
        matches = [g for g, c in remaining.items() if len(c) == len(prop_fields)]
        if len(matches) == 1:
            assign(prop_fields, matches[0])
        elif len(matches) > 1 and not any(f in mapping for f in prop_fields):
            raise InputError(
                f"several computes in the header have the {len(prop_fields)} columns of property_local "
                f"({', '.join(matches)}); give columns= to say which", file=file, parameter="property_local")
    def unexplained() -> str:
        left = [(g, c) for g, c in groups.items() if g not in taken_groups]
        return ", ".join(f"{g} ({len(c)} columns: {columns[c[0][0]]} .. {columns[c[-1][0]]})" for g, c in left)

    if pair_fields:
        try:
            group = _pick_group(groups, len(pair_fields), taken_groups, "pair_local", "pair_local", file)
        except InputError as error:
            if prop_fields and not any(f in mapping for f in prop_fields) and unexplained():
                raise InputError(
                    f"{error.message}; and property_local ({len(prop_fields)} keywords: "
                    f"{' '.join(property_local)}) explains no compute either: the header shows {unexplained()}; "
                    f"give property_local= (your compute property/local's keywords, e.g. 'patom1 patom2 ptype1 "
                    f"ptype2') and pair_local=", file=file, parameter="property_local") from None
            raise
        assign(pair_fields, group)
    if prop_fields and "particle_i" not in mapping and any(g not in taken_groups for g in groups):
        raise InputError(
            f"property_local has {len(prop_fields)} keywords ({' '.join(property_local)}) but no compute of "
            f"{len(prop_fields)} columns is left for it; the header shows {unexplained()} besides the pair/local "
            f"compute: give property_local= with your compute property/local's keywords (e.g. 'patom1 patom2 "
            f"ptype1 ptype2')", file=file, parameter="property_local")
    # 4. names that say what they are
    for position, name in enumerate(columns):
        if position in taken_columns:
            continue
        field = name if name in FIELDS else keyword_field(name, pair_style)
        if field is not None and field not in mapping and not re.fullmatch(r"p\d+", field):
            put(field, position)
    return mapping
