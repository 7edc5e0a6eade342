"""The ``deme`` source: DEM-Engine (DEME, Chrono's GPU DEM) contact CSVs and sphere files.

``DEMSolver::WriteContactFile`` (``DEMDynamicThread::writeContactsAsCsv``)
writes one comma-separated header line, no spaces, with the groups its
``SetContactOutputContent`` flags ask for, in this fixed order::

    contact_type[,A,B][,geoA,geoB][,f_x,f_y,f_z][,X,Y,Z][,n_x,n_y,n_z][,torque_x,torque_y,torque_z][,<wildcards>]

(the default: ``contact_type,A,B,geoA,geoB,f_x,f_y,f_z,X,Y,Z`` and the
contact wildcards of the model, in alphabetical order).  ``contact_type`` is
``SS`` (sphere-sphere), ``SM`` (sphere-mesh) or ``SA`` (sphere-analytical
object: plane, plate, cylinder...); ``geoA`` is a sphere, ``geoB`` a sphere,
a triangle or an analytical entity; ``A``/``B`` are their owners.  ``f`` is
the contact force **on A** (B gets -f), ``X,Y,Z`` the contact point and
``n`` = normalize(contact point - centre of A), A's outward normal.

In the dataset ``particle_i`` is geoA + 1 (the sphere: row geoA of the sphere
file; the owner ``A`` where the file has no geometry ids; granstat's ids are
positive), ``particle_j`` geoB + 1 for a sphere, or the wall of an ``SA``/``SM`` entity named by its
inward normal (-n, the mean over its contacts: +z bottom, -z top, +x left,
-x right, +y front, -y back, else "other").  The force on ``particle_i`` is
``f``; the normal force ``-f.n`` (compression positive), the tangential force
``|f - (f.n) n|``; the branch vector ``x_B - x_A`` for a pair, the contact
point minus ``x_A`` for a wall; the overlap of a pair ``r_A + r_B - |x_B - x_A|``.
Without ``n`` columns the normal comes from the positions (``spheres=``):
the contact point minus the centre of A.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np
import pandas as pd

from granstat.dataset import SNAPSHOT_VARIABLES, WALL_IDS, from_ragged
from granstat.errors import InputError
from granstat.sources import ForceSource
from granstat.sources.contacts import apply_tensile, check_tensile, lengths, repeated_pair, wall_from_normal
from granstat.sources.boxes import BOX_ATTRIBUTE, NO_BOX, OPTION_BOX, box_option, grain_roles
from granstat.sources.series import existing_files, file_token, pair_by_step, series_dataset
from granstat.sources.tables import RowLines, read_table
from granstat_chrono._kernels import NORMAL_COLUMNS, NORMAL_FROM_CENTRES, NORMAL_FROM_POINT, pair_contacts, pair_ids
from granstat_chrono.files import (ID_OFFSET, UNITS, body_ids, check_units, expand, first_line_starts, header_of,
                                   read_spheres, step_of)

__all__ = ["DemeSource", "CONTACT_TYPES", "read_contacts"]

#: DEM-Engine's contact types: sphere-sphere, sphere-mesh, sphere-analytical.
CONTACT_TYPES = ("SS", "SM", "SA")


#: The columns :func:`deme_snapshot` uses (of geoA/geoB and A/B only the first pair the file has).
USED_COLUMNS = frozenset({"contact_type", "geoA", "geoB", "A", "B", "f_x", "f_y", "f_z", "X", "Y", "Z", "n_x", "n_y",
                          "n_z"})


def read_contacts(path: str, columns=None) -> dict[str, np.ndarray]:
    """The columns of a DEM-Engine contact CSV (``contact_type`` a pandas Categorical).

    ``columns``: the names wanted (default every column of the header); the
    others' fields must be there in every row but are passed over unconverted.
    """
    names = header_of(path)
    if names[0] != "contact_type":
        raise InputError(f"a DEM-Engine contact file starts with the column contact_type; its header is "
                         f"{','.join(names)}", file=path, line=1)
    for group in (("f_x", "f_y", "f_z"),):
        if not all(name in names for name in group):
            raise InputError("the file has no contact forces f_x,f_y,f_z (SetContactOutputContent must include "
                             "FORCE)", file=path, line=1)
    if not (("geoA" in names and "geoB" in names) or ("A" in names and "B" in names)):
        raise InputError("the file names no bodies: it needs geoA,geoB (GEO_ID) or A,B (OWNER)", file=path, line=1)
    if len(set(names)) != len(names):
        raise InputError(f"a column appears twice in the header {','.join(names)}", file=path, line=1)
    # every column but contact_type is numbers: ids, forces, points, normals, torques, and the contact
    # wildcards (DEM-Engine keeps them as floats): a cell of a column read that is not a number is refused,
    # naming it
    skipped = () if columns is None else [name for name in names if name not in columns and name != "contact_type"]
    table = read_table(path, names, delimiter=",", skip_lines=1, text_columns=("contact_type",), categorical=True,
                       skip_columns=skipped)
    kinds = table["contact_type"]  # a Categorical: a code per row, a word per kind
    unknown = [k for k, word in enumerate(kinds.categories) if word not in CONTACT_TYPES]
    if unknown:
        k = int(np.flatnonzero(np.isin(kinds.codes, unknown))[0])
        raise InputError(f"unknown contact_type {str(kinds[k])!r} (DEM-Engine writes SS, SM, SA)", file=path,
                         line=int(RowLines(path, kinds.size, skip_lines=1)[k]), column="contact_type")
    return table


def deme_snapshot(path: str, spheres: dict | None, *, units: str, tensile: str, walls: dict) -> dict:
    """One snapshot of a DEM-Engine contact file (see the module docstring), in SI units."""
    names = header_of(path)
    geo = "geoA" in names and "geoB" in names
    wanted = USED_COLUMNS - ({"A", "B"} if geo else set())
    table = read_contacts(path, wanted)
    m = table["contact_type"].size
    snap = table_snapshot(path, table, spheres, units=units, tensile=tensile, walls=walls)
    if geo:  # spheres by their geometry ids: a pair is one contact (by owners, two clumps may touch at several)
        _refuse_repeated_contacts(path, table, m)
    step = step_of(path)
    if step is not None:
        snap["timestep"] = step
    return snap


def _refuse_repeated_contacts(path: str, table: dict, m: int) -> None:
    """Refuse a contact listed twice: a sphere with one sphere (SS, either order), one analytical entity (SA) or
    one mesh triangle (SM), by geometry ids (checked whole and >= 0 by the snapshot), naming both lines."""
    kinds = table["contact_type"]
    codes = np.asarray(kinds.codes, dtype=np.int64)
    words = list(kinds.categories)
    a, b = table["geoA"].astype(np.int64), table["geoB"].astype(np.int64)
    big = int(max(a.max(), b.max())) + 1 if m else 0
    if big * (len(words) + 1) >= 2**62:  # ids too large to shift apart by kind (DEM-Engine writes none)
        return
    pair = codes == (words.index("SS") if "SS" in words else -1)
    found = repeated_pair(a, np.where(pair, b, b + big * (codes + 1)))  # each kind's bodies apart from spheres
    if found is None:
        return
    earlier, later = found
    lines = RowLines(path, m, skip_lines=1)
    kind = words[int(codes[later])]
    other = "sphere" if pair[later] else "triangle" if kind == "SM" else "entity"
    raise InputError(f"the {kind} contact of sphere {int(a[later])} with {other} {int(b[later])} is listed twice "
                     f"(also at line {int(lines[earlier])}); DEM-Engine writes each once", file=path,
                     line=int(lines[later]))


def table_snapshot(path: str, table: dict, spheres: dict | None, *, units: str, tensile: str, walls: dict,
                   fused: bool | None = None) -> dict:
    """The snapshot of the columns ``table`` of a contact file (:func:`read_contacts`; its force and contact
    columns may be changed in place).

    A file of sphere-sphere contacts only, with its spheres, is computed by
    the one-pass kernel (:func:`granstat_chrono._kernels.pair_contacts`)
    where :func:`fused_matches` (default; ``fused`` forces the choice); any
    other by NumPy, one array a step.  The same bits either way.
    """
    m = table["contact_type"].size
    geo = "geoA" in table
    kinds = table["contact_type"]
    codes = np.asarray(kinds.codes)
    words = list(kinds.categories)
    pair = codes == words.index("SS") if "SS" in words else np.zeros(m, dtype=bool)  # compared as integer codes
    all_pairs = bool(pair.all())
    snap = None
    if all_pairs and spheres is not None and (fused_matches() if fused is None else fused):
        snap = _fused_snapshot(table, spheres, table["geoA" if geo else "A"], table["geoB" if geo else "B"],
                               units=units, tensile=tensile)
    if snap is None:  # the NumPy path, which also names a bad id
        lines = RowLines(path, m, skip_lines=1)  # the file line of each row, found if an error names one
        id_a = body_ids(path, table["geoA" if geo else "A"], "geoA" if geo else "A")
        id_b = body_ids(path, table["geoB" if geo else "B"], "geoB" if geo else "B")
        if spheres is not None:
            n_spheres = spheres["radius"].size
            for ids, name, mask in ((id_a, "geoA", None), (id_b, "geoB", pair)):
                outside = ids >= n_spheres if mask is None else mask & (ids >= n_spheres)
                if outside.any():
                    k = int(np.flatnonzero(outside)[0])
                    raise InputError(f"sphere {int(ids[k])} is not in the sphere file ({n_spheres} spheres)",
                                     file=path, line=int(lines[k]), column=name if geo else name[-1])
        snap = _numpy_snapshot(path, table, spheres, id_a, id_b, kinds, pair, all_pairs, lines, units=units,
                               tensile=tensile, walls=walls)
    top = snap["particle_j"] == WALL_IDS["top"]
    if top.any():
        snap["applied_load"] = float(snap["normal_force"][top].sum())
    return snap


def _fused_snapshot(table, spheres, geo_a, geo_b, *, units, tensile) -> dict | None:
    """:func:`_numpy_snapshot` of sphere-sphere contacts in one pass; None (the table untouched) where an id is
    not a sphere's row (the NumPy path names it) or where rows with a tensile normal force are to be dropped or
    refused (the NumPy path does that).

    New memory is only the dataset's new columns (no id, file-line or
    ``(m, 3)`` temporaries): each is a separate array, which reuses the
    memory of arrays freed before it (a block of them all, 7 MB, took 37 %
    more first-touch page faults in a fresh process, where the benchmark reads).
    """
    length, force_unit = UNITS[units]
    m = geo_a.size
    ids = [np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)]
    if not pair_ids(geo_a, geo_b, spheres["radius"].size, ID_OFFSET, ids[0], ids[1]):
        return None
    empty = np.empty(0)
    cp = all(c in table for c in "XYZ")
    columns = all(f"n_{a}" in table for a in "xyz")
    mode = NORMAL_COLUMNS if columns else NORMAL_FROM_POINT if cp else NORMAL_FROM_CENTRES
    f = [table[name] for name in ("f_x", "f_y", "f_z")]
    c = [table[name] for name in "XYZ"] if cp else [empty] * 3
    n = [table[f"n_{a}"] for a in "xyz"] if columns else [empty] * 3
    clip = tensile == "clip"
    # the outputs: the input columns themselves (a row is written with what was read from it, changed only by
    # the clip, which never hands back to the NumPy path), or new columns where the units scale them
    scaled_force, scaled_contact = force_unit != 1.0, cp and length != 1.0
    new = [np.empty(m) for _ in range(6 + 3 * scaled_force + 3 * scaled_contact)]
    normal, tangential, overlap, *branch = new[:6]
    force = new[6:9] if scaled_force else f
    contact = (new[-3:] if scaled_contact else c) if cp else [empty] * 3
    negatives, nan_branch = pair_contacts(*f, *c, *n, spheres["x"], spheres["y"], spheres["z"], spheres["radius"],
                                          ids[0], ids[1], ID_OFFSET, mode, force_unit, length, clip, normal,
                                          tangential, *force, *contact, *branch, overlap)
    if negatives and not clip:
        return None
    snap = {"normal_force": normal, "tangential_force": tangential, "particle_i": ids[0], "particle_j": ids[1],
            "force_x": force[0], "force_y": force[1], "force_z": force[2]}
    if cp:
        snap.update(contact_x=contact[0], contact_y=contact[1], contact_z=contact[2])
    if not nan_branch:
        snap.update(branch_x=branch[0], branch_y=branch[1], branch_z=branch[2])
    snap["overlap"] = overlap
    return snap


def _numpy_snapshot(path, table, spheres, id_a, id_b, kinds, pair, all_pairs, lines, *, units, tensile,
                    walls) -> dict:
    """The snapshot by NumPy, one array a step (any contact types; the spheres' rows already checked)."""
    length, force_unit = UNITS[units]
    m = id_a.size
    codes = np.asarray(kinds.codes)

    def of_kind(word):  # the rows of one contact type, compared as integer codes
        words = list(kinds.categories)
        return codes == words.index(word) if word in words else np.zeros(m, dtype=bool)

    f = np.column_stack([table["f_x"], table["f_y"], table["f_z"]])
    if force_unit != 1.0:  # in place: the same products, no second array
        f *= force_unit
    cp = np.column_stack([table["X"], table["Y"], table["Z"]]) if all(c in table for c in "XYZ") else None
    if cp is not None and length != 1.0:
        cp *= length
    xyz = None
    if spheres is not None:
        xyz = np.column_stack([spheres["x"], spheres["y"], spheres["z"]])
        xa = xyz.take(id_a, axis=0)  # the centre of sphere A of each contact (take: fancy indexing's rows, faster)
    if all(f"n_{a}" in table for a in "xyz"):
        n = np.column_stack([table[f"n_{a}"] for a in "xyz"])
    elif xyz is not None and cp is not None:
        n = cp - xa
        n /= lengths(n)[:, None]
    elif xyz is not None and not (~pair).any():
        n = xyz.take(id_b, axis=0) - xa
        n /= lengths(n)[:, None]
    else:
        raise InputError("the normal direction is unknown: the file has no n_x,n_y,n_z (SetContactOutputContent "
                         "NORMAL) and no sphere file was given (spheres=)", file=path, parameter="spheres")
    fn_signed = np.einsum("ij,ij->i", f, n)
    np.negative(fn_signed, out=fn_signed)  # in place: fewer new arrays, fewer first-touch page faults
    keep, normal, _ = apply_tensile(fn_signed, tensile, file=path, lines=lines)
    if keep.all():
        keep = slice(None)  # every row: views, not copies
    tangential_vector = n * fn_signed[:, None]
    tangential_vector += f  # f + fn n, the same sums (IEEE + and * commute)
    force = f
    negative = fn_signed < 0
    if tensile == "clip" and negative.any():
        force = f.copy()
        force[negative] += fn_signed[negative, None] * n[negative]  # no normal force left: the tangential part
    particle_j = id_b if all_pairs else id_b.copy()
    inward = None if all_pairs else -n
    for kind in ("SA", "SM") if not all_pairs else ():
        rows = of_kind(kind)
        for entity in np.unique(id_b[rows]):
            mask = rows & (id_b == entity)
            key = (kind, int(entity))
            particle_j[mask] = walls.get(key, wall_from_normal(inward[mask].mean(axis=0)))
    particle_j = particle_j + ID_OFFSET if all_pairs else np.where(pair, particle_j + ID_OFFSET, particle_j)
    snap = {"normal_force": normal, "tangential_force": lengths(tangential_vector)[keep],
            "particle_i": id_a[keep] + ID_OFFSET, "particle_j": particle_j[keep],
            "force_x": force[keep, 0], "force_y": force[keep, 1], "force_z": force[keep, 2]}
    if cp is not None:
        snap.update(contact_x=cp[keep, 0], contact_y=cp[keep, 1], contact_z=cp[keep, 2])
    if xyz is not None:
        id_b_spheres = id_b if all_pairs else np.where(pair, id_b, 0)
        centres = xyz.take(id_b_spheres, axis=0)  # from sphere A to sphere B (row 0 for a wall contact)
        centres -= xa
        branch = centres if all_pairs else np.where(pair[:, None], centres, np.nan)
        if cp is not None and not all_pairs:
            branch[~pair] = cp[~pair] - xa[~pair]
        if not np.isnan(branch).any():
            snap.update(branch_x=branch[keep, 0], branch_y=branch[keep, 1], branch_z=branch[keep, 2])
        r = spheres["radius"]
        overlap = r.take(id_a)
        overlap += r.take(id_b_spheres)
        overlap -= lengths(centres)  # (r_a + r_b) - |centres|, as before, in one array
        if not all_pairs:
            overlap = np.where(pair, overlap, np.nan)
        snap["overlap"] = overlap[keep]
    return snap


@functools.lru_cache(maxsize=1)
def fused_matches() -> bool:
    """Whether the one-pass kernel gives the NumPy path's bits here (checked once per process, on a probe).

    The probe has every kind of row the kernel distinguishes (zero and
    signed-zero forces, tensile rows under the clip, a contact point on a
    centre, each source of the normal, CGS units): every output of both
    paths is compared byte for byte.  NumPy's ``einsum`` adds a row's three
    products in an order of its own (SIMD-dependent); where it is not the
    kernel's, the reader keeps to NumPy.
    """
    rng = np.random.default_rng(23)
    m, n_spheres = 4096, 500
    spheres = {"x": rng.uniform(0, 0.1, n_spheres), "y": rng.uniform(0, 0.1, n_spheres),
               "z": rng.uniform(0, 0.1, n_spheres), "radius": rng.uniform(1e-3, 2e-3, n_spheres)}
    id_a = rng.integers(0, n_spheres, m).astype(np.float64)
    id_b = rng.integers(0, n_spheres, m).astype(np.float64)
    columns = {name: rng.normal(scale=0.02, size=m) for name in ("f_x", "f_y", "f_z", "n_x", "n_y", "n_z")}
    for name, axis in (("X", "x"), ("Y", "y"), ("Z", "z")):
        columns[name] = rng.uniform(0, 0.1, m)
    for name in ("f_x", "f_y", "f_z"):  # zero forces, signed zeros
        columns[name][:64] = 0.0
        columns[name][64:128] = -0.0
        columns[name][128:160] = rng.choice([0.0, -0.0, 1e-300], 32)
    for name, axis in (("X", "x"), ("Y", "y"), ("Z", "z")):  # a contact point on the centre of A
        columns[name][200] = spheres[axis][int(id_a[200])]
    kinds = pd.Categorical.from_codes(np.zeros(m, dtype=np.int8), categories=["SS"])
    for units in UNITS:
        for drop in ((), ("n_x", "n_y", "n_z"), ("n_x", "n_y", "n_z", "X", "Y", "Z")):
            table = {"contact_type": kinds, "geoA": id_a, "geoB": id_b,
                     **{k: v.copy() for k, v in columns.items() if k not in drop}}
            twin = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in table.items()}
            with np.errstate(invalid="ignore", divide="ignore"):
                fast = table_snapshot("probe", table, spheres, units=units, tensile="clip", walls={}, fused=True)
                slow = table_snapshot("probe", twin, spheres, units=units, tensile="clip", walls={}, fused=False)
            if list(fast) != list(slow) or any(not _same_bits(fast[k], slow[k]) for k in fast):
                return False
    return True


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(
        b).tobytes()


