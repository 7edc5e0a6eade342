"""Fabric tensors, their anisotropies and the stress-force-fabric relation.

For the contacts c (``n`` = l/|l| from particle i to j, ``g = -f`` the force
on j, ``f_n = g . n`` the normal force, ``g_t = g - f_n n`` its tangential part):

    contact fabric (Satake)  chi^c = (1/N_c) sum n (x) n                   trace 1
    normal-force fabric      chi^n = (1/(N_c <f_n>)) sum f_n n (x) n       trace 1
    tangential-force fabric  chi^t = (1/(N_c <f_n>)) sum n (x) g_t         trace 0
    branch fabric            chi^l = (1/(N_c <l>)) sum |l| n (x) n         trace 1

and the stress of Eq. (1) of :mod:`granstat.network.stress` is exactly
``sigma = (1/V) sum |l| n (x) g``, which the stress-force-fabric relation
approximates by ``sigma ~ (N_c <l> <f_n> / V) (chi^n + chi^t)`` (exact when
|l| is uncorrelated with the forces).

Anisotropies (the linear decomposition of Rothenburg & Bathurst 1989 in 2D,
Ouadfel & Rothenburg 2001 in 3D): with ``A = 4`` (2D) or ``15/2`` (3D) and
``'`` the deviatoric part, ``a^c = A chi^c'``, ``a^n = A chi^n' - a^c``,
``a^t = A sym(chi^t)``, ``a^l = A chi^l' - a^c``.  In 2D, ``E(theta) = (1 + a_c
cos 2(theta - theta_c)) / 2 pi`` gives the scalar ``a_c`` (the positive eigenvalue
of ``a^c``) and the direction ``theta_c``, and to first order
``q/p ~ (a_c + a_n + a_t)/2``; in 3D the scalar is the invariant
``sqrt(3/2 a:a)`` and ``q/p ~ (2/5)(a_c + a_n + a_t)`` (axisymmetric states).
The amplitudes add with the sign of their directions: :func:`q_over_p_fabric`
sums the tensors, so a contact anisotropy across the force anisotropy
subtracts (60 vertical contacts of force 1 and 40 horizontal of force 2: a_c =
0.4 vertical, a_n = 0.686 horizontal, q/p = (0.686 - 0.4)/2 = 0.143, the stress's).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import n_snapshots
from granstat.errors import InputError
from granstat.network.contacts import particle_ids, snapshot_contacts, spatial_axes, unit_and_length

__all__ = ["fabric", "anisotropy", "FABRIC_KINDS", "fabric_tensors", "q_over_p_fabric"]

FABRIC_KINDS = ("contact", "normal_force", "tangential_force", "branch")
_LONG = {"contact": "contact fabric tensor (Satake)", "normal_force": "normal-force fabric tensor",
         "tangential_force": "tangential-force fabric tensor", "branch": "branch fabric tensor"}


def fabric_tensors(c, select=None) -> dict:
    """The four fabrics (d, d) and N_c, <l>, <f_n> and ``sum |l| n (x) g`` of contacts ``c[select]``.

    ``select``: a boolean mask or None (all); the sums are matrix products (BLAS), O(N_c d^2).
    """
    d = c.d
    if select is not None and not np.all(select):
        branch, g = c.branch[select], -c.force[select]
    else:
        branch, g = c.branch, -c.force
    n_c = branch.shape[0]
    out = {"n_contacts": n_c}
    if n_c == 0:
        nan = np.full((d, d), np.nan)
        out.update(contact=nan, normal_force=nan, tangential_force=nan, branch=nan, mean_length=np.nan,
                   mean_normal_force=np.nan, exact=nan)
        return out
    unit, length = unit_and_length(branch)
    fn = np.sum(g * unit, axis=1)
    gt = g - fn[:, None] * unit
    mean_fn = fn.mean()
    mean_l = length.mean()
    out["contact"] = (unit.T @ unit) / n_c
    with np.errstate(invalid="ignore", divide="ignore"):
        out["normal_force"] = ((unit * fn[:, None]).T @ unit) / (n_c * mean_fn)
        out["tangential_force"] = (unit.T @ gt) / (n_c * mean_fn)
    out["branch"] = (branch.T @ unit) / (n_c * mean_l)
    out["mean_length"] = mean_l
    out["mean_normal_force"] = mean_fn
    out["exact"] = branch.T @ g
    return out


def _kind(kind):
    if kind not in FABRIC_KINDS:
        raise InputError(f"unknown fabric kind {kind!r}; known: {', '.join(FABRIC_KINDS)}", parameter="kind")
    return kind


def fabric(ds: xr.Dataset, kind: str = "contact", walls: bool = False) -> xr.DataArray:
    """A fabric tensor of every snapshot: DataArray (snapshot, row, column), dimensionless.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    kind : {"contact", "normal_force", "tangential_force", "branch"}
        ``"contact"`` (default: Satake's, trace 1), ``"normal_force"``,
        ``"tangential_force"``, ``"branch"`` (see the module docstring).
    walls : bool
        Include the wall contacts (default False: particle pairs only).

    Returns
    -------
    xarray.DataArray
        (snapshot, row, column), dimensionless.  An empty snapshot gives NaN.
    """
    kind = _kind(kind)
    axes = spatial_axes(ds)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    out = np.full((n_s, len(axes), len(axes)), np.nan)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what=f"the {kind} fabric", ids=ids, axes=axes)
        out[k] = fabric_tensors(c, None if walls else c.pair)[kind]
    return xr.DataArray(out, dims=("snapshot", "row", "column"), coords={"row": list(axes), "column": list(axes)},
                        attrs={"units": "1", "long_name": _LONG[kind], "kind": kind, "walls": int(bool(walls)),
                               "spatial_axes": " ".join(axes)})


def _deviator(t):
    d = t.shape[-1]
    return t - np.trace(t) / d * np.eye(d)


def as_scalar(a):
    """2D: the positive eigenvalue of a traceless symmetric a and its direction (deg); 3D: sqrt(3/2 a:a)."""
    if not np.all(np.isfinite(a)):
        return np.nan, np.nan
    if a.shape[0] == 2:
        u, v = a[0, 0], 0.5 * (a[0, 1] + a[1, 0])
        return float(np.hypot(u, v)), float(np.degrees(0.5 * np.arctan2(v, u)) % 180.0)
    return float(np.sqrt(1.5 * np.sum(a * a))), np.nan


def anisotropy_tensors(tensors: dict, d: int) -> dict:
    """The traceless anisotropy tensors a^c, a^n, a^t, a^l (d, d) from :func:`fabric_tensors`."""
    factor = 4.0 if d == 2 else 7.5
    a_c = factor * _deviator(tensors["contact"])
    return {
        "contact": a_c,
        "normal_force": factor * _deviator(tensors["normal_force"]) - a_c,
        "tangential_force": factor * 0.5 * (tensors["tangential_force"] + tensors["tangential_force"].T),
        "branch": factor * _deviator(tensors["branch"]) - a_c,
    }


def anisotropy_of(tensors: dict, d: int) -> dict:
    """Scalar anisotropies a_c, a_n, a_t, a_l (and 2D directions) from :func:`fabric_tensors`."""
    return {name: as_scalar(value) for name, value in anisotropy_tensors(tensors, d).items()}


def q_over_p_fabric(tensors: dict, d: int) -> float:
    """q/p of the stress-force-fabric relation: the anisotropies added as tensors, with their directions.

    ``a^c + a^n + a^t = A dev(chi^n + sym chi^t)`` (the a^c terms cancel), so in
    2D q/p = a/2 and in 3D q/p = (2/5) sqrt(3/2 a:a) of the sum a: the
    Rothenburg-Bathurst sum ``(a_c cos 2(theta_c - theta_s) + a_n cos 2(theta_n -
    theta_s) + ...)/2`` in which an anisotropy across the others subtracts.  It is
    exactly the q/p of ``(N_c <l> <f_n>/V)(chi^n + chi^t)`` (its distance from the
    stress is ``stress_force_fabric_error``); adding the unsigned amplitudes
    overstates q/p wherever the directions differ.
    """
    parts = anisotropy_tensors(tensors, d)
    total = parts["contact"] + parts["normal_force"] + parts["tangential_force"]
    amplitude = as_scalar(total)[0]
    return amplitude / 2.0 if d == 2 else 0.4 * amplitude


def anisotropy(ds: xr.Dataset, walls: bool = False) -> xr.Dataset:
    """Fabric anisotropies and the stress-force-fabric check of every snapshot.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    walls : bool
        Include the wall contacts (default False: particle pairs only).

    Returns
    -------
    xarray.Dataset
        Variables (snapshot): ``anisotropy_contact`` (a_c), ``anisotropy_normal_force``
        (a_n), ``anisotropy_tangential_force`` (a_t), ``anisotropy_branch`` (a_l);
        in 2D their directions ``direction_*`` (degrees from the first axis towards
        the second, in [0, 180)); ``q_over_p_fabric``, the first-order estimate of
        q/p from them; ``stress_force_fabric_error``, the relative Frobenius
        distance between the stress and ``(N_c <l> <f_n>/V)(chi^n + chi^t)``
        (independent of V), the measure of how well the relation holds.
    """
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    names = ("contact", "normal_force", "tangential_force", "branch")
    amp = {n: np.full(n_s, np.nan) for n in names}
    direction = {n: np.full(n_s, np.nan) for n in names}
    err = np.full(n_s, np.nan)
    ratio = np.full(n_s, np.nan)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the fabric anisotropy", ids=ids, axes=axes)
        t = fabric_tensors(c, None if walls else c.pair)
        if t["n_contacts"] == 0:
            continue
        for name, (a, theta) in anisotropy_of(t, d).items():
            amp[name][k], direction[name][k] = a, theta
        ratio[k] = q_over_p_fabric(t, d)
        approx = t["n_contacts"] * t["mean_length"] * t["mean_normal_force"] * (t["normal_force"] + t["tangential_force"])
        norm = np.linalg.norm(t["exact"])
        err[k] = np.linalg.norm(approx - t["exact"]) / norm if norm > 0 else np.nan
    data = {}
    for name in names:
        data[f"anisotropy_{name}"] = ("snapshot", amp[name], {"units": "1", "long_name":
                                                               f"{name.replace('_', '-')} anisotropy"})
        if d == 2:
            data[f"direction_{name}"] = ("snapshot", direction[name], {"units": "degree", "long_name":
                                                                        f"direction of the {name.replace('_', '-')} anisotropy"})
    data["q_over_p_fabric"] = ("snapshot", ratio, {"units": "1", "long_name":
                                                    "q/p from the anisotropies, added with their directions"})
    data["stress_force_fabric_error"] = ("snapshot", err, {"units": "1", "long_name":
                                                           "relative error of the stress-force-fabric relation"})
    return xr.Dataset(data, attrs={"walls": int(bool(walls)), "spatial_axes": " ".join(axes)})
