"""The YADE text's one-pass snapshot kernel (granstat_yade._snapshot_kernels) against the NumPy way
(granstat_yade.contacts.contact_snapshot): the same variables, bit for bit, on random tables with boundaries on
either side, tensile contacts, signed zeros and numbers of every magnitude."""

from __future__ import annotations

import numpy as np
import pytest

from granstat.dataset import WALL_IDS
from granstat_yade.contacts import Bodies, contact_snapshot
from granstat_yade.reader import _STANDARD, Snapshot, _text_snapshot, _vector, kernel_matches


def _scene(seed, m=4000, walls=3, tensile=0.0, contiguous=True):
    rng = np.random.default_rng(seed)
    spheres = 300
    ids = np.arange(walls + spheres) if contiguous else np.sort(rng.choice(10 * (walls + spheres), walls + spheres,
                                                                            replace=False))
    positions = rng.normal(size=(ids.size, 3)) * 10.0 ** rng.integers(-6, 3, (ids.size, 1))
    is_sphere = np.arange(ids.size) >= walls
    shape = np.where(is_sphere, "Sphere", "Wall").astype(object)
    if walls:
        shape[0] = "Box"
    bodies = Bodies(ids, positions, np.where(is_sphere, 1e-3, 0.0), None, is_sphere, shape=shape)
    a = rng.integers(0, ids.size, m)
    b = rng.integers(walls, ids.size, m)  # one sphere at least
    swap = rng.random(m) < 0.3  # a boundary as id2 too: the flipped rows
    id1, id2 = np.where(swap, b, a), np.where(swap, a, b)
    table = {"id1": ids[id1].astype(np.float64), "id2": ids[id2].astype(np.float64)}
    for name in _STANDARD + ("penetrationDepth",):
        values = rng.normal(size=m) * 10.0 ** rng.integers(-12, 4, m)
        values[rng.random(m) < 0.05] = 0.0
        values[rng.random(m) < 0.05] = -0.0
        table[name] = values
    n = np.column_stack([table[f"n_{axis}"] for axis in "xyz"])
    fn = np.column_stack([table[f"fn_{axis}"] for axis in "xyz"])
    flip = rng.random(m) < tensile  # make these tensile: fn against n
    sign = np.where(np.einsum("ij,ij->i", fn, n) < 0, -1.0, 1.0) * np.where(flip, -1.0, 1.0)
    for k, axis in enumerate("xyz"):
        table[f"fn_{axis}"] = fn[:, k] * sign
    block = np.vstack([table[name] for name in ("id1", "id2") + _STANDARD + ("penetrationDepth",)])
    return {name: block[k] for k, name in enumerate(("id1", "id2") + _STANDARD + ("penetrationDepth",))}, bodies


def _numpy_way(table, bodies, tensile, walls, count):
    contacts = {"id1": table["id1"].astype(np.int64), "id2": table["id2"].astype(np.int64),
                "fn": _vector(table, "fn"), "fs": _vector(table, "fs", view=True), "n": _vector(table, "n"),
                "cp": _vector(table, "cp", view=True), "depth": table["penetrationDepth"]}
    return contact_snapshot(contacts, bodies, tensile=tensile, walls=walls, tensile_count=count)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("tensile", ["clip", "drop"])
@pytest.mark.parametrize("threads", [False, True])
def test_the_kernel_gives_contact_snapshots_bits(seed, tensile, threads, monkeypatch):
    """Both variants, serial and threaded (the benchmark's size takes the threads; forced here)."""
    import granstat_yade.reader as reader

    monkeypatch.setattr(reader, "PARALLEL_ROWS", 0 if threads else 1 << 62)
    table, bodies = _scene(seed, walls=3 if seed % 3 else 0, tensile=0.1 if seed % 2 else 0.0,
                           contiguous=seed < 4)
    walls = {int(bodies.ids[1]): WALL_IDS["top"]} if seed == 2 else {}  # as wall_names gives them
    if not kernel_matches():  # this machine's einsum adds in another order: the reader keeps to NumPy
        pytest.skip("the one-pass kernel is not used here")
    counts, reference_counts = [], []
    fast = _text_snapshot(table, bodies, tensile=tensile, walls=walls, tensile_count=counts)
    reference = _numpy_way(table, bodies, tensile, walls, reference_counts)
    if tensile == "drop" and reference_counts[0]:
        assert fast is None and not counts  # dropping rows is the NumPy way's
        return
    assert isinstance(fast, Snapshot) and counts == reference_counts
    assert list(fast) == list(reference)
    for name, value in reference.items():
        got = np.asarray(fast[name])
        value = np.asarray(value)
        assert got.dtype == value.dtype and got.shape == value.shape, name
        assert got.tobytes() == value.tobytes(), name


