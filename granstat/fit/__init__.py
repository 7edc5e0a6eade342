"""Fitting models to P(f): unbinned maximum likelihood, binned Poisson likelihood, goodness of fit.

``granstat.fit`` is both this package and the function :func:`granstat.fit.api.fit`
(the module is callable): ``gs.fit(ds, models="all", method="mle")``.

Formulas (see :mod:`granstat.fit.core`): AIC = 2k - 2 ln L, BIC = k ln n - 2 ln L,
with k the number of free parameters and n the number of forces (MLE) or of
counts (binned: n = sum of counts); ln L is granstat's own likelihood
(unbinned: sum ln P(f_i); binned: the Poisson likelihood of the counts).
"""

import sys
import types

from granstat.fit.api import fit, resolve_models
from granstat.fit.bootstrap import parametric_bootstrap
from granstat.fit.core import FitResult, bin_probabilities, fit_histogram, fit_sample
from granstat.fit.report import CRITERIA, FitReport

__all__ = ["CRITERIA", "FitReport", "FitResult", "bin_probabilities", "fit", "fit_histogram", "fit_sample",
           "parametric_bootstrap", "resolve_models"]


class _CallableModule(types.ModuleType):
    """Lets ``gs.fit(...)`` call :func:`fit` while ``gs.fit.FitReport`` stays the package's name."""

    def __call__(self, *args, **kwargs):
        return fit(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