def parse_walls(value) -> dict:
    """The ``walls`` option: ``"SA:0=bottom SA:1=top"`` or ``{("SA", 0): "bottom"}`` -> {(type, id): wall id}."""
    if value is None:
        return {}
    if isinstance(value, str):
        pairs = [item.split("=", 1) for item in value.split()]
        if any(len(p) != 2 or ":" not in p[0] for p in pairs):
            raise InputError("walls is 'SA:ID=NAME ...', e.g. 'SA:0=bottom SM:12=other'", parameter="walls")
        value = {tuple(k.split(":", 1)): v for k, v in pairs}
    if not isinstance(value, Mapping):
        raise InputError(f"walls is 'SA:ID=NAME ...' or a mapping {{('SA', 0): 'bottom'}}, got {value!r}",
                         parameter="walls")
    out = {}
    for key, name in dict(value).items():
        kind, entity = (key.split(":", 1) if isinstance(key, str) else key)
        if kind not in ("SA", "SM") or str(entity).strip().lstrip("-").isdigit() is False:
            raise InputError(f"walls: {key!r} is not 'SA:ID' or 'SM:ID'", parameter="walls")
        if str(name).lower() not in WALL_IDS:
            raise InputError(f"walls: unknown wall {name!r}; names: {', '.join(WALL_IDS)}", parameter="walls")
        out[(kind, int(entity))] = WALL_IDS[str(name).lower()]
    return out


