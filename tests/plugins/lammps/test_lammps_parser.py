"""The LAMMPS dump reader (granstat_lammps.dump and its numba kernel): items, formats, broken input."""

import gzip
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import granstat as gs
from granstat.errors import GranstatWarning
from granstat_lammps import _kernels
from granstat_lammps.dump import index_frames, iter_frames, read_frame_at

HEADER = "index c_prop[1] c_prop[2] c_pl[1] c_pl[2]"


def frame_text(timestep, rows, *, header=HEADER, label="ENTRIES", count=None, box="ff ff pp",
               bounds=("0 0.04", "0 0.07", "-0.001 0.001"), pre=""):
    lines = [pre + "ITEM: TIMESTEP", str(timestep), f"ITEM: NUMBER OF {label}",
             str(len(rows) if count is None else count), f"ITEM: BOX BOUNDS {box}", *bounds,
             f"ITEM: {label} {header} "]
    lines += [" ".join(map(str, r)) + " " for r in rows]  # LAMMPS writes a trailing blank
    return "\n".join(lines) + "\n"


def rows(n, seed=0):
    rng = np.random.default_rng(seed)
    return [[k + 1, int(rng.integers(1, 300)), int(rng.integers(1, 300)), f"{rng.uniform(0.001, 0.002):g}",
             f"{rng.uniform(0, 0.01):g}"] for k in range(n)]


def kparse(text: bytes, n_cols: int, parallel=False, chunks=None):
    """The kernels on a block of text: (values, status, cols, flags) per row."""
    buf = np.frombuffer(text, dtype=np.uint8)
    k, pos = _kernels.find_line_ends_count(buf, 0, buf.size, text.count(b"\n") + 1)
    assert k == text.count(b"\n") and (k == 0 or text[pos - 1:pos] == b"\n")
    end = pos - 1 if k else 0
    if pos < buf.size:  # a last line without a newline
        end = buf.size
        k += 1
    out = np.empty((k, n_cols))
    status, cols, exact = np.empty(k, np.int8), np.empty(k, np.int64), np.empty(k, np.int8)
    ends = np.empty(k, np.int64)
    if parallel:
        _kernels.parse_block_parallel(buf, 0, end, out, status, cols, exact, ends, chunks or 7)
    else:
        _kernels.parse_block_serial(buf, 0, end, out, status, cols, exact, ends, 1)
    lines = text.split(b"\n")
    np.testing.assert_array_equal(ends, np.cumsum([len(line) + 1 for line in lines[:k]]) - 1)  # newline or end
    return out, status, cols, exact


def write(tmp_path, text, name="dump.local", mode="w"):
    path = tmp_path / name
    if name.endswith(".gz"):
        with gzip.open(path, "wt") as handle:
            handle.write(text)
    else:
        path.write_text(text)
    return str(path)


def assert_input_error(path, *, line, timestep, match, **kw):
    with pytest.raises(gs.InputError, match=match) as info:
        list(iter_frames(path, **kw))
    error = info.value
    assert error.file == path
    assert error.line == line, str(error)
    assert error.timestep == timestep, str(error)
    return error


# ------------------------------------------------------------------ kernel vs NumPy
@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("fmt", ["%g", "%.10g", "%.16e", "%.3f", "%d"])
def test_kernel_matches_strtod(fmt, parallel):
    rng = np.random.default_rng(3)
    values = rng.standard_normal((50, 7)) * 10.0 ** rng.integers(-12, 12, size=(50, 7))
    if fmt == "%d":
        values = np.rint(values * 1e-6)
    text = "\n".join(" ".join(fmt % v for v in row) + "  \t" for row in values) + "\n"
    out, status, _, exact_rows = kparse(text.encode(), values.shape[1], parallel)
    assert out.shape == values.shape and not status.any()
    reference = np.fromstring(text, sep=" ").reshape(values.shape)
    assert exact_rows.all()  # 17 digits too (Eisel-Lemire): no re-parse
    np.testing.assert_array_equal(out, reference)


