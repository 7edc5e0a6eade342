"""granstat.sources.integer_ids: id columns to int64, a value int64 cannot hold refused at its line."""

import re

import numpy as np
import pytest

import granstat as gs
from granstat.sources import integer_ids


def test_whole_numbers_become_int64_ids():
    ids = integer_ids(np.array([0.0, 7.0, -3.0, 2.0**62]), "id", file="f.txt")
    assert ids.dtype == np.int64 and ids.tolist() == [0, 7, -3, 2**62]
    assert integer_ids(np.array([5, 6], dtype=np.int32), "id", file=None).dtype == np.int64


@pytest.mark.parametrize("value, shown", [(1.5, "1.5"), (np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf"),
                                          (1e19, "1e+19"), (2.0**63, "9.223372036854776e+18"), (-1e19, "-1e+19")])
def test_a_value_int64_cannot_hold_is_refused_at_its_line(value, shown):
    # numpy's cast of each of these gives -9223372036854775808 (or truncates the fraction)
    with pytest.raises(gs.InputError, match=rf"f.txt:12: column 'id2': {re.escape(shown)} is not a body id"):
        integer_ids(np.array([1.0, value]), "id2", file="f.txt", lines=[11, 12], what="a body id")


def test_a_minimum():
    with pytest.raises(gs.InputError, match=r"f.csv:3: column 'bi': -1.0 is not an id \(a whole number below 2\*\*63 in magnitude, from 0\)"):
        integer_ids(np.array([0.0, -1.0]), "bi", file="f.csv", lines=[2, 3], minimum=0)
    with pytest.raises(gs.InputError, match=r"column 'bi': -2 is not an id"):
        integer_ids(np.array([-2]), "bi", file=None, minimum=0)


def test_a_yade_body_id_beyond_int64_is_named_as_written(tmp_path):
    (tmp_path / "b-interactions.txt").write_text("# id1 id2 fn_x fn_y fn_z\n0 1e19 1 2 3\n")
    (tmp_path / "b-bodies.txt").write_text("# id shape x y z radius mass vx vy vz Fx Fy Fz\n"
                                           "0 Sphere 0 0 0 1 1 0 0 0 0 0 0\n")
    # it had been named as the body -9223372036854775808, the cast's value
    with pytest.raises(gs.InputError, match=r"b-interactions.txt:2: column 'id2': 1e\+19 is not a body id"):
        gs.load(tmp_path / "b-interactions.txt", source="yade")
