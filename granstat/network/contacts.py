"""Shared plumbing of :mod:`granstat.network`: one snapshot's contacts as plain arrays.

:func:`snapshot_contacts` turns snapshot ``k`` of a canonical contact dataset
into a :class:`Contacts` record (particle rows, wall ids, forces, branch and
force vectors restricted to the axes present).  Every statistic of the package
(and the force chains and fields built on it) starts from it, so the rules
live in one place:

* particles are the dataset's ``particle_id`` coordinate where it exists (so
  particles without contacts are known), else the positive ids that occur in
  any contact; without ``particle_id`` the particles *of a snapshot* are those
  of its own contacts (:attr:`Contacts.present`): the snapshots of a pooled
  sweep hold different packs, and one's particles are not another's;
* the axes are the global attribute ``spatial_axes`` (``"x z"`` for the DEM),
  else those along which the pack extends by more than a mean radius (2D
  LAMMPS packs lie in x-y; a monolayer whose z varies a little is 2D); at
  least two are kept (x, y, z order): :func:`axes_and_reason`;
* the branch vector ``l`` (centre of i to centre of j, or to the contact point
  for a wall) is ``branch_x/y/z``, else made from the particle positions and,
  for walls, the contact points (or the wall's normal and the radius); the force
  ``f`` on particle i is ``force_x/y/z``, else ``-F_n l/|l|`` where no
  tangential force is known or it is zero (frictionless data);
* every difference of positions (branch vectors from positions, wall lever arms
  from contact points) takes the minimum image across the box's periodic axes
  (:func:`granstat.dataset.snapshot_box`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from granstat.dataset import check_snapshot, contact_slice, minimum_image, snapshot_box
from granstat.errors import InputError

AXES = ("x", "y", "z")


def periods(ds: xr.Dataset, k: int, axes) -> np.ndarray:
    """(d,) periods (m) of snapshot ``k`` along ``axes``: the box length along a periodic axis, else 0.

    Zeros where the dataset has no box: :func:`granstat.dataset.minimum_image` is then the identity.
    """
    box = snapshot_box(ds, k)
    return np.zeros(len(axes)) if box is None else box.periods(axes)


#: an axis along which the particle centres spread less than this many mean radii is flat: the pack is one
#: particle deep along it (two layers of touching spheres differ by at least 0.71 diameters, 1.4 radii)
MONOLAYER_SPREAD = 1.0


def _given_axes(ds: xr.Dataset):
    given = ds.attrs.get("spatial_axes")
    if given is None:
        return None
    axes = tuple(str(given).replace(",", " ").split())
    if len(axes) not in (2, 3) or any(a not in AXES for a in axes) or len(set(axes)) != len(axes):
        raise InputError(f"attribute spatial_axes must name 2 or 3 of x, y, z, got {given!r}",
                         parameter="spatial_axes")
    return tuple(a for a in AXES if a in axes)


def _spread(ds: xr.Dataset, a: str) -> tuple[float, str]:
    """(spread in m, what it is of) along axis ``a``: of the particle centres, else of the branch vectors."""
    if a in ds.variables:
        values = np.asarray(ds[a].values, dtype=np.float64)
        finite = values[np.isfinite(values)]
        if finite.size:
            return float(np.ptp(finite)), "centres"
    name = f"branch_{a}"
    if name in ds.variables:
        values = np.abs(np.nan_to_num(np.asarray(ds[name].values, dtype=np.float64)))
        if values.size:
            return float(values.max()), "branch vectors"
    return 0.0, "nothing"


def axes_and_reason(ds: xr.Dataset) -> tuple[tuple[str, ...], str]:
    """The axes the pack lives in and why (the text results carry as ``spatial_axes_reason``).

    In order: the attribute ``spatial_axes`` (the user's or the source's: the
    DEM's ``"x z"``); else every axis along which the pack extends, an axis
    being flat where the centres (else the branch vectors) spread by less than
    ``MONOLAYER_SPREAD`` mean radii (a monolayer, or a pack one particle deep,
    whose z varies a little is 2D) or not at all; the attribute ``dimension = 2``
    (LAMMPS ``dimension 2``, where a source knows it) drops the flattest of
    three.  At least two axes are kept (x, y, z order).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).

    Returns
    -------
    axes : tuple of str
        The axes, in x, y, z order: ``("x", "z")``, ``("x", "y")`` or ``("x", "y", "z")``.
    reason : str
        Why those axes (the attribute or the spread that decided).
    """
    check_dataset(ds)
    given = _given_axes(ds)
    if given is not None:
        return given, "given (attribute spatial_axes)"
    r = None
    if "radius" in ds.variables:
        values = np.asarray(ds["radius"].values, dtype=np.float64)
        values = values[np.isfinite(values) & (values > 0)]
        r = float(values.mean()) if values.size else None
    spreads = {a: _spread(ds, a) for a in AXES}
    limit = MONOLAYER_SPREAD * r if r is not None else 0.0
    varying = [a for a in AXES if spreads[a][0] > limit]
    notes = []
    for a in AXES:
        spread, what = spreads[a]
        if a not in varying and what != "nothing" and spread > 0:
            notes.append(f"{a} is flat: its {what} spread by {spread:.3g} m, less than "
                         f"{MONOLAYER_SPREAD:g} mean radius ({limit:.3g} m), so the pack is one particle deep")
    dimension = ds.attrs.get("dimension")
    if len(varying) == 3 and dimension is not None and str(dimension).strip() == "2":
        flattest = min(varying, key=lambda a: spreads[a][0])
        varying.remove(flattest)
        notes.append(f"{flattest} dropped: the source says dimension 2")
    for a in sorted(AXES, key=lambda a: -spreads[a][0]):  # a line of particles (or nothing known): still a plane
        if len(varying) >= 2:
            break
        if a not in varying:
            varying.append(a)
    axes = tuple(a for a in AXES if a in varying)
    reason = "; ".join(notes) if notes else (
        "every axis along which the pack extends" if any(s[1] != "nothing" for s in spreads.values())
        else "no positions or branch vectors: x y assumed")
    return axes, reason


def spatial_axes(ds: xr.Dataset) -> tuple[str, ...]:
    """The axes the pack lives in: ``("x", "z")`` (DEM), ``("x", "y")`` (2D LAMMPS, monolayers), ``("x", "y", "z")``.

    A user states them with ``ds.attrs["spatial_axes"] = "x y"``; else they are
    detected (:func:`axes_and_reason`, whose text every result carries).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).

    Returns
    -------
    tuple of str
        The axes, in x, y, z order.
    """
    return axes_and_reason(ds)[0]


def check_dataset(ds, what: str = "the network statistics") -> xr.Dataset:
    """``ds`` itself when it is a contact dataset (an :class:`xarray.Dataset` with ``normal_force``), else an
    InputError saying what was passed: the one type check of every public entry of :mod:`granstat.network`
    (each calls :func:`spatial_axes` first)."""
    if not isinstance(ds, xr.Dataset):
        hint = (" (a DataArray: pass the whole dataset, not one of its variables)"
                if isinstance(ds, xr.DataArray) else "")
        raise InputError(f"{what} need a contact dataset (xarray.Dataset), got {type(ds).__name__}{hint}",
                         parameter="ds")
    if "normal_force" not in ds.variables or "contact_count" not in ds.variables:
        raise InputError(f"{what} need a contact dataset: this Dataset has no normal_force / contact_count "
                         f"(granstat.load reads one)", parameter="ds")
    return ds


def dimension_known(ds: xr.Dataset) -> bool:
    """Whether the data says its dimension: ``spatial_axes``, branch vectors or particle positions."""
    return ("spatial_axes" in ds.attrs or any(f"branch_{a}" in ds.variables for a in AXES)
            or any(a in ds.variables for a in AXES))


def up_axis(axes: tuple[str, ...]) -> int:
    """Position of the vertical axis in ``axes``: z where present, else the last (y of a 2D x-y pack)."""
    return axes.index("z") if "z" in axes else len(axes) - 1


def particle_ids(ds: xr.Dataset) -> np.ndarray:
    """Sorted ids of the particles (the ``particle_id`` coordinate, else the ids seen in contacts)."""
    check_dataset(ds)
    if "particle_id" in ds.coords or "particle_id" in ds.variables:
        ids = np.asarray(ds["particle_id"].values, dtype=np.int64)
        if np.any(np.diff(np.sort(ids)) == 0):
            raise InputError("particle_id lists an id twice", parameter="particle_id")
        return ids
    if "particle_i" not in ds.variables:
        raise InputError("the network needs particle ids: the dataset has no particle_i / particle_j",
                         parameter="particle_i")
    both = np.concatenate([ds["particle_i"].values, ds["particle_j"].values])
    return np.unique(both[both > 0]).astype(np.int64)


def volume_units(d: int) -> str:
    return "m^2" if d == 2 else "m^3"


def stress_units(d: int) -> str:
    return "N/m" if d == 2 else "Pa"


@dataclass
class Contacts:
    """One snapshot's contacts as arrays (``n`` contacts, ``d`` axes).

    ``i``, ``j``: rows of the particles in :attr:`ids` (``-1`` for a wall);
    ``wall``: the wall id (-1..-7) of a wall contact, 0 for a pair; ``fn``,
    ``ft``: normal and tangential force magnitudes (N; ``ft`` NaN where
    unknown); ``force`` (n, d): the force on i (N) and ``branch`` (n, d): from i
    to j or to the contact point (m), None unless asked for.  Wall contacts are
    stored with the particle as ``i`` (a contact listed wall-first is turned
    round: ``force`` and ``branch`` change sign, the branch then running from
    the particle's centre to the contact point).
    """

    k: int
    ids: np.ndarray
    axes: tuple
    i: np.ndarray
    j: np.ndarray
    wall: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    force: np.ndarray | None = None
    branch: np.ndarray | None = None
    present: np.ndarray | None = None  # bool per row of ids: the particle belongs to this snapshot (None: all)

    @property
    def n_particles(self) -> int:
        """The number of particles of this snapshot (rows of :attr:`ids` that are :attr:`present`)."""
        return int(self.ids.size if self.present is None else np.count_nonzero(self.present))

    @property
    def n(self) -> int:
        return int(self.fn.size)

    @property
    def d(self) -> int:
        return len(self.axes)

    @property
    def pair(self) -> np.ndarray:
        return self.wall == 0


def _rows(ids: np.ndarray, values: np.ndarray, k: int) -> np.ndarray:
    """Rows of ``values`` (particle ids, > 0) in ``ids``; walls (<= 0) become -1.

    Ids ``first .. first + N - 1`` in order (every source writes them so) are a
    subtraction; other ids a lookup table (when the largest id is below 8 N)
    or a binary search.
    """
    out = np.full(values.size, -1, dtype=np.int64)
    particle = values > 0
    if not particle.any():
        return out
    wanted = values[particle]
    n = ids.size
    hi = int(wanted.max())
    if n and ids[0] + n - 1 == ids[-1] and np.all(np.diff(ids) == 1):
        rows = wanted - ids[0]
        bad = (rows < 0) | (rows >= n)
    elif n and 0 <= ids.min() and max(hi, int(ids.max())) < 8 * n + 1024:
        table = np.full(max(hi, int(ids.max())) + 1, -1, dtype=np.int64)
        table[ids] = np.arange(n)
        rows = table[wanted]
        bad = rows < 0
    else:
        order = np.argsort(ids, kind="stable")
        sorted_ids = ids[order]
        pos = np.clip(np.searchsorted(sorted_ids, wanted), 0, max(n - 1, 0))
        bad = (sorted_ids[pos] != wanted) if n else np.ones(wanted.size, dtype=bool)
        rows = order[pos] if n else pos
    if np.any(bad):
        raise InputError(f"snapshot {k}: a contact names particle {int(wanted[np.argmax(bad)])}, which is not in "
                         f"particle_id", parameter="particle_id")
    out[particle] = rows
    return out


def _particle_values(ds: xr.Dataset, name: str, k: int) -> np.ndarray | None:
    if name not in ds.variables:
        return None
    var = ds[name]
    if "snapshot" in var.dims:
        return np.asarray(var.isel(snapshot=k).values, dtype=np.float64)
    return np.asarray(var.values, dtype=np.float64)


def _load_bearing(ds: xr.Dataset, k: int, n: int) -> np.ndarray:
    """Boolean per particle row: the particle is in a contact of snapshot ``k`` (it bears load)."""
    ids = particle_ids(ds)
    if ids.size != n or "particle_i" not in ds.variables:
        return np.ones(n, dtype=bool)
    sl = contact_slice(ds, k)
    touched = np.zeros(n, dtype=bool)
    for name in ("particle_i", "particle_j"):
        rows = _rows(ids, np.asarray(ds[name].values[sl], dtype=np.int64), k)
        touched[rows[rows >= 0]] = True
    return touched


#: the ``parameter`` of the refusal of a non-finite position or radius of a particle in contact: bad data,
#: which a statistic that skips what it cannot compute (:func:`granstat.network.summary`) passes on
BAD_PARTICLE_DATA = ("position", "radius")


def _finite_where_loaded(ds: xr.Dataset, k: int, values: np.ndarray, what: str) -> np.ndarray:
    """``values`` (per particle row), refused when one of a load-bearing particle is NaN or infinite.

    A particle without contacts may have an unknown (NaN) position or radius: nothing uses it.
    """
    bad = ~np.isfinite(values) if values.ndim == 1 else ~np.all(np.isfinite(values), axis=1)
    if bad.any():
        bad &= _load_bearing(ds, k, values.shape[0])
        if bad.any():
            ids = particle_ids(ds)
            first = int(ids[np.argmax(bad)]) if ids.size == bad.size else int(np.argmax(bad))
            raise InputError(f"snapshot {k}: {int(bad.sum())} particle(s) in contact have a non-finite {what} "
                             f"(the first: particle {first}); the network needs them finite", parameter=what)
    return values


def positions(ds: xr.Dataset, k: int, axes) -> np.ndarray | None:
    """(N, d) particle positions of snapshot ``k`` (m), or None; non-finite ones of particles in contact refused."""
    cols = [_particle_values(ds, a, k) for a in axes]
    if any(c is None for c in cols):
        return None
    return _finite_where_loaded(ds, k, np.stack(cols, axis=1), "position")


def radii(ds: xr.Dataset, k: int) -> np.ndarray | None:
    """Particle radii of snapshot ``k`` (m), or None; non-finite ones of particles in contact refused."""
    values = _particle_values(ds, "radius", k)
    return None if values is None else _finite_where_loaded(ds, k, values, "radius")


def snapshot_contacts(ds: xr.Dataset, k: int, *, vectors: bool = False, what: str = "this statistic",
                      ids: np.ndarray | None = None, axes: tuple | None = None) -> Contacts:
    """Snapshot ``k`` of ``ds`` as a :class:`Contacts` record; ``vectors=True`` also makes force and branch.

    Raises :class:`InputError` naming what ``what`` needs and the dataset lacks
    (particle ids, force or branch vectors and how to get them, NaN components).
    """
    if "particle_i" not in ds.variables:
        raise InputError(f"{what} needs the particle ids of the contacts (particle_i, particle_j)",
                         parameter="particle_i")
    sl = contact_slice(ds, k)
    k = check_snapshot(ds, k)
    ids = particle_ids(ds) if ids is None else ids
    axes = spatial_axes(ds) if axes is None else axes
    pi = np.asarray(ds["particle_i"].values[sl], dtype=np.int64)
    pj = np.asarray(ds["particle_j"].values[sl], dtype=np.int64)
    fn = np.asarray(ds["normal_force"].values[sl], dtype=np.float64)
    ft = (np.asarray(ds["tangential_force"].values[sl], dtype=np.float64) if "tangential_force" in ds.variables
          else np.full(fn.size, np.nan))
    flip = pi < 0  # a wall listed first: make the particle i
    i_ids = np.where(flip, pj, pi)
    j_ids = np.where(flip, pi, pj)
    wall = np.where(j_ids < 0, j_ids, 0)
    contacts = Contacts(k=k, ids=ids, axes=axes, i=_rows(ids, i_ids, k), j=_rows(ids, j_ids, k),
                        wall=wall, fn=fn, ft=ft)
    if not ("particle_id" in ds.coords or "particle_id" in ds.variables):
        # no list of particles: those of this snapshot are those in its contacts, not the union over snapshots
        present = np.zeros(ids.size, dtype=bool)
        present[contacts.i[contacts.i >= 0]] = True
        present[contacts.j[contacts.j >= 0]] = True
        contacts.present = present
    if vectors:
        sign = np.where(flip, -1.0, 1.0)[:, None]
        contacts.branch = _branch(ds, k, sl, contacts, what) * sign
        contacts.force = _force(ds, sl, contacts, what, flip)
    return contacts


def _components(ds, prefix, sl, axes):
    names = [f"{prefix}_{a}" for a in axes]
    if not all(n in ds.variables for n in names):
        return None
    return np.stack([np.asarray(ds[n].values[sl], dtype=np.float64) for n in names], axis=1)


def _branch(ds, k, sl, c: Contacts, what) -> np.ndarray:
    """Branch vectors in the dataset's own orientation (before turning wall-first contacts round)."""
    branch = _components(ds, "branch", sl, c.axes)
    missing = np.ones(c.n, dtype=bool) if branch is None else ~np.all(np.isfinite(branch), axis=1)
    if branch is not None and not missing.any():  # (a snapshot without contacts and without branch_x: made below)
        return branch
    if branch is None:
        branch = np.full((c.n, c.d), np.nan)
    pos = positions(ds, k, c.axes)
    if pos is None:
        raise InputError(
            f"{what} needs branch vectors: the dataset has no branch_x/y/z"
            f"{' (or NaN ones)' if branch is not None else ''} and no particle positions "
            f"({', '.join(c.axes)}) to make them from", parameter="branch_x")
    pi = np.asarray(ds["particle_i"].values[sl], dtype=np.int64)
    pair = missing & (c.wall == 0)
    sign = np.where(pi < 0, -1.0, 1.0)  # dataset orientation: from particle_i
    period = periods(ds, k, c.axes)
    branch[pair] = minimum_image(pos[c.j[pair]] - pos[c.i[pair]], period) * sign[pair, None]
    walls = missing & (c.wall != 0)
    if walls.any():
        point = _components(ds, "contact", sl, c.axes)
        lever = np.full((int(walls.sum()), c.d), np.nan)
        if point is not None:
            lever = minimum_image(point[walls] - pos[c.i[walls]], period)
        bad = ~np.all(np.isfinite(lever), axis=1)
        if bad.any():
            r = radii(ds, k)
            if r is None:
                raise InputError(f"{what} needs the branch vectors of wall contacts: give branch_x/y/z, "
                                 "contact_x/y/z or particle radii", parameter="branch_x")
            overlap = (np.asarray(ds["overlap"].values[sl], dtype=np.float64)[walls] if "overlap" in ds.variables
                       else np.zeros(int(walls.sum())))
            overlap = np.nan_to_num(overlap)
            up = up_axis(c.axes)
            normal = np.zeros((int(walls.sum()), c.d))  # from the particle towards the wall
            wid = c.wall[walls]
            normal[wid == -1, up] = -1.0
            normal[wid == -2, up] = 1.0
            normal[wid == -3, 0] = -1.0
            normal[wid == -4, 0] = 1.0
            if "y" in c.axes and c.axes.index("y") != up:  # front (y low) and back (y high): 3D walls normal to y
                normal[wid == -6, c.axes.index("y")] = -1.0
                normal[wid == -7, c.axes.index("y")] = 1.0
            unknown_wall = bad & ~np.any(normal != 0, axis=1) & (wid != -5)
            if unknown_wall.any():
                raise InputError(f"{what}: {int(unknown_wall.sum())} wall contact(s) (wall "
                                 f"{int(wid[unknown_wall][0])}) have no branch vector or contact point and their "
                                 "wall is not normal to an axis of the pack", parameter="branch_x")
            unknown = bad & (wid == -5)
            if unknown.any():
                raise InputError(f"{what}: {int(unknown.sum())} contact(s) with wall -5 ('other') have no branch "
                                 "vector or contact point, so their lever arm is unknown", parameter="branch_x")
            arm = (r[c.i[walls]] - 0.5 * overlap)[:, None] * normal
            lever[bad] = arm[bad]
        branch[walls] = lever * sign[walls, None]
    return branch


def _force(ds, sl, c: Contacts, what, flip) -> np.ndarray:
    force = _components(ds, "force", sl, c.axes)
    if force is not None:
        bad = ~np.all(np.isfinite(force), axis=1)
        if bad.any():
            raise InputError(f"{what}: {int(bad.sum())} contact(s) of snapshot {c.k} have NaN force components "
                             f"(first at contact {sl.start + int(np.argmax(bad))})", parameter="force_x")
        return force * np.where(flip, -1.0, 1.0)[:, None]
    if np.all(np.isnan(c.ft)) or not np.any(np.nan_to_num(c.ft)):
        length = np.linalg.norm(c.branch, axis=1)
        if np.any(length == 0):
            raise InputError(f"{what}: a contact of snapshot {c.k} has a zero branch vector, so the "
                             "direction of its force is unknown", parameter="branch_x")
        return -c.fn[:, None] * c.branch / length[:, None]
    raise InputError(f"{what} needs the contact force vectors force_x/y/z: the dataset has tangential forces "
                     "but not their directions (LAMMPS: dump fx fy fz and p1 p2 p3; LIGGGHTS: the force group)",
                     parameter="force_x")


def unit_and_length(branch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, d) unit vectors ``l / |l|`` and lengths ``|l|`` (m); a zero branch is an InputError."""
    length = np.sqrt(np.sum(branch * branch, axis=1))
    if np.any(length == 0):
        raise InputError("a contact has a zero branch vector (coincident centres): its direction is unknown",
                         parameter="branch_x")
    return branch / length[:, None], length

