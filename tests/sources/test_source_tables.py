"""granstat.sources.tables.read_table: every number read is float(token) exactly, every bad row is named."""

from __future__ import annotations

import re

import numpy as np
import pytest

import granstat as gs
from granstat.sources.tables import read_table

hypothesis = pytest.importorskip("hypothesis")


def _tokens(rng, n):
    values = np.concatenate([rng.normal(size=n) * 10.0 ** rng.integers(-30, 30, n), rng.integers(-10**6, 10**6, n),
                             rng.uniform(0, 1, n)])
    formats = ["{:g}", "{:.6e}", "{:.15g}", "{!r}", "{:.3f}", "{:+.2E}", "{:.0f}", "{:.17g}"]
    return [formats[k % len(formats)].format(float(v)) for k, v in enumerate(values)]


@pytest.mark.parametrize("delimiter, sep", [(",", ","), (None, " "), (",", ", "), ("\t", "\t")])
def test_every_value_is_float_of_its_token(tmp_path, delimiter, sep):
    rng = np.random.default_rng(7)
    tokens = _tokens(rng, 2000)
    tokens += ["0", "-0.0", "007", "1e5", ".5", "5.", "-.25e-3", "1E+22", "9007199254740993", "1e-22", "1e23", "0.000",
               "0.000000000000000000001234567890123456789", "-000.00012345678901234567", "00.00e-3", "-0",
               "0.012345678901234567", "0.0123456789012345678", "000000000000000000000000012.5", "0.e1"]
    tokens = tokens[: len(tokens) // 4 * 4]
    rows = [tokens[k:k + 4] for k in range(0, len(tokens), 4)]
    path = tmp_path / "t.txt"
    path.write_text("# a comment\n\n" + "\n".join(sep.join(r) for r in rows) + "\n")
    table = read_table(path, ["a", "b", "c", "d"], delimiter=delimiter, comment="#")
    got = np.column_stack([table[n] for n in "abcd"])
    expected = np.array([[float(t) for t in r] for r in rows])
    assert got.tobytes() == expected.tobytes()  # bit for bit, the signs of zeros too


def test_fast_path_alone_and_text_columns(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text("kind,x\nSS,1.5\nSA,-2\nSS,3e-3\n")
    table = read_table(path, ["kind", "x"], delimiter=",", skip_lines=1, text_columns=["kind"])
    assert list(table["kind"]) == ["SS", "SA", "SS"]
    np.testing.assert_array_equal(table["x"], [1.5, -2.0, 3e-3])
    path.write_text("kind,x\nSphere,1\nPolyhedra,2\n")  # a text field longer than 8 bytes: the other parser
    table = read_table(path, ["kind", "x"], delimiter=",", skip_lines=1, text_columns=["kind"])
    assert list(table["kind"]) == ["Sphere", "Polyhedra"]


@pytest.mark.parametrize("body, message", [
    ("1,2,3\n4,5\n", r":2: column 3: 2 columns, expected 3"),
    ("1,2,3\n4,5,6,7\n", r":2: column 4: 4 columns, expected 3"),
    ("1,2,3\n4,x,6\n", r":2: column 'b': 'x' is not a finite number"),
    ("1,2,3\n4,,6\n", r":2: column 'b': '' is not a finite number"),
    ("1,2,3\n4,inf,6\n", r":2: column 'b': 'inf' is not a finite number"),
    ("1,2,3\n4,5", r":2: column 3: 2 columns, expected 3 .*cut short"),
    ("1,2,3\n4,0.12345678901234567,6\n7,8\n", r":3: column 3: 2 columns"),
])
def test_bad_rows_are_named(tmp_path, body, message):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(gs.InputError, match=message):
        read_table(path, ["a", "b", "c"], delimiter=",")


def test_a_span_names_the_lines_of_the_whole_file(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("1,2\n3,4\n5,x\n")
    start = len("1,2\n3,4\n")
    with pytest.raises(gs.InputError, match=r"s.csv:3: column 'b'"):
        read_table(path, ["a", "b"], span=(start, path.stat().st_size, 3))
    table = read_table(path, ["a", "b"], span=(4, 8, 2))
    np.testing.assert_array_equal(table["a"], [3.0])


def test_categorical_text_columns_and_a_table_off_the_fast_path_after_its_first_lines(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text("kind,x\nSS,1.5\nSA,-2\nSS,3e-3\n")
    kinds = read_table(path, ["kind", "x"], delimiter=",", skip_lines=1, text_columns=["kind"],
                       categorical=True)["kind"]
    assert list(kinds.categories) == ["SA", "SS"] and list(np.asarray(kinds == "SS")) == [True, False, True]
    path.write_text("kind,x\n" + "Sphere,1\n" * 3)  # long words: pandas' parser, a Categorical too
    assert list(read_table(path, ["kind", "x"], delimiter=",", skip_lines=1, text_columns=["kind"],
                           categorical=True)["kind"].categories) == ["Sphere"]
    # 100 lines on the fast path, then 17-digit numbers: the kernel's probe passes, pandas reads the rest exactly
    values = [0.5 * k for k in range(100)] + [0.1 + 1e-17 * k for k in range(100)]
    path.write_text("".join(f"{v!r} {k}\n" for k, v in enumerate(values)))
    table = read_table(path, ["v", "k"], delimiter=None)
    assert table["v"].tobytes() == np.array(values).tobytes()


def test_every_column_is_the_callers_own_on_both_parsers(tmp_path):
    # pandas' copy-on-write hands out read-only views: the DEM-Engine reader, which writes its forces into
    # the columns it read, failed in numba's typing on a table that went to pandas (found by mutating files)
    path = tmp_path / "t.csv"
    names = ["kind", "x", "y", "z"]
    path.write_text("kind,x,y,z\nSS,1.5,0,1\nSA,-2,3,4\n")
    fast = read_table(path, names, delimiter=",", skip_lines=1, text_columns=["kind"])
    path.write_text("kind,x,y,z\nSphereSphere,1.5,0,1\nSA,-2,3,4\n")  # a word longer than 8 bytes: pandas
    slow = read_table(path, names, delimiter=",", skip_lines=1, text_columns=["kind"])
    for table in (fast, slow):
        assert table["x"].tolist() == [1.5, -2.0] and all(column.flags.writeable for column in table.values())


def test_line_numbers_count_the_blank_and_comment_lines(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("a b\n1 2\n3 4\n")
    assert read_table(path, ["a", "b"], delimiter=None, skip_lines=1, line_numbers=True)["line"].tolist() == [2, 3]
    path.write_text("a b\n1 2\n\n# note\n  \n3 4\n5 6")
    table = read_table(path, ["a", "b"], delimiter=None, comment="#", skip_lines=1, line_numbers=True)
    assert table["line"].tolist() == [2, 6, 7] and table["a"].tolist() == [1, 3, 5]


@pytest.mark.parametrize("delimiter", [",", None])
def test_skipped_columns_are_not_returned_but_must_be_there(tmp_path, delimiter):
    sep = "," if delimiter else " "
    path = tmp_path / "t.txt"
    path.write_text("\n".join(sep.join(row) for row in [["1.5", "x", "2"], ["-3", "4e-3", "0.1"]]) + "\n")
    table = read_table(path, ["a", "b", "c"], delimiter=delimiter, skip_columns=["b"])
    assert list(table) == ["a", "c"]
    assert table["a"].tolist() == [1.5, -3.0] and table["c"].tolist() == [2.0, 0.1]
    path.write_text(sep.join(["1.5", "x", "2"]) + "\n" + sep.join(["1", "2"]) + "\n")
    with pytest.raises(gs.InputError) as error:
        read_table(path, ["a", "b", "c"], delimiter=delimiter, skip_columns=["b"])
    assert error.value.line == 2


@pytest.mark.parametrize("last_newline", [True, False])
def test_skipped_and_text_fields_of_every_length_end_at_their_delimiter(tmp_path, last_newline):
    """The delimiter search (eight bytes a step) on fields of 0-20 bytes, blanks around them, at the file's end."""
    rng = np.random.default_rng(5)
    rows, expected = [], []
    for k in range(400):
        skipped = "".join(rng.choice(list("abc-e.9 "), int(rng.integers(1, 20)))).strip() or "z"
        word = "".join(rng.choice(list("SMA"), int(rng.integers(1, 9))))
        value = float(rng.normal()) * 10.0 ** int(rng.integers(-5, 5))
        pad = " " * int(rng.integers(0, 3))
        rows.append(f"{pad}{skipped}{pad},{word}{pad},{pad}{value!r}")
        expected.append((word, value))
    path = tmp_path / "t.csv"
    path.write_text("\n".join(rows) + ("\n" if last_newline else ""))
    table = read_table(path, ["s", "w", "v"], delimiter=",", text_columns=["w"], skip_columns=["s"])
    assert list(table) == ["w", "v"]
    assert table["w"].tolist() == [w for w, _ in expected]
    assert table["v"].tobytes() == np.array([v for _, v in expected]).tobytes()
    path.write_text("\n".join(rows[:-1] + [rows[-1].split(",")[0] + "," + rows[-1].split(",")[1]]))
    with pytest.raises(gs.InputError) as error:  # the last row cut short inside its text field
        read_table(path, ["s", "w", "v"], delimiter=",", text_columns=["w"], skip_columns=["s"])
    assert error.value.line == len(rows)


def test_blank_and_comment_lines_inside_a_threaded_read(tmp_path, monkeypatch):
    from granstat.sources import tables
    monkeypatch.setattr(tables, "PARALLEL_BYTES", 1)
    monkeypatch.setattr(tables, "RANGE_BYTES", 64)
    rows = [f"{k},{k * 0.1!r}" for k in range(400)]
    rows[37] = "# a comment"
    rows[200] = ""
    path = tmp_path / "t.csv"
    path.write_text("\n".join(rows))  # the last line without its line end
    table = read_table(path, ["k", "x"], delimiter=",", comment="#")
    kept = [k for k in range(400) if k not in (37, 200)]
    assert table["k"].tolist() == kept and table["x"].tolist() == [k * 0.1 for k in kept]
    rows[300] = "300,"
    path.write_text("\n".join(rows) + "\n")
    with pytest.raises(gs.InputError) as error:
        read_table(path, ["k", "x"], delimiter=",", comment="#")
    assert error.value.line == 301


@hypothesis.settings(max_examples=60, deadline=None)
@hypothesis.given(hypothesis.strategies.lists(hypothesis.strategies.floats(allow_nan=False, allow_infinity=False),
                                              min_size=3, max_size=3))
def test_the_kernel_reads_every_double_as_float_does(tmp_path_factory, values):
    """Leading zeros (``%.25f``), 17 digits (``repr``) and exponents: each read back as ``float(token)``."""
    tokens = [f"{values[0]!r}", f"{values[1]:.25f}", f"{values[2]:.17e}"]
    path = tmp_path_factory.mktemp("floats") / "t.txt"
    path.write_text(" ".join(tokens) + "\n" + " ".join(tokens[::-1]) + "\n")
    table = read_table(path, ["a", "b", "c"], delimiter=None)
    got = np.array([table[n] for n in "abc"]).T
    assert got.tobytes() == np.array([[float(t) for t in tokens], [float(t) for t in tokens[::-1]]]).tobytes()


def test_tables_read_by_two_threads_at_once_under_the_workqueue_layer(tmp_path):
    """numba's workqueue layer aborts the process when two threads launch threaded kernels at once: a table read
    by a thread other than the main one then takes the serial kernels (the YADE reader reads its bodies file so,
    beside the interactions; dask's workers read lazy chunks so)."""
    import subprocess
    import sys
    import textwrap

    rng = np.random.default_rng(3)
    path = tmp_path / "t.txt"
    path.write_text("".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rng.normal(size=(3000, 5))))
    script = textwrap.dedent(f"""
        import threading
        import numba
        import granstat.sources.tables as tables
        tables.PARALLEL_BYTES, tables.RANGE_BYTES = 1, 4096  # threads for this small table
        reference = tables.read_table({str(path)!r}, list("abcde"), delimiter=None)
        same = []
        def read():
            for _ in range(10):
                table = tables.read_table({str(path)!r}, list("abcde"), delimiter=None)
                same.append(all((table[name] == reference[name]).all() for name in "abcde"))
        workers = [threading.Thread(target=read) for _ in range(2)]
        for worker in workers:
            worker.start()
        read()
        for worker in workers:
            worker.join()
        print(numba.threading_layer(), len(same), all(same))
    """)
    import os

    environment = dict(os.environ, NUMBA_THREADING_LAYER="workqueue", NUMBA_NUM_THREADS="2")
    run = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=environment, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.split() == ["workqueue", "30", "True"]


@pytest.mark.parametrize("name, text, options, message", [
    ("DEMdemo_contact_0001.csv", "contact_type,A,B,geoA,geoB,f_x,f_y,f_z,X,Y,Z\nSS,0,1,0,1,1,0,0,0,0,0\n\n"
     "XX,0,1,0,1,1,0,0,0,0,0\n", {"source": "deme"}, r":4: column 'contact_type': unknown contact_type 'XX'"),
    ("contact000001.csv", "bi, bj, n_mag, fx, fy, fz\n0, 1, 1, 0, 0, 0\n\n2, 2, 1, 0, 0, 0\n",
     {"source": "chrono", "units": "si"}, r":4: column 'bj': sphere 2 in contact with itself"),
    ("b-interactions.txt", "# id1 id2 fn_x fn_y fn_z\n0 1 1 2 3\n\n0 1.5 1 2 3\n", {"source": "yade"},
     r":4: column 'id2': 1.5 is not a body id"),
])
def test_a_readers_error_names_the_line_below_a_blank_one(tmp_path, name, text, options, message):
    # the readers had counted the rows' lines as if the file had no blank line, naming the line above (line 3)
    (tmp_path / "b-bodies.txt").write_text("# id shape x y z radius mass vx vy vz Fx Fy Fz\n"
                                           "0 Sphere 0 0 0 1 1 0 0 0 0 0 0\n1 Sphere 0 0 2 1 1 0 0 0 0 0 0\n")
    (tmp_path / name).write_text(text)
    with pytest.raises(gs.InputError, match=re.escape(name) + message):
        gs.load(tmp_path / name, **options)


def test_row_lines_are_found_only_when_asked(tmp_path):
    from granstat.sources.tables import RowLines
    path = tmp_path / "t.txt"
    path.write_text("a\n1\n\n2\n")
    lines = RowLines(path, 2, skip_lines=1)
    path.unlink()  # nothing is read until a line is asked for
    with pytest.raises(gs.InputError, match="t.txt"):
        lines[0]
    path.write_text("a\n1\n\n2\n")
    assert RowLines(path, 2, skip_lines=1)[1] == 4 and len(lines) == 2 and np.asarray(lines).tolist() == [2, 4]
