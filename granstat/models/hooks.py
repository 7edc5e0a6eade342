"""What the fitting code may ask of a model: the declared protocol and its default implementations.

A model is a density first (:class:`~granstat.models.ForceModel`: ``pdf``,
``logpdf``, ``cdf``, ``sf``, ``ppf``, ``rvs``, ``mean``).  The maximum-likelihood
and binned fits of :mod:`granstat.fitting` need more: where to start, how to
evaluate ln L fast, which constraints hold beyond the box bounds, which interval
method suits a sample size, what to report besides the parameters.  Those
questions are the *fitting hooks*; :class:`Fittable` declares every member the
fitting code may call and what it returns, and :class:`FittingHooks` is the
mixin that gives :class:`~granstat.models.ForceModel` a default for each, so
that a model overrides only what it knows better (a closed-form MLE, sufficient
statistics, a known tail).

==========================  ==================================================================
member                      returns (``values``: every parameter, free and fixed, by name)
==========================  ==================================================================
``parameters``              names of the density's parameters, in order (class attribute)
``bounds``, ``defaults``    ``name -> (low, high)``, ``name -> value`` (class attributes)
``fixed``                   ``name -> value`` of the parameters held fixed (class attribute)
``free_parameters``         the parameters a fit adjusts (``parameters`` minus ``fixed``)
``values(params)``          complete, validated values (raises InputError out of bounds)
``expensive``               True: one density evaluation is costly; search on a spline surrogate
``spline_points``           points of that surrogate (uniform in ln f over the data)
``profile_below``           ``intervals="auto"`` uses profile intervals below this sample size
``mean_one_parameter``      the parameter <f> = 1 fixes in the mean-one version, or None
``mean_is_one``             True: the mean is 1 for every value (the model is its own mean-one version)
``in_bounds(values)``       bool: every value in its bounds and ``constraint_ok``
``constraint_ok(v)``        bool: constraints beyond the box bounds (e.g. beta <= alpha)
``clip_to_bounds(v)``       the values moved just inside their bounds (a start for a search)
``initial_guess(f)``        a data-driven start for the free parameters from a raw sample
``starts(f)``               several starts for a multi-start search
``closed_form_mle(f)``      the MLE in closed form, or None
``negloglik_factory(f)``    a function ``values -> -sum ln P(f_i)`` (+inf where L = 0)
``interval_method(n)``      ``"profile"`` or ``"wald"`` for a sample of n forces
``tail_index(values)``      r of the tail P(f) ~ f^-(1+r) (``inf``: lighter than any power)
``scale_of(values)``        the natural scale of f (in units of <F>) for these values
``derived(values)``         further reported quantities, ``name -> value``
``notes(values)``           a remark for the fit message, or ``""``
``density``                 the pure density ``(f, **values)`` (class attribute)
``log_density``             its logarithm, or None: the spline surrogate evaluates it
``cumulative``              the CDF ``(f, **values)``, or None
``pdf``, ``logpdf``,        the distribution (``granstat.models.ForceModel``)
``cdf``, ``sf``,
``rvs``, ``mean``
==========================  ==================================================================

The fitting code calls nothing else on a model, so a model written against
this table fits without knowing how granstat fits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

__all__ = ["Fittable", "FittingHooks"]


@runtime_checkable
class Fittable(Protocol):
    """The members :mod:`granstat.fitting` may use on a model (see the table in this module)."""

    name: str
    parameters: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    defaults: dict[str, float]
    fixed: dict[str, float]
    expensive: bool
    spline_points: int
    profile_below: int
    mean_one_parameter: str | None
    mean_is_one: bool
    density: Callable
    log_density: Callable | None
    cumulative: Callable | None

    @property
    def free_parameters(self) -> tuple[str, ...]: ...
    def values(self, params: dict | None = None, /, **kwargs: float) -> dict[str, float]: ...
    def in_bounds(self, values: dict[str, float]) -> bool: ...
    def constraint_ok(self, values: dict[str, float]) -> bool: ...
    def clip_to_bounds(self, values: dict[str, float]) -> dict[str, float]: ...
    def initial_guess(self, f: np.ndarray) -> dict[str, float]: ...
    def starts(self, f: np.ndarray) -> list[dict[str, float]]: ...
    def closed_form_mle(self, f: np.ndarray) -> dict[str, float] | None: ...
    def negloglik_factory(self, f: np.ndarray) -> Callable[[dict[str, float]], float]: ...
    def interval_method(self, n: int) -> str: ...
    def tail_index(self, values: dict[str, float]) -> float: ...
    def scale_of(self, values: dict[str, float]) -> float: ...
    def derived(self, values: dict[str, float]) -> dict[str, float]: ...
    def notes(self, values: dict[str, float]) -> str: ...
    def pdf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray: ...
    def logpdf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray: ...
    def cdf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray: ...
    def sf(self, f, params: dict | None = None, /, **kwargs: float) -> np.ndarray: ...
    def rvs(self, size: int | tuple = 1, params: dict | None = None, /, *, seed=None,
            **kwargs: float) -> np.ndarray: ...
    def mean(self, params: dict | None = None, /, **kwargs: float) -> float: ...


class FittingHooks:
    """Default fitting hooks, mixed into :class:`~granstat.models.ForceModel`.

    The host class provides ``parameters``, ``bounds``, ``defaults``, ``fixed``, the pure
    functions ``density`` / ``log_density`` and the method ``logpdf``; every hook below
    may be overridden by a model that knows better.
    """

    parameters: ClassVar[tuple[str, ...]] = ()
    bounds: ClassVar[dict[str, tuple[float, float]]] = {}
    defaults: ClassVar[dict[str, float]] = {}
    fixed: ClassVar[dict[str, float]] = {}

    #: True where one density evaluation is costly (special functions): the
    #: fit then searches on a subsample and a spline of the log-density.
    expensive: ClassVar[bool] = False
    #: Points of that spline (uniform in ln f over the data's range).
    spline_points: ClassVar[int] = 1500
    #: ``intervals="auto"`` gives profile-likelihood intervals to samples of fewer forces than this
    #: (Wald intervals above); set per model from ``benchmarks/fit_coverage.py`` (docs/fitting.md).
    profile_below: ClassVar[int] = 0

    # ------------------------------------------------------------------ parameters and constraints
    @property
    def free_parameters(self) -> tuple[str, ...]:
        """The parameters a fit adjusts (those not in ``fixed``)."""
        return tuple(p for p in self.parameters if p not in self.fixed)

    def in_bounds(self, values: dict[str, float]) -> bool:
        """Whether every value lies within its bounds and :meth:`constraint_ok` holds.

        Parameters
        ----------
        values : dict
            Every parameter by name.

        Returns
        -------
        bool
        """
        for p in self.parameters:
            low, high = self.bounds.get(p, (-np.inf, np.inf))
            if not low <= values[p] <= high:
                return False
        return self.constraint_ok(values)

    def constraint_ok(self, values: dict[str, float]) -> bool:
        """Constraints beyond the box bounds (override, e.g. beta <= alpha); True by default."""
        return True

    def clip_to_bounds(self, values: dict[str, float]) -> dict[str, float]:
        """The values moved just inside their bounds, non-finite ones replaced by the defaults.

        A scale-like parameter (bounds 0 < low, high/low > 1e3) keeps a relative margin of 1e-6,
        any other a margin of 1e-6 of its range: a start for a search that must not sit on a bound.

        Parameters
        ----------
        values : dict
            Some or all parameters by name.

        Returns
        -------
        dict
            The same names, clipped.
        """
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

    # ------------------------------------------------------------------ starts and likelihood
    def initial_guess(self, f: np.ndarray) -> dict[str, float]:
        """A data-driven start for the free parameters from a raw sample of normalized forces
        (override); the defaults here."""
        return {p: self.defaults.get(p, 1.0) for p in self.free_parameters}

    def starts(self, f: np.ndarray) -> list[dict[str, float]]:
        """Starting points for a multi-start fit: the guess, and each bounded shape parameter
        (every free one but ``scale``) moved to 1/4 and 3/4 of its range."""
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

    def closed_form_mle(self, f: np.ndarray) -> dict[str, float] | None:
        """Maximum-likelihood values in closed form, where the model has them (else None)."""
        return None

    def negloglik_factory(self, f: np.ndarray) -> Callable[[dict[str, float]], float]:
        """The negative log-likelihood of a fixed sample, -ln L = -sum_i ln P(f_i).

        Override to precompute statistics of the sample (sufficient statistics, powers of f).

        Parameters
        ----------
        f : numpy.ndarray
            Normalized forces (dimensionless, > 0).

        Returns
        -------
        callable
            ``values -> float``: ``values`` holds every parameter (free and fixed); +inf where
            the likelihood vanishes or the values break :meth:`constraint_ok`.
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

    def interval_method(self, n: int) -> str:
        """The interval method ``intervals="auto"`` uses for a sample of ``n`` forces: ``"profile"``
        below :attr:`profile_below`, else ``"wald"`` (the coverage study's choice)."""
        return "profile" if n < self.profile_below else "wald"

    # ------------------------------------------------------------------ what the report adds
    def scale_of(self, values: dict[str, float]) -> float:
        """The natural scale s of f for these values (dimensionless, in units of <F>): ``scale``
        where the model has one, else 1 (override: Mueth's 1/d).  The numerical CDF works in f/s."""
        return float(values.get("scale", 1.0))

    def tail_index(self, values: dict[str, float]) -> float:
        """The order r of the power-law tail P(f) ~ f^-(1+r): moments E f^m exist only for m < r.

        ``inf`` for a tail that falls faster than every power (exponential, Gaussian,
        stretched exponential, M-Wright).  Built-in models give it exactly (the neutral
        law: r = alpha).  The default estimates it from the density itself: the local
        exponent -d ln P / d ln f - 1 at f = 1e6 and 1e8 scales; a density that has
        underflowed there, or whose exponent still grows, has no power-law tail (inf).

        Parameters
        ----------
        values : dict
            Every parameter by name.

        Returns
        -------
        float
            r >= 0, or ``math.inf``.
        """
        scale = self.scale_of(values)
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

    def derived(self, values: dict[str, float]) -> dict[str, float]:
        """Derived quantities for the report (e.g. the paper's D with z = 1); ``{}`` by default."""
        return {}

    def notes(self, values: dict[str, float]) -> str:
        """A short remark on the fitted ``values`` for the fit message (e.g. a range
        where the density is only known numerically), or ``""``."""
        return ""
