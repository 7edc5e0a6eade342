"""The Janssen fit: no start value divides by the top stress, lambda only where the data determine it,
and what the data cannot fix is NaN with a reason, never an error of 0 (issues 22, 27, 28)."""

import os
import warnings

import numpy as np
import pytest

import granstat as gs
from helpers import TESTS

LAMMPS = os.path.join(TESTS, "data", "lammps")
GAMMA, RH = 5.0e4, 0.02


def _profile(rng, top_stress, lam=0.08, depth=np.linspace(0.005, 0.3, 30), noise=0.03):
    clean = gs.network.janssen_stress(depth, 0.6, lam, top_stress, GAMMA)
    err = noise * np.maximum(clean, 0.05 * clean.max())
    return depth, clean + err * rng.standard_normal(depth.size), err


@pytest.mark.parametrize("top_stress", [0.0, 1e-9, 2.0e4])
def test_any_top_stress_recovers_K_without_warnings(top_stress):
    rng = np.random.default_rng(7)
    h, s, e = _profile(rng, top_stress)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy and scipy stay silent
        r = gs.network.janssen_fit(h, s, e, unit_weight=GAMMA, hydraulic_radius=RH, top_stress=top_stress)
    assert r["success"] and r["saturation_length_determined"]
    assert abs(r["K"] - 0.6) < 3 * r["K_stderr"]  # was K = 14444 at 1e-9, a NumPy error at 0
    assert abs(r["saturation_length"] - 0.08) < 3 * r["saturation_length_stderr"]
    lo, hi = r["K_interval"]
    assert lo < r["K"] < hi and (hi - lo) == pytest.approx(2 * r["K_stderr"], rel=0.3)
    lo, hi = r["saturation_length_interval"]
    assert lo < r["saturation_length"] < hi
    assert -1 < r["K_saturation_length_correlation"] < -0.5  # K and lambda trade off
    assert r["wall_stress_ratio"] == pytest.approx(RH / (r["K"] * r["saturation_length"]))
    assert "k_mu" not in r and "mu" not in r


def test_a_pack_far_shorter_than_lambda_reports_K_and_no_lambda():
    rng = np.random.default_rng(8)
    h, s, e = _profile(rng, 2.0e4, lam=5.0, depth=np.linspace(0.002, 0.04, 12), noise=0.02)
    r = gs.network.janssen_fit(h, s, e, unit_weight=GAMMA, hydraulic_radius=RH, top_stress=2.0e4)
    assert r["success"] and not r["saturation_length_determined"]
    assert np.isnan(r["saturation_length"]) and np.isnan(r["saturation_length_stderr"])
    assert np.isnan(r["wall_coupling"]) and np.isnan(r["wall_stress_ratio"])
    assert "not determined" in r["not_determined"]["saturation_length"]
    assert abs(r["K"] - 0.6) < 3 * r["K_stderr"] and r["K_stderr"] > 0
    assert r["saturation_length_interval"][1] == np.inf


def _lammps():
    return gs.load(os.path.join(LAMMPS, "contacts.granular.dump.gz"), source="lammps", preset="lammps-granular",
                   atoms=os.path.join(LAMMPS, "atoms.granular.dump.gz"))


def test_lammps_fixture_never_gives_an_error_of_zero():
    j = gs.network.janssen(_lammps())
    for name in ("janssen_K", "saturation_length", "wall_coupling", "wall_stress_ratio"):
        err = j[f"{name}_stderr"].values
        assert not np.any(err == 0), name  # was lambda = 696 m +- 0 in a 4 cm pack
        assert np.array_equal(np.isnan(err), np.isnan(j[name].values)), name
    # the 4 cm pack shows no saturation: lambda is not determined, K is
    assert np.isnan(j.saturation_length.values).all()
    assert all("saturation_length: not determined" in text for text in j.janssen_not_determined.values)
    assert np.all((j.janssen_K.values > 0.05) & (j.janssen_K.values < 1.0))
    assert np.all(j.measured_wall_stress_ratio.values > 0)


