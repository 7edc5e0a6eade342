"""Special functions of fractional diffusion (paper Eqs. 5-11), pure numerics.

All functions are the paper's *symmetric* functions on the real line,
vectorized over ``x`` with NumPy broadcasting (a scalar in gives a scalar
out).  Bad orders (outside their range, NaN, not a real scalar) raise
:class:`granstat.errors.InputError`, a :class:`ValueError` naming the
parameter.  This package imports nothing else of granstat but
:mod:`granstat.errors`.
"""

from granstat.special.m_wright import log_mwright, mwright, mwright_tables
from granstat.special.stfd import mittag_leffler, stfd_green
from granstat.special.neutral import (
    log_neutral_density,
    neutral_cdf,
    neutral_density,
    neutral_ppf,
    neutral_sf,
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
]
