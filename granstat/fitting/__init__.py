"""Fitting models to P(f): unbinned maximum likelihood, binned Poisson likelihood, goodness of fit.

The entry point is :func:`granstat.fitting.api.fit`, exported as ``gs.fit``:
``gs.fit(ds, models="all", method="mle")``.  (The package is called ``fitting``
rather than ``fit`` so that ``gs.fit`` is a plain function, not a module.)

Formulas (see :mod:`granstat.fitting.result`): AIC = 2k - 2 ln L, BIC = k ln n - 2 ln L,
with k the number of free parameters and n the number of forces (MLE) or of
counts (binned: n = sum of counts); ln L is granstat's own likelihood
(unbinned: sum ln P(f_i); binned: the Poisson likelihood of the counts).
"""

from granstat.fitting.api import fit, resolve_models
from granstat.fitting.binned import fit_histogram
from granstat.fitting.ensemble import ensemble_selection
from granstat.fitting.gof import bin_probabilities
from granstat.fitting.mle import fit_sample
from granstat.fitting.optimize import maximize_likelihood
from granstat.fitting.report import CRITERIA, FitReport
from granstat.fitting.result import FitResult, failed_result
from granstat.fitting.sample import prepare_sample
from granstat.fitting.uncertainty import parametric_bootstrap

__all__ = ["CRITERIA", "FitReport", "FitResult", "bin_probabilities", "ensemble_selection", "failed_result", "fit",
           "fit_histogram", "fit_sample", "maximize_likelihood", "parametric_bootstrap", "prepare_sample",
           "resolve_models"]
