"""The :class:`ForceModel` base: a normalized density on f >= 0 as an lmfit Model and a distribution.

A model is a thin :class:`lmfit.Model` subclass around one pure density
function of :mod:`granstat.models._pdfs` (independent variable ``f``, the
normalized force), plus what a distribution needs: ``logpdf``, ``cdf``
(closed form where one exists, otherwise numerical and cached), ``ppf``
(closed form or numerical inversion of the CDF), a sampler ``rvs`` and a
:class:`scipy.stats.rv_continuous` view (:meth:`ForceModel.rv`).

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

Only ``density`` is required; ``log_density``, ``cumulative`` and
``quantile`` (pure functions with the same keywords) make it faster and more
accurate.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, ClassVar

import lmfit
import numpy as np
from scipy import stats as _stats

from granstat.errors import InputError

__all__ = ["ForceModel", "COMMON_GUESS_DOC"]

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

#: Panels of the numerical CDF (in units of the model's scale): geometric near 0,
#: dense and linear around the bulk (x ~ 1), geometric in u = 1/x for the tail.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(12)


def merge_knots(knots: np.ndarray, rtol: float = 1e-6) -> np.ndarray:
    """Sorted knots with near-duplicates merged: a knot within ``rtol`` (relative) of the one kept
    before it is dropped.

    ``np.unique`` keeps 0.09999999999999999 and 0.1 (geometric and linear grids meeting): a
    panel of width 1.4e-17 whose end values differ by the quadrature's rounding gives a
    monotone interpolant a near-infinite slope there (CDF errors of 1e-4 around the knot).
    """
    knots = np.sort(np.asarray(knots, dtype=np.float64).ravel())
    if knots.size == 0:
        return knots
    kept = [knots[0]]
    for x in knots[1:]:
        if x - kept[-1] > rtol * max(abs(x), abs(kept[-1])):
            kept.append(x)
    return np.array(kept)


def _panel_edges() -> np.ndarray:
    near = np.geomspace(1e-10, 1.0, 161)
    bulk = np.linspace(0.01, 1.0, 199)
    return merge_knots(np.concatenate([[0.0], near, bulk]))


_LOWER_EDGES = _panel_edges()  # in x = f/scale, 0 .. 1
_UPPER_EDGES = _panel_edges()  # in u = 1/x, 0 .. 1  (x from infinity down to 1)


def _panel_integrals(func: Callable[[np.ndarray], np.ndarray], edges: np.ndarray) -> np.ndarray:
    """Cumulative Gauss-Legendre integrals of ``func`` at ``edges`` (first value 0)."""
    left, right = edges[:-1], edges[1:]
    half = 0.5 * (right - left)
    nodes = (0.5 * (left + right))[:, None] + half[:, None] * _GL_NODES[None, :]
    values = np.nan_to_num(func(nodes.ravel()).reshape(nodes.shape), nan=0.0, posinf=0.0)
    return np.concatenate([[0.0], np.cumsum(half * (values @ _GL_WEIGHTS))])


class _LogHermite:
    """Interpolant of a nondecreasing cumulative integral C(x) >= 0 from its values and exact slopes.

    A cubic Hermite spline of ln C with slopes C'/C (the integrand over the integral): fourth-order
    accurate, and relative rather than absolute, so a steep light tail (sf ~ exp(-x^(4/3))) is as
    accurate as the bulk; a monotone PCHIP of C itself, which estimates the slopes from the values,
    was off by 1e-2 relative there.  Below the first knot where C > 0 it is continued as a power
    law with the exponent x C'/C of that knot.  Where the integrand is not finite at a knot (a
    density with a pole at 0) the PCHIP slope of ln C stands in.
    """

    def __init__(self, knots: np.ndarray, values: np.ndarray, slopes: np.ndarray):
        from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

        positive = values > 0
        self.knots = knots[positive]
        log_values = np.log(values[positive])
        with np.errstate(divide="ignore", invalid="ignore"):
            log_slopes = np.asarray(slopes, dtype=np.float64)[positive] / values[positive]
        bad = ~np.isfinite(log_slopes) | (log_slopes < 0)
        if np.any(bad) and self.knots.size > 1:
            log_slopes = np.where(bad, PchipInterpolator(self.knots, log_values).derivative()(self.knots),
                                  log_slopes)
        self.first_value = float(values[positive][0])
        self.exponent = max(float(self.knots[0] * log_slopes[0]), 0.0) if self.knots.size else 0.0
        self.top = float(self.knots[-1]) if self.knots.size else 0.0
        self._spline = CubicHermiteSpline(self.knots, log_values, log_slopes) if self.knots.size > 1 else None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        if self._spline is None:
            return np.zeros(x.shape)
        inside = x >= self.knots[0]
        with np.errstate(divide="ignore", over="ignore", invalid="ignore", under="ignore"):
            head = self.first_value * np.power(np.maximum(x, 0.0) / self.knots[0], self.exponent)
            body = np.exp(self._spline(np.clip(x, self.knots[0], self.top)))
        return np.where(inside, body, np.where(x > 0, head, 0.0))


class _NumericCDF:
    """CDF of a density on [0, inf) by Gauss-Legendre panels, interpolated monotonically.

    ``F(x) = int_0^x p`` for x <= 1 and ``1 - int_0^(1/x) p(1/u) / u^2 du`` for x > 1
    (x in units of the scale), so heavy power-law tails are integrated to
    infinity.  ``total`` is the sum of both halves: 1 for a normalized density
    (the normalization check).
    """

    def __init__(self, standard_pdf: Callable[[np.ndarray], np.ndarray]):
        lower = _panel_integrals(standard_pdf, _LOWER_EDGES)

        def tail_integrand(u):
            with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
                return np.where(u > 0, standard_pdf(1.0 / np.where(u > 0, u, 1.0)) / np.where(u > 0, u * u, 1.0), 0.0)

        upper = _panel_integrals(tail_integrand, _UPPER_EDGES)
        self.total = float(lower[-1] + upper[-1])
        # normalize away the (tiny) quadrature error so F runs exactly from 0 to 1
        with np.errstate(all="ignore"):
            self._lower = _LogHermite(_LOWER_EDGES, lower / self.total, standard_pdf(_LOWER_EDGES) / self.total)
            self._upper = _LogHermite(_UPPER_EDGES, upper / self.total, tail_integrand(_UPPER_EDGES) / self.total)

    def cdf(self, x: np.ndarray) -> np.ndarray:
        x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
        with np.errstate(divide="ignore"):
            u = np.where(x > 1, 1.0 / np.where(x > 1, x, 1.0), 1.0)
        return np.clip(np.where(x <= 1, self._lower(np.minimum(x, 1.0)), 1.0 - self._upper(u)), 0.0, 1.0)

    def sf(self, x: np.ndarray) -> np.ndarray:
        x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
        with np.errstate(divide="ignore"):
            u = np.where(x > 1, 1.0 / np.where(x > 1, x, 1.0), 1.0)
        return np.clip(np.where(x <= 1, 1.0 - self._lower(np.minimum(x, 1.0)), self._upper(u)), 0.0, 1.0)


class ForceModel(lmfit.Model):
    """A normalized density P(f) on f >= 0 of the normalized force f = F/<F>.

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
    #: True where one density evaluation is costly (special functions): the
    #: fit then searches on a subsample and a spline of the log-density.
    expensive: ClassVar[bool] = False
    #: Points of that spline (uniform in ln f over the data's range).
    spline_points: ClassVar[int] = 1500

    #: ``intervals="auto"`` gives profile-likelihood intervals to samples of fewer forces than this
    #: (Wald intervals above); set per model from ``benchmarks/fit_coverage.py`` (docs/fitting.md).
    profile_below: ClassVar[int] = 0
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
        self._cdf_cache: dict[tuple, _NumericCDF] = {}

    # ------------------------------------------------------------------ parameters
    @property
    def free_parameters(self) -> tuple[str, ...]:
        """The parameters a fit adjusts (those not in ``fixed``)."""
        return tuple(p for p in self.parameters if p not in self.fixed)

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

    def in_bounds(self, values: dict[str, float]) -> bool:
        """Whether every value lies within its bounds (and the model's own constraints)."""
        for p in self.parameters:
            low, high = self.bounds.get(p, (-np.inf, np.inf))
            if not low <= values[p] <= high:
                return False
        return self.constraint_ok(values)

    def notes(self, values: dict[str, float]) -> str:
        """A short remark on the fitted ``values`` for the fit message (e.g. a range
        where the density is only known numerically), or ``""``."""
        return ""

    def constraint_ok(self, values: dict[str, float]) -> bool:
        """Constraints beyond the box bounds (override, e.g. beta <= alpha)."""
        return True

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

    def _scale_of(self, values: dict[str, float]) -> float:
        return float(values.get("scale", 1.0))

    def numeric_cdf(self, values: dict[str, float]) -> _NumericCDF:
        """The cached numerical CDF for these parameter values (in x = f / scale)."""
        key = tuple(values[p] for p in self.parameters)
        table = self._cdf_cache.get(key)
        if table is None:
            scale = self._scale_of(values)
            density = type(self).density
            table = _NumericCDF(lambda x: scale * density(x * scale, **values))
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
        return self.numeric_cdf(values).cdf(f / self._scale_of(values))

    def sf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """1 - F(f), computed without cancellation where the CDF is numerical."""
        values = self.values(params, **kwargs)
        f = np.asarray(f, dtype=np.float64)
        if type(self).survival is not None:
            return type(self).survival(f, **values)
        if type(self).cumulative is not None:
            return 1.0 - type(self).cumulative(f, **values)
        return self.numeric_cdf(values).sf(f / self._scale_of(values))

    def ppf(self, q, params: dict | None = None, /, **kwargs: float) -> np.ndarray:
        """Quantile function: closed form, or bisection of the CDF in log f (to ~1e-12 relative)."""
        values = self.values(params, **kwargs)
        q = np.asarray(q, dtype=np.float64)
        if np.any((q < 0) | (q > 1)):
            raise InputError("probabilities must lie in [0, 1]", parameter="q")
        if type(self).quantile is not None:
            return type(self).quantile(q, **values)
        scale = self._scale_of(values)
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
        return _model_distribution(self)(**{p: values[p] for p in self.parameters})

    def interval_method(self, n: int) -> str:
        """The interval method ``intervals="auto"`` uses for a sample of ``n`` forces: ``"profile"``
        below :attr:`profile_below`, else ``"wald"`` (the coverage study's choice)."""
        return "profile" if n < self.profile_below else "wald"

    def tail_index(self, values: dict[str, float]) -> float:
        """The order r of the power-law tail P(f) ~ f^-(1+r): moments E f^m exist only for m < r.

        ``inf`` for a tail that falls faster than every power (exponential, Gaussian,
        stretched exponential, M-Wright).  Built-in models give it exactly (the neutral
        law: r = alpha).  The default estimates it from the density itself: the local
        exponent -d ln P / d ln f - 1 at f = 1e6 and 1e8 scales; a density that has
        underflowed there, or whose exponent still grows, has no power-law tail (inf).
        Override it where the tail is known.
        """
        scale = self._scale_of(values)
        x = scale * np.array([1e6, 1.1e6, 1e8, 1.1e8])
        with np.errstate(all="ignore"):
            logp = np.asarray(self.logpdf(x, values), dtype=float)
        if not np.all(np.isfinite(logp)):
            return math.inf
        near = -(logp[1] - logp[0]) / math.log(1.1) - 1.0
        far = -(logp[3] - logp[2]) / math.log(1.1) - 1.0
        if far > near + 0.05 or far > 50:
            return math.inf
        return max(float(far), 0.0)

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
        scale = self._scale_of(values)
        head = quad(lambda x: x * self.pdf(x, values), 0, scale, limit=200)[0]
        tail = quad(lambda x: x * self.pdf(x, values), scale, np.inf, limit=200)[0]
        return head + tail

    def negloglik_factory(self, f: np.ndarray) -> Callable[[dict[str, float]], float]:
        """``values -> -sum(ln P(f_i))`` for a fixed sample (override to precompute statistics).

        ``values`` holds every parameter (free and fixed); returns +inf where
        the likelihood vanishes or the values break a constraint.
        """
        f = np.asarray(f, dtype=np.float64)
        log_density = type(self).log_density
        density = type(self).density

        def nll(values):
            if not self.constraint_ok(values):
                return np.inf
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                logp = log_density(f, **values) if log_density is not None else np.log(density(f, **values))
                total = -float(np.sum(logp))
            return total if np.isfinite(total) else np.inf

        return nll

    def closed_form_mle(self, f: np.ndarray) -> dict[str, float] | None:
        """Maximum-likelihood values in closed form, where the model has them (else None)."""
        return None

    # ------------------------------------------------------------------ paper and derived
    def derived(self, values: dict[str, float]) -> dict[str, float]:
        """Derived quantities (e.g. the paper's D with z = 1); ``{}`` by default."""
        return {}

    def paper_curve(self, f, **params: float) -> np.ndarray:
        """The curve as the paper draws it (override: D, z and the symmetric, unnormalized form)."""
        return self.pdf(f, **params)

    # ------------------------------------------------------------------ guesses
    def initial_guess(self, f: np.ndarray) -> dict[str, float]:
        """Data-driven start for the free parameters from a raw sample (override)."""
        return {p: self.defaults.get(p, 1.0) for p in self.free_parameters}

    def starts(self, f: np.ndarray) -> list[dict[str, float]]:
        """Several starting points for a multi-start fit: the guess and spread shape values."""
        guess = self.clip_to_bounds(self.initial_guess(f))
        starts = [guess]
        for p in self.free_parameters:
            if p == "scale":
                continue
            low, high = self.bounds.get(p, (-np.inf, np.inf))
            if np.isfinite(low) and np.isfinite(high):
                for frac in (0.25, 0.75):
                    start = dict(guess)
                    start[p] = low + frac * (high - low)
                    starts.append(self.clip_to_bounds(start))
        return starts

    def clip_to_bounds(self, values: dict[str, float]) -> dict[str, float]:
        out = {}
        for p, v in values.items():
            low, high = self.bounds.get(p, (-np.inf, np.inf))
            v = float(v) if np.isfinite(v) else float(self.defaults.get(p, 1.0))
            if low > 0 and high / low > 1e3:  # a scale-like parameter: relative margins
                inner_low, inner_high = low * (1 + 1e-6), high * (1 - 1e-6)
            else:
                span = (high - low) if np.isfinite(high - low) else max(abs(v), 1.0)
                inner_low, inner_high = low + 1e-6 * span, high - 1e-6 * span
            out[p] = min(max(v, inner_low), inner_high)
        return out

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