def test_kernel_flags_only_undecidable_long_numbers():
    """A 20-digit number whose 18 kept digits leave the double open is flagged; the reader re-parses it exactly."""
    text = b"1 0.100000000000000012490009027033011079765856266021728515625001 2\n" \
           b"1.00000000000000011102230246251565404236316680908203125001 2 3\n1 2 3\n"
    out, status, _, flags = kparse(text, 3)
    assert not status.any() and flags.tolist() == [0, 0, _kernels.DECIDED]
    np.testing.assert_array_equal(out[2], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("fmt", ["%g", "%.10g", "%.16e", "%.17g"])
def test_reader_values_equal_strtod(tmp_path, fmt):
    rng = np.random.default_rng(4)
    values = rng.standard_normal((30, 5)) * 10.0 ** rng.integers(-30, 30, size=(30, 5))
    path = write(tmp_path, frame_text(1, [[fmt % v for v in row] for row in values]))
    data = next(iter_frames(path)).data
    expected = np.array([[float(fmt % v) for v in row] for row in values])
    np.testing.assert_array_equal(data, expected)


def test_kernel_special_values_and_errors():
    text = b"nan -nan inf -Inf 1e5 +2.5E-3 .5 5. -0\n1 2 3 4 5 6 7 8 1e400\n1 2 3 4 5 6 7 8 -1e308\n"
    out, status, _, flags = kparse(text, 9)
    assert not status.any()
    nonfinite = _kernels.DECIDED | _kernels.NONFINITE  # the readers check finiteness only where this is set
    assert flags.tolist() == [nonfinite, nonfinite, _kernels.DECIDED] and out[1, 8] == np.inf
    assert np.isnan(out[0, :2]).all() and out[0, 2] == np.inf and out[0, 3] == -np.inf
    np.testing.assert_array_equal(out[0, 4:], [1e5, 2.5e-3, 0.5, 5.0, -0.0])
    for bad, status_expected, col in [(b"1 2 x\n", 4, 2), (b"1 2\n", 2, 2), (b"1 2 3 4\n", 3, 3),
                                      (b"1 2 1e\n", 4, 2), (b"1 - 3\n", 4, 1), (b"ITEM: TIMESTEP\n", 5, 0),
                                      (b"1 2 3e+", 4, 2), (b"1 2 3x", 4, 2), (b"\x001 2 3\n", 4, 0)]:
        _, status, cols, _ = kparse(bad, 3)
        assert (status[0], cols[0]) == (status_expected, col), bad


def test_parallel_block_parse_equals_serial_for_any_chunking():
    """Byte ranges cut anywhere (mid-number, at newlines, blank and bad rows) give the serial result."""
    rng = np.random.default_rng(11)
    lines = []
    for k in range(300):
        n = 4 if k % 37 else int(rng.integers(2, 6))  # some rows with too few / too many fields
        line = " ".join(f"{v:.{int(rng.integers(1, 9))}g}" for v in rng.standard_normal(n) * 10.0 ** rng.integers(-5, 5))
        if k % 53 == 0:
            line = ""  # a blank row
        if k % 71 == 0:
            line = "1 2 zz 4"
        lines.append(line + " " * int(rng.integers(0, 3)))
    for text in ("\n".join(lines) + "\n", "\n".join(lines)):
        data = text.encode()
        serial = kparse(data, 4)
        for chunks in (1, 2, 3, 7, 64, 299, 300, 1000):
            parallel = kparse(data, 4, parallel=True, chunks=chunks)
            ok = serial[1] == 0
            np.testing.assert_array_equal(parallel[0][ok], serial[0][ok])
            for a, b in zip(parallel[1:], serial[1:]):
                np.testing.assert_array_equal(a, b)
        assert set(np.unique(serial[1])) == {0, 2, 3, 4}


@pytest.mark.parametrize("parallel", [False, True])
def test_blank_rows_at_the_end_of_a_block_are_rows(parallel):
    for text, n in ((b"\n", 1), (b"1 2\n\n", 2), (b"1 2\n3 4\n \n", 3), (b"\n\n", 2)):
        out, status, cols, _ = kparse(text, 2, parallel=parallel, chunks=3)
        assert status.size == n and status[-1] == 2 and cols[-1] == 0, text
        assert (status[:-1][np.array([bool(line.strip()) for line in text.split(b"\n")[:n - 1]], bool)] == 0).all()


def test_a_blank_row_is_an_error_naming_its_line(tmp_path):
    path = write(tmp_path, frame_text(7, [[1, 2, 3, "1e-3", "2e-3"]]).replace("1 2 3 1e-3 2e-3 ", ""))
    assert_input_error(path, line=10, timestep=7, match="row has 0 fields")


def test_find_line_ends_count_matches_a_byte_loop():
    rng = np.random.default_rng(5)
    raw = rng.choice(np.frombuffer(b"0123456789 .\n", np.uint8), size=5000, p=[0.06] * 10 + [0.2, 0.1, 0.1])
    buf = np.ascontiguousarray(raw)
    newlines = np.flatnonzero(buf == 10)
    for _ in range(300):
        start = int(rng.integers(0, 4000))
        end = int(rng.integers(start, 5000))
        need = int(rng.integers(0, 400))
        found, pos = _kernels.find_line_ends_count(buf, start, end, need)
        inside = newlines[(newlines >= start) & (newlines < end)]
        assert found == min(need, inside.size)
        assert pos == (int(inside[found - 1]) + 1 if found else start)


def test_first_nonfinite_matches_numpy():
    """The first NaN/inf of the used columns in row-major order, as np.nonzero finds it (blocks of 4096 rows)."""
    rng = np.random.default_rng(12)
    for _ in range(200):
        data = np.asfortranarray(rng.normal(size=(int(rng.integers(1, 10000)), 6)))
        for _ in range(int(rng.integers(0, 4))):
            data[rng.integers(0, data.shape[0]), rng.integers(0, 6)] = (np.nan, np.inf, -np.inf)[rng.integers(0, 3)]
        columns = np.sort(rng.choice(6, size=int(rng.integers(1, 7)), replace=False)).astype(np.int64)
        bad = ~np.isfinite(data[:, columns])
        expected = tuple(int(v[0]) for v in np.nonzero(bad)) if bad.any() else (-1, -1)
        assert _kernels.first_nonfinite(data, columns) == expected


def test_id_and_contact_row_kernels_match_numpy():
    values = np.array([1.0, 17.0000001, 2e1, 3.5, 0.0, np.nan, 1e20, 12.0])
    out = np.empty(values.size, np.int64)
    assert _kernels.whole_ids(values[:3], out) == -1 and out[:3].tolist() == [1, 17, 20]
    for k in (3, 4, 5, 6):
        assert _kernels.whole_ids(values[k:], out) == 0
    assert _kernels.whole_ids(values[1::3], out) == 1 and out[0] == 17  # strided (a column of a frame)
    rng = np.random.default_rng(2)
    normal = rng.normal(size=200)
    normal[::9] = 0.0
    tangential = np.abs(rng.normal(size=200))
    tangential[::18] = 0.0
    for has_tangential in (True, False):
        t = tangential if has_tangential else np.zeros(200)
        zero = (normal == 0) & (t == 0)
        tensile = ~zero & (normal < 0)
        for mode in (0, 1, 2):
            keep, normal_out = np.empty(200, bool), np.empty(200)
            result = _kernels.classify_contacts(normal, tangential, has_tangential, mode, keep, normal_out)
            assert result == (-1, int(zero.sum()), int(tensile.sum()), int(np.argmax(tensile)))
            np.testing.assert_array_equal(keep, ~zero & ~(tensile if mode == 1 else False))
            np.testing.assert_array_equal(normal_out, np.where(tensile, 0.0, normal) if mode == 0 else normal)
    bad = normal.copy()
    bad[50] = np.inf
    keep, normal_out = np.empty(200, bool), np.empty(200)
    assert _kernels.classify_contacts(bad, tangential, True, 0, keep, normal_out)[0] == 50
    bad_t = tangential.copy()
    bad_t[20] = np.nan
    assert _kernels.classify_contacts(normal, bad_t, True, 0, keep, normal_out)[0] == 20


# ------------------------------------------------------------------ items and formats
def test_items_units_time_triclinic_label_and_trailing_blanks(tmp_path):
    text = ("ITEM: UNITS\nsi\nITEM: TIME\n0.25\n"
            + frame_text(100, rows(3), box="xy xz yz ff ff pp",
                         bounds=("0 4e-02 1e-3", "0 0.07 0", "-1e-03 1e-03 0"))
            + frame_text(200, [], label="CONTACTS")
            + frame_text(300, rows(2)).replace("\n", "\r\n"))
    path = write(tmp_path, text)
    frames = list(iter_frames(path))
    assert [f.timestep for f in frames] == [100, 200, 300]
    first = frames[0]
    assert first.units == "si" and first.time == 0.25
    assert first.boundary == ["ff", "ff", "pp"]
    np.testing.assert_array_equal(first.tilt, [1e-3, 0, 0])
    np.testing.assert_array_equal(first.box, [[0, 0.04], [0, 0.07], [-1e-3, 1e-3]])
    assert first.columns == HEADER.split() and first.data.shape == (3, 5)
    assert first.line == 1 and first.data_line == 14
    assert frames[1].label == "CONTACTS" and frames[1].data.shape == (0, 5)
    assert frames[2].data.shape == (2, 5)
    np.testing.assert_array_equal(frames[0].data[:, 0], [1, 2, 3])


def test_decimal_ids_and_counts_and_g_box(tmp_path):
    text = frame_text(1.2e3, [[1.0, 17.000000, 2.0e1, 1e-3, 2e-3]], count="1.0",
                      bounds=("0 4e-2", "0 7e-02", "-1e-3 1e-3"))
    frames = list(iter_frames(write(tmp_path, text)))
    assert frames[0].timestep == 1200
    np.testing.assert_array_equal(frames[0].data[0, :3], [1, 17, 20])


def test_offset_index_and_random_access(tmp_path):
    text = "".join(frame_text(t, rows(4 + t, seed=t)) for t in range(5))
    path = write(tmp_path, text)
    index = index_frames(path)
    assert [i.timestep for i in index] == list(range(5))
    assert [i.count for i in index] == [4, 5, 6, 7, 8]
    eager = list(iter_frames(path))
    for info, frame in zip(index, eager):
        again = read_frame_at(info)
        assert again.timestep == frame.timestep and again.line == frame.line
        np.testing.assert_array_equal(again.data, frame.data)


@pytest.mark.parametrize("parallel_rows", [20000, 1])
def test_frames_larger_than_the_read_buffer(tmp_path, monkeypatch, parallel_rows):
    import granstat_lammps.rows as rows_module
    import granstat_lammps.stream as stream

    monkeypatch.setattr(stream, "READ_CHUNK", 64)  # every frame spans many buffer refills
    monkeypatch.setattr(rows_module, "PARALLEL_ROWS", parallel_rows)  # 1: the threaded kernel
    monkeypatch.setattr(rows_module, "CHUNK_BYTES", 100)  # ... over many byte ranges of a frame
    text = "".join(frame_text(t, rows(40, seed=t)) for t in range(3))
    path = write(tmp_path, text, "dump.local.gz")
    frames = list(iter_frames(path))
    assert [f.data.shape for f in frames] == [(40, 5)] * 3
    reference = np.fromstring(" ".join(" ".join(map(str, r)) for r in rows(40, seed=2)), sep=" ")
    np.testing.assert_array_equal(frames[2].data.ravel(), reference)
    assert frames[2].line == 1 + 2 * (9 + 40)


def test_zstd_and_series(tmp_path):
    zstandard = pytest.importorskip("zstandard")
    for t in (1000, 200, 30):  # numeric order, not text order
        (tmp_path / f"dump.{t}.txt").write_text(frame_text(t, rows(3, seed=t)))
    frames = list(iter_frames(str(tmp_path / "dump.*.txt")))
    assert [f.timestep for f in frames] == [30, 200, 1000]
    path = tmp_path / "dump.local.zst"
    path.write_bytes(zstandard.ZstdCompressor().compress(frame_text(5, rows(6)).encode()))
    assert list(iter_frames(str(path)))[0].data.shape == (6, 5)


# ------------------------------------------------------------------ broken input
def test_wrong_number_of_fields(tmp_path):
    good = rows(4)
    bad = good[:2] + [good[2][:4]] + good[3:]
    path = write(tmp_path, frame_text(10, rows(2)) + frame_text(20, bad))
    error = assert_input_error(path, line=9 + 2 + 9 + 3, timestep=20, match="4 fields")
    assert "5" in str(error)
    too_many = good[:1] + [good[1] + [7]] + good[2:]
    path = write(tmp_path, frame_text(20, too_many), "b.local")
    assert_input_error(path, line=11, timestep=20, match="more than the 5 fields")


def test_non_numeric_value(tmp_path):
    bad = rows(3)
    bad[1][3] = "1.5e-3x"
    path = write(tmp_path, frame_text(7, bad))
    error = assert_input_error(path, line=11, timestep=7, match="not a number")
    assert error.column == 4 and "1.5e-3x" in str(error)
    path = write(tmp_path, frame_text("abc", rows(1)), "c.local")
    assert_input_error(path, line=2, timestep=None, match="TIMESTEP must be a whole number")


def test_number_of_entries_too_large_and_too_small(tmp_path):
    path = write(tmp_path, frame_text(10, rows(3), count=5) + frame_text(20, rows(2)))
    assert_input_error(path, line=13, timestep=10, match="says 5 rows but the frame has only 3")
    path = write(tmp_path, frame_text(10, rows(3), count=2) + frame_text(20, rows(2)), "b.local")
    assert_input_error(path, line=12, timestep=10, match="more rows than its NUMBER OF")
    # too large in the last frame: the file ends early -> truncated
    path = write(tmp_path, frame_text(10, rows(2)) + frame_text(20, rows(3), count=4), "c.local")
    assert_input_error(path, line=23, timestep=20, match="truncated file.*3 of the 4 rows")  # its last line


def test_missing_entries_header_and_number(tmp_path):
    text = frame_text(10, rows(2)).replace(f"ITEM: ENTRIES {HEADER} \n", "") + frame_text(20, rows(1))
    path = write(tmp_path, text)
    assert_input_error(path, line=9, timestep=10, match="unexpected line")
    text = frame_text(10, rows(2)).replace(f"ITEM: ENTRIES {HEADER} \n1", "ITEM: TIMESTEP\n1") 
    path = write(tmp_path, text, "b.local")
    assert_input_error(path, line=9, timestep=10, match="missing ITEM: ENTRIES header")
    text = frame_text(10, rows(2)).replace("ITEM: NUMBER OF ENTRIES\n2\n", "")
    path = write(tmp_path, text, "c.local")
    assert_input_error(path, line=7, timestep=10, match="without a preceding ITEM: NUMBER OF")
    text = frame_text(10, rows(2)).replace("ITEM: ENTRIES", "ITEM: ATOMZ")
    path = write(tmp_path, text, "d.local")
    assert_input_error(path, line=9, timestep=10, match="unknown item")


def test_empty_and_not_a_dump(tmp_path):
    for text in ("", "\n  \n"):
        path = write(tmp_path, text, f"e{len(text)}.local")
        with pytest.raises(gs.InputError, match="empty file") as info:
            list(iter_frames(path))
        assert info.value.file == path and info.value.line is not None
    path = write(tmp_path, "id x y\n1 2 3\n", "f.local")
    with pytest.raises(gs.InputError, match="not a LAMMPS dump file") as info:
        list(iter_frames(path))
    assert info.value.line == 1


def test_truncated_last_frame_needs_the_option(tmp_path):
    text = frame_text(10, rows(3)) + frame_text(20, rows(3))
    cut = text[: text.rindex("\n", 0, len(text) - 30)]  # inside the last frame's rows
    path = write(tmp_path, cut)
    error = assert_input_error(path, line=cut.count("\n") + 1, timestep=20, match="truncated file")
    assert "truncated='drop'" in str(error)
    with pytest.warns(GranstatWarning, match=r"timestep 20\) is truncated"):
        frames = list(iter_frames(path, truncated="drop"))
    assert [f.timestep for f in frames] == [10]
    # cut inside the header of the last frame
    path = write(tmp_path, text[: text.index("ITEM: BOX", 200)], "b.local")
    with pytest.raises(gs.InputError, match="truncated") as info:
        list(iter_frames(path))
    assert info.value.timestep == 20
    with pytest.warns(GranstatWarning):
        assert len(list(iter_frames(path, truncated="drop"))) == 1
    with pytest.raises(gs.InputError, match="truncated must be"):
        list(iter_frames(path, truncated="keep"))


def test_gzip_cut_short(tmp_path):
    text = "".join(frame_text(t, rows(200, seed=t)) for t in (1, 2, 3))
    full = tmp_path / "full.local.gz"
    with gzip.open(full, "wt") as handle:
        handle.write(text)
    data = full.read_bytes()
    path = tmp_path / "cut.local.gz"
    path.write_bytes(data[: int(len(data) * 0.8)])
    with pytest.raises(gs.InputError, match="truncated file.*compressed stream ends early") as info:
        list(iter_frames(str(path)))
    assert info.value.file == str(path) and info.value.timestep == 3 and info.value.line > 400
    with pytest.warns(GranstatWarning, match="truncated"):
        frames = list(iter_frames(str(path), truncated="drop"))
    assert [f.timestep for f in frames] == [1, 2]
    corrupt = tmp_path / "corrupt.local.gz"
    corrupt.write_bytes(data[:20] + bytes(200) + data[220:])
    with pytest.raises(gs.InputError) as info:
        list(iter_frames(str(corrupt)))
    assert info.value.file == str(corrupt)


def test_source_reports_file_line_timestep(tmp_path):
    bad = rows(3)
    bad[2][4] = "nope"
    path = write(tmp_path, frame_text(99, bad))
    with pytest.raises(gs.InputError) as info:
        gs.load(path, source="lammps", pair_local="dist force")
    text = str(info.value)
    assert path in text and ":12:" in text and "timestep 99" in text


# ------------------------------------------------------------------ fuzz
_PIECES = st.sampled_from([
    "ITEM: TIMESTEP\n", "ITEM: NUMBER OF ENTRIES\n", "ITEM: BOX BOUNDS ff ff pp\n", "ITEM: BOX BOUNDS xy xz yz pp pp pp\n",
    f"ITEM: ENTRIES {HEADER}\n", "ITEM: TIME\n", "ITEM: UNITS\n", "ITEM: ATOMS id x\n", "ITEM:\n", "ITEM: \n",
    "0 1\n", "1 2 3 4 5\n", "1 2 3 4 5 \n", "3\n", "-1\n", "1e400\n", "nan\n", "abc\n", "\n", " \t\n", "1 2 3\n",
    "0 0.04 0.1\n", "\x00\xff\n", "ITEM: NUMBER OF\n", "2.5\n", "1 2 3 4 5 6\n",
])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pieces=st.lists(_PIECES, max_size=30), cut=st.integers(0, 2000), seed_frame=st.booleans())
def test_fuzz_only_input_errors(tmp_path_factory, pieces, cut, seed_frame):
    text = (frame_text(5, rows(2)) if seed_frame else "") + "".join(pieces)
    text = text[: max(cut, 0)] if cut < len(text) else text
    path = tmp_path_factory.mktemp("fuzz") / "dump.local"
    path.write_bytes(text.encode("latin-1"))
    for truncated in ("raise", "drop"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GranstatWarning)
            try:
                for frame in iter_frames(str(path), truncated=truncated):
                    assert frame.data.shape == (frame.data.shape[0], len(frame.columns))
            except gs.InputError as error:
                assert error.file == str(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GranstatWarning)
            try:
                index_frames(str(path), truncated=truncated)
            except gs.InputError as error:
                assert error.file == str(path)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.lists(st.floats(allow_nan=False, width=64), min_size=1, max_size=40),
       fmt=st.sampled_from(["%r", "%g", "%.10g", "%.17g", "%.3e"]))
