"""Distribution models of normalized contact forces P(f), f = F/<F> >= 0.

>>> import granstat as gs
>>> gs.models.names()[:3]
['gaussian', 'time-fractional', 'neutral-fractional']
>>> model = gs.models.get("neutral-fractional")
>>> float(model.pdf(1.0, alpha=1.7, scale=1.0))  # doctest: +ELLIPSIS
0.9...

Every model is a normalized density on f >= 0 (the fractional ones are the
paper's symmetric Green functions folded, 2 G), an :class:`lmfit.Model` for
curve fitting and a distribution (``cdf``, ``ppf``, ``rvs``, ``rv()`` as
:class:`scipy.stats.rv_continuous`).  The pure functions are in
:mod:`granstat.models._pdfs`; the registry in :mod:`granstat.models.registry`.
"""

from granstat.models.base import ForceModel
from granstat.models.meanone import mean_one
from granstat.models.registry import (
    BUILTIN_MODELS,
    PAPER_MODELS,
    available_models,
    broken,
    get,
    get_model,
    names,
    refresh,
)

__all__ = ["ForceModel", "mean_one", "BUILTIN_MODELS", "PAPER_MODELS", "available_models", "broken", "get", "get_model",
           "names", "refresh"]
