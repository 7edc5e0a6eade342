"""granstat.sources.contacts.lengths: np.linalg.norm(v, axis=1) bit for bit, edges included."""

from __future__ import annotations

import numpy as np

from granstat.sources.contacts import lengths


def test_lengths_are_numpys_norm_bit_for_bit():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(20000, 3)) * 10.0 ** rng.integers(-160, 160, (20000, 3))
    edges = np.array([[0.0, -0.0, 0.0], [np.inf, 1.0, 0.0], [np.nan, 1.0, 2.0], [5e-324, 5e-324, 0.0],
                      [1e200, 1e200, 1.0], [-3.0, 4.0, 12.0], [np.inf, np.nan, 0.0]])
    v = np.vstack([v, edges])
    with np.errstate(over="ignore", invalid="ignore"):  # the squares of 1e200 overflow in both
        for layout in (v, np.asfortranarray(v), v[::3], v.astype(np.float32)):
            expected = np.linalg.norm(np.asarray(layout, dtype=np.float64), axis=1)
            assert lengths(layout).tobytes() == expected.tobytes()


def test_other_shapes_go_to_numpy():
    v = np.array([[3.0, 4.0], [1.0, 0.0]])
    assert lengths(v).tolist() == [5.0, 1.0]
