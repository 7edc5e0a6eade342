"""Mean-one versions of the models: one parameter fixed by <f> = 1.

Normalized forces f = F/<F> have mean 1 by construction, but a fitted law
need not: the neutral laws fitted to packs (alpha 1.08-1.29) have means of
several times their medians, or none.  :func:`mean_one` builds the version of
a model in which the parameter :attr:`~granstat.models.ForceModel.mean_one_parameter`
(the ``scale`` of the fractional, Gaussian and exponential laws; ``beta`` of
Mueth; ``d`` of the generalized Mueth form) is no longer free but solves
E f = 1 for the other parameters, so it has one free parameter fewer.  The
q-model has mean 1 for every k: its mean-one version is the model itself.

Where the mean is infinite (the neutral law at alpha <= 1, the space-time law
at alpha <= 1: :meth:`~granstat.models.ForceModel.tail_index` <= 1) there is
no mean-one version of those parameter values: the likelihood is zero
there (``constraint_ok`` is False), so a mean-one fit searches only where the
mean exists, and says so when its optimum runs to that edge.
"""

from __future__ import annotations

import functools
import inspect
import math

import numpy as np

from granstat.errors import InputError
from granstat.models.base import ForceModel
from granstat.models.registry import get_model

__all__ = ["mean_one", "solve_mean_one"]


def solve_mean_one(model: ForceModel, values: dict[str, float]) -> float | None:
    """The value of ``model.mean_one_parameter`` that makes E f = 1 (the others as in ``values``);
    None where no value within the bounds does (an infinite mean, or 1 out of reach).

    A ``scale`` multiplies the mean: s = 1 / E f at s = 1 (checked).  Any other parameter: a
    bracketing root search of ln E f in its bounds (the mean is monotone in it for the built-ins).
    """
    from scipy.optimize import brentq

    name = model.mean_one_parameter
    low, high = model.bounds.get(name, (-np.inf, np.inf))

    try:  # the other parameters checked once: each trial below changes ``name`` alone
        checked = model.values(values)
    except InputError:
        checked = None

    def mean_at(x):
        trial = dict(values)
        trial[name] = float(x)
        if not model.constraint_ok(trial) or not model.tail_index(trial) > 1.0:
            return math.inf
        if checked is not None and low <= trial[name] <= high:
            # what model.mean(trial) computes, without checking the unchanged parameters again
            # (~40 % of a solve's time, ~13 means a solve)
            closed = model.mean_standard({**checked, name: trial[name]})
            if closed is not None:
                return float(closed)
        try:
            return float(model.mean(trial))
        except InputError:
            return math.nan

    if name == "scale":
        unit = mean_at(1.0)
        if not (math.isfinite(unit) and unit > 0):
            return None
        scale = 1.0 / unit
        if low <= scale <= high and abs(mean_at(scale) - 1.0) < 1e-9:
            return scale
    lo = low if np.isfinite(low) else -1e6
    hi = high if np.isfinite(high) else 1e6
    use_log = lo > 0
    grid = _root_grid(float(lo), float(hi), use_log)
    log_mean = {}

    def g(i):
        """ln E f at grid[i] (NaN where the mean is infinite or undefined), each computed once."""
        if i not in log_mean:
            with np.errstate(all="ignore"):
                m = mean_at(grid[i])
            log_mean[i] = math.log(m) if (math.isfinite(m) and m > 0) else math.nan
        return log_mean[i]

    bracket = _bisect_grid(g, grid.size)
    if bracket is None:  # not monotone-looking (non-finite ends or interior): the first sign change of a scan
        for i in range(grid.size - 1):
            if np.isfinite(g(i)) and np.isfinite(g(i + 1)) and g(i) * g(i + 1) <= 0:
                bracket = i
                break
    if bracket is None:
        return None
    i = bracket
    if g(i) == 0:
        return float(grid[i])
    f = (lambda t: math.log(mean_at(math.exp(t)))) if use_log else (lambda t: math.log(mean_at(t)))
    a, b = (math.log(grid[i]), math.log(grid[i + 1])) if use_log else (grid[i], grid[i + 1])
    root = brentq(f, a, b, xtol=1e-13, rtol=1e-13)
    return float(math.exp(root) if use_log else root)


@functools.lru_cache(maxsize=64)
def _root_grid(lo: float, hi: float, use_log: bool) -> np.ndarray:
    """The 41 points of :func:`solve_mean_one`'s bracket search over [lo, hi] (geometric for lo > 0),
    built once per parameter range (read-only)."""
    grid = np.geomspace(lo, hi, 41) if use_log else np.linspace(lo, hi, 41)
    grid.setflags(write=False)
    return grid


def _bisect_grid(g, size: int) -> int | None:
    """Index i of the grid cell [i, i + 1] where ln E f = g changes sign, by bisection (~log2(size)
    evaluations instead of ``size``); None where an evaluated point is not finite or the ends have
    the same sign (the caller then scans the whole grid).

    Where g is monotone (the built-ins) it has one sign change and this is the cell the scan finds.
    """
    lo, hi = 0, size - 1
    if not (np.isfinite(g(lo)) and np.isfinite(g(hi))) or g(lo) * g(hi) > 0:
        return None
    if g(lo) == 0:
        return lo
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if not np.isfinite(g(mid)):
            return None
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return lo


