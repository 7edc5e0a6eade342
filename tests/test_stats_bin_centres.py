"""granstat.stats.geometric_bin_centres: the one home of the geometric bin centre."""

from __future__ import annotations

import numpy as np

import granstat as gs
from granstat.stats import geometric_bin_centres


def test_log_bins_have_the_geometric_mean_of_their_edges():
    edges = np.array([0.01, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(geometric_bin_centres(edges), [10**-1.5, 10**-0.5, 10**0.5], rtol=1e-15)


def test_a_bin_from_zero_takes_its_arithmetic_centre():
    edges = np.array([0.0, 1.0, 4.0, 9.0])
    np.testing.assert_allclose(geometric_bin_centres(edges), [0.5, 2.0, 6.0], rtol=1e-15)
    np.testing.assert_allclose(geometric_bin_centres([-1.0, 1.0, 4.0]), [0.0, 2.0], rtol=1e-15)


def test_force_distribution_uses_it_on_log_and_linear_bins():
    f = np.random.default_rng(3).exponential(size=500)
    for spacing in ("log", "linear"):
        dist = gs.stats.force_distribution(f, bins=12, spacing=spacing)
        edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
        np.testing.assert_array_equal(dist["center_geometric"].values, geometric_bin_centres(edges))
