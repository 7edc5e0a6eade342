"""The correlation length comes from the measured C(r), not from an anchor at C(0) = 1 (issue 22)."""

import numpy as np
import pytest

import granstat as gs


def _lattice_pack(normal_force, n=40):
    """n x n disks of diameter 1 on a square lattice (x-y); contacts to the right and up, forces given."""
    ids = np.arange(1, n * n + 1)
    x = ((ids - 1) % n).astype(float)
    y = ((ids - 1) // n).astype(float)
    right = ids[(ids - 1) % n < n - 1]
    up = ids[ids <= n * (n - 1)]
    i = np.r_[right, up]
    j = np.r_[right + 1, up + n]
    branch = np.stack([x[j - 1] - x[i - 1], y[j - 1] - y[i - 1], np.zeros(i.size)], axis=1)
    fn = normal_force(i.size, 0.5 * (x[i - 1] + x[j - 1]), 0.5 * (y[i - 1] + y[j - 1]))
    snap = {"normal_force": fn, "particle_i": i, "particle_j": j}
    for a, c in enumerate("xyz"):
        snap[f"branch_{c}"] = branch[:, a]
        snap[f"force_{c}"] = -fn * branch[:, a]
    particles = {"particle_id": ids, "radius": np.full(ids.size, 0.5), "x": x, "y": y, "z": np.zeros(ids.size)}
    return gs.from_snapshots([snap], particles=particles, source="test")


def test_independent_forces_have_no_correlation_length():
    rng = np.random.default_rng(11)
    lengths = []
    for _ in range(5):
        ds = _lattice_pack(lambda n, cx, cy: rng.exponential(1.0, n))
        corr = gs.network.force_correlation(ds)
        lengths.append(float(corr.correlation_length[0]))
    # was 0.12-0.13 diameters: the trapezoid from (0, 1) to the first bin
    assert np.mean(lengths) < 0.02
    assert max(lengths) < 0.05


def test_planted_exponential_field_gives_its_length():
    rng = np.random.default_rng(3)
    xi_true = 2.0  # diameters (1 m)
    # a Gaussian field with covariance exp(-r/xi) in 2D, sampled at the contact points (Cholesky)
    def field(n, cx, cy):
        pts = np.stack([cx, cy], axis=1)
        r = np.sqrt(((pts[:, None, :] - pts[None, :, :]) ** 2).sum(-1))
        chol = np.linalg.cholesky(np.exp(-r / xi_true) + 1e-10 * np.eye(n))
        return 5.0 + chol @ rng.standard_normal(n)
    ds = _lattice_pack(field, n=24)
    corr = gs.network.force_correlation(ds, bin_width=0.5, max_distance=8.0)
    c = corr.correlation.values[0]
    assert c[1] == pytest.approx(np.exp(-0.75 / xi_true), abs=0.15)
    xi = float(corr.correlation_length[0])
    assert 0.6 * xi_true < xi < 1.3 * xi_true
    fit = float(gs.network.force_correlation(ds, bin_width=0.5, max_distance=8.0, method="exponential")
                .correlation_length[0])
    assert 0.6 * xi_true < fit < 1.5 * xi_true
    with pytest.raises(gs.InputError, match="method"):
        gs.network.force_correlation(ds, method="first")
