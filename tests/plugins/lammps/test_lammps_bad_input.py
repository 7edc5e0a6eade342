"""LAMMPS dumps that used to give silently wrong results or a MemoryError: refused or warned, naming the place."""

from __future__ import annotations

import gzip
import json
import tracemalloc

import numpy as np
import pytest

import granstat as gs
from granstat_lammps.dump import iter_frames
from helpers import TESTS


def frame(timestep, header, rows, count=None, units=None):
    lines = (["ITEM: UNITS", units] if units else []) + [
        "ITEM: TIMESTEP", str(timestep), "ITEM: NUMBER OF ENTRIES", str(len(rows) if count is None else count),
        "ITEM: BOX BOUNDS ff ff ff", "0 0.1", "0 0.1", "-0.001 0.001", f"ITEM: ENTRIES {header}"]
    return "\n".join(lines + [" ".join(map(str, r)) for r in rows]) + "\n"


def atoms(timestep, rows):
    lines = ["ITEM: TIMESTEP", str(timestep), "ITEM: NUMBER OF ATOMS", str(len(rows)),
             "ITEM: BOX BOUNDS ff ff ff", "0 0.1", "0 0.1", "-0.001 0.001", "ITEM: ATOMS id x y z radius"]
    return "\n".join(lines + [" ".join(map(str, r)) for r in rows]) + "\n"


CONTACTS = [[1, 2, 0.0019, 1.5, 0.1], [2, 3, 0.00195, 2.5, 0.2]]
ATOMS = [[1, 0.010, 0.010, 0.0, 0.001], [2, 0.0119, 0.010, 0.0, 0.001], [3, 0.01385, 0.010, 0.0, 0.001]]
HEADER = "c_prl[1] c_prl[2] c_pl[1] c_pl[2] c_pl[3]"
OPTIONS = dict(property_local="patom1 patom2", pair_local="dist force p4")


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_a_header_claiming_1e12_entries_is_refused_before_allocating(tmp_path):
    text = frame(0, HEADER, CONTACTS, count=10**12)
    for name, data in (("huge.local", text.encode()), ("huge.local.gz", gzip.compress(text.encode()))):
        path = tmp_path / name
        path.write_bytes(data)
        tracemalloc.start()
        try:
            with pytest.raises(gs.InputError, match="2 of the 1000000000000 rows") as info:
                list(iter_frames(str(path)))
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < 50 * 2**20 and info.value.file == str(path) and info.value.timestep == 0


@pytest.mark.parametrize("timestep, count, line, what", [
    (0, 2**63, 4, "NUMBER OF ENTRIES 9223372036854775808"), (0, 10**20, 4, "NUMBER OF ENTRIES 100000000000000000000"),
    (-10**20, 2, 2, "TIMESTEP -100000000000000000000"), (0, "1e30", 4, "NUMBER OF ENTRIES 1e30")])
@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_count_or_timestep_beyond_64_bits_is_refused_with_its_line(tmp_path, timestep, count, line, what, chunks):
    """LAMMPS writes both as 64-bit integers; 2**63 reached numba's row kernel as a Python int (a TypingError)."""
    path = write(tmp_path, "big.local", frame(timestep, HEADER, CONTACTS, count=count))
    with pytest.raises(gs.InputError, match=f"{what} does not fit in 64 bits") as info:
        gs.load(path, source="lammps", chunks=chunks, **OPTIONS).load()
    assert info.value.file == path and info.value.line == line


@pytest.mark.parametrize("timesteps, words", [((0, 0), "same frame twice"), ((100, 50), "go backwards")])
def test_repeated_or_backward_timesteps_are_refused(tmp_path, timesteps, words):
    path = write(tmp_path, "c.local", "".join(frame(t, HEADER, CONTACTS) for t in timesteps))
    with pytest.raises(gs.InputError, match=words) as info:
        gs.load(path, source="lammps", **OPTIONS)
    assert info.value.file == path and info.value.line == 12 and info.value.timestep == timesteps[1]


