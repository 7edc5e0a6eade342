"""The :class:`ForceModel` base: a normalized density P(f) on f >= 0 as a thin :class:`lmfit.Model`.

A model is a thin :class:`lmfit.Model` subclass around one pure density
function of :mod:`granstat.models._pdfs` (independent variable ``f``, the
normalized force f = F/<F>, dimensionless), as lmfit's ``GaussianModel`` is
around ``lineshapes.gaussian``, plus what a distribution needs: ``logpdf``,
``cdf`` (closed form where one exists, otherwise numerical and cached:
:mod:`granstat.models.numeric_cdf`), ``ppf`` (closed form or numerical
inversion of the CDF), a sampler ``rvs`` and a :class:`scipy.stats.rv_continuous`
view (:meth:`ForceModel.rv`, :mod:`granstat.models.distribution`).  What the
fitting code asks of a model beyond the density (starts, the likelihood
factory, constraints, tail index, derived quantities) is declared in
:mod:`granstat.models.hooks`, whose mixin gives every hook a default.

Subclass it to add a model (third parties register the class under the
entry-point group ``granstat.models``)::

    class LogNormal(ForceModel):
        name = "lognormal"
        description = "log-normal law"
        equation = "P(f) = exp(-(ln f - mu)^2 / (2 s^2)) / (f s sqrt(2 pi))"
        parameters = ("mu", "sigma")
        bounds = {"mu": (-5, 5), "sigma": (1e-3, 10)}
        defaults = {"mu": 0.0, "sigma": 1.0}
        density = staticmethod(lognormal_pdf)          # f, mu=..., sigma=...
        def initial_guess(self, f):                     # optional: data-driven start
            return {"mu": np.mean(np.log(f)), "sigma": np.std(np.log(f))}

Only ``density`` is required; ``log_density``, ``cumulative``, ``survival`` and
``quantile`` (pure functions with the same keywords) make it faster and more
accurate.  A parameter named ``scale`` must be a scale: P(f; ..., s) = P(f/s; ..., 1) / s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar

import lmfit
import numpy as np

from granstat.errors import InputError
from granstat.models.distribution import model_distribution
from granstat.models.hooks import FittingHooks
from granstat.models.numeric_cdf import NumericCDF, merge_knots

__all__ = ["ForceModel", "COMMON_GUESS_DOC", "merge_knots"]

COMMON_GUESS_DOC = """Estimate initial parameter values from data.

Parameters
----------
data : array_like
    Either the raw sample of normalized forces (``f`` omitted), or the
    density P(f) evaluated at ``f``.
f : array_like, optional
    Normalized forces at which ``data`` is the density.
**kws : optional
    Parameter values that override the guess (as in ``lmfit``).

Returns
-------
lmfit.Parameters
    With bounds and the fixed parameters of the model.
