"""Distribution models of normalized contact forces P(f), f = F/<F> >= 0.

>>> import granstat as gs
>>> gs.models.available()[:3]
['gaussian', 'time-fractional', 'neutral-fractional']
>>> model = gs.models.get("neutral-fractional")
>>> float(model.pdf(1.0, alpha=1.7, scale=1.0))  # doctest: +ELLIPSIS
0.9...

Every model is a normalized density on f >= 0 (the fractional ones are the
paper's symmetric Green functions folded, 2 G), an :class:`lmfit.Model` for
curve fitting and a distribution (``cdf``, ``ppf``, ``rvs``, ``rv()`` as
:class:`scipy.stats.rv_continuous`).

The modules, one job each:

* :mod:`granstat.models._pdfs`: the pure density, CDF and quantile functions;
* :mod:`granstat.models.base`: :class:`~granstat.models.ForceModel`, the thin lmfit model and distribution;
* :mod:`granstat.models.hooks`: what fitting may ask of a model
  (:class:`~granstat.models.hooks.Fittable`) and the defaults (:class:`~granstat.models.hooks.FittingHooks`);
* :mod:`granstat.models.numeric_cdf`: the numerical CDF of a density without a closed form;
* :mod:`granstat.models.distribution`: the :class:`scipy.stats.rv_continuous` view;
* :mod:`granstat.models.registry`: ``available``, ``broken``, ``get_model``
  (a class), ``get`` (an instance), ``refresh``, as :mod:`granstat.sources` lists sources;
* one module per family: ``gaussian``, ``fractional``, ``q``, ``mueth``, ``exponential``,
  and ``meanone`` (the versions with <f> = 1).
"""

from granstat.models.base import ForceModel
from granstat.models.hooks import Fittable, FittingHooks
from granstat.models.meanone import mean_one
from granstat.models.registry import (
    BUILTIN_MODELS,
    PAPER_MODELS,
    available,
    broken,
    get,
    get_model,
    names,
    refresh,
)

__all__ = ["ForceModel", "Fittable", "FittingHooks", "mean_one", "BUILTIN_MODELS", "PAPER_MODELS", "available",
           "broken", "get", "get_model", "names", "refresh"]