def test_backward_timesteps_in_the_atom_file_blame_the_atom_file(tmp_path):
    contacts = write(tmp_path, "c.local", "".join(frame(t, HEADER, CONTACTS) for t in (0, 100, 200)))
    atom_file = write(tmp_path, "a.dump", "".join(atoms(t, ATOMS) for t in (0, 100, 50, 200)))
    with pytest.raises(gs.InputError, match="follows timestep 100 in the atom file") as info:
        gs.load(contacts, source="lammps", atoms=atom_file, **OPTIONS)
    assert info.value.file == atom_file and info.value.timestep == 50
    # and contact frames that go backwards blame the contacts file, not the atom file
    contacts = write(tmp_path, "d.local", "".join(frame(t, HEADER, CONTACTS) for t in (100, 0)))
    atom_file = write(tmp_path, "b.dump", "".join(atoms(t, ATOMS) for t in (0, 100)))
    with pytest.raises(gs.InputError, match="go backwards") as info:
        gs.load(contacts, source="lammps", atoms=atom_file, **OPTIONS)
    assert info.value.file == contacts


def test_a_contact_of_a_particle_with_itself_is_refused_with_its_line(tmp_path):
    path = write(tmp_path, "c.local", frame(0, HEADER, [[1, 2, 0.0019, 1.5, 0.1], [3, 3, 0.0, 2.5, 0.1]]))
    with pytest.raises(gs.InputError, match="atom 3 with itself") as info:
        gs.load(path, source="lammps", **OPTIONS)
    assert info.value.line == 11


def test_a_negative_radius_in_the_atom_file_is_refused(tmp_path):
    contacts = write(tmp_path, "c.local", frame(0, HEADER, CONTACTS))
    bad = [list(r) for r in ATOMS]
    bad[1][4] = -0.001
    atom_file = write(tmp_path, "a.dump", atoms(0, bad))
    with pytest.raises(gs.InputError, match="atom 2 has radius -0.001") as info:
        gs.load(contacts, source="lammps", atoms=atom_file, **OPTIONS)
    assert info.value.file == atom_file and info.value.line == 11


def test_swapped_dist_and_force_columns_are_refused(tmp_path):
    contacts = write(tmp_path, "c.local", frame(0, HEADER, CONTACTS))
    atom_file = write(tmp_path, "a.dump", atoms(0, ATOMS))
    ds = gs.load(contacts, source="lammps", atoms=atom_file, **OPTIONS)  # the right order reads
    assert (ds["overlap"].values[ds["particle_j"].values > 0] > 0).all()
    with pytest.raises(gs.InputError, match="further apart than their radii.*pair_local") as info:
        gs.load(contacts, source="lammps", atoms=atom_file, property_local="patom1 patom2",
                pair_local="force dist p4")
    assert info.value.file == contacts


def test_units_in_the_file_against_the_option_warn_which_wins(tmp_path):
    path = write(tmp_path, "c.local", frame(0, "patom1 patom2 force", [[1, 2, 300.0]], units="cgs"))
    with pytest.warns(gs.GranstatWarning, match="ITEM: UNITS cgs but units='si' was given: the option wins"):
        ds = gs.load(path, source="lammps", units="si")
    assert ds["normal_force"].values.tolist() == [300.0]
    assert gs.load(path, source="lammps")["normal_force"].values.tolist() == [pytest.approx(3e-3)]


