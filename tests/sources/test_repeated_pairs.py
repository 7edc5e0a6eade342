"""granstat.sources.contacts.repeated_pair: a pair of particles listed twice in a snapshot, against a set of pairs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granstat.errors import InputError
from granstat.sources._pair_kernels import has_repeated_pair
from granstat.sources.contacts import refuse_repeated_pair, repeated_pair


def _by_hand(first, second):
    """(earlier, later) of the first repeat by row of its second listing, walls (negative ids) not compared."""
    seen = {}
    for k, (a, b) in enumerate(zip(first, second)):
        if a < 0 or b < 0:
            continue
        key = (min(a, b), max(a, b))
        if key in seen:
            return seen[key], k
        seen[key] = k
    return None


ids = st.one_of(st.integers(-7, 40), st.integers(0, 10**15))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(ids, ids), max_size=60))
def test_the_first_repeat_is_found_as_a_set_of_pairs_finds_it(rows):
    first = np.array([a for a, _ in rows], dtype=np.int64)
    second = np.array([b for _, b in rows], dtype=np.int64)
    assert repeated_pair(first, second) == _by_hand(first.tolist(), second.tolist())
    assert has_repeated_pair(first, second) == (_by_hand(first.tolist(), second.tolist()) is not None)


def test_either_order_and_walls():
    assert repeated_pair([1, 2, 3], [2, 3, 1]) is None
    assert repeated_pair([1, 2, 3, 2], [2, 3, 1, 1]) == (0, 3)  # (2, 1) is (1, 2)
    assert repeated_pair([1, 1, 3], [-1, -1, 4]) is None  # one sphere, one wall, two points
    assert repeated_pair([5, 7, 5], [10**16, 1, 10**16]) == (0, 2)  # ids far apart: sorted, not bucketed


def test_a_wall_body_with_thousands_of_contacts():
    # YADE's walls are bodies with ids: one body in every other row (its bucket is sorted, not compared pairwise)
    spheres = np.arange(1, 6001)
    first = np.concatenate([np.zeros(6000, dtype=np.int64), [0]])
    second = np.concatenate([spheres, [4321]])
    assert repeated_pair(first, second) == (4320, 6000)
    assert repeated_pair(first[:-1], second[:-1]) is None


def test_the_refusal_names_both_lines():
    lines = np.array([3, 4, 6, 9])
    with pytest.raises(InputError, match=r"f.txt:9: the contact of particles 2 and 1 is listed twice \(also at "
                                         r"line 3\)"):
        refuse_repeated_pair([1, 2, 3, 2], [2, 3, 4, 1], file="f.txt", lines=lines)
    with pytest.raises(InputError, match=r"rows 0 and 3"):
        refuse_repeated_pair([1, 2, 3, 2], [2, 3, 4, 1], file="f.txt")
    refuse_repeated_pair([1, 2], [2, 3], file="f.txt")
