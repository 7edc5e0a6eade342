"""The ``pfc`` preset of the ``csv`` source: the columns of the table docs/sources_engines.md has PFC write."""

import numpy as np
import pytest

import granstat as gs

TABLE = ("end1,end2,force_normal,force_shear,pos_x,pos_y,pos_z\n"
         "1,2,0.5,0.1,0.001,0.002,0.003\n"
         "2,-1,1.5,0.2,0.004,0.005,0.0\n")


def test_pfc_preset_names_the_columns(tmp_path):
    (tmp_path / "contacts.csv").write_text(TABLE)
    ds = gs.load(tmp_path / "contacts.csv", source="csv", preset="pfc")
    np.testing.assert_array_equal(ds.normal_force.values, [0.5, 1.5])
    np.testing.assert_array_equal(ds.tangential_force.values, [0.1, 0.2])
    np.testing.assert_array_equal(ds.particle_i.values, [1, 2])
    np.testing.assert_array_equal(ds.particle_j.values, [2, gs.dataset.WALL_IDS["bottom"]])
    np.testing.assert_array_equal(ds.contact_z.values, [0.003, 0.0])


def test_an_option_given_wins_over_the_preset_and_unknown_presets_are_refused(tmp_path):
    (tmp_path / "contacts.csv").write_text(TABLE.replace("force_shear", "shear"))
    ds = gs.load(tmp_path / "contacts.csv", source="csv", preset="pfc", tangential_column="shear")
    np.testing.assert_array_equal(ds.tangential_force.values, [0.1, 0.2])
    with pytest.raises(gs.InputError, match="unknown csv preset 'itasca'"):
        gs.load(tmp_path / "contacts.csv", source="csv", preset="itasca")
