import numpy as np
import pytest

import granstat as gs
from granstat.stats import bin_edges, force_distribution, geometric_bin_centres


def test_linear_hand_computed():
    pdf = force_distribution([0.0, 0.5, 1.0, 1.5, 2.0], bins=2, spacing="linear")
    np.testing.assert_array_equal(pdf["bin_left"], [0.0, 1.0])
    np.testing.assert_array_equal(pdf["count"], [2, 3])  # last bin includes its right edge
    np.testing.assert_allclose(pdf["density"], [2 / 5, 3 / 5])
    np.testing.assert_allclose(pdf["density_error"], np.sqrt([2, 3]) / 5)
    np.testing.assert_allclose(pdf["center"], [0.5, 1.5])
    assert pdf.attrs["zero_count"] == 1 and pdf.attrs["n_in_bins"] == 5


def test_log_bins_keep_every_positive_value_and_report_zeros():
    values = np.array([0.0, 0.0, 0.1, 1.0, 10.0])
    pdf = force_distribution(values, bins=2, spacing="log")
    np.testing.assert_allclose(pdf["bin_left"], [0.1, 1.0])
    np.testing.assert_allclose(pdf["bin_right"], [1.0, 10.0])
    np.testing.assert_array_equal(pdf["count"], [1, 2])
    np.testing.assert_allclose(pdf["center_geometric"], [np.sqrt(0.1), np.sqrt(10)])
    assert pdf.attrs["zero_count"] == 2
    assert pdf.attrs["zero_fraction"] == pytest.approx(0.4)
    total = float((pdf["density"] * pdf["width"]).sum()) + pdf.attrs["zero_fraction"]
    assert total == pytest.approx(1.0)


def test_log_single_value_and_all_equal():
    for values in ([3.0], [3.0] * 7):
        pdf = force_distribution(values, bins=10)
        assert pdf.sizes["bin"] == 1
        assert int(pdf["count"][0]) == len(values)
        assert float(pdf["bin_left"][0]) < 3.0 < float(pdf["bin_right"][0])
        assert float((pdf["density"] * pdf["width"]).sum()) == pytest.approx(1.0)


def test_log_bins_span_eight_decades(rng):
    values = 10.0 ** rng.uniform(-4, 4, 10_000)
    values[:2] = [1e-4, 1e4]
    pdf = force_distribution(values, bins=40)
    assert pdf.attrs["n_in_bins"] == values.size
    assert float(pdf["bin_left"][0]) == 1e-4 and float(pdf["bin_right"][-1]) == 1e4
    ratios = (pdf["bin_right"] / pdf["bin_left"]).values
    np.testing.assert_allclose(ratios, 10 ** (8 / 40))
    assert float((pdf["density"] * pdf["width"]).sum()) == pytest.approx(1.0)


def test_only_zeros_on_log_bins_is_an_error():
    with pytest.raises(gs.InputError, match="no positive values"):
        force_distribution([0.0, 0.0])
    pdf = force_distribution([0.0, 0.0], spacing="linear")
    assert int(pdf["count"].sum()) == 2


@pytest.mark.parametrize(
    "values, kwargs, message",
    [
        ([], {}, "no forces"),
        ([1.0, -1.0], {}, "negative"),
        ([1.0, np.nan], {}, "not finite"),
        ([1.0], {"spacing": "cubic"}, "spacing"),
        ([1.0], {"bins": 0}, "bins"),
        ([1.0], {"bins": [1.0, 0.5]}, "increasing"),
        ([1.0], {"bootstrap": 1}, "bootstrap"),
    ],
)
def test_bad_input(values, kwargs, message):
    with pytest.raises(gs.InputError, match=message):
        force_distribution(values, **kwargs)


def test_bootstrap_band_brackets_density(rng):
    values = rng.exponential(size=5000)
    pdf = force_distribution(values, bins=15, bootstrap=200, seed=3)
    inside = (pdf["density_low"] <= pdf["density"]) & (pdf["density"] <= pdf["density_high"])
    assert bool(inside.all())
    # the 68 % band is about the Poisson error where counts are large
    big = pdf["count"] > 200
    width = (pdf["density_high"] - pdf["density_low"])[big] / 2
    np.testing.assert_allclose(width, pdf["density_error"][big], rtol=0.35)
    again = force_distribution(values, bins=15, bootstrap=200, seed=3)
    np.testing.assert_array_equal(again["density_low"], pdf["density_low"])


def test_explicit_edges_count_values_outside():
    pdf = force_distribution([0.5, 1.5, 5.0], bins=np.array([1.0, 2.0, 3.0]))
    assert pdf.attrs["n_in_bins"] == 1 and pdf.attrs["n_total"] == 3


def test_bin_edges_exact_endpoints(rng):
    values = rng.random(1000) + 0.3
    edges = bin_edges(values, 13, "log")
    assert edges[0] == values.min() and edges[-1] == values.max()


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