def test_fuzz_numbers_match_float(tmp_path_factory, values, fmt):
    """Every value the reader returns equals Python's float() of the token (fast path or strtod)."""
    tokens = [(repr(v) if fmt == "%r" else fmt % v) for v in values]
    text = " ".join(tokens) + "\n"
    out, status, _, exact = kparse(text.encode(), len(values))
    assert not status.any()
    expected = np.array([float(w) for w in tokens])
    assert exact.all()
    np.testing.assert_array_equal(out[0], expected)
    header = " ".join(f"c_v[{k + 1}]" for k in range(len(values)))
    path = tmp_path_factory.mktemp("num") / "dump.local"
    path.write_text(frame_text(1, [tokens], header=header))
    np.testing.assert_array_equal(next(iter_frames(str(path))).data[0], expected)


def test_open_dask_is_lazy_and_matches_eager(tmp_path):
    pytest.importorskip("dask")
    from granstat_lammps.lazy import open_dask

    text = "".join(frame_text(t, rows(5 + t, seed=t)) for t in range(4))
    path = write(tmp_path, text, "dump.local.gz")
    ds = open_dask(path, columns={"c_pl[1]": "dist", "c_pl[2]": "force"})
    assert ds.row_count.values.tolist() == [5, 6, 7, 8] and ds.timestep.values.tolist() == [0, 1, 2, 3]
    assert ds.normal_force.chunks == ((5, 6, 7, 8),)  # one chunk per frame, nothing read yet
    eager = np.concatenate([f.data for f in iter_frames(path)])
    np.testing.assert_array_equal(ds.normal_force.values, eager[:, 4])
    np.testing.assert_array_equal(ds.particle_j.values, eager[:, 2])
    assert ds.normal_force.attrs["units"] == "N" and ds.distance.attrs["units"] == "m"


