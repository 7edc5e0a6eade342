"""Image tests: granstat's figures against small baseline PNGs, as matplotlib-based projects do them.

A change to a figure is then a visible diff, not an accident.  Each test draws
a figure from small, seeded synthetic data with matplotlib's test font
settings (DejaVu Sans, shipped with matplotlib; fixed hinting), writes it
with :func:`granstat.plot.save_figure` and compares it with
``tests/baseline_images/<name>.png`` by :func:`matplotlib.testing.compare.compare_images`
(RMS tolerance ``TOL``, in 0-255 grey levels).  On a failure, the drawn image
and a ``-failed-diff`` image stay in pytest's temporary folder.

After an intended change to a figure, regenerate the baselines and look at them::

    GRANSTAT_REGENERATE_BASELINES=1 python -m pytest tests/plot/test_plot_images.py
    git diff --stat tests/baseline_images/
"""

import os
import pathlib
import shutil

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.testing import set_font_settings_for_testing, set_reproducibility_for_testing
from matplotlib.testing.compare import compare_images

import granstat as gs
from granstat.plot import save_figure
from granstat.plot.style import MODEL_STYLES
from helpers import TESTS

BASELINES = TESTS / "baseline_images"
REGENERATE = os.environ.get("GRANSTAT_REGENERATE_BASELINES") == "1"
TOL = 2.0
DPI = 60


@pytest.fixture(autouse=True)
def _test_fonts():
    with mpl.rc_context():
        set_font_settings_for_testing()
        set_reproducibility_for_testing()
        yield


def _check(fig, name, tmp_path):
    actual = tmp_path / f"{name}.png"
    save_figure(fig, actual, dpi=DPI)
    expected = BASELINES / f"{name}.png"
    if REGENERATE:
        BASELINES.mkdir(exist_ok=True)
        shutil.copyfile(actual, expected)
        pytest.skip(f"regenerated {expected}")
    assert expected.exists(), f"no baseline {expected}: run with GRANSTAT_REGENERATE_BASELINES=1"
    return compare_images(str(expected), str(actual), tol=TOL)


def _fit_figure():
    rng = np.random.default_rng(3)
    f = rng.exponential(size=400)
    report = gs.fit(f, models=["exponential", "q-k3"], bins=20)  # closed-form or fixed: no optimizer noise
    return report.plot(snapshot=0, style="paper", paper_curves=[("gaussian", {"D": 1.0, "z": 1.0})])


def test_fit_figure(tmp_path):
    assert _check(_fit_figure(), "fit_paper", tmp_path) is None


def test_distribution_with_empty_and_single_count_bins(tmp_path):
    rng = np.random.default_rng(4)
    f = np.concatenate([rng.gamma(3, 1 / 3, 300), [12.0]])
    fig = gs.plot.plot_distribution(f, bins=20, style="paper")
    assert _check(fig, "distribution_paper", tmp_path) is None


def test_force_network(tmp_path):
    from test_plot import _network_dataset

    fig = gs.plot.force_network(_network_dataset(), 0, style="paper")
    assert _check(fig, "network_paper", tmp_path) is None


def test_a_changed_figure_fails_the_comparison(tmp_path):
    """The tolerance is tight enough to see a model change colour."""
    if REGENERATE:
        pytest.skip("regenerating")
    saved = dict(MODEL_STYLES["exponential"])
    MODEL_STYLES["exponential"]["color"] = "#FF00FF"
    try:
        result = compare_images_of(_fit_figure(), tmp_path)
    finally:
        MODEL_STYLES["exponential"] = saved
    assert result is not None and "did not match" in result


def compare_images_of(fig, tmp_path):
    actual = tmp_path / "changed.png"
    save_figure(fig, actual, dpi=DPI)
    return compare_images(str(BASELINES / "fit_paper.png"), str(actual), tol=TOL)
