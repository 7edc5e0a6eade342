"""Model selection an ensemble can stand behind: pooled fits with seed-level uncertainties.

The contacts of one pack are not independent draws, so the Wald errors of a
pooled fit (which treat every contact of every seed as independent) are too
small, and one pooled AIC ranking says nothing about how a different set of
seeds would rank the models.  :func:`ensemble_selection` takes the forces of
the members (seeds) of one snapshot and gives

* the pooled fit, each member normalized by its own mean (the paper's way);
* the winner by AIC and by BIC, Akaike weights;
* a seed-level (cluster) bootstrap of the winners: the members are drawn with
  replacement ``n_boot`` times and the models ranked by the AIC and BIC of the
  drawn members' log-likelihood contributions, each model at its pooled
  estimate (no refit: the contributions of a member are fixed numbers, so this
  is the bootstrap of the AIC differences over seeds);
* every member fitted on its own: the seed-to-seed mean and s.d. of each
  parameter and its standard error s.d. / sqrt(n_seeds), next to the pooled
  Wald error and their ratio.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd

from granstat.errors import InputError
from granstat.fitting.api import fit

__all__ = ["ensemble_selection"]


def ensemble_selection(members, models="paper", *, n_boot: int = 1000, seed: int = 0, mean_one: bool = False,
                       fit_members: bool = True) -> dict:
    """Pooled model selection with seed-level uncertainties for the forces of one snapshot's members.

    Parameters
    ----------
    members
        One array of forces (N, or already normalized) per member (seed), at least 2.
    models
        As in :func:`granstat.fit`.
    n_boot
        Seed-level bootstrap replicates of the winners.
    mean_one
        Fit the mean-one versions.
    fit_members
        Also fit every member alone (the seed-to-seed spread of the parameters).

    Returns
    -------
    dict
        ``"models"``: one row per model (pooled ln L, AIC, BIC, Akaike weight, bootstrap win
        frequencies ``p_win_aic``, ``p_win_bic``); ``"winners"``: one row (winner by AIC and BIC);
        ``"params"``: one row per (model, free parameter): pooled estimate and Wald error,
        seed mean, s.d., s.d./sqrt(n_seeds) and its ratio to the Wald error; ``"report"``: the
        pooled :class:`~granstat.fitting.FitReport`.
    """
    arrays = [np.asarray(m, dtype=np.float64).ravel() for m in members]
    if len(arrays) < 2:
        raise InputError("an ensemble needs at least 2 members", parameter="members")
    for i, a in enumerate(arrays):
        if a.size < 2 or not np.all(np.isfinite(a)) or np.any(a < 0) or not a.mean() > 0:
            raise InputError(f"member {i}: needs at least 2 finite, non-negative forces with a positive mean",
                             parameter="members")
    if isinstance(n_boot, bool) or int(n_boot) != n_boot or n_boot < 1:
        raise InputError(f"n_boot must be a positive integer, got {n_boot!r}", parameter="n_boot")
    normalized = [a / a.mean() for a in arrays]
    normalized = [a[a > 0] for a in normalized]  # zero forces: left out, as fit(zeros="drop") does
    sizes = np.array([a.size for a in normalized])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pooled = fit(np.concatenate(normalized), models=models, mean_one=mean_one)
    results = [r for r in pooled.results if r.success]
    names = [r.model for r in results]
    k = np.array([r.nvarys for r in results], dtype=float)
    # log-likelihood contributions of each member under each model at the pooled estimate
    contributions = np.empty((len(normalized), len(results)))
    for j, r in enumerate(results):
        model = pooled.model_objects[r.model]
        values = {p: r.params[p] for p in model.parameters}
        for i, a in enumerate(normalized):
            with np.errstate(divide="ignore"):
                contributions[i, j] = float(np.sum(model.logpdf(a, values)))
    rng = np.random.default_rng(seed)
    wins = {"aic": np.zeros(len(results)), "bic": np.zeros(len(results))}
    for _ in range(int(n_boot)):
        draw = rng.integers(0, len(normalized), len(normalized))
        loglik = contributions[draw].sum(axis=0)
        n = sizes[draw].sum()
        wins["aic"][np.argmin(2 * k - 2 * loglik)] += 1
        wins["bic"][np.argmin(k * math.log(n) - 2 * loglik)] += 1
    table = pooled.table.set_index("model")
    model_rows = []
    for j, name in enumerate(names):
        model_rows.append({"model": name, "nvarys": int(k[j]), "loglik": table.loc[name, "loglik"],
                           "aic": table.loc[name, "aic"], "bic": table.loc[name, "bic"],
                           "delta_aic": table.loc[name, "delta_aic"], "akaike_weight": table.loc[name, "akaike_weight"],
                           "p_win_aic": wins["aic"][j] / n_boot, "p_win_bic": wins["bic"][j] / n_boot})
    winners = pooled.winners().drop(columns="snapshot")
    winners["n_seeds"] = len(normalized)
    winners["n_boot"] = int(n_boot)
    param_rows = []
    member_fits = []
    if fit_members:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            member_fits = [fit(a, models=names, mean_one=mean_one) for a in normalized]
    for r in results:
        for p in r.free:
            row = {"model": r.model, "param": p, "pooled": r.params[p], "pooled_stderr": r.stderr[p]}
            if member_fits:
                values = np.array([m.result(r.model).params[p] if m.result(r.model).success else np.nan
                                   for m in member_fits])
                values = values[np.isfinite(values)]
                row.update(seeds=int(values.size), seed_mean=float(np.mean(values)) if values.size else math.nan,
                           seed_sd=float(np.std(values, ddof=1)) if values.size > 1 else math.nan)
                row["seed_stderr"] = row["seed_sd"] / math.sqrt(values.size) if values.size > 1 else math.nan
                row["ratio_to_wald"] = (row["seed_stderr"] / r.stderr[p]
                                        if np.isfinite(r.stderr[p]) and r.stderr[p] > 0 else math.nan)
            param_rows.append(row)
    return {"models": pd.DataFrame(model_rows), "winners": winners, "params": pd.DataFrame(param_rows),
            "report": pooled}
