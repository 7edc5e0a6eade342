"""The criteria a fit report ranks by, with their direction, and the formulas behind them."""

from __future__ import annotations

__all__ = ["CRITERIA", "FORMULAS"]

#: criterion -> "lower" or "higher" (which is better).
CRITERIA: dict[str, str] = {
    "aic": "lower",
    "bic": "lower",
    "loglik": "higher",
    "chi2": "lower",
    "ks_stat": "lower",
    "ad_stat": "lower",
    "ks_pvalue": "higher",
    "ad_pvalue": "higher",
}

FORMULAS = ("AIC = 2k - 2 ln L; BIC = k ln n - 2 ln L; k = free parameters; n = forces (mle) or sum of counts "
            "(binned); ln L unbinned: sum ln P(f_i); binned Poisson: sum [O ln E - E - ln O!]")
