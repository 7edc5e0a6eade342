"""The core's row parser of engine frames (granstat.sources.rows) converts every number exactly, as float() does."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from granstat import InputError
from granstat.sources import _row_kernels as K
from granstat.sources.rows import block_rows


def _parse(text: str, n_cols: int):
    buf = np.frombuffer(text.encode(), dtype=np.uint8)
    n_rows = int(K.count_rows(buf, 0, buf.size))
    return block_rows(buf, 0, buf.size, n_rows, n_cols, file="frame.txt", first_line=1, what="test")


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=3, max_size=3))
def test_every_double_written_by_repr_reads_back_bit_for_bit(values):
    """17 significant digits (repr) were within an ulp or two off Clinger's fast path; now exact."""
    text = " ".join(repr(v) for v in values) + "\n" + " ".join(f"{v:.16e}" for v in values) + "\n"
    out = _parse(text, 3)
    np.testing.assert_array_equal(out, [values, values])
    assert np.all(np.signbit(out) == np.signbit([values, values]))


def test_long_numbers_leading_zeros_and_undecidable_ones():
    text = ("0.0000000000000000000012345678901234567890 1e-5 7\n"  # 22 leading zeros: once read as 0
            "9007199254740993.0000001 -0.00 123456789012345678901234\n")  # halfway + a little: Python's float
    out = _parse(text, 3)
    expected = [[float(w) for w in line.split()] for line in text.splitlines()]
    np.testing.assert_array_equal(out, expected)
    assert out[1, 0] == 9007199254740994.0 and np.signbit(out[1, 1])
    with pytest.raises(InputError, match=r"frame.txt:2: .*'1\.5x' is not a number"):
        _parse("1 2 3\n9007199254740993.0000001 1.5x 3\n", 3)


def test_count_rows_counts_the_non_blank_lines_of_any_bytes():
    """The newline-based count (lines that do not start with a blank) and the byte-by-byte one agree."""
    def reference(data: bytes) -> int:
        return sum(1 for line in data.split(b"\n") if any(c > 32 for c in line))

    rng = np.random.default_rng(0)
    alphabet = np.frombuffer(b"1.e- \n\n\t\r#x", dtype=np.uint8)
    for _ in range(3000):
        data = rng.choice(alphabet, int(rng.integers(0, 60))).astype(np.uint8)
        a = int(rng.integers(0, data.size + 1))
        b = int(rng.integers(a, data.size + 1))
        assert K.count_rows(data, a, b) == reference(data[a:b].tobytes()), (data.tobytes(), a, b)
    rows = np.frombuffer(b"".join(b"1 2.5 -3e-4\n" for _ in range(1000)) + b"7 8 9", dtype=np.uint8)
    assert K.count_rows(rows, 0, rows.size) == 1001 and K.count_rows(rows, 3, rows.size - 1) == 1001


_ROW = st.lists(st.sampled_from(["1", "-0.5", "2.25e-3", "nan", "7x", "", "\t"]), min_size=0, max_size=4)
_LINES = st.lists(st.one_of(_ROW.map(" ".join), st.sampled_from(["", "  ", "# 1 2", "  # 3", "1 2 #"])), max_size=12)


@settings(max_examples=300, deadline=None)
@given(_LINES, st.integers(1, 5))
def test_threaded_frame_parse_agrees_with_the_serial_one_pass_parse(lines, n_chunks):
    """Where the rows end (frame_rows_end) and the rows parsed by threads are those of parse_frame_rows."""
    buf = np.frombuffer("\n".join(lines).encode(), dtype=np.uint8)
    serial = K.parse_frame_rows(buf, 0, buf.size, 2, 4)
    stop = K.frame_rows_end(buf, 0, buf.size)
    if stop < 0:  # a '#' inside a row: the serial parse refuses the frame
        assert serial[2] != K.OK
        return
    threaded = K.parse_block_parallel(buf, 0, stop, 2, n_chunks)
    if serial[2] == K.OK:
        assert serial[5] == stop and threaded[2] == K.OK
        assert threaded[1] == serial[1] and threaded[6] == serial[6]  # rows, newlines before the end
        np.testing.assert_array_equal(threaded[0], serial[0][: serial[1]])
    else:
        assert threaded[2] != K.OK


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(["1 2", "", "  ", " 3", "4\t5", "66666666 7"]), max_size=20), st.integers(0, 8))
def test_skip_lines_by_newlines_agrees_with_the_byte_loop(lines, n):
    buf = np.frombuffer("\n".join(lines).encode(), dtype=np.uint8)
    pos, done = 0, 0
    while done < n and pos < buf.size:  # the byte loop's definition
        blank = True
        while pos < buf.size and buf[pos] != 10:
            blank = blank and buf[pos] <= 32
            pos += 1
        pos += 1
        done += not blank
    assert K.skip_lines(buf, 0, buf.size, n) == (min(pos, buf.size), done)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 22), st.integers(1, 21), st.integers(0, 10**21), st.sampled_from(["", "e-7", "E+3", "e0"]))
def test_numbers_around_eighteen_digits_with_leading_zeros_read_as_float_does(zeros, point, digits, suffix):
    """The row loop puts every digit of a number of at most 18 digits (leading zeros included) in its mantissa,
    and counts the significant ones of a longer number: both exactly float(text)."""
    text = "0" * zeros + str(digits)
    word = (text[:point] + "." + text[point:] if point < len(text) else text) + suffix
    out = _parse(f"{word} -{word}\n", 2)
    assert out[0, 0] == float(word) and out[0, 1] == float("-" + word)


def test_threaded_kernels_only_from_threads_where_numba_allows_it(monkeypatch):
    """The main thread always (with two numba threads or more); another thread only under a threading layer that
    takes concurrent launches (tbb, omp), and not before any layer is chosen."""
    import threading

    import numba

    from granstat.sources import rows as rows_module

    seen = {}

    def probe(layer):
        def threading_layer():
            if layer is None:
                raise ValueError("Threading layer is not initialized.")
            return layer

        monkeypatch.setattr(numba, "threading_layer", threading_layer)
        thread = threading.Thread(target=lambda: seen.__setitem__(layer, rows_module.threads_allowed()))
        thread.start()
        thread.join()

    for layer in ("workqueue", "tbb", "omp", None):
        probe(layer)
    assert seen == {"workqueue": False, "tbb": True, "omp": True, None: False}
    monkeypatch.setattr(numba, "get_num_threads", lambda: 2)
    assert rows_module.threads_allowed()  # the main thread always may
    monkeypatch.setattr(numba, "get_num_threads", lambda: 1)
    assert not rows_module.threads_allowed()  # one numba thread: nothing to launch
