r"""The M-Wright (Mainardi) function M_nu(x): vectorized wrappers.

.. math::

    M_\nu(x) = \sum_{n\ge 0} \frac{(-x)^n}{n!\,\Gamma(1 - \nu - \nu n)}
             = \frac{1}{\pi}\sum_{n\ge 1}\frac{(-x)^{n-1}}{(n-1)!}\,
               \Gamma(\nu n)\sin(\pi\nu n),
    \qquad 0 < \nu < 1,\ x \ge 0

(paper Eq. 7).  M_1/2(x) = exp(-x^2/4)/sqrt(pi), M_1/3(x) = 3^(2/3) Ai(x/3^(1/3)),
M_nu -> exp(-x) as nu -> 0 and -> delta(x - 1) as nu -> 1, and
integral_0^inf x^n M_nu(x) dx = n!/Gamma(nu n + 1).  The paper's
time-fractional Green function (alpha = 2, beta = 2 nu) is M_nu(|x|)/2 on the
real line, so these functions accept any real x and use |x|.

Per nu, tables are built once and cached (series coefficients, the zeta
lattice of the integral representation; see :mod:`._mwright_kernels`) and,
for arrays of ``FAST_MIN_SIZE`` values or more, piecewise polynomial
interpolants of log M_nu (degree 16 Chebyshev from the accurate method,
re-expanded into degree-6 monomial pieces for arrays; see
:mod:`._mwright_fast`).  M below exp(-707) ~ 9.1e-308 is returned as 0
(absolute error < 1e-300; ``log_mwright`` stays finite there).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from granstat.special import _mwright_fast as F
from granstat.special import _mwright_kernels as K
from granstat.special._checks import InputError, as_float_array, check_order, scalar_or_array

__all__ = ["mwright", "log_mwright", "mwright_tables", "mwright_interpolant"]

_CACHE_SIZE = 64
#: arrays at least this long build (once per nu) and use the interpolants
FAST_MIN_SIZE = 500
_LOG_CUT = 790.0  # the interpolant covers log M >= ~ -790 (M underflows at -745)
_TAIL_SPLIT = 40.0  # on pieces with -log M above this, node values use the extended-precision leading term


@dataclass(frozen=True)
class MWrightTables:
    """Per-nu precomputed data of the accurate (slow) method."""

    nu: float
    coef_log_abs: np.ndarray
    coef_sign: np.ndarray
    log_weight: np.ndarray
    exp_zeta: np.ndarray
    count: int
    series_x_max: float

    def log_remainder(self, x: np.ndarray) -> np.ndarray:
        """log M_nu(|x|) + A_0 |x|^(1/(1-nu)), the smooth remainder of the far tail."""
        out = np.empty_like(x)
        K.log_mwright_remainder(
            x, self.nu, self.coef_log_abs, self.coef_sign, self.log_weight, self.exp_zeta, self.count,
            self.series_x_max, out,
        )
        return out

    def log_direct(self, x: np.ndarray) -> np.ndarray:
        """log M_nu(|x|) by the accurate methods, for a 1-D float64 array."""
        out = np.empty_like(x)
        K.log_mwright_direct(
            x, self.nu, self.coef_log_abs, self.coef_sign, self.log_weight, self.exp_zeta, self.count,
            self.series_x_max, out,
        )
        return out


_tables_cache: "OrderedDict[float, MWrightTables]" = OrderedDict()


def mwright_tables(nu: float) -> MWrightTables:
    """Build (or fetch from the per-nu cache) the tables of the accurate method."""
    nu = float(nu)
    hit = _tables_cache.get(nu)
    if hit is not None:
        _tables_cache.move_to_end(nu)
        return hit
    coef_log_abs = np.empty(K.SERIES_TERMS)
    coef_sign = np.empty(K.SERIES_TERMS)
    K.series_coeffs(nu, coef_log_abs, coef_sign)
    dcoef = np.empty(K.LOGSINC_COEFFS.shape[0])
    K.taylor_coeffs(nu, K.LOGSINC_COEFFS, dcoef)
    p = nu / (1.0 - nu)
    log_a0 = p * math.log(nu) + math.log1p(-nu)
    series_x_max = K.SERIES_X_MAX if nu <= 0.99 else K.SERIES_X_MAX_NEAR_ONE
    # smallest y handled by the quadrature is at x = series_x_max; for nu within
    # ~1e-4 of 1 the cap leaves (0.9, ~1) to a truncated lattice (reduced accuracy)
    zeta_max = -(log_a0 + math.log(series_x_max) / (1.0 - nu)) + K.LATTICE_TAIL_RIGHT + 2.0
    zeta_max = min(zeta_max, K.LATTICE_ZETA_CAP)
    n = int(math.ceil((zeta_max - K.LATTICE_ZETA_MIN) / K.LATTICE_STEP)) + 2
    log_weight = np.empty(n)
    exp_zeta = np.empty(n)
    count = K.build_lattice(nu, dcoef, zeta_max, log_weight, exp_zeta)
    tables = MWrightTables(nu, coef_log_abs, coef_sign, log_weight[:count], exp_zeta[:count], count, series_x_max)
    _tables_cache[nu] = tables
    if len(_tables_cache) > _CACHE_SIZE:
        _tables_cache.popitem(last=False)
    return tables


@dataclass(frozen=True)
class MWrightInterpolant:
    """Piecewise interpolants of log M_nu on [0, x_hi] (see :mod:`._mwright_fast`).

    ``lookup``, ``inv_cell``, ``piece_lo``, ``piece_scale`` and ``coefs``: the
    degree-16 Chebyshev pieces (scalar callers); ``eval_lookup`` (row offsets
    per finest cell, uint32), ``eval_inv_cell`` and ``eval_rows`` (flat, 64-byte
    aligned, per piece [m_p, a_0 .. a_6]: log M = sum a_j u^j, u = x - m_p): the
    degree-6 pieces that arrays are evaluated with; ``x_cut``: where log M_nu
    falls below ``LOG_FLOOR`` = -707 past the mode (M = 0 from there on);
    ``converged``: False when some degree-6 piece reached the finest level
    allowed without meeting its tolerance (nu > ~0.998, where the spike at
    x = 1 narrows); arrays are then evaluated on the degree-16 pieces.
    """

    nu: float
    x_hi: float
    lookup: np.ndarray
    inv_cell: float
    piece_lo: np.ndarray
    piece_scale: np.ndarray
    coefs: np.ndarray
    eval_lookup: np.ndarray
    eval_inv_cell: float
    eval_rows: np.ndarray
    x_cut: float
    converged: bool

    @property
    def n_pieces(self) -> int:
        return self.coefs.shape[0]

    @property
    def n_eval_pieces(self) -> int:
        return self.eval_rows.size // F.EVAL_ROW

    def evaluate(self, x: np.ndarray, *, log: bool) -> np.ndarray:
        """log M_nu(|x|) or M_nu(|x|) for a contiguous float64 array ``x``.

        Unconverged degree-6 pieces (see the class) hand the work to the degree-16 ones.
        """
        out = np.empty_like(x)
        if not self.converged:
            F.eval_chebyshev(x, self.lookup, self.inv_cell, self.piece_lo, self.piece_scale, self.coefs, self.x_hi, out)
            if log:
                idx = np.flatnonzero(np.abs(x) >= self.x_hi)
                if idx.size:
                    out[idx] = mwright_tables(self.nu).log_direct(np.ascontiguousarray(x[idx]))
                return out
            return np.exp(out, out=out)
        pieces = (self.eval_lookup, self.eval_inv_cell, self.eval_rows)
        if log:
            x_last = np.nextafter(self.x_hi, 0.0)
            if F.eval_log(x, *pieces, self.x_hi, x_last, out):
                idx = np.flatnonzero(np.abs(x) >= self.x_hi)  # NaN stays NaN
                if idx.size:
                    out[idx] = mwright_tables(self.nu).log_direct(np.ascontiguousarray(x[idx]))
        else:
            keep = np.empty(x.shape[0], dtype=np.uint8)
            n_over = F.eval_exp_argument(x, *pieces, self.x_cut, out, keep)
            np.exp(out, out=out)  # NumPy's SIMD exp: every argument >= LOG_FLOOR keeps it on its fast path
            if n_over:
                F.apply_keep(keep, out)
        return out


_interp_cache: "OrderedDict[float, MWrightInterpolant]" = OrderedDict()
_NODES = F.chebyshev_nodes(F.DEGREE)


def _cosine_matrix_ld(degree: int) -> np.ndarray:
    """(2/n) cos(pi j (k + 1/2)/n), row 0 halved: values at first-kind nodes -> coefficients (long double)."""
    n = degree + 1
    j = np.arange(n, dtype=np.longdouble)[:, None]
    k = np.arange(n, dtype=np.longdouble)[None, :]
    pi = np.longdouble("3.14159265358979323846264338327950288")
    mat = (2 / np.longdouble(n)) * np.cos(pi * j * (k + np.longdouble(0.5)) / n)
    mat[0] *= np.longdouble(0.5)
    return mat


_COS_LD = _cosine_matrix_ld(F.DEGREE)
_COS_EVAL = _cosine_matrix_ld(F.EVAL_DEGREE).astype(np.float64)
_TO_MONOMIAL_LD = F.chebyshev_to_monomial_matrix(F.EVAL_DEGREE, np.longdouble)


def _piece_tolerance(nu: float, values: np.ndarray) -> float:
    """Target for the trailing Chebyshev coefficients of log M on a piece.

    The allowed error of log M is max(1e-12, 10 cond 2.2e-16) with cond ~ |log M|/(1 - nu);
    the target keeps a factor >= 5 below it.
    """
    return max(5e-14, 4e-16 * float(np.min(np.abs(values))) / (1.0 - nu))


def _lookup_table(x_hi: float, levels: np.ndarray) -> tuple[np.ndarray, float]:
    """Piece index over the finest dyadic cells of [0, x_hi] for sorted dyadic pieces; 1/cell width."""
    finest = int(levels.max())
    lookup = np.repeat(np.arange(levels.size, dtype=np.int32), 2 ** (finest - levels))
    return lookup, 2**finest / x_hi


def _aligned_rows(values: np.ndarray, alignment: int = 64) -> np.ndarray:
    """A copy of ``values`` (float64) whose first byte sits on an ``alignment``-byte boundary, so that
    every 8-number row of the evaluation pieces fills one cache line."""
    spare = alignment // values.itemsize
    buffer = np.empty(values.size + spare)
    start = (-buffer.ctypes.data % alignment) // values.itemsize
    out = buffer[start:start + values.size]
    out[:] = values
    return out


def _evaluation_pieces(nu, x_hi, piece_lo, piece_hi, piece_level, coefs):
    """The degree-6 monomial pieces (lookup of row offsets, 1/cell, rows), x_cut, and whether all converged."""
    n1 = F.EVAL_DEGREE + 1
    capacity = 4 * piece_lo.size * 8
    while True:
        out_lo = np.empty(capacity)
        out_hi = np.empty(capacity)
        out_level = np.empty(capacity, dtype=np.int64)
        out_chebyshev = np.empty((capacity, n1))
        count, unconverged = F.refine_pieces(
            piece_lo, piece_hi, piece_level.astype(np.int64), coefs, nu, _COS_EVAL,
            F.EVAL_MAX_LEVEL, out_lo, out_hi, out_level, out_chebyshev,
        )
        if count <= capacity:
            break
        capacity = count
    lo, hi, level = out_lo[:count], out_hi[:count], out_level[:count]
    pieces, inv_cell = _lookup_table(x_hi, level)
    # one more cell: x_last * inv_cell may round up to the cell count
    lookup = (np.append(pieces, pieces[-1]) * F.EVAL_ROW).astype(np.uint32)
    # monomials in u = x - m (m the midpoint, exact for dyadic pieces; t = u s, s = 2/(hi - lo)),
    # formed in extended precision: one rounding per coefficient
    # (the powers s^k by float64 products, <= 6 roundings: a longdouble ** took 4x the whole set-up)
    middle = 0.5 * (lo + hi)
    powers = np.ones((count, F.EVAL_DEGREE + 1))
    powers[:, 1:] = np.cumprod(np.repeat((2.0 / (hi - lo))[:, None], F.EVAL_DEGREE, axis=1), axis=1)
    monomial = out_chebyshev[:count].astype(np.longdouble) @ _TO_MONOMIAL_LD.T
    monomial *= powers
    rows = _aligned_rows(np.column_stack([middle, monomial.astype(np.float64)]).ravel())
    # x_cut: log M = LOG_FLOOR past the mode; log M(0) = -log Gamma(1 - nu) > LOG_FLOOR and
    # log M decreases beyond the mode, so {log M > LOG_FLOOR} is [0, x_cut)
    x_last = np.nextafter(x_hi, 0.0)
    a, b = 0.0, x_last
    for _ in range(200):
        mid = 0.5 * (a + b)
        if mid <= a or mid >= b:
            break
        if F.log_m_at(mid, lookup, inv_cell, rows, x_last) > F.LOG_FLOOR:
            a = mid
        else:
            b = mid
    return lookup, inv_cell, rows, b, unconverged == 0


def mwright_interpolant(nu: float) -> MWrightInterpolant:
    """Build (or fetch from the per-nu cache) the interpolants of log M_nu (see :class:`MWrightInterpolant`)."""
    nu = float(nu)
    hit = _interp_cache.get(nu)
    if hit is not None:
        _interp_cache.move_to_end(nu)
        return hit
    tables = mwright_tables(nu)
    p = nu / (1.0 - nu)
    a0 = math.exp(p * math.log(nu) + math.log1p(-nu))
    x_hi = (_LOG_CUT / a0) ** (1.0 - nu)
    # make sure log M(x_hi) is below the underflow of M
    while tables.log_direct(np.array([x_hi]))[0] > -760.0:
        x_hi *= 1.05
    n1 = F.DEGREE + 1
    pieces = []  # (lo, hi, coefs)
    stack = [(0.0, x_hi, 0)]
    coef = np.empty(n1)
    while stack:
        lo, hi, level = stack.pop()
        xs = 0.5 * (hi - lo) * _NODES + 0.5 * (hi + lo)
        vals = tables.log_direct(xs)
        if np.min(np.abs(vals)) > _TAIL_SPLIT:
            # far tail: log M = remainder - A_0 x^(1/(1-nu)); the large leading term
            # is formed in extended precision so the node values carry no more than
            # half an ulp of error and the fit converges to the conditioning bound
            xs_ld = xs.astype(np.longdouble)
            lead = np.longdouble(a0) * xs_ld * xs_ld ** np.longdouble(p)
            vals_ld = tables.log_remainder(xs).astype(np.longdouble) - lead
            coef[:] = (_COS_LD @ vals_ld).astype(np.float64)
            vals = vals_ld.astype(np.float64)
        else:
            F.chebyshev_coefficients(vals, coef)
        tol = _piece_tolerance(nu, vals)
        tail = float(np.max(np.abs(coef[-3:])))
        if tail <= tol or level >= F.MAX_LEVEL:
            pieces.append((lo, hi, level, coef.copy()))
        else:
            mid = 0.5 * (lo + hi)
            stack.append((mid, hi, level + 1))
            stack.append((lo, mid, level + 1))
    pieces.sort(key=lambda item: item[0])
    lookup, inv_cell = _lookup_table(x_hi, np.array([item[2] for item in pieces]))
    piece_lo = np.array([item[0] for item in pieces])
    piece_hi = np.array([item[1] for item in pieces])
    piece_scale = 2.0 / (piece_hi - piece_lo)
    coefs = np.array([item[3] for item in pieces])
    eval_pieces = _evaluation_pieces(nu, x_hi, piece_lo, piece_hi, np.array([item[2] for item in pieces]), coefs)
    interp = MWrightInterpolant(nu, x_hi, lookup, inv_cell, piece_lo, piece_scale, coefs, *eval_pieces)
    _interp_cache[nu] = interp
    if len(_interp_cache) > _CACHE_SIZE:
        _interp_cache.popitem(last=False)
    return interp


def _evaluate(x, nu, *, log: bool):
    nu = check_nu(nu)
    xa = as_float_array(x)
    flat = np.ascontiguousarray(xa, dtype=np.float64).ravel()
    if flat.size >= FAST_MIN_SIZE or nu in _interp_cache:
        out = mwright_interpolant(nu).evaluate(flat, log=log)
    else:
        out = mwright_tables(nu).log_direct(flat)
        if not log:
            out = np.exp(out)
    return scalar_or_array(out.reshape(xa.shape), x)


#: orders closer to 1 are refused.  The spike of M_nu at x = 1 (height ~0.18/(1 - nu)) is
#: resolved by the accurate method down to 1 - nu ~ 1e-5 (its mass is off by 5.7e-6 at
#: 1 - nu = 5e-6, by 2.6e-4 at 1e-6), but the degree-16 interpolant, whose finest piece is
#: x_hi/2**14, and hence stfd_green and mittag_leffler, only to ~3e-5 (0.45 of the accuracy
#: bound at 1e-3, 0.10 at 1e-4; 120000x the bound at 1e-5); the limit nu -> 1 is delta(x - 1)
NU_MAX = 1.0 - 1e-4


def check_nu(nu, name: str = "nu") -> float:
    """``nu`` as a float in (0, NU_MAX], or InputError naming ``name``."""
    nu = check_order(nu, name, 0.0, 1.0)
    if nu > NU_MAX:
        raise InputError(
            f"{name} = {nu!r} is within {1 - NU_MAX:.0e} of 1, where M_nu is a spike narrower than this "
            f"implementation resolves (the limit is delta(x - 1)); use at most {NU_MAX!r}",
            parameter=name,
        )
    return nu


def log_mwright(x, nu):
    r"""Natural logarithm of the M-Wright function, log M_nu(``|x|``).

    Finite far beyond the underflow of M itself (likelihoods need it):
    log M_nu(x) ~ -A_0 x^(1/(1-nu)) as x -> inf, A_0 = nu^(nu/(1-nu)) (1 - nu).

    Parameters
    ----------
    x : array_like
        Argument (dimensionless); ``|x|`` is used (the symmetric Green function).
    nu : float
        Order, 0 < nu < 1.

    Returns
    -------
    ndarray or float
        log M_nu(``|x|``): relative error of M within 1e-12 (10 x cond x 2.2e-16
        in the far tail, where the condition number ``|x M'/M|`` exceeds 1e3).
    """
    return _evaluate(x, nu, log=True)


def mwright(x, nu):
    r"""The M-Wright (Mainardi) function M_nu(``|x|``), paper Eq. 7.

    Parameters
    ----------
    x : array_like
        Argument (dimensionless); the function is defined for x >= 0 and, for
        convenience, evaluated at ``|x|`` (the paper's Green function is
        M_nu(``|x|``)/2 on the real line).
    nu : float
        Order, 0 < nu < 1 (nu = beta/2 of the paper).

    Returns
    -------
    ndarray or float
        M_nu(``|x|``) >= 0, relative error within 1e-12 where M > 1e-300 (the
        conditioning relaxation aside), 0 where it underflows; M(0) = 1/Gamma(1 - nu).
    """
    return _evaluate(x, nu, log=False)
