"""The box of the dataset: its variables, validation, netCDF round trip, and the LAMMPS BOX BOUNDS it comes from."""

from __future__ import annotations

import numpy as np
import pytest

import granstat as gs
from granstat.dataset import WALL_IDS, WALL_NAMES, from_snapshots, load_dataset, save, snapshot_box


def _snap(**extra):
    return {"normal_force": [1.0, 2.0], "particle_i": [1, 2], "particle_j": [2, -6], **extra}


def test_box_and_roles_round_trip_through_netcdf(tmp_path):
    ds = from_snapshots([_snap(box_lower=[0, 0, 0], box_upper=[1, 2, np.nan], box_periodic=[True, False, False]),
                         _snap()],
                        particles={"particle_id": [1, 2], "particle_role": ["grain", "piston"],
                                   "particle_type": [1, 2]}, source="test")
    assert ds.box_lower.dims == ("snapshot", "axis") and ds.axis.values.tolist() == ["x", "y", "z"]
    assert ds.box_periodic.dtype == np.int8 and ds.box_periodic.attrs["flag_meanings"] == "bounded periodic"
    assert ds.box_periodic.values.tolist() == [[1, 0, 0], [0, 0, 0]]  # a snapshot without a box: none periodic
    assert np.isnan(ds.box_upper.values[1]).all()
    save(ds, tmp_path / "box.nc")
    back = load_dataset(tmp_path / "box.nc")
    assert back.identical(ds)
    box = snapshot_box(back, 0)
    assert box.periods(("x", "y")).tolist() == [1.0, 0.0]
    assert snapshot_box(from_snapshots([_snap()], source="test"), 0) is None


@pytest.mark.parametrize("change, match", [
    (dict(box_lower=[0, 0, 0], box_upper=[1, -1, 1]), "upper bound along y"),
    (dict(box_lower=[0, 0, np.nan], box_upper=[1, 1, 1], box_periodic=[0, 0, 1]), "periodic along z"),
    (dict(box_lower=[0, 0], box_upper=[1, 1]), "3 values"),
    (dict(box_upper=[1, 1, 1]), "box_lower and box_upper"),
])
def test_a_bad_box_is_refused(change, match):
    with pytest.raises(gs.InputError, match=match):
        from_snapshots([_snap(**change)], source="test")


def test_wall_names_come_from_the_wall_ids():
    assert WALL_IDS["front"] == -6 and WALL_IDS["back"] == -7 and WALL_IDS["other"] == -5
    assert WALL_NAMES == {v: k for k, v in WALL_IDS.items()}
    with pytest.raises(gs.InputError, match="below -7"):
        from_snapshots([{"normal_force": [1.0], "particle_i": [1], "particle_j": [-8]}], source="test")


def _frame(box_item, bounds):
    rows = "0.0 0.0 0.0 0.001 0.0 0.0 1 2 0 -1.0 0.0 0.0\n"  # pos (i, j), id (i, j, periodic), force on i
    return (f"ITEM: TIMESTEP\n100\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS {box_item}\n"
            + "".join(b + "\n" for b in bounds)
            + "ITEM: ENTRIES " + " ".join(f"c_1[{k}]" for k in range(1, 13)) + "\n" + rows)


@pytest.mark.parametrize("flags, periodic", [("pp pp pp", [1, 1, 1]), ("ff fs pp", [0, 0, 1]),
                                             ("fm pp ss", [0, 1, 0])])
def test_the_lammps_box_and_its_periodic_flags(tmp_path, flags, periodic):
    path = tmp_path / "pair.dump"
    path.write_text(_frame(flags, ["0 0.1", "-0.05 0.05", "0 0.02"]))
    ds = gs.load(str(path), source="lammps", pair_gran_local="pos id force")
    assert ds.box_periodic.values.tolist() == [periodic]
    np.testing.assert_array_equal(ds.box_lower.values, [[0, -0.05, 0]])
    np.testing.assert_array_equal(ds.box_upper.values, [[0.1, 0.05, 0.02]])


def test_a_tilted_triclinic_box_is_refused(tmp_path):
    path = tmp_path / "pair.dump"
    path.write_text(_frame("xy xz yz pp pp pp", ["0 0.1 0.01", "0 0.1 0", "0 0.02 0"]))
    with pytest.raises(gs.InputError, match="triclinic box with tilt factors xy xz yz = 0.01 0 0"):
        gs.load(str(path), source="lammps", pair_gran_local="pos id force")
    path.write_text(_frame("xy xz yz pp pp ff", ["0 0.1 0", "0 0.1 0", "0 0.02 0"]))  # no tilt: orthogonal
    ds = gs.load(str(path), source="lammps", pair_gran_local="pos id force")
    assert ds.box_periodic.values.tolist() == [[1, 1, 0]]