def test_parallel_kernel_reports_the_first_bad_row(tmp_path, monkeypatch):
    import granstat_lammps.rows as rows_module

    monkeypatch.setattr(rows_module, "PARALLEL_ROWS", 1)
    monkeypatch.setattr(rows_module, "CHUNK_BYTES", 64)  # the bad rows fall in different byte ranges
    good = rows(50)
    bad = [list(r) for r in good]
    bad[30][2] = "x"
    bad[40] = bad[40][:3]
    path = write(tmp_path, frame_text(3, bad))
    error = assert_input_error(path, line=9 + 31, timestep=3, match="'x' is not a number")
    assert error.column == 3
    path = write(tmp_path, frame_text(3, good, count=60) + frame_text(4, good), "b.local")
    assert_input_error(path, line=9 + 51, timestep=3, match="says 60 rows but the frame has only 50")


@pytest.mark.parametrize("tail", ["", "no newline", "short", "item"])
def test_one_pass_read_equals_the_counted_read(tmp_path, tail):
    """A mapped plain file is parsed in one pass (rows until the count); a .gz stream counts line ends first.

    Both give the same frames, and the same error on a frame that is cut short or claims too many rows.
    """
    text = "".join(frame_text(t, rows(40 + t, seed=t)) for t in range(3))
    if tail == "no newline":
        text = text.rstrip("\n")
    elif tail == "short":
        text = text[: text.rindex("\n", 0, len(text) - 1) - 3]  # the last row cut short
    elif tail == "item":
        text += frame_text(9, rows(5), count=8) + frame_text(10, rows(2))
    plain, packed = write(tmp_path, text), write(tmp_path, text, "dump.local.gz")

    def read(path):
        try:
            return [(f.timestep, f.data.tobytes(), f.finite, f.data_line) for f in iter_frames(path)]
        except gs.InputError as error:
            return (type(error), str(error).replace(path, "PATH"), error.line)

    assert read(plain) == read(packed)