def test_the_probe_sees_an_einsum_of_another_order(monkeypatch):
    """Where np.einsum adds a row's products in another order, the probe says so (and the reader keeps to NumPy)."""
    einsum = np.einsum

    def other_order(subscripts, a, b, **kwargs):
        if subscripts == "ij,ij->i" and a.shape[1:] == (3,):
            return (a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]) + a[:, 2] * b[:, 2]
        return einsum(subscripts, a, b, **kwargs)

    monkeypatch.setattr(np, "einsum", other_order)
    assert not kernel_matches.__wrapped__()
    table, bodies = _scene(1, m=200)
    kernel_matches.cache_clear()
    try:
        assert _text_snapshot(table, bodies, tensile="clip", walls={}, tensile_count=None) is None
    finally:
        kernel_matches.cache_clear()


@pytest.mark.parametrize("threads", [False, True])
def test_the_kernel_hands_the_unusual_to_numpy(threads, monkeypatch):
    """An id that is not a body, or two boundaries in one interaction: None (the NumPy way names the error)."""
    import granstat_yade.reader as reader

    monkeypatch.setattr(reader, "PARALLEL_ROWS", 0 if threads else 1 << 62)
    table, bodies = _scene(0, m=50)
    for column, value in (("id1", 1e6), ("id2", float(bodies.ids[0]))):
        other = {name: values.copy() for name, values in table.items()}
        other[column][7] = value
        other["id1"][7] = bodies.ids[1] if column == "id2" else value
        assert _text_snapshot(other, bodies, tensile="clip", walls={}, tensile_count=None) is None
    missing = {name: values for name, values in table.items() if name != "cp_z"}
    assert _text_snapshot(missing, bodies, tensile="clip", walls={}, tensile_count=None) is None


def test_the_bodies_thread_gives_the_serial_reading(tmp_path, monkeypatch):
    """The bodies read by a thread (forced here for the small fixture): the dataset of the reading without the
    thread, and a later reading of another file changes nothing in an earlier dataset."""
    import shutil

    import granstat as gs
    import granstat_yade.reader as reader
    from helpers import TESTS

    base = str(TESTS / "data" / "yade" / "yade_settled_s1")
    lines = open(base + "-interactions.txt").read().splitlines(keepends=True)
    rows = [line for line in lines if not line.startswith("#")]
    other = tmp_path / "o-interactions.txt"
    other.write_text("".join(line for line in lines if line.startswith("#")) + "".join(rows[::-1]))
    shutil.copy(base + "-bodies.txt", tmp_path / "o-bodies.txt")
    serial = gs.load(base + "-interactions.txt", source="yade")
    monkeypatch.setattr(reader, "THREAD_BYTES", 0)
    first = gs.load(base + "-interactions.txt", source="yade")
    kept = {name: first[name].values.copy() for name in first.data_vars}
    second = gs.load(other, source="yade")
    for name in first.data_vars:
        assert first[name].values.tobytes() == kept[name].tobytes() == serial[name].values.tobytes(), name
    assert second["normal_force"].values.tobytes() == serial["normal_force"].values[::-1].tobytes()


def test_the_interactions_error_comes_first_with_the_bodies_thread(tmp_path, monkeypatch):
    """A bad interactions file and a bad bodies file: the interactions' error, as without the thread."""
    import granstat as gs
    import granstat_yade.reader as reader
    from granstat.errors import InputError

    (tmp_path / "b-interactions.txt").write_text("# id1 id2 fn_x fn_y fn_z\n0 1.5 1 2 3\n")
    (tmp_path / "b-bodies.txt").write_text("# id shape x y z radius mass vx vy vz Fx Fy Fz\n0 Sphere 1 2\n")
    monkeypatch.setattr(reader, "THREAD_BYTES", 0)
    with pytest.raises(InputError, match=r"b-interactions.txt:2: column 'id2': 1.5 is not a body id"):
        gs.load(tmp_path / "b-interactions.txt", source="yade")
    (tmp_path / "b-interactions.txt").write_text("# id1 id2 fn_x fn_y fn_z\n0 1 1 2 3\n")
    with pytest.raises(InputError, match="b-bodies.txt"):
        gs.load(tmp_path / "b-interactions.txt", source="yade")


def test_an_interactions_file_without_rows_is_a_snapshot_without_contacts(tmp_path):
    """(main raised ZeroDivisionError here: the (m, 3) view of a table of no rows.)"""
    import shutil

    import granstat as gs
    from helpers import TESTS

    base = str(TESTS / "data" / "yade" / "yade_settled_s1")
    header = [line for line in open(base + "-interactions.txt") if line.startswith("#")]
    (tmp_path / "e-interactions.txt").write_text("".join(header))
    shutil.copy(base + "-bodies.txt", tmp_path / "e-bodies.txt")
    ds = gs.load(tmp_path / "e-interactions.txt", source="yade")
    assert ds.sizes["contact"] == 0 and ds.sizes["snapshot"] == 1 and ds["normal_force"].dtype == np.float64
