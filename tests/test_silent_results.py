"""Inputs that used to give silently wrong results: now refused, or right."""

from __future__ import annotations

import numpy as np
import pytest

import granstat as gs
from granstat.scene import read_scene


def test_forces_whose_sum_overflows_keep_their_normalized_values():
    rng = np.random.default_rng(0)
    raw = rng.gamma(2.0, 0.5, 400)
    huge = raw * 1e306  # the sum overflows float64; every force is finite
    ds = gs.from_snapshots([{"normal_force": huge}, {"normal_force": raw}], source="test")
    with np.errstate(over="raise"):
        f_huge = ds.granstat.normalized_forces(0)
    np.testing.assert_allclose(f_huge, ds.granstat.normalized_forces(1), rtol=1e-12)
    assert np.isfinite(ds.granstat.describe()["per_snapshot"][0]["mean_force"])
    report = gs.fit(ds, models="gaussian")
    assert report.table["success"].all()
    a, b = (report.result("gaussian", k).params for k in (0, 1))
    assert a == pytest.approx(b, rel=1e-9)


def test_identical_sweep_members_are_refused_with_their_line(tmp_path):
    (tmp_path / "scene.toml").write_text('[source]\nname = "dem"\nparticles = 40\nseed = [1, 2, 1]\n')
    with pytest.raises(gs.InputError, match="twice") as info:
        read_scene(tmp_path / "scene.toml")
    assert info.value.line == 4 and info.value.parameter == "seed"
    (tmp_path / "float.toml").write_text('[source]\nname = "dem"\nparticles = 40\nseed = [1, 1.0]\n')
    with pytest.raises(gs.InputError, match="twice"):
        read_scene(tmp_path / "float.toml")
    (tmp_path / "zip.toml").write_text('[source]\nname = "dem"\nparticles = 40\nseed = [1, 1]\n'
                                       'material = ["steel", "elastomer"]\n[sweep]\nmode = "zip"\n')
    assert len(read_scene(tmp_path / "zip.toml").members) == 2  # zipped: the members differ


def test_particles_true_is_not_one_particle():
    with pytest.raises(gs.InputError, match="particles must be an integer") as info:
        gs.open_source("dem", particles=True)
    assert info.value.parameter == "particles"
