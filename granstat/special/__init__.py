"""Special functions of fractional diffusion (paper Eqs. 5-11), pure numerics.

All functions are the paper's *symmetric* functions on the real line,
vectorized over ``x`` with NumPy broadcasting (a scalar in gives a scalar
out).  Bad orders (outside their range, NaN, not a real scalar) raise
:class:`granstat.errors.InputError`, a :class:`ValueError` naming the
parameter.  This package imports nothing else of granstat but
:mod:`granstat.errors`.

* :func:`mwright`, :func:`log_mwright` -- the M-Wright function ``M_nu(|x|)``, 0 < nu < 1
  (Eq. 7; the alpha = 2 Green function is ``M_(beta/2)(|x|)/2``), module :mod:`.m_wright`
  with the numba kernels in :mod:`._mwright_kernels` (accurate method) and
  :mod:`._mwright_fast` (per-nu piecewise polynomial interpolants of log M_nu).
* :func:`neutral_density`, :func:`log_neutral_density`, :func:`neutral_cdf`,
  :func:`neutral_sf`, :func:`neutral_ppf` -- the neutral-fractional density K_alpha,
  and :func:`sum_log_neutral_density` (a likelihood's sum of log K from log x),
  0 < alpha <= 2 (Eq. 10), closed forms, module :mod:`.neutral`.
* :func:`stfd_green` -- the space-time fractional Green function G_(alpha,beta)(x)
  (Fourier transform ``E_beta(-|k|^alpha)``), :func:`mittag_leffler` -- E_beta(z), z <= 0,
  module :mod:`.stfd` (kernels in :mod:`._stfd_kernels`).
* :func:`mwright_tables` -- the cached per-nu tables (for warming a cache or timing).

Numba kernels are compiled with ``cache=True``; set ``NUMBA_CACHE_DIR`` where the
package directory is read-only.
"""

from granstat.special.m_wright import log_mwright, mwright, mwright_tables
from granstat.special.stfd import mittag_leffler, stfd_green
from granstat.special.neutral import (
    log_neutral_density,
    neutral_cdf,
    neutral_density,
    neutral_ppf,
    neutral_sf,
    sum_log_neutral_density,
)

__all__ = [
    "log_mwright",
    "mwright",
    "mwright_tables",
    "mittag_leffler",
    "stfd_green",
    "log_neutral_density",
    "neutral_cdf",
    "neutral_density",
    "neutral_ppf",
    "neutral_sf",
    "sum_log_neutral_density",
]
