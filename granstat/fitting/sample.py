"""Checks before a fit: the sample of normalized forces, and which parameters are free."""

from __future__ import annotations

import warnings

import numpy as np

from granstat.errors import GranstatWarning, InputError
from granstat.models import ForceModel

__all__ = ["INTERVAL_METHODS", "check_intervals", "degenerate_reason", "free_and_fixed", "prepare_sample"]

#: The interval methods a fit accepts (``"auto"``: the model's choice for the sample size).
INTERVAL_METHODS = ("wald", "profile", "auto")


def check_intervals(intervals: str) -> None:
    """Refuse an ``intervals`` that is not ``"wald"``, ``"profile"`` or ``"auto"`` (InputError)."""
    if intervals not in INTERVAL_METHODS:
        raise InputError(f"intervals must be 'wald', 'profile' or 'auto', got {intervals!r}", parameter="intervals")


def prepare_sample(forces, *, zeros: str = "drop", parameter: str = "forces") -> tuple[np.ndarray, int]:
    """Validate a sample of normalized forces; returns (sample used, number of zero forces).

    ``zeros``: ``"drop"`` leaves zero forces out of the likelihood (with a
    :class:`~granstat.GranstatWarning`; the count is reported), ``"keep"``
    keeps them (models whose density vanishes at f = 0 then fail), ``"error"``
    refuses them.
    """
    f = np.asarray(forces, dtype=np.float64).reshape(-1)
    if zeros not in ("drop", "keep", "error"):
        raise InputError(f"zeros must be 'drop', 'keep' or 'error', got {zeros!r}", parameter="zeros")
    if not np.all(np.isfinite(f)):
        raise InputError(f"{int(np.sum(~np.isfinite(f)))} forces are not finite", parameter=parameter)
    if np.any(f < 0):
        raise InputError(f"{int(np.sum(f < 0))} forces are negative", parameter=parameter)
    n_zero = int(np.count_nonzero(f == 0))
    if n_zero and zeros == "error":
        raise InputError(f"{n_zero} forces are exactly zero (pass zeros='drop' or 'keep')", parameter=parameter)
    if n_zero and zeros == "drop":
        warnings.warn(f"{n_zero} zero forces left out of the fit (zeros='drop'); reported as n_zero",
                      GranstatWarning, stacklevel=3)
        f = f[f > 0]
    return f, n_zero


def degenerate_reason(f: np.ndarray, min_forces: int) -> str | None:
    """Why no density can be fitted to ``f`` (too few forces, or all equal), or None."""
    if f.size < min_forces:
        return f"only {f.size} force{'' if f.size == 1 else 's'}: fewer than min_forces = {min_forces}"
    if np.ptp(f) == 0:
        return f"all {f.size} forces are equal ({f[0]:g}): no spread to fit a density to"
    return None


def free_and_fixed(model: ForceModel, fix: dict | None) -> tuple[list[str], dict]:
    """(free parameter names, fixed values): the model's own fixed parameters and ``fix``
    (``{parameter: value}``, checked against the model's names and bounds)."""
    fixed = dict(model.fixed)
    for p, v in (fix or {}).items():
        if p not in model.parameters:
            raise InputError(f"model {model.name!r} has no parameter {p!r} to fix; its parameters are: "
                             f"{', '.join(model.parameters)}", parameter="fix")
        fixed[p] = float(model.values({p: v})[p])
    free = [p for p in model.parameters if p not in fixed]
    return free, fixed

