"""A model as a :class:`scipy.stats.rv_continuous` distribution (scipy's ``gamma_gen`` pattern).

``model.rv(**values)`` is a frozen distribution; its ``dist`` is a
:class:`ForceDistribution`.  A model parameter named ``scale`` is scipy's own
``scale`` (P(f; ..., s) = P(f/s; ..., 1) / s, ``loc`` = 0); the others are the
shape parameters, in the model's order, declared through the documented
``shapes=`` string, and ``_argcheck`` enforces the model's bounds and
constraints element by element.  Every method is vectorized over the shape
parameters as scipy's own distributions are: ``dist.pdf([0.5, 0.5], [1, 3])``
of the q-model is P(0.5; k=1), P(0.5; k=3).  Where all shape values agree (the
frozen case) the model is evaluated once, with no per-element overhead.

scipy's private ``_shape_info`` is not implemented (scipy has no public way to
declare shape domains), so :func:`scipy.stats.fit` refuses these distributions;
fit with :func:`granstat.fit` or :func:`granstat.fitting.fit_sample`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
from scipy import stats

__all__ = ["ForceDistribution", "model_distribution"]


class ForceDistribution(stats.rv_continuous):
    """The distribution of a :class:`~granstat.models.ForceModel` on f >= 0.

    Parameters
    ----------
    model : ForceModel
        The model; its ``parameters`` are the shape parameters, in order.
    **kwargs
        Passed to :class:`scipy.stats.rv_continuous` (``a`` defaults to 0, ``name`` and
        ``shapes`` to the model's).
    """

    def __init__(self, model, *, a: float = 0.0, name: str | None = None, shapes: str | None = None,
                 **kwargs) -> None:
        self.model = model
        #: The model's parameters that are scipy shape parameters (all but ``scale``), in order.
        self.shape_names = tuple(p for p in model.parameters if p != "scale")
        #: Values added to each shape combination: the standardized scale, where the model has one.
        self.standard = {"scale": 1.0} if "scale" in model.parameters else {}
        super().__init__(a=a, name=name or model.name, shapes=shapes or ", ".join(self.shape_names) or None,
                         **kwargs)

    def _updated_ctor_param(self) -> dict:
        # scipy rebuilds the distribution from these when it freezes or copies it
        return dict(super()._updated_ctor_param(), model=self.model)

    def freeze_values(self, values: dict[str, float]):
        """The frozen distribution for complete model ``values`` (``scale`` as scipy's scale)."""
        shapes = [values[p] for p in self.shape_names]
        return self(*shapes, scale=values["scale"]) if self.standard else self(*shapes)

    # ------------------------------------------------------------------ shape parameters
    def shape_values(self, args) -> tuple[np.ndarray | None, list[dict[str, float]]]:
        """The distinct shape-parameter combinations among broadcast ``args``.

        Parameters
        ----------
        args : sequence of array_like
            One array per shape parameter (:attr:`shape_names`), broadcastable together.

        Returns
        -------
        inverse : numpy.ndarray or None
            For each element of the broadcast shape (raveled), the index of its combination;
            None where every element has the same combination (the frozen case).
        combinations : list of dict
            The distinct combinations as complete model values (``scale`` = 1 where the model
            has one), ``parameter -> value``.
        """
        arrays = [np.asarray(a, dtype=np.float64) for a in args]
        if any(a.size == 0 for a in arrays):
            return np.zeros(0, dtype=np.intp), []
        firsts = [float(a.flat[0]) for a in arrays]
        if all(a.size == 1 or not np.any(a != first) for a, first in zip(arrays, firsts)):
            return None, [dict(zip(self.shape_names, firsts), **self.standard)]  # one evaluation
        rows = np.stack([a.ravel() for a in np.broadcast_arrays(*arrays)], axis=1)
        if rows.shape[1] == 1:
            levels, inverse = np.unique(rows[:, 0], return_inverse=True)
            unique = levels[:, None]
        else:
            # one integer code per row from the codes of its columns: 1-D sorts, ~20x faster than
            # np.unique(rows, axis=0), which sorts the rows as opaque bytes
            codes = np.zeros(rows.shape[0], dtype=np.int64)
            for column in rows.T:
                levels, level = np.unique(column, return_inverse=True)
                codes = codes * levels.size + level.ravel()
            _, first, inverse = np.unique(codes, return_index=True, return_inverse=True)
            unique = rows[first]
        return inverse.ravel(), [dict(zip(self.shape_names, row.tolist()), **self.standard) for row in unique]

    def _args_shape(self, args) -> tuple[int, ...]:
        return np.broadcast_shapes(*[np.shape(a) for a in args]) if args else ()

    def by_shape(self, method: Callable, x, args) -> np.ndarray:
        """``method(x, values)`` evaluated per distinct combination of the shape parameters.

        Parameters
        ----------
        method : callable
            A model method ``(x, values) -> array`` (``model.pdf``, ``model.cdf``, ...).
        x : array_like
            Standardized forces f / scale, or probabilities, broadcastable with ``args``.
        args : sequence of array_like
            The shape parameters (:attr:`shape_names`).

        Returns
        -------
        numpy.ndarray
            The broadcast shape of ``x`` and ``args``.
        """
        x = np.asarray(x, dtype=np.float64)
        shape = np.broadcast_shapes(x.shape, self._args_shape(args))
        inverse, combinations = self.shape_values(args)
        if inverse is None:
            out = np.asarray(method(x, combinations[0]), dtype=np.float64)
            return out if out.shape == shape else np.array(np.broadcast_to(out, shape))
        flat_x = np.broadcast_to(x, shape).ravel()
        inverse = np.broadcast_to(inverse.reshape(self._args_shape(args)), shape).ravel()
        out = np.empty(flat_x.shape)
        for i, values in enumerate(combinations):
            where = inverse == i
            out[where] = method(flat_x[where], values)
        return out.reshape(shape)

    def _argcheck(self, *args):
        inverse, combinations = self.shape_values(args)
        ok = np.array([self.model.in_bounds(values) for values in combinations], dtype=bool)
        if inverse is None:
            return np.full(self._args_shape(args), ok[0])
        return ok[inverse].reshape(self._args_shape(args))

    # ------------------------------------------------------------------ the distribution
    def _pdf(self, x, *args):
        return self.by_shape(self.model.pdf, x, args)

    def _logpdf(self, x, *args):
        return self.by_shape(self.model.logpdf, x, args)

    def _cdf(self, x, *args):
        return self.by_shape(self.model.cdf, x, args)

    def _sf(self, x, *args):
        return self.by_shape(self.model.sf, x, args)

    def _ppf(self, q, *args):
        return self.by_shape(self.model.ppf, q, args)

    def _rvs(self, *args, size=None, random_state=None):
        inverse, combinations = self.shape_values(args)
        if inverse is None:
            return self.model.rvs(size, combinations[0], seed=random_state)
        rng = np.random.default_rng(random_state)
        inverse = np.broadcast_to(inverse.reshape(self._args_shape(args)), size).ravel()
        out = np.empty(inverse.size)
        for i, values in enumerate(combinations):
            where = inverse == i
            out[where] = self.model.sample(int(np.count_nonzero(where)), values, rng)
        return out.reshape(size)


@functools.lru_cache(maxsize=64)
def model_distribution(model) -> ForceDistribution:
    """The (cached) :class:`ForceDistribution` of ``model``."""
    return ForceDistribution(model)
