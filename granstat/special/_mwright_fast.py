r"""Numba kernels of the fast M-Wright path: a piecewise Chebyshev interpolant of log M_nu.

Per nu, [0, x_hi] (x_hi: log M_nu(x_hi) < -790, far past the underflow of M)
is split dyadically until the Chebyshev expansion of log M_nu of degree
``DEGREE`` on every piece has negligible trailing coefficients; the node values
come from the accurate method (:mod:`._mwright_kernels`), in the far tail as
the smooth remainder log M + A_0 x^(1/(1-nu)) minus the leading term formed in
extended precision (so they carry half an ulp of error, not the rounding of
the large leading term).  Pieces are located
in O(1) through a lookup table over the finest dyadic cells; each value costs
one Clenshaw recurrence (DEGREE + 1 multiply-adds) and, for M itself, one exp.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

DEGREE = 16
MAX_LEVEL = 14  # finest piece: (x_hi - 0) / 2**14


def chebyshev_nodes(degree: int = DEGREE) -> np.ndarray:
    """First-kind Chebyshev nodes t_k = cos(pi (k + 1/2)/(n)), n = degree + 1, on [-1, 1]."""
    n = degree + 1
    return np.cos(np.pi * (np.arange(n) + 0.5) / n)


@njit(cache=True, error_model="numpy")
def chebyshev_coefficients(values, out):
    """Coefficients c_j of sum' c_j T_j interpolating `values` at first-kind nodes (c_0 halved in)."""
    n = values.shape[0]
    for j in range(n):
        s = 0.0
        for k in range(n):
            s += values[k] * math.cos(math.pi * j * (k + 0.5) / n)
        out[j] = 2.0 * s / n
    out[0] *= 0.5


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def log_m_scalar(x, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi):
    """log M_nu(x) for one 0 <= x < x_hi from the interpolant (-inf for x >= x_hi)."""
    if x >= x_hi:
        return -np.inf
    n_cells = lookup.shape[0]
    cell = int(x * inv_cell)
    if cell >= n_cells:
        cell = n_cells - 1
    p = lookup[cell]
    t = (x - piece_lo[p]) * piece_scale[p] - 1.0
    b1 = 0.0
    b2 = 0.0
    t2 = 2.0 * t
    for j in range(coefs.shape[1] - 1, 0, -1):
        b0 = coefs[p, j] + t2 * b1 - b2
        b2 = b1
        b1 = b0
    return coefs[p, 0] + t * b1 - b2


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def eval_interpolant(xs, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi, out, beyond):
    """Write log M_nu(|xs|) from the interpolant into ``out``.

    ``beyond[i]`` is set to 1 where |x| >= x_hi (log M there must come from the
    accurate method; ``out`` holds -inf there, so exp(out) = M = 0), else 0.
    Contraction to fused multiply-adds is the only fast-math licence taken.
    """
    n_cells = lookup.shape[0]
    for i in range(xs.shape[0]):
        x = abs(xs[i])
        beyond[i] = 0
        if x != x:
            out[i] = np.nan
            continue
        if x >= x_hi:
            beyond[i] = 1
            out[i] = -np.inf
            continue
        cell = int(x * inv_cell)
        if cell >= n_cells:
            cell = n_cells - 1
        # the recurrence of log_m_scalar, written out again on purpose: calling a shared
        # inlined kernel here measured ~5 % slower at nu = 0.5 (benchmarks/special_speed.py)
        p = lookup[cell]
        t = (x - piece_lo[p]) * piece_scale[p] - 1.0
        b1 = 0.0
        b2 = 0.0
        t2 = 2.0 * t
        for j in range(DEGREE, 0, -1):  # DEGREE is a compile-time constant: unrolled
            b0 = coefs[p, j] + t2 * b1 - b2
            b2 = b1
            b1 = b0
        out[i] = coefs[p, 0] + t * b1 - b2