def test_gravity_only_pack_is_fitted():
    """A pack under its own weight (top stress 0): janssen() was NaN for every such pack."""
    folder = os.path.join(LAMMPS, "contact_atom")  # the pack of in.pack settled, the piston not touching it
    ds = gs.load(os.path.join(folder, "contacts.granular.dump.gz"), source="lammps", preset="lammps-granular",
                 atoms=os.path.join(folder, "atoms.granular.dump.gz"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        j = gs.network.janssen(ds)
    assert float(j.piston_load[0]) == 0.0 and int(j.side_wall_contacts[0]) > 0
    assert np.isfinite(j.janssen_K.values).all() and (j.janssen_K_stderr.values > 0).all()
    assert np.isnan(j.saturation_length.values).all() and "not determined" in str(j.janssen_not_determined.values[0])
    rng = np.random.default_rng(1)
    h, s, e = _profile(rng, 0.0, lam=0.05, depth=np.linspace(0.002, 0.2, 25))
    r = gs.network.janssen_fit(h, s, e, unit_weight=GAMMA, hydraulic_radius=RH, top_stress=0.0)
    assert r["success"] and abs(r["K"] - 0.6) < 3 * r["K_stderr"]


def test_network_chains_cli_shows_no_overflow_and_no_nan(capsys):
    from granstat.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "overflow encountered in dot" was a RuntimeWarning
        assert main(["network", os.path.join(LAMMPS, "contacts.granular.dump.gz"), "--option", "preset=lammps-granular",
                     "--option", f"atoms={os.path.join(LAMMPS, 'atoms.granular.dump.gz')}", "--chains"]) == 0
    captured = capsys.readouterr()
    text = captured.out + captured.err
    assert "overflow" not in text and "nan" not in text
    assert "saturation length and the wall coupling are not determined in snapshot(s) 0, 1, 2" in text
    assert "janssen_K " in text


def _box_3d(y_walls):
    """A 4 x 2 x 3 block of unit spheres in 3D: walls left/right (x) and, if asked, -5 walls on the y faces."""
    ids, xyz = [], []
    for i, (x, y, z) in enumerate(np.ndindex(4, 2, 3)):
        ids.append(i + 1)
        xyz.append((x + 0.5, y + 0.5, z + 0.5))
    xyz = np.array(xyz)
    pi, pj, branch = [], [], []
    for k, (x, y, z) in enumerate(xyz):
        for wall, lever, touch in ((-3, (-0.5, 0, 0), x < 1), (-4, (0.5, 0, 0), x > 3), (-1, (0, 0, -0.5), z < 1),
                                   (-5, (0, -0.5, 0), y_walls and y < 1), (-5, (0, 0.5, 0), y_walls and y > 1)):
            if touch:
                pi.append(k + 1)
                pj.append(wall)
                branch.append(lever)
    branch = np.array(branch, dtype=float)
    snap = {"normal_force": np.ones(len(pi)), "particle_i": np.array(pi), "particle_j": np.array(pj)}
    for a, c in enumerate("xyz"):
        snap[f"branch_{c}"] = branch[:, a]
        snap[f"force_{c}"] = -branch[:, a] * 2.0
    particles = {"particle_id": np.array(ids), "radius": np.full(len(ids), 0.5), "mass": np.ones(len(ids)),
                 "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]}
    return gs.from_snapshots([snap], particles=particles, source="test")


def test_hydraulic_radius_from_the_side_walls_in_the_data():
    two = gs.network.janssen(_box_3d(False))
    assert two.attrs["hydraulic_radius"] == pytest.approx(4.0 * 2.0 / (2 * 2.0))  # A / (2 Ly): was A / (2 (Lx + Ly))
    assert two.attrs["side_walls"] == "left, right"
    four = gs.network.janssen(_box_3d(True))
    assert four.attrs["hydraulic_radius"] == pytest.approx(8.0 / (2 * (4.0 + 2.0)))
