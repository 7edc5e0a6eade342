"""numba kernel of the YADE reader: the numbers of a legacy ASCII VTK file, counted in one pass over its bytes."""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import trailing_zeros

from granstat.sources._number_kernels import load8

__all__ = ["count_data_numbers"]

_LOW7 = np.uint64(0x7F7F7F7F7F7F7F7F)
_HIGH = np.uint64(0x8080808080808080)
_ONES = np.uint64(0x0101010101010101)
_SPACES = np.uint64(0x2020202020202020)
_TABS = np.uint64(0x0909090909090909)
_CRS = np.uint64(0x0D0D0D0D0D0D0D0D)
_LFS = np.uint64(0x0A0A0A0A0A0A0A0A)
_MINUS = np.uint64(0x2D2D2D2D2D2D2D2D)
_PLUS = np.uint64(0x2B2B2B2B2B2B2B2B)
_DOTS = np.uint64(0x2E2E2E2E2E2E2E2E)
_BELOW_0 = np.uint64(0x5050505050505050)  # 0x80 - 0x30: a byte >= '0' (below 0x80) gets its high bit
_ABOVE_9 = np.uint64(0x4646464646464646)  # 0x80 - 0x3A: a byte > '9' (below 0x80) gets its high bit
_B7 = np.uint64(7)
_B8 = np.uint64(8)
_B56 = np.uint64(56)


@njit(cache=True, inline="always")
def _zero_bytes(v):
    """The high bit of each zero byte of ``v``, exactly (no borrow from one byte into the next)."""
    return ~((((v & _LOW7) + _LOW7) | v) | _LOW7)


@njit(cache=True, inline="always")
def _count(high_bits):
    """How many bytes have their high bit set in ``high_bits`` (only high bits set)."""
    return np.int64(((high_bits >> _B7) * _ONES) >> _B56)


@njit(cache=True, inline="always")
def _blank(c):
    return c == 32 or c == 9 or c == 13 or c == 10


@njit(cache=True, inline="always")
def _number_start(c):
    return c == 45 or c == 43 or c == 46 or 48 <= c <= 57


@njit(cache=True)
def _line_fields(buf, k):
    """The fields of the line starting at ``buf[k]`` (to its newline or the end), and where that line ends."""
    fields = 0
    previous_blank = True
    while k < buf.size and buf[k] != 10:
        blank = _blank(buf[k])
        if not blank and previous_blank:
            fields += 1
        previous_blank = blank
        k += 1
    return fields, k


@njit(cache=True)
def count_data_numbers(buf, header_lines):
    """``(fields, last_line)``: the fields on the data lines of ``buf`` and the 1-based number of its last line
    that is not blank.

    A data line comes after the first ``header_lines`` lines and starts (its
    first byte) like a number: ``-``, ``+``, ``.`` or a digit.  A field
    starts at a byte that is not blank (space, tab, CR, LF) after one that is.

    Eight bytes a step (SWAR): every field start of the file after its
    header is counted, and the lines that start otherwise (keyword lines
    such as ``SCALARS id1 double 1``, blank lines: a handful in a VTK file)
    are found in the same step and their fields taken off, line by line.
    """
    size = buf.size
    # the last line that is not blank: the newlines before its last byte that is not blank
    last_byte = size - 1
    while last_byte >= 0 and _blank(buf[last_byte]):
        last_byte -= 1
    newlines_after = 0
    for k in range(last_byte + 1, size):
        if buf[k] == 10:
            newlines_after += 1
    # the header
    start = 0
    line = 1
    while line <= header_lines and start < size:
        if buf[start] == 10:
            line += 1
        start += 1
    newlines = line - 1  # the newlines counted so far
    fields = 0
    if line > header_lines:  # start: the first byte of the first data line (or of a line that is not one)
        previous_blank = np.uint64(0x80)  # the byte before start (a newline, or none) is blank
        line_start = np.uint64(0x80)  # start begins a line
        k = start
        while k + 8 <= size:
            word = load8(buf, k)
            newline = _zero_bytes(word ^ _LFS)
            blank = newline | _zero_bytes(word ^ _SPACES) | _zero_bytes(word ^ _TABS) | _zero_bytes(word ^ _CRS)
            fields += _count(~blank & _HIGH & ((blank << _B8) | previous_blank))
            newlines += _count(newline)
            starts = ((newline << _B8) | line_start) & _HIGH  # the lines that start in this word
            if starts != np.uint64(0):
                low = word & _LOW7
                digit = ((low + _BELOW_0) & ~(low + _ABOVE_9)) & ~word & _HIGH
                numeric = digit | _zero_bytes(word ^ _MINUS) | _zero_bytes(word ^ _PLUS) | _zero_bytes(word ^ _DOTS)
                other = starts & ~numeric  # lines that start otherwise: not data lines
                while other != np.uint64(0):
                    at = k + (np.int64(trailing_zeros(other)) >> 3)
                    taken, _ = _line_fields(buf, at)
                    fields -= taken
                    other &= other - np.uint64(1)
            previous_blank = blank >> _B56
            line_start = newline >> _B56
            k += 8
        # the last bytes, one at a time
        before_blank = previous_blank != np.uint64(0)
        data = True
        if line_start != np.uint64(0) and k < size:
            data = _number_start(buf[k])
        while k < size:
            c = buf[k]
            if c == 10:
                newlines += 1
                before_blank = True
                if k + 1 < size:
                    data = _number_start(buf[k + 1])
            else:
                is_blank = _blank(c)
                if not is_blank and before_blank and data:
                    fields += 1
                before_blank = is_blank
            k += 1
    last = 0 if last_byte < 0 else newlines - newlines_after + 1  # newlines: every one of the file by now
    return fields, last
