"""Regression tests for the defects of the independent audit (issue 14), each failing on the code before it."""

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import granstat as gs
from granstat.fitting.core import _UniformSpline


def _model(name):
    if name not in gs.models.names():
        pytest.skip(f"{name} unavailable: {gs.models.broken().get(name)}")
    return gs.models.get(name)


# --------------------------------------------------------------------------- (1) spline end point
def test_uniform_spline_is_exact_at_every_knot_including_the_last():
    grid = np.linspace(0.0, 1.0, 11)
    spline = _UniformSpline(0.0, 0.1, CubicSpline(grid, grid**2).c)
    np.testing.assert_allclose(spline(grid), grid**2, rtol=0, atol=1e-14)  # t = 1 gave 0.81
    # between the knots it is scipy's spline; beyond the ends it clamps to the end values
    t = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(spline(t), CubicSpline(grid, grid**2)(t), atol=1e-14)
    assert spline(np.array([1.5]))[0] == pytest.approx(1.0) and spline(np.array([-0.5]))[0] == pytest.approx(0.0)
