"""Numba kernels: decimal text to float64, correctly rounded (what Python's ``float(token)`` gives).

One converter for every text reader of granstat (the LAMMPS dump parser and
the table parser of :mod:`granstat.sources.tables`).  :func:`scan_number`
reads the number that starts at ``buf[i]``; :func:`decimal_to_double` turns a
decimal significand ``w`` and exponent ``q`` (the value ``w * 10**q``) into the
nearest double, ties to even:

1. Clinger's fast path (Clinger 1990): ``w <= 2**53`` and ``|q| <= 22``: ``w`` and
   ``10**|q|`` are exact doubles and ``w * 10**q`` (or ``w / 10**-q``) is one
   correctly rounded IEEE operation.
2. Eisel-Lemire (Lemire, "Number parsing at a gigabyte per second", Software:
   Practice and Experience 51, 1700, 2021; the algorithm of fast_float, Go's
   ``strconv`` and Rust's ``core``): ``w`` normalized to 64 bits times a
   128-bit truncation of ``5**q`` (:data:`POW5_HI`, :data:`POW5_LO`, made at
   import with Python integers for ``q`` in -342..308); the top 55 bits of the
   product decide the double (Mushtak and Lemire, "Fast number parsing without
   fallback", SP&E 53, 1355, 2023, prove the 128-bit product always suffices
   for a 64-bit ``w``), with exact halfway cases rounded to even and
   subnormals handled.  The 64x64 -> 128-bit products are one LLVM ``i128`` multiplication.
3. More than 18 significant digits: ``w`` keeps the first 18 and the value lies
   between ``w * 10**q`` and ``(w + 1) * 10**q``; when both round to the same
   double that is the answer, otherwise (rare, about one such number in a
   hundred) the number is undecidable here and flagged (status 1) for the
   caller's exact parser (C's ``strtod`` or Python's ``float``).

The digits are read in one pass, a fraction eight digits at a time where it
has them (fast_float's SWAR test and sum on one unaligned 64-bit load).
A number is ``[+-](digits[.digits*] | .digits)[(e|E)[+-]digits]``, or ``nan``,
``inf``, ``infinity`` (any case, with a sign).  Exponents beyond the double's
range give 0 or inf, as ``float`` does.  Tested bit for bit against ``float``
on hypothesis-made decimals in ``tests/sources/test_number_kernels.py``.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir as llvm_ir
from numba import njit, types
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros
from numba.extending import intrinsic

__all__ = ["scan_number", "decimal_to_double", "eisel_lemire", "long_significand", "load8", "byte_at", "eight_digits",
           "eight_digits_value", "digit_run", "leading_zeros_bytes", "POW10", "POW10_INT", "POW5_HI", "POW5_LO",
           "SMALLEST_POWER", "LARGEST_POWER", "DIGITS_KEPT"]

#: Exact powers of ten 1e0 .. 1e22 (all exactly representable in float64).
POW10 = np.array([10.0**k for k in range(23)], dtype=np.float64)
#: 10**k, k = 0..8, as integers (the scale of a run of k digits, :func:`digit_run`).
POW10_INT = np.array([10**k for k in range(9)], dtype=np.int64)
#: The decimal exponents of the table: below, every significand of 18 digits gives 0; above, inf.
SMALLEST_POWER = -342
LARGEST_POWER = 308
#: Significant digits accumulated in the int64 significand (10**18 - 1 < 2**63).
DIGITS_KEPT = 18


def _powers_of_five() -> tuple[np.ndarray, np.ndarray]:
    """128-bit truncations of 5**q, q = -342..308, the most significant bit set (fast_float's table).

    For q >= 0, 5**q shifted to [2**127, 2**128) and truncated.  For q < 0,
    ``2**b // 5**-q + 1`` with ``b`` chosen for 128 significant bits (and, for
    q < -27, computed with twice the bits, then truncated): the reciprocal
    rounded up, as the algorithm's error analysis assumes.
    """
    high, low = [], []
    for q in range(SMALLEST_POWER, LARGEST_POWER + 1):
        if q < 0:
            power5 = 5 ** -q
            z = power5.bit_length() if power5 & (power5 - 1) else power5.bit_length() - 1  # ceil(log2)
            if q >= -27:
                c = 2 ** (z + 127) // power5 + 1
            else:
                c = 2 ** (2 * z + 128) // power5 + 1
                while c >= 1 << 128:
                    c //= 2
        else:
            c = 5**q
            while c < 1 << 127:
                c *= 2
            while c >= 1 << 128:
                c //= 2
        high.append(c >> 64)
        low.append(c & ((1 << 64) - 1))
    return np.array(high, dtype=np.uint64), np.array(low, dtype=np.uint64)


#: The high and low 64 bits of the 128-bit truncated powers of five, index q - SMALLEST_POWER.
POW5_HI, POW5_LO = _powers_of_five()

_U32 = np.uint64(32)
_MASK32 = np.uint64(0xFFFFFFFF)
_MASK9 = np.uint64(0x1FF)
_ONE = np.uint64(1)
_TWO = np.uint64(2)
_THREE = np.uint64(3)
_B52 = np.uint64(52)
_B63 = np.uint64(63)
_HIDDEN = np.uint64(1 << 52)
_CARRY = np.uint64(1 << 53)
_FRACTION = np.uint64((1 << 52) - 1)
_INF_BITS = np.uint64(0x7FF0000000000000)
_SIGN_BIT = np.uint64(1 << 63)


@intrinsic
def _multiply(typingctx, a, b):
    """The 128-bit product of two uint64, as (high, low) uint64 halves.

    LLVM's ``mul i128`` of the two zero-extended operands: one 64x64 -> 128-bit
    ``mul`` on x86-64 (``mulx``/``mul``, ``umulh`` on AArch64), the exact
    product that the schoolbook sum of four 32-bit partial products gave
    (numba has no 128-bit integer type, LLVM has).
    """
    def codegen(context, builder, signature, args):
        wide = llvm_ir.IntType(128)
        product = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        low = builder.trunc(product, llvm_ir.IntType(64))
        high = builder.trunc(builder.lshr(product, llvm_ir.Constant(wide, 64)), llvm_ir.IntType(64))
        return context.make_tuple(builder, signature.return_type, (high, low))
    return types.UniTuple(types.uint64, 2)(types.uint64, types.uint64), codegen


@njit(cache=True)
def eisel_lemire(w, q):
    """The IEEE bits (uint64, sign clear) of the double nearest ``w * 10**q``, ties to even; ``w`` > 0 (int64).

    fast_float's ``compute_float<binary64>``: ``w`` shifted left until its top
    bit is set, times the 128-bit truncation of ``5**q``; the binary exponent
    is ``floor(q * log2(10))`` (``(217706 * q) >> 16``, exact over the table's
    range) plus the shifts.  Exact for every ``w`` below 2**64.
    """
    if q < SMALLEST_POWER:
        return np.uint64(0)
    if q > LARGEST_POWER:
        return _INF_BITS
    m = np.uint64(w)
    lz = leading_zeros(m)
    m = m << np.uint64(lz)
    index = q - SMALLEST_POWER
    high, low = _multiply(m, POW5_HI[index])
    if (high & _MASK9) == _MASK9:  # the low bits could carry into the 55 kept: the next 64 bits of 5**q
        second_high, _ = _multiply(m, POW5_LO[index])
        low = low + second_high
        if second_high > low:
            high = high + _ONE
    upper = high >> _B63
    shift = upper + np.uint64(9)
    mantissa = high >> shift
    power2 = ((217706 * q) >> 16) + 63 + np.int64(upper) - np.int64(lz) + 1023
    if power2 <= 0:  # subnormal (or zero)
        if -power2 + 1 >= 64:
            return np.uint64(0)
        mantissa = mantissa >> np.uint64(-power2 + 1)
        mantissa = mantissa + (mantissa & _ONE)
        mantissa = mantissa >> _ONE
        return mantissa  # below 2**52: a subnormal; exactly 2**52: the smallest normal (exponent field 1)
    # exactly halfway between two doubles (only possible for -4 <= q <= 23): round to even
    if low <= _ONE and -4 <= q <= 23 and (mantissa & _THREE) == _ONE and (mantissa << shift) == high:
        mantissa = mantissa & ~_ONE
    mantissa = mantissa + (mantissa & _ONE)
    mantissa = mantissa >> _ONE
    if mantissa >= _CARRY:  # rounding carried into a new bit
        mantissa = _HIDDEN
        power2 += 1
    if power2 >= 2047:
        return _INF_BITS
    return (np.uint64(power2) << _B52) | (mantissa & _FRACTION)


@njit(cache=True)
def _as_double(bits):
    """The float64 whose IEEE bits are ``bits`` (uint64)."""
    return np.uint64(bits).view(np.float64)


@njit(cache=True, inline="always")
def decimal_to_double(w, q, truncated, negative):
    """``(ok, value)``: the double nearest ``±w * 10**q``; ``w`` >= 0 (int64, at most 18 digits).

    ``truncated``: ``w`` holds the first 18 significant digits and some digit
    dropped after them was not 0 (the exact value lies strictly between
    ``w * 10**q`` and ``(w + 1) * 10**q``).  ``ok`` is False only for such a
    number whose two bounds round to different doubles: undecidable without
    all its digits (the caller's exact parser reads it).
    """
    if w == 0:
        return True, -0.0 if negative else 0.0
    if not truncated and w <= 9007199254740992 and -22 <= q <= 22:  # Clinger's fast path
        value = float(w)
        if q >= 0:
            value = value * POW10[q]
        else:
            value = value / POW10[-q]
        return True, -value if negative else value
    return _off_fast_path(w, q, truncated, negative)


@njit(cache=True)
def _off_fast_path(w, q, truncated, negative):
    """:func:`decimal_to_double` off Clinger's path: Eisel-Lemire (twice for a truncated ``w``)."""
    bits = eisel_lemire(w, q)
    if truncated and eisel_lemire(w + 1, q) != bits:
        return False, 0.0
    return True, _as_double(bits | _SIGN_BIT if negative else bits)


@njit(cache=True)
def _lower(c):
    return c | 32 if 65 <= c <= 90 else c


@njit(cache=True)
def _special(buf, i, b, negative):
    """``(status, value, end)`` of ``nan``/``inf``/``infinity`` at ``buf[i]`` (any case); status 4 if none."""
    if i + 3 <= b:
        c0 = _lower(buf[i])
        c1 = _lower(buf[i + 1])
        c2 = _lower(buf[i + 2])
        if c0 == 110 and c1 == 97 and c2 == 110:  # nan
            return 0, np.nan, i + 3
        if c0 == 105 and c1 == 110 and c2 == 102:  # inf
            value = -np.inf if negative else np.inf
            if i + 8 <= b and _lower(buf[i + 3]) == 105 and _lower(buf[i + 4]) == 110 \
                    and _lower(buf[i + 5]) == 105 and _lower(buf[i + 6]) == 116 and _lower(buf[i + 7]) == 121:
                return 0, value, i + 8  # infinity
            return 0, value, i + 3
    return 4, 0.0, i


_ASCII_ZEROS = np.uint64(0x3030303030303030)
_PLUS_46 = np.uint64(0x4646464646464646)
_HIGH_BITS = np.uint64(0x8080808080808080)
_BYTE_PAIRS = np.uint64(0x000000FF000000FF)
_MUL_1 = np.uint64(100 + (1000000 << 32))
_MUL_2 = np.uint64(1 + (10000 << 32))
_TEN = np.uint64(10)
_B8 = np.uint64(8)
_B16 = np.uint64(16)


@intrinsic
def load8(typingctx, buf, i):
    """The eight bytes ``buf[i:i + 8]`` (a uint8 array, ``0 <= i <= buf.size - 8``) as one little-endian uint64.

    One unaligned 64-bit load (numba's indexing would make eight byte loads,
    each with its negative-index check); the caller keeps ``i`` in bounds.
    """
    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        address = builder.gep(array.data, [args[1]])
        word = builder.bitcast(address, llvm_ir.IntType(64).as_pointer())
        return builder.load(word, align=1)
    return types.uint64(buf, i), codegen


@intrinsic
def byte_at(typingctx, buf, i):
    """``buf[i]`` of a uint8 array, ``0 <= i < buf.size``: one byte load, without numba's negative-index fix-up.

    numba's ``buf[i]`` for a signed ``i`` adds ``i + buf.size`` where ``i < 0``
    (a compare and a select at each byte, which LLVM cannot drop when ``i``
    comes from an argument); the byte loops of the text kernels read every
    byte this way and keep ``i`` in bounds themselves.
    """
    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.load(builder.gep(array.data, [args[1]]))
    return types.uint8(buf, i), codegen


@njit(cache=True, inline="always")
def eight_digits(word):
    """Whether all eight bytes of ``word`` are ASCII digits (fast_float's test, SWAR)."""
    return (((word + _PLUS_46) | (word - _ASCII_ZEROS)) & _HIGH_BITS) == np.uint64(0)


@njit(cache=True, inline="always")
def eight_digits_value(word):
    """The number 0..99999999 written by the eight ASCII digits of ``word`` (first digit in the low byte)."""
    word = word - _ASCII_ZEROS
    word = word * _TEN + (word >> _B8)
    word = (((word & _BYTE_PAIRS) * _MUL_1) + (((word >> _B16) & _BYTE_PAIRS) * _MUL_2)) >> _U32
    return np.int64(word & _MASK32)


@njit(cache=True, inline="always")
def digit_run(word):
    """``(k, value)``: the ASCII digits that ``word`` (eight bytes, the first in the low byte) starts with.

    ``k`` (0..8) is the count of leading digit bytes (fast_float's digit test
    per byte: a byte below the first non-digit never carries into it) and
    ``value`` the number they write.  No loop, no branch per digit: the digits
    are shifted to the top of the word and the bytes below filled with
    ``'0'``, then read eight at a time.
    """
    bad = ((word + _PLUS_46) | (word - _ASCII_ZEROS)) & _HIGH_BITS
    if bad == np.uint64(0):
        return 8, eight_digits_value(word)
    k = np.int64(trailing_zeros(bad)) >> 3
    if k == 0:
        return 0, np.int64(0)
    filled = (word << np.uint64(64 - 8 * k)) | (_ASCII_ZEROS >> np.uint64(8 * k))
    return k, eight_digits_value(filled)


@njit(cache=True, inline="always")
def leading_zeros_bytes(word):
    """How many of the eight bytes of ``word``, from its first, are ASCII ``0`` before any other byte: 0..8."""
    other = word ^ _ASCII_ZEROS
    return 8 if other == np.uint64(0) else np.int64(trailing_zeros(other)) >> 3


@njit(cache=True)
def long_significand(buf, i, b):
    """``(w, q, truncated)`` of the digits ``[digits][.digits]`` in ``buf[i:b]`` of more than 18 digits.

    ``w``: the first 18 significant digits (leading zeros skipped), ``q`` the
    decimal exponent of its last digit, ``truncated`` whether a digit after
    them is not 0.  The rare path of :func:`scan_number` (more than 18
    significant digits) and of the LAMMPS row kernel, which counts leading
    zeros as digits to keep its loop short.
    """
    w = np.int64(0)
    digits = 0
    q = 0
    truncated = False
    point = False
    while i < b:
        c = buf[i]
        i += 1
        if c == 46:
            point = True
            continue
        d = np.int64(c) - 48
        if digits < 18:
            w = w * 10 + d
            if w != 0:
                digits += 1
            if point:
                q -= 1
        else:
            if not point:
                q += 1
            truncated |= d != 0
    return w, q, truncated


@njit(cache=True, inline="always")
def scan_number(buf, i, b):
    """``(status, value, end)`` of the number that starts at ``buf[i]`` (uint8 array), read at most to ``b``.

    It ends at the first byte that cannot continue it (``end``; the caller
    checks that a delimiter follows).  Status 0: ``value`` is the correctly
    rounded double; 1: a number of more than 18 significant digits that this
    converter cannot decide (``value`` 0, see :func:`decimal_to_double`); 4: no
    number starts here (``end`` where the reading stopped).  Inlined into its
    callers' loops (numba ``inline="always"``), with one exit.
    """
    negative = False
    if i < b and (buf[i] == 45 or buf[i] == 43):  # - +
        negative = buf[i] == 45
        i += 1
    start = i
    w = np.int64(0)
    q = 0  # decimal exponent of w's last digit
    zeros = 0  # leading zeros, not significant: 0.0123... keeps 17 digits within the 18 accumulated
    while i < b and buf[i] == 48:
        zeros += 1
        i += 1
    n = 0  # significant digits: more than 18 takes the rare path
    while i < b:
        d = np.int64(buf[i]) - 48
        if d < 0 or d > 9:
            break
        if n < 18:
            w = w * 10 + d
        else:
            q += 1
        n += 1
        i += 1
    if i < b and buf[i] == 46:  # '.'
        i += 1
        if n == 0:  # 0.000123: the fraction's leading zeros only move the exponent
            while i < b and buf[i] == 48:
                zeros += 1
                q -= 1
                i += 1
        while n <= 10 and i + 8 <= b:  # eight digits at a time while w has room for them (SWAR)
            word = load8(buf, i)
            if not eight_digits(word):
                break
            w = w * 100000000 + eight_digits_value(word)
            q -= 8
            n += 8
            i += 8
        while i < b:
            d = np.int64(buf[i]) - 48
            if d < 0 or d > 9:
                break
            if n < 18:
                w = w * 10 + d
                q -= 1
            n += 1
            i += 1
    status = 0
    value = 0.0
    if n == 0 and zeros == 0:
        status = 4
        if i == start:  # no digit and no point: nan, inf or not a number
            status, value, i = _special(buf, i, b, negative)
    else:
        stop = i
        e10 = 0  # the written exponent
        if i < b and (buf[i] | 32) == 101:  # e E
            i += 1
            sign = 1
            if i < b and (buf[i] == 45 or buf[i] == 43):
                if buf[i] == 45:
                    sign = -1
                i += 1
            e = 0
            n_e = 0
            while i < b:
                d = np.int64(buf[i]) - 48
                if d < 0 or d > 9:
                    break
                if e < 100000:  # beyond any double's range either way; no overflow
                    e = e * 10 + d
                n_e += 1
                i += 1
            if n_e == 0:
                status = 4
            e10 = sign * e
        if status == 0:
            truncated = False
            if n > 18:  # digits beyond the 18 kept: count them exactly
                w, q, truncated = long_significand(buf, start, stop)
            ok, value = decimal_to_double(w, q + e10, truncated, negative)
            if not ok:
                status = 1
    return status, value, i
