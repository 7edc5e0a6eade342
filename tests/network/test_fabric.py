"""The anisotropies add with the sign of their directions (Rothenburg-Bathurst), issue 22.

q/p from the fabric is the q/p of ``(N_c <l> <f_n>/V)(chi^n + chi^t)``: with
branch vectors of one length that is the stress itself, so the two must agree
to rounding whatever the directions of the anisotropies.
"""

import numpy as np
import pytest

import granstat as gs


def _pack(branch, force):
    """Each contact between its own two particles; branch (n, 3) from i to j, force (n, 3) on i."""
    n = branch.shape[0]
    unit = branch / np.linalg.norm(branch, axis=1)[:, None]
    fn = -np.einsum("ij,ij->i", force, unit)
    ft = np.linalg.norm(force + fn[:, None] * unit, axis=1)
    snap = {"normal_force": fn, "tangential_force": ft,
            "particle_i": np.arange(1, 2 * n, 2), "particle_j": np.arange(2, 2 * n + 1, 2)}
    for a, c in enumerate("xyz"):
        snap[f"force_{c}"] = force[:, a]
        snap[f"branch_{c}"] = branch[:, a]
    ids = np.arange(1, 2 * n + 1)
    return gs.from_snapshots([snap], particles={"particle_id": ids, "radius": np.full(ids.size, 0.5)},
                             source="test")


def _pair_q_over_p(ds):
    return float(gs.network.principal_stresses(gs.network.stress(ds, volume=1.0, walls=False)).q_over_p[0])


def test_contact_and_force_anisotropies_across_each_other_subtract():
    # 60 vertical contacts of force 1, 40 horizontal of force 2 (2D, x-y)
    branch = np.array([[0.0, 1.0, 0.0]] * 60 + [[1.0, 0.0, 0.0]] * 40)
    force = -branch * np.r_[np.ones(60), 2 * np.ones(40)][:, None]
    ds = _pack(branch, force)
    an = gs.network.anisotropy(ds)
    assert float(an.anisotropy_contact[0]) == pytest.approx(0.4)
    assert float(an.direction_contact[0]) == pytest.approx(90.0)
    assert float(an.anisotropy_normal_force[0]) == pytest.approx(0.4 + 2 / 7)
    assert float(an.direction_normal_force[0]) == pytest.approx(0.0)
    assert _pair_q_over_p(ds) == pytest.approx(1 / 7)
    assert float(an.q_over_p_fabric[0]) == pytest.approx(1 / 7)  # was 0.543, the unsigned sum
    summary = gs.network.summary(ds, volume=1.0)
    assert float(summary.q_over_p_fabric[0]) == pytest.approx(1 / 7)


@pytest.mark.parametrize("dim", [2, 3])
def test_stress_force_fabric_relation_with_directions_that_differ(dim):
    rng = np.random.default_rng(5)
    n = 400
    unit = rng.normal(size=(n, 3))
    if dim == 2:
        unit[:, 2] = 0.0
    unit /= np.linalg.norm(unit, axis=1)[:, None]
    # contacts crowd towards x, normal forces grow towards z (or y), friction along a tilted axis
    keep = rng.random(n) < 0.4 + 0.6 * unit[:, 0] ** 2
    unit = unit[keep]
    up = 2 if dim == 3 else 1
    fn = 1.0 + 1.5 * unit[:, up] ** 2 + 0.3 * rng.random(unit.shape[0])
    tilt = np.array([1.0, 1.0, 0.5 if dim == 3 else 0.0])
    tang = tilt - (unit @ tilt)[:, None] * unit
    g = fn[:, None] * unit + 0.2 * fn[:, None] * tang  # force on j
    ds = _pack(1.3 * unit, -g)  # one branch length: the relation is exact
    an = gs.network.anisotropy(ds)
    assert float(an.stress_force_fabric_error[0]) == pytest.approx(0.0, abs=1e-12)
    assert float(an.q_over_p_fabric[0]) == pytest.approx(_pair_q_over_p(ds), rel=1e-10)
    unsigned = float(an.anisotropy_contact[0] + an.anisotropy_normal_force[0] + an.anisotropy_tangential_force[0])
    assert (unsigned / 2 if dim == 2 else 0.4 * unsigned) > 1.2 * _pair_q_over_p(ds)  # the old sum overstates it
