"""Wall contacts are measured against the wall's friction coefficient where the dataset has it (issue 22)."""

import numpy as np
import pytest

import granstat as gs


def _pack(attrs):
    snap = {"normal_force": np.array([1.0, 1.0, 2.0]), "tangential_force": np.array([0.3, 0.2, 0.1]),
            "particle_i": np.array([1, 1, -1]), "particle_j": np.array([2, -3, 2])}
    particles = {"particle_id": np.array([1, 2]), "radius": np.full(2, 0.5), "x": np.array([0.5, 1.5]),
                 "y": np.array([0.5, 0.5]), "z": np.zeros(2)}
    return gs.from_snapshots([snap], particles=particles, source="test", attrs=attrs)


def test_mobilization_uses_wall_friction():
    ds = _pack({"friction": 0.5, "wall_friction": 0.2})
    mob = gs.network.mobilization(ds)
    np.testing.assert_allclose(mob.mobilization.values, [0.6, 1.0, 0.25])  # the grain mu would give 0.4, 0.1
    assert float(mob.sliding_fraction[0]) == pytest.approx(1 / 3)
    assert mob.attrs["wall_mu"] == 0.2
    s = gs.network.summary(ds)
    assert float(s.sliding_fraction[0]) == pytest.approx(1 / 3)
    assert float(s.mean_mobilization[0]) == pytest.approx((0.6 + 1.0 + 0.25) / 3)
    # an explicit wall_mu wins; without either the grains' mu is used
    np.testing.assert_allclose(gs.network.mobilization(ds, wall_mu=0.4).mobilization.values, [0.6, 0.5, 0.125])
    np.testing.assert_allclose(gs.network.mobilization(_pack({"friction": 0.5})).mobilization.values,
                               [0.6, 0.4, 0.1])
    # a frictionless wall: its contacts have no mobilization
    frictionless = gs.network.mobilization(_pack({"friction": 0.5, "wall_friction": 0.0})).mobilization.values
    assert frictionless[0] == pytest.approx(0.6) and np.isnan(frictionless[1:]).all()
    with pytest.raises(gs.InputError, match="wall_mu"):
        gs.network.mobilization(ds, wall_mu="a lot")
