r"""The result of one fit: :class:`FitResult`, its JSON object, the information criteria and their directions.

AIC and BIC are computed here from granstat's own ln L (never from lmfit's
scalar-objective statistics), with k free parameters and n observations:

.. math:: \mathrm{AIC} = 2k - 2\ln L, \qquad \mathrm{BIC} = k\ln n - 2\ln L

(lower is better for both; n is the number of forces of an MLE fit, the sum of
the counts of a binned one).  k is :attr:`FitResult.nvarys`, lmfit's name.
The chi-square counts mean what they mean in lmfit: :attr:`FitResult.chi2` is
lmfit's ``chisqr``, :attr:`FitResult.nfree` its ``nfree`` (the degrees of
freedom, here the pooled bins minus k) and ``redchi = chi2 / nfree``.
:data:`CRITERIA` says which way each criterion a report ranks by is better, and
:data:`FORMULAS` how it is computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granstat.models import ForceModel

__all__ = ["FitResult", "failed_result", "information_criteria", "CRITERIA", "FORMULAS"]


# ---------------------------------------------------------------------- the result of one fit

def information_criteria(loglik: float, k: int, n: float) -> tuple[float, float]:
    """(AIC, BIC) = (2k - 2 ln L, k ln n - 2 ln L) for k free parameters and n observations (n >= 1)."""
    return 2 * k - 2 * loglik, k * math.log(max(n, 1.0)) - 2 * loglik


@dataclass
class FitResult:
    """One model fitted to one sample: parameters, errors and goodness of fit.

    ``params`` holds every parameter (free and fixed), ``stderr`` the free
    ones' standard errors (NaN where unavailable, None for fixed ones).
    """

    model: str
    method: str
    params: dict[str, float]
    stderr: dict[str, float | None]
    free: tuple[str, ...]
    nobs: int
    loglik: float = math.nan
    aic: float = math.nan
    bic: float = math.nan
    chi2: float = math.nan
    redchi: float = math.nan
    nfree: int = 0
    ks_stat: float = math.nan
    ks_pvalue: float = math.nan
    ad_stat: float = math.nan
    ad_pvalue: float = math.nan
    success: bool = False
    message: str = ""
    derived: dict[str, float] = field(default_factory=dict)
    derived_stderr: dict[str, float] = field(default_factory=dict)
    ci_low: dict[str, float] = field(default_factory=dict)
    ci_high: dict[str, float] = field(default_factory=dict)
    ci_method: str = "wald"
    confidence: float = 0.95
    covariance: np.ndarray | None = None
    n_zero: int = 0
    snapshot: int | None = None
    likelihood: str = "unbinned"
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def nvarys(self) -> int:
        """k, the number of free (varied) parameters, lmfit's ``nvarys``; AIC = 2k - 2 ln L."""
        return len(self.free)

    def as_json(self) -> dict:
        """The ``granstat fit --format json`` object (the keys docs/fitting.md lists, then extras)."""

        def clean(v):
            if v is None:
                return None
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "snapshot": self.snapshot,
            "model": self.model,
            "method": self.method,
            "params": {k: clean(v) for k, v in self.params.items()},
            "stderr": {k: clean(v) for k, v in self.stderr.items()},
            "nobs": int(self.nobs),
            "chi2": clean(self.chi2),
            "redchi": clean(self.redchi),
            "aic": clean(self.aic),
            "bic": clean(self.bic),
            "ks_stat": clean(self.ks_stat),
            "ks_pvalue": clean(self.ks_pvalue),
            "success": bool(self.success),
            "message": self.message,
            "loglik": clean(self.loglik),
            "nvarys": self.nvarys,
            "nfree": int(self.nfree),
            "ad_stat": clean(self.ad_stat),
            "ad_pvalue": clean(self.ad_pvalue),
            "derived": {k: clean(v) for k, v in self.derived.items()},
            "fixed": [p for p in self.params if p not in self.free],
            "ci_low": {k: clean(v) for k, v in self.ci_low.items()},
            "ci_high": {k: clean(v) for k, v in self.ci_high.items()},
            "ci_method": self.ci_method,
            "likelihood": self.likelihood,
        }



def failed_result(model: ForceModel, method: str, nobs: int, free, fixed: dict, reason: str, **kw) -> FitResult:
    """A :class:`FitResult` with ``success = False`` and ``reason`` as its message.

    Parameters
    ----------
    model : ForceModel
        The model that was (to be) fitted.
    method : str
        ``"mle"`` or ``"binned"``.
    nobs : int
        Number of observations n.
    free : sequence of str
        The free parameters (their values and standard errors are NaN).
    fixed : dict
        Values of the fixed parameters (reported as given).
    reason : str
        Why there is no fit.
    **kw
        Further :class:`FitResult` fields (``n_zero``, ``likelihood``).
    """
    params = {p: fixed.get(p, math.nan) for p in model.parameters}
    stderr = {p: (math.nan if p in free else None) for p in model.parameters}
    return FitResult(model.name, method, params, stderr, tuple(free), nobs, success=False, message=reason, **kw)


# ---------------------------------------------------------------------- the criteria a report ranks by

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