@functools.lru_cache(maxsize=64)
def _model_distribution(model: ForceModel):
    """An ``rv_continuous`` subclass instance wrapping ``model`` (scipy's gamma_gen pattern)."""
    names = model.parameters

    class _Distribution(_stats.rv_continuous):
        def _shape_info(self):
            return [_stats._distn_infrastructure._ShapeInfo(p, False, model.bounds.get(p, (-np.inf, np.inf)),
                                                            (True, True)) for p in names]

        def _argcheck(self, *args):
            ok = np.ones(np.broadcast(*args).shape, dtype=bool) if args else True
            for p, a in zip(names, args):
                low, high = model.bounds.get(p, (-np.inf, np.inf))
                ok = ok & (np.asarray(a) >= low) & (np.asarray(a) <= high)
            return ok

        def _values(self, args):
            return {p: float(np.asarray(a).ravel()[0]) for p, a in zip(names, args)}

        def _pdf(self, x, *args):
            return model.pdf(x, self._values(args))

        def _logpdf(self, x, *args):
            return model.logpdf(x, self._values(args))

        def _cdf(self, x, *args):
            return model.cdf(x, self._values(args))

        def _sf(self, x, *args):
            return model.sf(x, self._values(args))

        def _ppf(self, q, *args):
            return model.ppf(q, self._values(args))

        def _rvs(self, *args, size=None, random_state=None):
            return model.rvs(size, self._values(args), seed=random_state)

    return _Distribution(a=0.0, name=model.name, shapes=", ".join(names))