def test_a_nan_in_the_atom_file_names_the_atom_file(tmp_path):
    contacts = write(tmp_path, "c.local", frame(0, HEADER, CONTACTS))
    bad = [list(r) for r in ATOMS]
    bad[2][1] = "nan"
    atom_file = write(tmp_path, "a.dump", atoms(0, bad))
    with pytest.raises(gs.InputError, match="atom 3 has a non-finite x y z") as info:
        gs.load(contacts, source="lammps", atoms=atom_file, **OPTIONS)
    assert info.value.file == atom_file and info.value.line == 12


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_nan_in_a_wall_fix_column_is_refused_at_its_line(tmp_path, chunks):
    """Found by mutating files: a NaN in an atom's ``f_wb[3]`` (fix wall/gran's contact force) became a wall
    contact's normal force, refused by the dataset's check without its line (lazily, without its file)."""
    folder = TESTS / "data" / "lammps"
    contacts = tmp_path / "contacts.dump"
    contacts.write_bytes(gzip.decompress((folder / "contacts.granular.dump.gz").read_bytes()))
    lines = gzip.decompress((folder / "atoms.granular.dump.gz").read_bytes()).decode().splitlines(keepends=True)
    header = next(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    column = lines[header].split()[2:].index("f_wb[3]")
    row = next(k for k in range(header + 1, len(lines)) if lines[k].split()[column - 2] != "0")  # a wall contact
    words = lines[row].split()
    words[column] = "nan"
    lines[row] = " ".join(words) + "\n"
    atom_file = tmp_path / "atoms.dump"
    atom_file.write_text("".join(lines))
    with pytest.raises(gs.InputError, match=r"wall contact \(wb\) has a non-finite value \(nan\)") as info:
        gs.load(str(contacts), source="lammps", preset="lammps-granular", atoms=str(atom_file), chunks=chunks).load()
    assert info.value.file == str(atom_file) and info.value.line == row + 1 and info.value.column == "f_wb[3]"


def test_a_non_finite_tangential_force_is_reported_with_its_own_value(tmp_path):
    path = write(tmp_path, "c.local", frame(0, HEADER, [[1, 2, 0.0019, 1.5, 0.1], [2, 3, 0.0019, 2.5, "inf"]]))
    with pytest.raises(gs.InputError, match=r"non-finite tangential force \(inf\) in row 2") as info:
        gs.load(path, source="lammps", **OPTIONS)
    assert info.value.line == 11


@pytest.mark.parametrize("value", ["1e400", "-inf", "NaN"])
def test_a_number_beyond_the_double_range_is_refused_like_inf(tmp_path, value):
    """The parser flags the frame (an overflow too, not only the words nan and inf): the check still runs."""
    path = write(tmp_path, "c.local", frame(0, HEADER, [[1, 2, 0.0019, 1.5, 0.1], [2, 3, value, 2.5, 0.2]]))
    with pytest.raises(gs.InputError, match=r"non-finite .* in row 2") as info:
        gs.load(path, source="lammps", **OPTIONS)
    assert info.value.line == 11


@pytest.mark.parametrize("layout", ["lammps", "liggghts"])
def test_one_wall_fix_for_both_side_walls_gives_left_and_right(tmp_path, layout):
    # fix ws all wall/gran ... xplane 0.0 0.1 contacts: one fix, two walls; each contact by its own normal
    r = 0.001
    rows = [[1, 0.0009, 0.01, 0.0, r], [2, 0.0991, 0.01, 0.0, r], [3, 0.05, 0.0009, 0.0, r], [4, 0.05, 0.05, 0, r]]
    if layout == "lammps":
        header = "id x y z radius " + " ".join(f"f_ws[{k}]" for k in range(1, 9))
        walls = [[1, 2.0, 0, 0, 0.0, 0.01, 0, r], [1, -3.0, 0, 0, 0.1, 0.01, 0, r], [0] * 8, [0] * 8]
    else:
        header = "id x y z radius f_force_ws[1] f_force_ws[2] f_force_ws[3]"
        walls = [[2.0, 0, 0], [-3.0, 0, 0], [0, 0, 0], [0, 0, 0]]
    table = [a + w for a, w in zip(rows, walls)]
    text = atoms(0, table).replace("ITEM: ATOMS id x y z radius", f"ITEM: ATOMS {header}")
    atom_file = write(tmp_path, "a.dump", text)
    contacts = write(tmp_path, "c.local", frame(0, HEADER, [[3, 4, 0.0491, 0.0, 0.0]]))
    ds = gs.load(contacts, source="lammps", atoms=atom_file, **OPTIONS, tensile="drop")
    walls_of = dict(zip(ds["particle_i"].values.tolist(), ds["particle_j"].values.tolist()))
    assert walls_of[1] == -3 and walls_of[2] == -4  # left, right (not -5, "other")
    assert json.loads(ds.attrs["lammps_walls"]) == {"ws": [-4, -3]}
    forces = dict(zip(ds["particle_i"].values.tolist(), ds["normal_force"].values.tolist()))
    assert forces[1] == pytest.approx(2.0) and forces[2] == pytest.approx(3.0)


def test_every_liggghts_group_and_contact_point_from_a_real_dump():
    import os

    path = os.path.join(TESTS, "data", "liggghts", "allgroups.local.gz")
    groups = "contactPoint delta contactArea history torque force_tangential force_normal force id vel pos"
    ds = gs.load(path, source="lammps", pair_gran_local=groups)  # any order: the compute's is fixed
    raw = next(iter_frames(path)).data
    assert ds.sizes["contact"] == raw.shape[0] == 95
    np.testing.assert_array_equal(ds["contact_x"].values, raw[:, 32])
    np.testing.assert_array_equal(ds["overlap"].values, raw[:, 31])
    # the contact point lies between the centres, and the normal force is |force_normal|
    mid = 0.5 * (raw[:, 0:3] + raw[:, 3:6])
    assert np.abs(raw[:, 32:35] - mid).max() < 2e-5
    np.testing.assert_allclose(ds["normal_force"].values, np.linalg.norm(raw[:, 18:21], axis=1), rtol=1e-6)
    with pytest.raises(gs.InputError, match="make 32 columns but the compute has 35") as info:
        gs.load(path, source="lammps", pair_gran_local=groups.replace("history ", ""))
    assert info.value.file == path  # found by the fuzzing tool (seed 231, lazy): the refusal named no file
    with pytest.raises(gs.InputError, match="known: .*contactPoint"):
        gs.load(path, source="lammps", pair_gran_local="pos contactpoint")


def test_property_local_with_more_keywords_than_the_default_says_which_option(tmp_path):
    header = "index c_prl[1] c_prl[2] c_prl[3] c_prl[4] c_pl[1] c_pl[2] c_pl[3]"
    path = write(tmp_path, "c.local", frame(0, header, [[1, 1, 2, 1, 1, 0.0019, 1.5, 0.1]]))
    with pytest.raises(gs.InputError, match=r"c_prl \(4 columns.*give property_local=") as info:
        gs.load(path, source="lammps", pair_local="dist force p4")
    assert info.value.parameter == "property_local"
    ds = gs.load(path, source="lammps", pair_local="dist force p4", property_local="patom1 patom2 ptype1 ptype2")
    assert ds["normal_force"].values.tolist() == [1.5]


def test_real_lammps_xplane_lo_hi_fix_gives_left_and_right_walls():
    import os

    here = os.path.join(TESTS, "data", "lammps")  # made by in.xplane (real LAMMPS)
    ds = gs.load(os.path.join(here, "contacts.xplane.dump.gz"), source="lammps",
                 atoms=os.path.join(here, "atoms.xplane.dump.gz"), preset="lammps-granular")
    pj, pi = ds["particle_j"].values, ds["particle_i"].values
    assert json.loads(ds.attrs["lammps_walls"]) == {"wb": -1, "ws": [-4, -3]}
    assert not (pj == -5).any() and (pj == -3).any() and (pj == -4).any()
    x = dict(zip(ds["particle_id"].values.tolist(), ds["x"].values[0].tolist()))
    width = 0.020
    assert all(x[i] < width / 2 for i in pi[pj == -3]) and all(x[i] > width / 2 for i in pi[pj == -4])