"""


class ForceModel(FittingHooks, lmfit.Model):
    """A normalized density P(f) on f >= 0 of the normalized force f = F/<F> (dimensionless).

    The fitting hooks (``starts``, ``negloglik_factory``, ``tail_index``, ...) come from
    :class:`~granstat.models.hooks.FittingHooks`, which declares what fitting may call.

    Class attributes (the registry and the fit read them):

    name, description, equation
        Registry name, one line of words, the equation in plain text.
    parameters
        Names of the density's parameters, in order.
    bounds, defaults
        ``name -> (low, high)`` and ``name -> value``.
    fixed
        Parameters held fixed (a variant such as the q-model with k = 3).
    density, log_density, cumulative, survival, quantile
        Pure functions ``(f, **params)`` (``quantile(q, **params)``); only
        ``density`` is required.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    equation: ClassVar[str] = ""
    parameters: ClassVar[tuple[str, ...]] = ()
    bounds: ClassVar[dict[str, tuple[float, float]]] = {}
    defaults: ClassVar[dict[str, float]] = {}
    fixed: ClassVar[dict[str, float]] = {}
    #: Modules the model needs beyond granstat's own dependencies.
    requires: ClassVar[tuple[str, ...]] = ()
    #: The parameter that <f> = 1 fixes in the mean-one version (:func:`granstat.models.mean_one`):
    #: the scale by default; None (or a name the model lacks): no mean-one version.
    mean_one_parameter: ClassVar[str | None] = "scale"
    #: True where the mean is 1 for every parameter value (the q-model): the model is its own
    #: mean-one version.
    mean_is_one: ClassVar[bool] = False

    density: ClassVar[Callable]
    log_density: ClassVar[Callable | None] = None
    cumulative: ClassVar[Callable | None] = None
    quantile: ClassVar[Callable | None] = None
    survival: ClassVar[Callable | None] = None

    def __init__(self, prefix: str = "", nan_policy: str = "raise", **kws: Any) -> None:
        if not self.parameters:
            raise TypeError(f"{type(self).__name__} declares no parameters")
        super().__init__(type(self).density, prefix=prefix, independent_vars=["f"],
                         nan_policy=nan_policy, name=self.name or type(self).__name__, **kws)
        for p in self.parameters:
            low, high = self.bounds.get(p, (-np.inf, np.inf))
            self.set_param_hint(p, value=self.fixed.get(p, self.defaults.get(p, 1.0)), min=low, max=high,
                                vary=p not in self.fixed)
        self._cdf_cache: dict[tuple, NumericCDF] = {}

    def values(self, params: dict | None = None, /, **kwargs: float) -> dict[str, float]:
        """Complete parameter values: defaults, then fixed values, then ``params``/``kwargs``.

        Raises :class:`InputError` for an unknown name or a value outside the bounds.
        """
        given = dict(params or {}, **kwargs)
        unknown = sorted(set(given) - set(self.parameters))
        if unknown:
            raise InputError(
                f"model {self.name!r} has no parameter {unknown[0]!r}; its parameters are: "
                f"{', '.join(self.parameters)}",
                parameter=unknown[0],
            )
        values = {p: float(self.defaults.get(p, 1.0)) for p in self.parameters}
        values.update({p: float(v) for p, v in self.fixed.items()})
        for p, v in given.items():
            v = float(v)
            low, high = self.bounds.get(p, (-np.inf, np.inf))
            if not (low <= v <= high) or math.isnan(v):
                raise InputError(f"model {self.name!r}: {p} = {v} is outside [{low}, {high}]", parameter=p)
            values[p] = v
        return values

    # ------------------------------------------------------------------ distribution
    def pdf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """The density P(f) (dimensionless), normalized on f >= 0."""
        return type(self).density(np.asarray(f, dtype=np.float64), **self.values(params, **kwargs))

    def logpdf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """ln P(f); -inf where P(f) = 0."""
        values = self.values(params, **kwargs)
        f = np.asarray(f, dtype=np.float64)
        if type(self).log_density is not None:
            return type(self).log_density(f, **values)
        with np.errstate(divide="ignore"):
            return np.log(type(self).density(f, **values))

    def numeric_cdf(self, values: dict[str, float]) -> NumericCDF:
        """The cached numerical CDF for these parameter values (in x = f / scale)."""
        key = tuple(values[p] for p in self.parameters)
        table = self._cdf_cache.get(key)
        if table is None:
            scale = self.scale_of(values)
            density = type(self).density
            table = NumericCDF(lambda x: scale * density(x * scale, **values))
            if len(self._cdf_cache) > 64:
                self._cdf_cache.clear()
            self._cdf_cache[key] = table
        return table

    def cdf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """F(f) = int_0^f P; closed form where the model has one, else numerical (cached per parameters)."""
        values = self.values(params, **kwargs)
        f = np.asarray(f, dtype=np.float64)
        if type(self).cumulative is not None:
            return type(self).cumulative(f, **values)
        return self.numeric_cdf(values).cdf(f / self.scale_of(values))

    def sf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """1 - F(f), computed without cancellation where the CDF is numerical."""
        values = self.values(params, **kwargs)
        f = np.asarray(f, dtype=np.float64)
        if type(self).survival is not None:
            return type(self).survival(f, **values)
        if type(self).cumulative is not None:
            return 1.0 - type(self).cumulative(f, **values)
        return self.numeric_cdf(values).sf(f / self.scale_of(values))

    def ppf(self, q, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """Quantile function: closed form, or bisection of the CDF in log f (to ~1e-12 relative)."""
        values = self.values(params, **kwargs)
        q = np.asarray(q, dtype=np.float64)
        if np.any((q < 0) | (q > 1)):
            raise InputError("probabilities must lie in [0, 1]", parameter="q")
        if type(self).quantile is not None:
            return type(self).quantile(q, **values)
        scale = self.scale_of(values)
        low = np.full(q.shape, math.log(scale) - 40.0)
        high = np.full(q.shape, math.log(scale) + 40.0)
        for _ in range(90):
            mid = 0.5 * (low + high)
            below = self.cdf(np.exp(mid), values) < q
            low = np.where(below, mid, low)
            high = np.where(below, high, mid)
        out = np.exp(0.5 * (low + high))
        return np.where(q <= 0, 0.0, np.where(q >= 1, np.inf, out))

    def sample(self, size: int, values: dict[str, float], rng: np.random.Generator) -> np.ndarray:
        """Draw ``size`` forces (override with a known construction); default: inverse CDF."""
        return self.ppf(rng.uniform(size=size), values)

    def rvs(self, size: int | tuple = 1, params: dict | None = None, /, *, seed=None, **kwargs: float) -> np.ndarray:
        """Random normalized forces from the model (``seed``: int, Generator or None)."""
        values = self.values(params, **kwargs)
        rng = np.random.default_rng(seed)
        n = int(np.prod(size))
        return np.asarray(self.sample(n, values, rng), dtype=np.float64).reshape(size)

    def rv(self, params: dict | None = None, /, **kwargs: float):
        """A frozen :class:`scipy.stats.rv_continuous` for these parameters (pdf, cdf, ppf, rvs, moments)."""
        values = self.values(params, **kwargs)
        return model_distribution(self).freeze_values(values)

    def mean_standard(self, values: dict[str, float]) -> float | None:
        """The mean in closed form where the model has one (None: by quadrature); never called where
        the tail makes the mean infinite."""
        return None

    def mean(self, params: dict | None = None, /, **kwargs: float) -> float:
        """Mean of f under the model; ``inf`` where it diverges.

        The mean exists only where the tail index (:meth:`tail_index`) exceeds 1: the
        neutral-fractional law at alpha <= 1 (alpha = 1 is the folded Cauchy law), the
        space-time law at alpha <= 1 have an infinite mean.  Elsewhere: the closed form
        (:meth:`mean_standard`) or quadrature.
        """
        from scipy.integrate import quad

        values = self.values(params, **kwargs)
        if not self.tail_index(values) > 1.0:
            return math.inf
        closed = self.mean_standard(values)
        if closed is not None:
            return float(closed)
        scale = self.scale_of(values)
        head = quad(lambda x: x * self.pdf(x, values), 0, scale, limit=200)[0]
        tail = quad(lambda x: x * self.pdf(x, values), scale, np.inf, limit=200)[0]
        return head + tail

    # ------------------------------------------------------------------ the paper's conventions
    def paper_curve(self, f, **params: float) -> np.ndarray:
        """The curve as the paper draws it (override: D, z and the symmetric, unnormalized form)."""
        return self.pdf(f, **params)

    # ------------------------------------------------------------------ lmfit
    def guess(self, data, f=None, **kws):
        sample = np.asarray(data, dtype=np.float64)
        if f is not None:
            # density at f -> a weighted pseudo-sample of the same shape
            f = np.asarray(f, dtype=np.float64)
            weights = np.clip(sample, 0, None) * np.gradient(f)
            weights = weights / weights.sum() if weights.sum() > 0 else np.full(f.shape, 1.0 / f.size)
            sample = np.repeat(f, np.maximum(1, np.round(weights * 5000).astype(int)))
        sample = sample[np.isfinite(sample) & (sample > 0)]
        if sample.size == 0:
            raise InputError("no positive, finite values to guess parameters from", parameter="data")
        pars = self.make_params()
        for p, v in self.clip_to_bounds(self.initial_guess(sample)).items():
            pars[f"{self.prefix}{p}"].value = v
        return lmfit.models.update_param_vals(pars, self.prefix, **kws)

    guess.__doc__ = COMMON_GUESS_DOC

    def __repr__(self) -> str:
        return f"<granstat model {self.name!r}: {', '.join(self.parameters)}>"