def _with_signature(func, names, defaults):
    params = [inspect.Parameter("f", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    params += [inspect.Parameter(p, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=float(defaults.get(p, 1.0)))
               for p in names]
    func.__signature__ = inspect.Signature(params)
    return func


@functools.lru_cache(maxsize=None)
def _mean_one_class(base_cls: type[ForceModel]) -> type[ForceModel]:
    base = base_cls()
    name = base.mean_one_parameter
    if base.mean_is_one:
        return base_cls
    if name is None or name not in base.parameters:
        raise InputError(f"model {base.name!r} has no mean-one version: it names no parameter that <f> = 1 could "
                         f"fix (mean_one_parameter)", parameter="mean_one")
    names = tuple(p for p in base.parameters if p != name)
    if not names:  # nothing else free (Gaussian, exponential): the law with that value fixed
        value = solve_mean_one(base, {p: base.defaults.get(p, 1.0) for p in base.parameters})
        if value is None:
            raise InputError(f"model {base.name!r} has no finite mean: no mean-one version", parameter="mean_one")
        return type(f"MeanOne{base_cls.__name__}", (base_cls,), {
            "__doc__": f"{base_cls.__name__} with {name} = {value:.12g} fixed by <f> = 1.",
            "__module__": __name__, "fixed": {**base.fixed, name: value}, "mean_is_one": True,
            "mean_one_parameter": None, "base_model": base_cls, "eliminated": name,
            "description": f"{base.description}; mean-one version ({name} fixed by <f> = 1)"})

    @functools.lru_cache(maxsize=256)
    def _solve(key):
        return solve_mean_one(base, dict(zip(names, key), **{name: base.defaults.get(name, 1.0)}))

    def full(values):
        """Every parameter of the base model, or None where no mean-one value exists."""
        key = tuple(float(values[p]) for p in names)
        x = _solve(key)
        return None if x is None else dict(zip(names, key), **{name: x})

    def wrap(function, nan_value=math.nan):
        if function is None:
            return None

        def wrapped(f, **values):
            values = full(values)
            if values is None:
                return np.full(np.shape(f), nan_value)
            return function(f, **values)

        return staticmethod(_with_signature(wrapped, names, base.defaults))

    namespace = {
        "__doc__": f"{base_cls.__name__} with {name} fixed by <f> = 1 (one free parameter fewer).",
        "__module__": __name__,
        "name": base.name,
        "description": f"{base.description}; mean-one version ({name} fixed by <f> = 1)",
        "equation": f"{base.equation};  {name} such that <f> = 1",
        "parameters": names,
        "bounds": {p: base.bounds[p] for p in names if p in base.bounds},
        "defaults": {p: base.defaults[p] for p in names if p in base.defaults},
        "fixed": {p: v for p, v in base.fixed.items() if p in names},
        "expensive": base.expensive,
        "spline_points": base.spline_points,
        "profile_below": base.profile_below,
        "mean_one_parameter": None,
        "mean_is_one": True,
        "base_model": base_cls,
        "eliminated": name,
        "density": wrap(base_cls.density),
        "log_density": wrap(base_cls.log_density),
        "cumulative": wrap(base_cls.cumulative),
        "survival": wrap(base_cls.survival),
        "quantile": wrap(base_cls.quantile),
        "full_values": staticmethod(full),
    }
    if base_cls.log_density is None:
        namespace["log_density"] = wrap(lambda f, **v: np.log(base_cls.density(f, **v)))

    def constraint_ok(self, values):
        values = full(values)
        return values is not None and base.constraint_ok(values)

    def tail_index(self, values):
        complete = full(values)
        if complete is None:  # the base model's tail at these shape values (any value of the fixed one)
            complete = dict(values, **{name: base.defaults.get(name, 1.0)})
        return base.tail_index(complete)

    def mean_standard(self, values):
        values = full(values)
        return math.nan if values is None else base.mean(values)

    def scale_of(self, values):
        values = full(values)
        return 1.0 if values is None else base.scale_of(values)

    def negloglik_factory(self, f):
        base_nll = base.negloglik_factory(f)

        def nll(values):
            values = full(values)
            return math.inf if values is None else base_nll(values)

        return nll

    def derived(self, values):
        values = full(values)
        if values is None:
            return {name: math.nan}
        return {name: values[name], **{k: v for k, v in base.derived(values).items() if k not in names}}

    def sample(self, size, values, rng):
        return base.sample(size, full(values), rng)

    def starts(self, f):
        out = []
        for start in base.starts(f):
            trial = {p: start[p] for p in names if p in start}
            if constraint_ok(self, trial):
                out.append(self.clip_to_bounds(trial))
        if not out:  # every start of the base model has an infinite mean: the middle of each range
            mid = {p: 0.5 * (self.bounds[p][0] + self.bounds[p][1]) if all(np.isfinite(self.bounds[p]))
                   else self.defaults.get(p, 1.0) for p in names}
            out.append(self.clip_to_bounds(mid))
        return out

    def initial_guess(self, f):
        return self.starts(f)[0]

    def paper_curve(self, f, **params):
        return base.paper_curve(f, **params)

    def notes(self, values):
        text = base.notes(full(values)) if full(values) is not None else ""
        return text

    namespace.update(constraint_ok=constraint_ok, tail_index=tail_index, mean_standard=mean_standard,
                     scale_of=scale_of, negloglik_factory=negloglik_factory, derived=derived, sample=sample,
                     starts=starts, initial_guess=initial_guess, paper_curve=paper_curve, notes=notes)
    return type(f"MeanOne{base_cls.__name__}", (ForceModel,), namespace)


def mean_one(model) -> ForceModel:
    """The mean-one version of ``model`` (a name, class or instance): ``mean_one_parameter`` fixed by
    <f> = 1, one free parameter fewer; the model itself where its mean is 1 for every parameter value
    (q).  Raises :class:`InputError` for a model that names no such parameter."""
    return _mean_one_class(get_model(model))()
