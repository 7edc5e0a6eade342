"""Deprecated: the old home of the one-model fits, now split by job (docs/architecture.md).

``granstat.fitting.core`` held ten jobs in one file; they now live in
:mod:`~granstat.fitting.result` (FitResult and its JSON),
:mod:`~granstat.fitting.sample` (checks of the sample and the parameters),
:mod:`~granstat.fitting.probabilities` (bin probabilities),
:mod:`~granstat.fitting.surrogate` (the log-density spline),
:mod:`~granstat.fitting.profile_search` (the profiled-scale search),
:mod:`~granstat.fitting.maximize` (the MLE driver),
:mod:`~granstat.fitting.finish` (standard errors, delta method, goodness of fit),
:mod:`~granstat.fitting.intervals` (profile and bounded intervals),
:mod:`~granstat.fitting.mle` (:func:`fit_sample`) and
:mod:`~granstat.fitting.binned` (:func:`fit_histogram`).  Import the public
names from :mod:`granstat.fitting`; this module re-exports them with a
:class:`DeprecationWarning`.
"""

import warnings

from granstat.fitting.binned import fit_histogram
from granstat.fitting.maximize import SUBSAMPLE_SIZE
from granstat.fitting.mle import fit_sample
from granstat.fitting.probabilities import bin_probabilities
from granstat.fitting.result import FitResult
from granstat.fitting.sample import prepare_sample

__all__ = ["FitResult", "fit_sample", "fit_histogram", "bin_probabilities", "prepare_sample", "SUBSAMPLE_SIZE"]

warnings.warn("granstat.fitting.core is deprecated: import FitResult, fit_sample, fit_histogram, bin_probabilities "
              "and prepare_sample from granstat.fitting", DeprecationWarning, stacklevel=2)
