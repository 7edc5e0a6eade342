"""Generate tests/data/special_reference.npz: mpmath reference values of granstat.special.

Every value is computed twice with mpmath, at 40 and at 60 significant digits
(plus whatever guard digits the method needs to absorb cancellation), and the
script refuses to write a value on which the two passes disagree by more than
1e-30 relative.  Nothing of granstat's code is used:

* M-Wright M_nu(x): the power series (paper Eq. 7) summed with the working
  precision raised by the size of its largest term over the result; where
  the series would need more than 3000 terms (far tails, nu near 1), mpmath
  quadrature of the positive integral of Kanter's function instead (the
  representation granstat's accurate method also uses, with an unrelated
  quadrature; the two mpmath methods agree to ~1e-70 where both are cheap).
* neutral density and CDF: the closed forms of paper Eq. 10 with 40 guard
  digits (the denominator cancels near the narrow peak as alpha -> 2).
* stfd_green G_{alpha,beta}(x): residue series of its Mellin-Barnes integral
  (make_special_reference_stfd.py), convergent or, where only asymptotic,
  cut far below its smallest term; points neither can afford are skipped.

Usage::

    python tools/make_special_reference.py [--only mwright,neutral,stfd] [--out PATH]

Existing sections of the output file are kept when ``--only`` restricts the run.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import mpmath as mp
import numpy as np

OUT = pathlib.Path(__file__).resolve().parents[1] / "tests" / "data" / "special_reference.npz"
AGREE = mp.mpf(10) ** -30


# ----------------------------------------------------------------------------- M-Wright
def _mwright_series(x, nu, dps):
    """Series of M_nu(x) at `dps` significant digits of the result."""
    x = mp.mpf(x)
    nu = mp.mpf(nu)
    if x == 0:
        with mp.workdps(dps):
            return mp.rgamma(1 - nu)
    with mp.workdps(30):
        a0 = nu ** (nu / (1 - nu)) * (1 - nu)
        lres = -(a0 * x ** (1 / (1 - nu))) / mp.log(10)  # log10 of the result, roughly
        lx = mp.log10(x)
        lmax = mp.mpf(0)
        n = 0
        while True:
            lt = n * lx - mp.log10(mp.factorial(n)) + mp.log10(abs(mp.gamma(nu * (n + 1))))
            lmax = max(lmax, lt)
            if n > 10 and lt < lmax - 5 and lt < min(lres, 0) - dps - 30:
                break
            n += 1
        nmax = n
    extra = int(lmax - min(lres, 0)) + 30
    with mp.workdps(dps + extra):
        s = mp.mpf(0)
        t = mp.mpf(1)
        for k in range(nmax + 20):
            s += t * mp.rgamma(1 - nu - nu * k)
            t *= -x / (k + 1)
        return +s


def _series_terms_needed(x, nu, dps):
    """Rough number of series terms to reach 10^-dps of the result (0 if x == 0)."""
    if x == 0:
        return 0
    a0 = nu ** (nu / (1 - nu)) * (1 - nu)
    target = a0 * x ** (1 / (1 - nu)) / math.log(10) + dps + 30  # decades below the largest term
    n = 1
    while True:  # log10 |term_n| ~ n log10 x - (1 - nu) n log10 n + ... decreasing past the peak
        lt = n * math.log10(x) + (math.lgamma(nu * (n + 1)) - math.lgamma(n + 1)) / math.log(10)
        if n > 10 and lt < -target:
            return n
        n = int(n * 1.2) + 1
        if n > 10**8:
            return n


def _mwright_integral(x, nu, dps):
    """M_nu(x) from the positive integral of Kanter's function (module granstat.special._mwright_kernels).

    M = x^(nu/(1-nu)) / (pi (1-nu)) int_0^pi A exp(-A y) dphi, y = x^(1/(1-nu)),
    summed by mpmath's tanh-sinh rule on panels graded towards phi = 0 (where
    the integrand of width ~ y^-1/2 sits for large y).
    """
    with mp.workdps(dps + 60):
        x = mp.mpf(x)
        nu = mp.mpf(nu)
        p = nu / (1 - nu)
        y = x ** (1 / (1 - nu))
        a0 = nu**p * (1 - nu)

        def excess(phi):  # A(phi) - A0 and A(phi)
            a = (mp.sin(nu * phi) / mp.sin(phi)) ** p * mp.sin((1 - nu) * phi) / mp.sin(phi)
            return a - a0, a

        def f(phi):
            if phi == 0:
                return a0
            d, a = excess(phi)
            return a * mp.exp(-d * y)

        w = 1 / mp.sqrt(y * a0)
        pts = [mp.mpf(0)]
        edge = w / 64
        while edge < mp.pi / 2:
            pts.append(edge)
            edge *= 4
        pts += [mp.pi / 2] + [mp.pi - mp.pi / 2**k for k in range(2, 16)] + [mp.pi]
        val = mp.quad(f, pts)
        return +(x**p / (mp.pi * (1 - nu)) * mp.exp(-a0 * y) * val)


def mwright_reference(x, nu):
    if _series_terms_needed(x, nu, 60) > 3000:
        a = _mwright_integral(x, nu, 40)
        b = _mwright_integral(x, nu, 60)
    else:
        a = _mwright_series(x, nu, 40)
        b = _mwright_series(x, nu, 60)
    if b == 0 or abs((a - b) / b) > AGREE:
        raise RuntimeError(f"M-Wright reference passes disagree at nu={nu}, x={x}: {a} vs {b}")
    return b


def mwright_grid():
    nus = [0.01, 0.05, 0.1, 0.2, 1 / 3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 0.95, 0.99]
    pts = []
    for nu in nus:
        a0 = nu ** (nu / (1 - nu)) * (1 - nu)
        # x where -log M ~ 680 (M ~ 1e-295): A0 x^(1/(1-nu)) = 680
        x_end = (680.0 / a0) ** (1 - nu)
        xs = [0.0, 1e-3, 0.1, 0.3, 0.5, 0.5000001, 0.7, 0.9, 1.0]
        xs += list(np.geomspace(1.02, x_end, 14))
        for x in xs:
            if x <= x_end:
                pts.append((nu, float(x)))
    return pts


# ----------------------------------------------------------------------------- neutral
def neutral_reference(x, alpha, dps=60):
    # 40 guard digits: near the narrow peak (alpha -> 2, x -> 1) the denominator
    # 1 + 2 x^a cos + x^2a cancels by ~ (2 - alpha)^2 (x - 1)^2
    with mp.workdps(dps + 40):
        x = abs(mp.mpf(x))
        a = mp.mpf(alpha)
        if x == 0:
            return mp.inf if a < 1 else (1 / mp.pi if a == 1 else mp.mpf(0))
        return +(x ** (a - 1) * mp.sinpi(a / 2) / (1 + 2 * x**a * mp.cospi(a / 2) + x ** (2 * a)) / mp.pi)


def neutral_cdf_reference(x, alpha, dps=60):
    """CDF on the real line; mass (0,|x|) = atan2(u sin, 1 + u cos)/(alpha pi) (checked by quadrature in tests)."""
    with mp.workdps(dps + 40):
        a = mp.mpf(alpha)
        x = mp.mpf(x)
        if abs(x) > 1:  # use x -> 1/x invariance to keep tail probabilities accurate
            u = abs(x) ** (-a)
            beyond = mp.atan2(u * mp.sinpi(a / 2), 1 + u * mp.cospi(a / 2)) / (a * mp.pi)
            return +(beyond if x < 0 else 1 - beyond)
        u = abs(x) ** a
        inner = mp.atan2(u * mp.sinpi(a / 2), 1 + u * mp.cospi(a / 2)) / (a * mp.pi)
        return +(mp.mpf(1) / 2 + (inner if x >= 0 else -inner))


def neutral_grid():
    alphas = [0.01, 0.1, 0.5, 0.9, 1.0, 1.1, 1.45, 1.7, 1.85, 1.95, 1.99, 1.999999]
    xs = [1e-200, 1e-8, 0.01, 0.3, 0.9, 0.99, 0.999999, 1.0, 1.000001, 1.01, 1.1, 2.0, 10.0, 1e8, 1e100]
    return [(a, x) for a in alphas for x in xs]


# ----------------------------------------------------------------------------- main
def build(sections):
    data = {}
    if "mwright" in sections:
        t0 = time.time()
        pts = mwright_grid()
        nu_arr, x_arr, val, logval = [], [], [], []
        for i, (nu, x) in enumerate(pts):
            v = mwright_reference(x, nu)
            nu_arr.append(nu)
            x_arr.append(x)
            val.append(float(v))
            with mp.workdps(40):
                logval.append(float(mp.log(v)))
            print(f"mwright {i + 1}/{len(pts)} nu={nu:.4g} x={x:.6g} M={mp.nstr(v, 12)}", flush=True)
        data.update(
            mwright_nu=np.array(nu_arr),
            mwright_x=np.array(x_arr),
            mwright_value=np.array(val),
            mwright_log=np.array(logval),
        )
        print(f"mwright: {len(pts)} points in {time.time() - t0:.0f} s", flush=True)
    if "neutral" in sections:
        pts = neutral_grid()
        a_arr, x_arr, val, logval, cdf_neg, cdf_pos = [], [], [], [], [], []
        for alpha, x in pts:
            v40 = neutral_reference(x, alpha, 40)
            v = neutral_reference(x, alpha, 60)
            if v != 0 and abs((v40 - v) / v) > AGREE:
                raise RuntimeError(f"neutral reference disagrees at alpha={alpha}, x={x}")
            c40n, cn = neutral_cdf_reference(-x, alpha, 40), neutral_cdf_reference(-x, alpha, 60)
            c40p, cp = neutral_cdf_reference(x, alpha, 40), neutral_cdf_reference(x, alpha, 60)
            if abs((c40n - cn) / cn) > AGREE or abs((c40p - cp) / cp) > AGREE:
                raise RuntimeError(f"neutral CDF reference disagrees at alpha={alpha}, x={x}")
            a_arr.append(alpha)
            x_arr.append(x)
            val.append(float(v))
            with mp.workdps(40):
                logval.append(float(mp.log(v)) if v > 0 else -math.inf)
            cdf_neg.append(float(cn))
            cdf_pos.append(float(cp))
        data.update(
            neutral_alpha=np.array(a_arr),
            neutral_x=np.array(x_arr),
            neutral_value=np.array(val),
            neutral_log=np.array(logval),
            neutral_cdf_neg=np.array(cdf_neg),
            neutral_cdf_pos=np.array(cdf_pos),
        )
        print(f"neutral: {len(pts)} points", flush=True)
    if "stfd" in sections:
        from make_special_reference_stfd import stfd_section  # noqa: E402  (sibling module)

        data.update(stfd_section(AGREE))
    return data


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="mwright,neutral,stfd")
    parser.add_argument("--out", default=str(OUT))
    args = parser.parse_args(argv)
    sections = set(args.only.split(","))
    out = pathlib.Path(args.out)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    new = build(sections)
    data = {}
    if out.exists():  # keep the sections not rebuilt (read at the end: runs may overlap)
        with np.load(out) as old:
            data = {k: old[k] for k in old.files}
    data.update(new)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, **data)
    print(f"wrote {out} ({out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