class DemeSource(ForceSource):
    """DEM-Engine contact CSVs (see the module docstring).

    Options
    -------
    spheres : str, optional
        The ``WriteSphereFile`` CSV of the same frame (``X,Y,Z,r``...), or a
        ``*`` pattern with one per contact file: positions, radii, branch
        vectors, overlaps.
    units : {"si", "cgs"}
        The units of the files (default si, as DEM-Engine's demos).
    walls : dict or str, optional
        ``"SA:0=bottom"``: the wall of an analytical (``SA``) or mesh (``SM``)
        entity; default named by its normal.
    tensile : {"clip", "drop", "raise"}
        Contacts with an attractive normal force (cohesive models).
    chunks : {None, "snapshot"}
        A lazy dataset, one dask chunk per file of a series.
    box : list of float or str, optional
        The simulation domain, ``xmin xmax ymin ymax zmin zmax`` in the files'
        units (``nan`` where unknown): the files do not carry it.  Default: no box.
    periodic : str
        The periodic axes of ``box`` (``"xy"``); default none.
    """

    name = "deme"
    description = "DEM-Engine (DEME) contact CSV files (WriteContactFile) with their sphere files"
    url = "https://github.com/projectchrono/DEM-Engine"
    file_extensions = (".csv",)
    file_options = ("spheres",)
    list_options = ("box",)
    option_help = {"spheres": "the WriteSphereFile CSV of the same frame (positions and radii)",
                   "box": "the domain xmin xmax ymin ymax zmin zmax (files' units): not in the files",
                   "units": "units of the files: si (default) or cgs"}

    def __init__(self, path=None, *, spheres: str | None = None, units: str = "si", walls=None,
                 tensile: str = "clip", chunks: str | None = None, box: list[float] | None = None,
                 periodic: str = "") -> None:
        check_units(units, required=True)
        if chunks not in (None, "snapshot"):
            raise InputError(f"chunks must be None or 'snapshot', got {chunks!r}", parameter="chunks")
        self._box = box_option(box, periodic, length=UNITS[units][0])
        super().__init__(path, spheres=spheres, units=units, walls=walls, tensile=check_tensile(tensile),
                         chunks=chunks, box=box, periodic=periodic)
        self._walls = parse_walls(walls)
        files = expand(self.path)
        if spheres is None:
            self._frames = [(f, None) for f in files]
        else:
            self._frames = pair_by_step(files, existing_files(spheres, "spheres"), parameter="spheres")

    @classmethod
    def guess_can_open(cls, path) -> bool:
        return first_line_starts(path, "contact_type,")

    def _spheres(self, path):
        if path is None:
            return None
        cache = self.__dict__.setdefault("_sphere_cache", {})  # particles_of and the snapshots read each file
        if path not in cache:
            cache[path] = read_spheres(path, length=UNITS[self.options["units"]][0])
        return cache[path]

    def _read_one(self, frame):
        path, spheres = frame
        snap = deme_snapshot(path, self._spheres(spheres), units=self.options["units"],
                             tensile=self.options["tensile"], walls=self._walls)
        return {**snap, **self._box} if self._box else snap

    def _read(self):
        self.__dict__.pop("_sphere_cache", None)
        attrs = {"deme_force_convention": "f is the force on A (particle_i = geoA + 1)",
                 "particle_id_offset": ID_OFFSET, BOX_ATTRIBUTE: OPTION_BOX if self._box else NO_BOX}
        lazy = self.options["chunks"] == "snapshot"
        if not lazy and len(self._frames) == 1 and not self._box:  # one file: its columns are the dataset's
            particles = particles_of(self._frames, self._spheres)  # first, as series_dataset's argument
            snap = self._read_one(self._frames[0])
            scalars = {name: np.asarray([snap.pop(name)]) for name in list(snap) if name in SNAPSHOT_VARIABLES}
            return from_ragged(snap, [snap["normal_force"].size], scalars=scalars, source=self.name,
                               source_options=self.options, particles=particles, attrs=attrs, check=False)
        return series_dataset(self._frames, self._read_one, source=self.name, source_options=self.options,
                              particles=particles_of(self._frames, self._spheres), attrs=attrs, lazy=lazy,
                              token=file_token([f for pair in self._frames for f in pair if f]))


def particles_of(frames, read) -> dict | None:
    """Radii of the first sphere file, positions of each (snapshot, particle); None without sphere files."""
    if frames[0][1] is None:
        return None
    first = read(frames[0][1])
    out = {"particle_id": first["particle_id"], "radius": first["radius"],
           **grain_roles(first["radius"].size, first.get("particle_type"))}
    if len(frames) == 1:
        out.update(x=first["x"], y=first["y"], z=first["z"])
        return out
    stacks = {a: [] for a in "xyz"}
    for _, path in frames:
        spheres = first if path == frames[0][1] else read(path)
        if spheres["radius"].size != first["radius"].size:
            raise InputError(f"{spheres['radius'].size} spheres here, {first['radius'].size} in the first file",
                             file=path)
        for a in "xyz":
            stacks[a].append(spheres[a])
    out.update({a: np.vstack(stacks[a]) for a in "xyz"})
    return out
