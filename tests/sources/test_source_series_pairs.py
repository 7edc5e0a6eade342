"""granstat.sources.series.pair_by_step: a series' files with their particle files, pair by pair of the same step."""

import pytest

from granstat.errors import InputError
from granstat.sources.series import pair_by_step


def test_files_pair_with_the_companion_of_their_step():
    files = ["c_0001.csv", "c_0002.csv"]
    assert pair_by_step(files, ["s_0001.csv", "s_0002.csv"], parameter="spheres") == [
        ("c_0001.csv", "s_0001.csv"), ("c_0002.csv", "s_0002.csv")]
    assert pair_by_step(files, ["s.csv"], parameter="spheres") == [("c_0001.csv", "s.csv"), ("c_0002.csv", "s.csv")]
    # names without numbers pair in their order
    assert pair_by_step(files, ["a.csv", "b.csv"], parameter="spheres") == [("c_0001.csv", "a.csv"),
                                                                            ("c_0002.csv", "b.csv")]


def test_another_step_or_count_is_refused_naming_the_file():
    with pytest.raises(InputError, match=r"s_0003.csv: parameter 'spheres': is step 3, paired with c_0002.csv of step "
                                         r"2: the files given as spheres= must be those of the same steps \(none of "
                                         r"step 2\)"):
        pair_by_step(["c_0001.csv", "c_0002.csv"], ["s_0001.csv", "s_0003.csv"], parameter="spheres")
    with pytest.raises(InputError, match=r"parameter 'particles': 3 particles files for 2 contact files"):
        pair_by_step(["c_1.csv", "c_2.csv"], ["p_1.csv", "p_2.csv", "p_3.csv"], parameter="particles")
