"""The small-force exponent theta of P(f) ~ f^theta at small f, without bins.

Below a cutoff ``f_c`` a power law ``P(f) ~ f^theta`` makes the cumulative
distribution ``C(f) ~ f^(1 + theta)``, so the k smallest forces, divided by
the (k+1)-th smallest (the cutoff), are independent draws of
``(1 + theta) u^theta`` on [0, 1].  Their log-sum ``S = sum ln(f_c / f_i)`` is
Gamma(k, 1 + theta) distributed, which gives the estimator (Hill's, for a
lower tail; the binning-free route of Charbonneau et al., Phys. Rev. Lett. 114,
125504 (2015) and Lerner, During & Wyart, Soft Matter 9, 8252 (2013), who fit
the cumulative distribution of the smallest forces)

    1 + theta = (k - 1) / S,     stderr(theta) = (1 + theta) / sqrt(k - 2),

unbiased and exact for a pure power law.  The range is the smallest
``fraction`` of the forces (default 10 %, at least ``min_forces``) or every
force below ``fmax``.  Exact zeros (no force) are left out and counted.
Forces are ``f = F_n / <F_n>`` of the backbone (rattlers removed, see
:mod:`granstat.network.coordination`) or of every contact.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from granstat.dataset import n_snapshots, normal_forces
from granstat.network import _arguments as check
from granstat.network.coordination import rattler_mask

__all__ = ["small_force_exponent", "power_law_exponent"]


def power_law_exponent(f: np.ndarray, *, fraction: float = 0.1, fmax: float | None = None,
                       min_forces: int = 10) -> dict:
    """theta, its standard error and the range used, from a 1-D sample of positive forces (any scale).

    1 + theta = (k - 1) / S with S = sum ln(f_c / f_i) over the k smallest forces
    below the cutoff f_c, stderr(theta) = (1 + theta) / sqrt(k - 2) (module docstring).

    Parameters
    ----------
    f : numpy.ndarray
        The forces, 1-D, in any unit (exact zeros are left out and counted).
    fraction : float
        The range is the smallest ``fraction`` of the forces, in (0, 1] (default
        0.1, at least ``min_forces`` forces) ...
    fmax : float, optional
        ... or every force below ``fmax`` (> 0), when given.
    min_forces : int
        The fewest forces an estimate uses (default 10, and never fewer than 3).

    Returns
    -------
    dict
        ``theta``, ``theta_stderr``, ``n_used`` (k), ``f_low`` and ``f_high`` (the
        range used: the smallest force and the cutoff, in the unit of ``f``);
        too few forces give NaN with ``n_used`` 0.
    """
    f = check.sample(f, "f", instead="small_force_exponent(ds) for each snapshot")
    fmax = check.number(fmax, "fmax", minimum=0.0, strict_min=True, optional=True)
    fraction = check.number(fraction, "fraction", minimum=0.0, maximum=1.0, strict_min=True)
    min_forces = check.whole(min_forces, "min_forces")
    f = f[f > 0]
    out = {"theta": math.nan, "theta_stderr": math.nan, "n_used": 0, "f_low": math.nan, "f_high": math.nan}
    if fmax is not None:
        low = np.sort(f[f < fmax])
        k, cut = low.size, float(fmax)
    else:
        k = max(int(min_forces), int(math.ceil(fraction * f.size)))
        if k >= f.size:
            return out
        part = np.partition(f, k)
        low, cut = np.sort(part[:k]), float(part[k])
    if k < max(3, int(min_forces)):
        return out
    s = float(np.sum(np.log(cut / low)))
    if not s > 0:
        return out
    one_plus = (k - 1) / s
    return {"theta": one_plus - 1.0, "theta_stderr": one_plus / math.sqrt(k - 2), "n_used": int(k),
            "f_low": float(low[0]), "f_high": cut}


def small_force_exponent(ds: xr.Dataset, *, exclude_rattlers: bool = True, zmin: int | None = None,
                         fraction: float = 0.1, fmax: float | None = None, min_forces: int = 10) -> xr.Dataset:
    """theta of P(f) ~ f^theta per snapshot, with f = F_n/<F_n> (module docstring).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    exclude_rattlers : bool
        Keep the backbone's contacts only (default True); ``<F_n>`` is over the contacts kept.
    zmin : int, optional
        The rattler criterion with ``exclude_rattlers`` (:func:`~granstat.network.coordination`;
        the criterion is in the attrs).
    fraction : float
        The range is the smallest ``fraction`` of the forces, in (0, 1] (default
        0.1, at least ``min_forces`` forces) ...
    fmax : float, optional
        ... or every force below ``fmax`` (> 0), when given.
    min_forces : int
        The fewest forces an estimate uses (default 10, and never fewer than 3).

    Returns
    -------
    xarray.Dataset
        Along ``snapshot``: ``theta``, ``theta_stderr``, ``n_used``, ``f_low``,
        ``f_high`` (the range of ``f`` used) and ``n_zero`` (exact zeros left out).
        Too few forces give NaN with ``n_used`` 0.
    """
    n_s = n_snapshots(ds)
    rows = {name: np.full(n_s, np.nan) for name in ("theta", "theta_stderr", "f_low", "f_high")}
    n_used = np.zeros(n_s, dtype=np.int64)
    n_zero = np.zeros(n_s, dtype=np.int64)
    criteria = set()
    for k in range(n_s):
        forces = normal_forces(ds, k)
        if exclude_rattlers:
            _, keep, _, text = rattler_mask(ds, k, zmin)
            criteria.add(text)
            forces = forces[keep]
        n_zero[k] = np.count_nonzero(forces == 0)
        if forces.size == 0 or not forces.mean() > 0:
            continue
        est = power_law_exponent(forces / forces.mean(), fraction=fraction, fmax=fmax, min_forces=min_forces)
        for name in rows:
            rows[name][k] = est[name]
        n_used[k] = est["n_used"]
    criterion = "; ".join(sorted(criteria)) if exclude_rattlers else "none (every contact)"
    return xr.Dataset(
        {
            "theta": ("snapshot", rows["theta"], {"units": "1", "long_name": "small-force exponent theta"}),
            "theta_stderr": ("snapshot", rows["theta_stderr"], {"units": "1", "long_name":
                                                                 "standard error of theta"}),
            "n_used": ("snapshot", n_used, {"units": "1", "long_name": "forces used for theta"}),
            "f_low": ("snapshot", rows["f_low"], {"units": "1", "long_name": "smallest f used"}),
            "f_high": ("snapshot", rows["f_high"], {"units": "1", "long_name": "cutoff f of the range used"}),
            "n_zero": ("snapshot", n_zero, {"units": "1", "long_name": "zero forces left out"}),
        },
        attrs={"rattler_criterion": criterion, "fraction": fraction, "fmax": "none" if fmax is None else fmax,
               "estimator": "Hill: 1 + theta = (k - 1) / sum ln(f_c / f_i)"},
    )
