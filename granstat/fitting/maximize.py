"""The maximum-likelihood driver: from a model and a sample to the maximum of ln L.

ln L = sum_i ln P(f_i; theta) over the free parameters theta, with the
others fixed.  :func:`maximize_likelihood` is the one entry point (the fits,
the bootstrap and the API call it): a multi-start search
(:func:`search_maximum`), refinement on the full sample, re-optimization of the
other parameters where one ends on a bound, and a final check against the
nested mean-one fit, whose maximum the free one can never lie below.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from granstat.errors import InputError
from granstat.fitting.optimize import Minimum, minimize_nll, near_bounds, refine_minimum
from granstat.fitting.profile_search import profile_search
from granstat.fitting.surrogate import checked_loglik, spline_negloglik
from granstat.models import ForceModel

__all__ = ["SUBSAMPLE_SIZE", "maximize_likelihood", "search_maximum", "starts_for"]

#: Above this many forces the multi-start search runs on a random subsample of
#: this size, and only the best point is refined on the full sample.
SUBSAMPLE_SIZE = 3000


def starts_for(model: ForceModel, sample: np.ndarray, free: list[str], fixed: dict) -> list[dict]:
    """The model's starts (:meth:`~granstat.models.ForceModel.starts`) for the ``free`` parameters,
    inside the bounds (the defaults where the model gives none)."""
    starts = []
    for start in model.starts(sample):
        s = {p: start.get(p, model.defaults.get(p, 1.0)) for p in free}
        starts.append(model.clip_to_bounds(s))
    return starts or [model.clip_to_bounds({p: model.defaults.get(p, 1.0) for p in free})]


def _subsample(f: np.ndarray, rng_seed: int) -> np.ndarray:
    """``f``, or a random subsample of :data:`SUBSAMPLE_SIZE` of its forces when it has more."""
    if f.size <= SUBSAMPLE_SIZE:
        return f
    return f[np.random.default_rng(rng_seed).choice(f.size, SUBSAMPLE_SIZE, replace=False)]


def search_maximum(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict,
                   starts: list[dict] | None = None, rng_seed: int = 0) -> tuple[Minimum, Any]:
    """Multi-start MLE from the model's starts (or ``starts``); returns (minimum, NLL used for the curvature).

    Closed form where the model has one; for a costly density with a free ``scale`` the
    profile search on the spline surrogate (:func:`~granstat.fitting.profile_search.profile_search`);
    otherwise bounded Nelder-Mead from every start.  Above :data:`SUBSAMPLE_SIZE` forces the
    search runs on a random subsample (seeded by ``rng_seed``) and the best point is refined on
    the full sample (:func:`~granstat.fitting.optimize.refine_minimum`).
    """
    n = f.size
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    closed = model.closed_form_mle(f) if not fixed or set(fixed) <= set(model.fixed) else None
    full_nll = model.negloglik_factory(f)
    if closed is not None and set(closed) == set(free):
        values = {**fixed, **model.clip_to_bounds(closed)}
        value = full_nll(values)
        return Minimum(values, value, bool(np.isfinite(value)), "closed form", 1, 1), full_nll
    starts = starts or starts_for(model, f, free, fixed)
    if model.expensive and "scale" in free:
        search = profile_search(model, _subsample(f, rng_seed), free, fixed, starts)
        if not search.success:
            return search, full_nll
        surrogate = spline_negloglik(model, f)
        refined = refine_minimum(surrogate, search, free, bounds, scale=n)
        exact, note = checked_loglik(model, f, refined.values, surrogate, full_nll)
        if exact is None and note:  # costly exact likelihood and a surrogate that fails its check
            refined.success = False
            refined.message = f"the likelihood could not be verified: {note}"
            return refined, surrogate
        if exact is None:  # the surrogate disagrees with the (affordable) exact likelihood: refine on it
            refined = refine_minimum(full_nll, refined, free, bounds, scale=n)
            refined.nll, refined.exact = full_nll(refined.values), True
            return refined, full_nll
        refined.nll, refined.exact = exact, True
        if note:
            refined.message = f"{refined.message}; {note}"
        return refined, surrogate
    if n > SUBSAMPLE_SIZE:
        sub = _subsample(f, rng_seed)
        search = minimize_nll(model.negloglik_factory(sub), free, fixed, bounds, starts, scale=sub.size,
                              polish=False)
        refine_nll = spline_negloglik(model, f) if model.expensive and "scale" in free else full_nll
        if not search.success:
            return minimize_nll(refine_nll, free, fixed, bounds, starts, scale=n), refine_nll
        return refine_minimum(refine_nll, search, free, bounds, scale=n), refine_nll
    best = minimize_nll(full_nll, free, fixed, bounds, starts, scale=n, polish=False)
    return refine_minimum(full_nll, best, free, bounds, scale=n), full_nll


def maximize_likelihood(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, *,
                        starts: list[dict] | None = None, rng_seed: int = 0,
                        nested: bool = True) -> tuple[Minimum, Callable[[dict], float]]:
    """Multi-start MLE that ends at least as high as the nested mean-one optimum.

    The mean-one version of the model (:func:`granstat.models.mean_one`) is the
    free model on the surface <f> = 1, so the free maximum of ln L can never lie
    below the mean-one maximum.  With ``nested`` the mean-one version is fitted
    too, and where its optimum (mapped to every parameter) has a lower NLL than
    the free search's end point, the free fit restarts from it.  Returns
    (minimum, NLL used for the curvature).

    Parameters
    ----------
    model : ForceModel
        The model; its ``negloglik_factory``, ``starts``, ``closed_form_mle`` and bounds are used.
    f : ndarray
        Normalized forces f > 0 (dimensionless), already checked
        (:func:`~granstat.fitting.sample.prepare_sample`).
    free : list of str
        The parameters to vary.
    fixed : dict
        Values of the other parameters.
    starts : list of dict, optional
        Starts of the search (default: the model's); a bootstrap refit passes the estimate.
    rng_seed : int
        Seed of the subsample of a large sample.
    nested : bool
        Also fit the mean-one version and restart from its optimum where it lies higher.

    Returns
    -------
    minimum : Minimum
        ``values`` (every parameter), ``nll`` = -ln L, ``success``, ``message``, ``at_bound``;
        ``exact`` says whether ``nll`` is the exact likelihood of the full sample.
    nll : callable
        The -ln L (exact or the spline surrogate) for the curvature at the optimum.
    """
    minimum, nll = search_maximum(model, f, free, fixed, starts, rng_seed)
    if nested:
        minimum = _not_below_mean_one(model, f, free, fixed, minimum, nll, rng_seed)
    return minimum, nll


#: ln L by which the mean-one optimum must beat the free search to restart from it
_NESTED_TOLERANCE = 1e-3


def _not_below_mean_one(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, minimum: Minimum, nll,
                        rng_seed: int) -> Minimum:
    """The free minimum, restarted from the mean-one optimum where that one lies lower (see
    :func:`maximize_likelihood`)."""
    from granstat.models import mean_one

    eliminated = model.mean_one_parameter
    if model.mean_is_one or eliminated is None or eliminated not in free or len(free) < 2:
        return minimum
    if model.expensive and len(free) > 2:
        # the mean-one fit of a costly density with two shape parameters is a search on the exact
        # density without the profiled scale (minutes for the space-time law): not done
        return minimum
    try:
        nested = mean_one(model)
    except InputError:
        return minimum
    nested_free = [p for p in free if p != eliminated]
    nested_fixed = {p: v for p, v in fixed.items() if p in nested.parameters}
    inner, _ = maximize_likelihood(nested, f, nested_free, nested_fixed, rng_seed=rng_seed, nested=False)
    if not inner.success or not np.isfinite(inner.nll):
        return minimum
    point = {**fixed, **nested.full_values({p: inner.values[p] for p in nested.parameters})}
    point = {**point, **model.clip_to_bounds({p: point[p] for p in free})}
    here = nll(minimum.values) if minimum.success else math.inf
    there = nll(point)
    if not there < here - _NESTED_TOLERANCE:
        return minimum
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    restart = minimize_nll(nll, free, fixed, bounds, [{p: point[p] for p in free}], scale=f.size)
    restart = refine_minimum(nll, restart, free, bounds, scale=f.size)
    if not restart.success or not restart.nll <= there:
        restart = Minimum(point, there, True, "converged", 1, 1)
    restart.values = {**fixed, **restart.values}
    restart.nll = float(nll(restart.values))
    gain = (here - restart.nll) if np.isfinite(here) else math.inf
    restart.message = (f"{minimum.message if minimum.success else 'converged'}; restarted from the mean-one "
                       f"optimum (ln L higher by {gain:.3g} than the free search's end)")
    restart.n_starts = minimum.n_starts + 1
    restart.n_converged = minimum.n_converged + 1
    restart.distinct_optima = minimum.distinct_optima + 1
    restart.at_bound = near_bounds(restart.values, free, bounds)
    return restart

