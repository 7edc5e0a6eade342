"""A real LAMMPS pack with a piston made of particles: grain statistics with the piston left out, its load measured.

tests/data/lammps_piston: 300 grains (type 1) under a rigid row of 15 piston
spheres (type 2, ``fix rigid``), loads 0 and 490 N, side and floor walls
(``fix wall/gran ... contacts``); in.piston and regenerate.sh made it.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.errors import GranstatWarning
from helpers import TESTS

DATA = TESTS / "data" / "lammps_piston"
OPTIONS = dict(source="lammps", pair_local="force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12",
               property_local="patom1 patom2 ptype1 ptype2")
PISTON = np.arange(301, 316)


def _load(**extra):
    return gs.load(str(DATA / "contacts.*.dump.gz"), atoms=str(DATA / "atoms.*.dump.gz"), **OPTIONS, **extra)


@pytest.fixture(scope="module")
def pack():
    return _load(roles="piston=2")


def _quiet(func, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return func(*args, **kwargs)


def test_the_reader_keeps_the_atom_types_and_names_the_piston(pack):
    assert pack.particle_type.values.tolist() == [1] * 300 + [2] * 15
    assert pack.particle_role.values.tolist() == ["grain"] * 300 + ["piston"] * 15
    plain = _load()
    assert set(plain.particle_role.values.tolist()) == {"grain"}  # roles not given: every atom a grain
    alone = gs.load(str(DATA / "contacts.*.dump.gz"), roles={"piston": [2]}, **OPTIONS)  # the ptype columns
    types = dict(zip(alone.particle_id.values.tolist(), alone.particle_type.values.tolist()))
    assert all(types[p] == (2 if p > 300 else 1) for p in types)  # the atoms in contact, by their ptype
    touching = set(np.concatenate([alone.particle_i.values, alone.particle_j.values]).tolist()) & set(PISTON.tolist())
    assert (alone.particle_role.values == "piston").sum() == len(touching) == 12
    with pytest.raises(gs.InputError, match="type.*9"):
        _load(roles="piston=9")
    with pytest.raises(gs.InputError, match="roles"):
        _load(roles="piston")


def test_coordination_takes_the_grains_and_says_what_it_left_out(pack):
    with pytest.warns(GranstatWarning, match="left out 15 particle"):
        co = gs.network.coordination(pack, zmin=2)
    assert co.attrs["left_out_particles"] == 15
    assert co.sizes["particle"] == 300 and not np.isin(co.particle_id.values, PISTON).any()
    # independent count: every contact of a grain (grains, walls, piston spheres) over the 300 grains
    for k in range(2):
        sl = pack.granstat.contact_slice(k)
        pi, pj = pack.particle_i.values[sl], pack.particle_j.values[sl]
        grain = lambda p: (p > 0) & (p <= 300)  # noqa: E731
        ends = grain(pi).sum() + grain(pj).sum()
        assert co.z_mean.values[k] == pytest.approx(ends / 300, rel=1e-12)
    plain = _quiet(gs.network.coordination, pack, zmin=2, grains_only=False)
    assert plain.z_mean.values[1] == pytest.approx(3.7111, abs=1e-4)  # the piston counted as 15 grains
    assert co.z_mean.values[1] == pytest.approx(3.8567, abs=1e-4)
    assert np.isin(plain.particle_id.values[plain.rattler.values[1]], PISTON).sum() == 15
    assert co.rattler.values[1].sum() == 1


def test_the_piston_s_load_is_measured_from_its_contacts(pack):
    walls = _quiet(gs.network.walls, pack)
    sl = pack.granstat.contact_slice(1)
    pi, pj, fn = (pack[v].values[sl] for v in ("particle_i", "particle_j", "normal_force"))
    on_piston = np.isin(pi, PISTON) | np.isin(pj, PISTON)
    assert walls.contacts.sel(wall="top").values[1] == on_piston.sum() > 0
    assert walls.normal_load.sel(wall="top").values[1] == pytest.approx(fn[on_piston].sum(), rel=1e-12)
    assert -walls.force_y.sel(wall="top").values[1] == pytest.approx(490.0, rel=2e-3)  # fix addforce: 490 N
    janssen = _quiet(gs.network.janssen, pack)
    assert janssen.piston_load.values[1] == pytest.approx(490.0, rel=2e-3)
    # the vertical balance: bottom = piston + weight - side walls, to the pack's residual motion
    assert abs(janssen.balance_residual.values[1]) < 1e-2
    assert janssen.weight.values[1] == pytest.approx(300 * 7900.0 * 4 / 3 * np.pi * 0.005**3 * 9.81, rel=1e-6)
    plain = _quiet(gs.network.janssen, pack, grains_only=False)
    assert plain.piston_load.values[1] == 0.0 and plain.balance_residual.values[1] > 30


def test_summary_and_fit_say_what_they_left_out(pack):
    with pytest.warns(GranstatWarning, match="left out 15"):
        summary = gs.network.summary(pack, chains=True)
    assert summary.attrs["left_out_particles"] == 15
    assert summary.particle_count.values.tolist() == [300, 300]
    with pytest.warns(GranstatWarning, match="left out 15"):
        report = gs.fit(pack, models="gaussian", snapshot=1, exclude_walls=True)
    assert report.attrs["left_out_particles"] == 15
    grains = (pack.particle_i.values > 0) & (pack.particle_i.values <= 300) & (pack.particle_j.values > 0) & (
        pack.particle_j.values <= 300)
    assert int(report.table.nobs.iloc[0]) == int(grains[pack.granstat.contact_slice(1)].sum())


def test_the_backbone_and_its_fit_take_the_grains_and_say_what_they_kept(pack):
    with pytest.warns(GranstatWarning, match="left out 15"):
        backbone = gs.network.backbone(pack, zmin=2)
    assert backbone.attrs["left_out_particles"] == 15
    assert backbone["rattler_zmin"].values.tolist() == [2, 2]
    grains, _ = gs.dataset.grains_only(pack)
    assert backbone["contact_count_with_rattlers"].values.tolist() == grains.contact_count.values.tolist()
    with pytest.warns(GranstatWarning) as record:
        report = gs.fit(backbone, models="gaussian", snapshot=1)
    kept = int(backbone.contact_count.values[1])
    text = (f"snapshot 1: kept {kept} of {int(grains.contact_count.values[1])} contacts")
    assert report.attrs["left_out"].startswith(text) and "rattlers with zmin = 2" in report.attrs["left_out"]
    assert any(text in str(w.message) for w in record) and report.attrs["left_out_particles"] == 15
    assert int(report.table.nobs.iloc[0]) == kept


def test_the_lazy_reading_carries_the_box_and_the_roles(pack):
    pytest.importorskip("dask")
    lazy = _load(roles="piston=2", chunks="snapshot")
    for name in ("box_lower", "box_upper", "box_periodic", "particle_role", "particle_type"):
        np.testing.assert_array_equal(lazy[name].values, pack[name].values, err_msg=name)
    assert lazy.box_periodic.values.tolist() == [[0, 0, 1], [0, 0, 1]]  # boundary f f p
    co = _quiet(gs.network.coordination, lazy)
    assert co.attrs["left_out_particles"] == 15
