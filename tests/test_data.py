"""granstat.data: the small example files that ship with granstat (the gallery reads them)."""

import pathlib

import pytest

import granstat as gs

FIXTURES = pathlib.Path(__file__).resolve().parent / "data"


def test_every_function_names_a_shipped_file_or_folder():
    assert gs.data.synthetic_forces().is_file()
    for folder, expected in [
        (gs.data.carbon_paper(), {"marks_run1.csv", "marks_run1.csv.meta.toml", "calibration_area.csv",
                                      "calibration_darkness.csv", "true_forces.csv"}),
        (gs.data.lammps_pack(), {"contacts.granular.dump.gz", "atoms.granular.dump.gz",
                                     "contacts.hooke.dump.gz", "atoms.hooke.dump.gz", "in.pack"}),
        (gs.data.liggghts_pack(), {"contacts.dump.gz", "atoms.dump.gz", "in.pack"}),
        (gs.data.yade_pack(), {"yade_settled_s1-interactions.txt", "yade_settled_s1-bodies.txt",
                               "yade_settled_s1-yade_reference.json", "NOTICE.md"}),
    ]:
        assert folder.is_dir() and folder.parent == gs.data.data_dir()
        assert expected <= {p.name for p in folder.iterdir()}, folder
    assert gs.data.deme_contact_pairs().is_file() and gs.data.deme_contact_pairs().parent.name == "deme"
    assert "lammps/in.pack" in gs.data.names() and not any(n.endswith(".py") for n in gs.data.names())


def test_an_unknown_name_is_an_input_error_listing_the_files():
    with pytest.raises(gs.InputError, match="ships no file 'nope.csv'.*synthetic_forces.csv"):
        gs.data.file("nope.csv")


@pytest.mark.parametrize("name", [n for n in gs.data.names()
                                  if n.split("/")[0] in ("lammps", "liggghts", "mercurydpm", "yade", "deme")
                                  and not n.endswith("NOTICE.md")])
def test_the_dump_copies_are_the_test_fixtures(name):
    assert gs.data.file(name).read_bytes() == (FIXTURES / name).read_bytes()


def test_the_shipped_files_read():
    table = gs.load(gs.data.synthetic_forces(), run_column="run")
    assert table.sizes["snapshot"] == 3 and table.attrs["source"] == "csv"
    folder = gs.data.liggghts_pack()
    ds = gs.load(folder / "contacts.dump.gz", source="lammps", pair_gran_local="pos id force delta",
                 atoms=folder / "atoms.dump.gz")
    assert ds.sizes["snapshot"] == 3 and (ds["particle_j"].values == -2).any()
    folder = gs.data.yade_pack()
    yade = gs.load(folder / "yade_settled_s1-interactions.txt", source="yade",
                   bodies=folder / "yade_settled_s1-bodies.txt")
    assert yade.attrs["source"] == "yade" and (yade["particle_j"].values == gs.dataset.WALL_IDS["bottom"]).any()
