"""Force-Chain Finder parity on FCF's own periodic LIGGGHTS pack, and a real pair across a periodic face.

tests/data/fcf/ holds two steps (2000, 4000) of the quasi-2D periodic LIGGGHTS
compression that Force-Chain Finder ships (``compute pair/gran/local pos id
force delta`` dumps, the atom dumps, and FCF's own chain CSVs at alpha = pi/4,
pi/6, pi/8), GPL-3 (tests/data/fcf/README.md).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

import granstat as gs
from helpers import TESTS

DATA = TESTS / "data" / "fcf"
STEPS = (2000, 4000)


def _load(step, atoms=True):
    options = {"pair_gran_local": "pos id force delta"}
    if atoms:
        options["atoms"] = str(DATA / f"compress{step}.liggghts.gz")
    ds = gs.load(str(DATA / f"pair{step}.txt.gz"), source="lammps", **options)
    # FCF works in 3D; granstat reads this slab one particle deep as a monolayer in x-y (its z spreads by 0.22
    # radius), where the 2D tensor gives other chains at 2 of the 6 (step, angle): 31 for 30 at pi/6 on step 2000,
    # 44 for 45 at pi/4 on step 4000. State FCF's axes
    ds.attrs["spatial_axes"] = "x y z"
    return ds


@pytest.fixture(scope="module", params=STEPS, ids=[f"step{s}" for s in STEPS])
def fcf_pack(request):
    return request.param, _load(request.param)


def _partition(ids, labels):
    return {frozenset(ids[labels == label].tolist()) for label in np.unique(labels[labels >= 0])}


@pytest.mark.parametrize("divisor", [4, 6, 8], ids=["pi/4", "pi/6", "pi/8"])
def test_force_chains_are_fcf_s_particle_for_particle(fcf_pack, divisor):
    step, ds = fcf_pack
    ref = pd.read_csv(DATA / f"forceChains_pi_{divisor}_{step}.csv.gz")
    expected = {frozenset(group.LiggghtsId.tolist()) for _, group in ref.groupby("chainId")}
    chains = gs.network.force_chains(ds, angle=180.0 / divisor, min_stress=None, tensor="raw", lever_arm="overlap")
    got = _partition(chains.particle_id.values, chains.chain.values[0])
    assert len(got) == len(expected) and got == expected
    assert chains.attrs["tensor"] == "raw"


def test_fcf_s_most_compressive_stresses_to_its_printed_digits():
    from granstat.network.chains import _most_compressive_raw, snapshot_particle_stress
    from granstat.network.contacts import snapshot_contacts, spatial_axes

    ds = _load(4000)
    axes = spatial_axes(ds)
    c = snapshot_contacts(ds, 0, vectors=True, axes=axes)
    s1, _ = _most_compressive_raw(snapshot_particle_stress(ds, 0, c, axes, "overlap"))
    ref = pd.read_csv(DATA / "forceChains_pi_4_4000.csv.gz")
    rows = np.searchsorted(ds.particle_id.values, ref.LiggghtsId.values)
    # FCF prints tension positive, with 6 significant digits (a relative rounding of at most 5e-6)
    np.testing.assert_allclose(-s1[rows], ref.minorStress.values, rtol=5e-6)


def test_the_symmetric_tensor_is_not_fcf_s():
    """The default (the symmetric part, lever arm to the contact point) gives other chains on step 2000."""
    ds = _load(2000)
    ref = pd.read_csv(DATA / "forceChains_pi_4_2000.csv.gz")
    expected = {frozenset(group.LiggghtsId.tolist()) for _, group in ref.groupby("chainId")}
    chains = gs.network.force_chains(ds, angle=45.0, min_stress=None, tensor="symmetric", lever_arm="overlap")
    assert _partition(chains.particle_id.values, chains.chain.values[0]) != expected
    with pytest.raises(gs.InputError, match="tensor"):
        gs.network.force_chains(ds, tensor="transposed")
    with pytest.raises(gs.InputError, match="lever_arm"):
        gs.network.force_chains(ds, lever_arm="centre")


def test_a_pair_across_a_periodic_face_without_an_atom_file():
    """Step 4000 has 7 pairs across the periodic faces: without the minimum image they were 'tensile'."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "tensile" warning
        alone = _load(4000, atoms=False)
    joined = _load(4000)
    box = gs.dataset.snapshot_box(alone, 0)
    assert box.periodic.tolist() == [True, True, True]
    np.testing.assert_allclose(box.lower, [0.022, 0.022, 0.0])  # the compressed box of step 4000
    np.testing.assert_allclose(box.upper, [0.124059, 0.124059, 0.0055])
    branch = np.stack([alone[f"branch_{a}"].values for a in "xyz"], axis=1)
    length = np.linalg.norm(branch, axis=1)
    assert length.max() < 2 * 0.0025 + 1e-9  # every pair is two touching spheres, none spans the box
    raw = np.loadtxt(DATA / "pair4000.txt.gz", skiprows=9)
    across = np.abs(raw[:, 0:3] - raw[:, 3:6]).max(axis=1) > 0.05
    assert across.sum() == 7
    assert np.all(alone.normal_force.values > 0)
    np.testing.assert_allclose(alone.normal_force.values, joined.normal_force.values, rtol=1e-12)
    np.testing.assert_allclose(branch, np.stack([joined[f"branch_{a}"].values for a in "xyz"], axis=1), rtol=1e-12)


def test_the_periodic_fields_keep_the_love_weber_sum_on_fcf_s_pack():
    """Periodic in x, y and z (a 1.1-diameter-thick slab): each axis has its own spacing; nothing is lost."""
    ds = _load(4000)
    fields = gs.network.fields(ds, width=1.0)
    assert fields.attrs["periodic_axes"] == "x y z"
    assert fields.sizes["z"] == 3 and fields.attrs["spacing"][2] == pytest.approx(0.0055 / 3)
    integral = fields.stress.sum(dim=("x", "y", "z")).values[0] * fields.attrs["cell_volume"]
    love_weber = gs.network.stress(ds, volume=1.0).values[0]
    np.testing.assert_allclose(integral, love_weber, rtol=0, atol=1e-12 * np.abs(love_weber).max())
    np.testing.assert_allclose(fields.x.values[[0, -1]], [0.022 + 0.5 * fields.attrs["spacing"][0],
                                                        0.124059 - 0.5 * fields.attrs["spacing"][0]])
