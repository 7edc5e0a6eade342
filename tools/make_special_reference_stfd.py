"""mpmath reference values of the space-time fractional Green function G_{alpha,beta}(x).

Used by make_special_reference.py (section "stfd").  Both series come from
the residues of the Mellin-Barnes integral of G (see granstat.special.stfd):

* beta < alpha (both sums converge for every x > 0):

  G(x) = sum_m (-1)^m x^(2m) / (alpha (2m)! sin(pi (2m+1)/alpha) Gamma(1 - beta (2m+1)/alpha))
       + sum_j (-1)^(j+1) x^(alpha j - 1) / (2 Gamma(alpha j) cos(pi alpha j/2) Gamma(1 - beta j)),

* alpha < beta <= 1 (converges for every x > 0):

  G(x) = 1/(pi x) sum_j (-1)^(j+1) sin(pi alpha j/2) Gamma(1 + alpha j)/Gamma(1 + beta j) x^(-alpha j).

Each is summed at a working precision raised by the size of its largest term
over the result (alpha values are chosen off the rationals where poles of the
two left series coincide), at 40 and at 60 digits, and the two must agree.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np

PAIRS = [  # (alpha, beta): both cases, near the ends of the ranges, the paper's orders
    (1.7, 1.4),
    (1.9, 1.4),
    (1.95, 1.85),
    (1.45, 0.8),
    (1.3, 1.1),
    (1.1, 0.3),
    (0.9, 0.5),
    (0.7, 0.9),
    (0.3, 0.6),
    (0.45, 1.0),
    (0.9, 0.95),
    (1.99, 0.7),
]
XS = [0.01, 0.1, 0.5, 0.9, 1.0, 1.2, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0]


def _terms_left(x, a, b):
    """Generators of the two left series' terms (mp numbers) for beta < alpha."""
    m = 0
    j = 1
    while True:
        k = 2 * m + 1
        ta = (-1) ** m * x ** (2 * m) * mp.rgamma(2 * m + 1) / (a * mp.sin(mp.pi * k / a)) * mp.rgamma(1 - b * k / a)
        tb = (-1) ** (j + 1) * x ** (a * j - 1) * mp.rgamma(a * j) * mp.rgamma(1 - b * j) / (2 * mp.cos(mp.pi * a * j / 2))
        yield ta + tb, max(abs(ta), abs(tb)), m
        m += 1
        j += 1


def _asymptotic(x, a, b, dps, extra):
    """beta < alpha, large x: the right (asymptotic) series cut at its smallest term.

    Returns (value, size of the smallest term relative to the value)."""
    with mp.workdps(dps + extra):
        x = mp.mpf(x)
        a = mp.mpf(a)
        b = mp.mpf(b)
        z = x ** (-a)
        total = mp.mpf(0)
        prev = mp.inf
        j = 1
        while True:
            size = mp.gamma(1 + a * j) * mp.rgamma(1 + b * j) * z**j
            if size > prev and j > 3:
                break
            total += (-1) ** (j + 1) * mp.sin(mp.pi * a * j / 2) * size
            prev = size
            j += 1
            if j > 5000:
                break
        total = total / (mp.pi * x)
        return +total, prev / (mp.pi * x) / abs(total)


def _sum(x, a, b, dps, extra, left=None):
    """Sum the left (x^(2m), x^(alpha j - 1)) or the right (x^(-alpha j)) residue series.

    left=None picks the convergent one (left for beta < alpha).  For
    alpha < beta the left series is asymptotic at small x: it is summed until
    its terms fall below the requested accuracy, long before they grow again.
    """
    if left is None:
        left = b < a
    with mp.workdps(dps + extra):
        x = mp.mpf(x)
        a = mp.mpf(a)
        b = mp.mpf(b)
        total = mp.mpf(0)
        biggest = mp.mpf(0)
        if left:
            # magnitude of term m ~ |x|^(2m)/(2m)! Gamma(beta(2m+1)/alpha) -> decays eventually
            small_run = 0  # terms vanish where 1/Gamma hits a pole: stop only after a run of small ones
            for term, size, n in _terms_left(x, a, b):
                total += term
                biggest = max(biggest, size)
                if n > 10 and size < biggest * mp.mpf(10) ** (-(dps + extra)) and size < abs(total) * mp.mpf(10) ** (-dps - 10):
                    small_run += 1
                    if small_run >= 40:
                        break
                else:
                    small_run = 0
                if n > 6000:
                    raise RuntimeError("left series did not converge")
        else:
            z = x ** (-a)
            j = 1
            while True:
                size = mp.gamma(1 + a * j) * mp.rgamma(1 + b * j) * z**j
                total += (-1) ** (j + 1) * mp.sin(mp.pi * a * j / 2) * size
                biggest = max(biggest, size)
                if j > 10 and size < biggest * mp.mpf(10) ** (-(dps + extra)) and size < abs(total) * mp.mpf(10) ** (-dps - 10):
                    break
                j += 1
                if j > 6000:
                    raise RuntimeError("right series did not converge")
            total = total / (mp.pi * x)
        return +total, biggest


def green_reference(x, a, b, dps):
    """G_{a,b}(x) to `dps` digits (precision raised until the cancellation is absorbed).

    None where neither series is affordable to that accuracy.
    """
    extra = 30
    left = None
    if a < b:
        right_terms = (2.72 * x ** (-a)) ** (1.0 / (b - a))
        if right_terms > 3000:
            left = True  # small x: the asymptotic left series, cut far below its smallest term
    if b < a:
        nu = b / a
        left_terms = (2.72 * x) ** (1.0 / (1.0 - nu)) / 2 + 60
        if left_terms > 3000:
            val, rel = _asymptotic(x, a, b, dps, 30)
            if rel > mp.mpf(10) ** (-dps - 5):
                return None
            return val
    for _ in range(6):
        try:
            val, biggest = _sum(x, a, b, dps, extra, left)
        except RuntimeError:  # series not summable at an affordable cost here
            return None
        if val == 0:
            extra *= 2
            continue
        loss = int(mp.log10(biggest / abs(val))) + 1 if biggest > abs(val) else 0
        if loss + 20 <= extra:
            return val
        extra = loss + 40
    raise RuntimeError(f"could not absorb the cancellation at x={x}, alpha={a}, beta={b}")


def stfd_section(agree):
    alphas, betas, xs, vals = [], [], [], []
    for a, b in PAIRS:
        for x in XS:
            v40 = green_reference(x, a, b, 40)
            v60 = green_reference(x, a, b, 60)
            if v40 is None or v60 is None:
                print(f"stfd alpha={a} beta={b} x={x}: no affordable reference, skipped", flush=True)
                continue
            if abs((v40 - v60) / v60) > agree:
                raise RuntimeError(f"stfd reference passes disagree at x={x}, alpha={a}, beta={b}")
            if v60 < mp.mpf(10) ** -250:
                continue
            alphas.append(a)
            betas.append(b)
            xs.append(x)
            vals.append(float(v60))
            print(f"stfd alpha={a} beta={b} x={x} G={mp.nstr(v60, 12)}", flush=True)
    return dict(
        stfd_alpha=np.array(alphas),
        stfd_beta=np.array(betas),
        stfd_x=np.array(xs),
        stfd_value=np.array(vals),
    )
