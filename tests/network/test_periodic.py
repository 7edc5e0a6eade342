"""Periodic boxes: a pack split across each periodic face gives the network numbers of the same pack unsplit.

The pack is a jittered cubic lattice of overlapping spheres with random
contact forces (normal along the line of centres, a tangential part), in the
middle of a box periodic along x, y and z.  Shifting it by half the box along
one axis and wrapping the centres (and contact points) into the box splits it
across that face: every branch vector, lever arm, contact point, pair
distance and chain then crosses the face, and only the minimum image keeps
the numbers.  The dataset carries no branch vectors, so the network makes
them from the positions.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.dataset import from_snapshots, snapshot_box

N_SIDE = 5
RADIUS = 0.5e-3
SPACING = 0.99 * 2 * RADIUS
BOX = 10 * 2 * RADIUS  # 10 diameters per axis


def _pack(shift_axis: int | None = None, *, periodic=(True, True, True), plane: bool = False):
    """The pack (module docstring); ``plane``: a 2D pack in the x-z plane (y = 0), periodic along x only."""
    rng = np.random.default_rng(7)
    grid = np.stack(np.meshgrid(*[np.arange(N_SIDE)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    if plane:
        grid = grid[grid[:, 1] == 0]
        periodic = (True, False, False)
    centre = 0.5 * BOX - 0.5 * (N_SIDE - 1) * SPACING
    pos = centre + grid * SPACING + rng.uniform(-2e-6, 2e-6, size=grid.shape)
    n = pos.shape[0]
    index = {tuple(g): k for k, g in enumerate(grid)}
    pi, pj = [], []
    for k, g in enumerate(grid):
        for axis in range(3):
            other = tuple(g + np.eye(3, dtype=int)[axis])
            if other in index:
                pi.append(k)
                pj.append(index[other])
    pi, pj = np.asarray(pi), np.asarray(pj)
    branch = pos[pj] - pos[pi]
    distance = np.linalg.norm(branch, axis=1)
    unit = branch / distance[:, None]
    overlap = 2 * RADIUS - distance
    fn = rng.lognormal(0.0, 0.6, size=pi.size)
    tangent = np.cross(unit, rng.standard_normal((pi.size, 3)) * (np.array([0.0, 1.0, 0.0]) if plane else 1.0))
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    ft = 0.3 * fn * rng.uniform(size=pi.size)
    force = -fn[:, None] * unit + ft[:, None] * tangent  # on i, pushed away from j
    point = pos[pi] + (RADIUS - overlap / 2)[:, None] * unit
    if shift_axis is not None:  # split the pack across the faces normal to shift_axis
        pos = pos.copy()
        pos[:, shift_axis] = np.mod(pos[:, shift_axis] + 0.5 * BOX, BOX)
        point = point.copy()
        point[:, shift_axis] = np.mod(point[:, shift_axis] + 0.5 * BOX, BOX)
    snap = {"normal_force": fn, "tangential_force": ft, "particle_i": pi + 1, "particle_j": pj + 1,
            "overlap": overlap, "box_lower": np.zeros(3), "box_upper": np.full(3, BOX),
            "box_periodic": np.asarray(periodic)}
    for a, name in enumerate("xyz"):
        snap[f"force_{name}"] = force[:, a]
        snap[f"contact_{name}"] = point[:, a]
    if plane:
        pos[:, 1] = 0.0
        point[:, 1] = 0.0
        snap["force_y"] = np.zeros(pi.size)
        snap["contact_y"] = np.zeros(pi.size)
        snap["box_lower"], snap["box_upper"] = np.array([0.0, np.nan, 0.0]), np.array([BOX, np.nan, BOX])
    particles = {"particle_id": np.arange(1, n + 1), "radius": np.full(n, RADIUS), "mass": np.full(n, 1e-6),
                 "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}
    return from_snapshots([snap], particles=particles, source="test",
                          attrs={"spatial_axes": "x z"} if plane else None)


def _numbers(ds, axes=("x", "y", "z")):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chains = gs.network.force_chains(ds, min_stress=None)
        fields = gs.network.fields(ds, width=1.0)
        corr = gs.network.force_correlation(ds, max_distance=4.0)
    return {
        "z_mean": gs.network.coordination(ds).z_mean.values,
        "stress": gs.network.stress(ds, volume=BOX ** len(axes)).values,
        "particle_stress": gs.network.particle_stress(ds).values,
        "fabric": gs.network.fabric(ds).values,
        "chain": chains.chain.values,
        "chain_extent": chains.chain_extent.values,
        "fields_integral": fields.stress.sum(dim=axes).values * fields.attrs["cell_volume"],
        "correlation": corr.correlation.values,
        "pair_count": corr.pair_count.values,
    }


@pytest.fixture(scope="module")
def unsplit():
    return _numbers(_pack())


@pytest.mark.parametrize("axis", [0, 1, 2], ids=["x", "y", "z"])
def test_a_pack_split_across_a_periodic_face_gives_the_numbers_of_the_unsplit_pack(unsplit, axis):
    split = _pack(axis)
    pos = np.stack([split[a].values for a in "xyz"], axis=1)
    spread = np.ptp(pos[:, axis])
    assert spread > 0.8 * BOX  # really split: particles on both sides of the face
    got = _numbers(split)
    assert unsplit["chain"].max() >= 1  # chains to compare
    for name, value in unsplit.items():
        if name in ("chain", "pair_count", "z_mean"):
            np.testing.assert_array_equal(got[name], value, err_msg=name)
        else:
            scale = np.nanmax(np.abs(value))
            np.testing.assert_allclose(got[name], value, rtol=0, atol=1e-9 * scale, err_msg=name)


def test_a_2d_pack_split_across_its_periodic_face():
    """The x-z plane (the DEM's), periodic along x only: the k-d tree and the kernel mix periodic and bounded."""
    unsplit = _numbers(_pack(plane=True), ("x", "z"))
    split = _pack(0, plane=True)
    assert np.ptp(split.x.values) > 0.8 * BOX
    got = _numbers(split, ("x", "z"))
    assert unsplit["stress"].shape == (1, 2, 2) and unsplit["chain"].max() >= 1
    for name, value in unsplit.items():
        if name in ("chain", "pair_count", "z_mean"):
            np.testing.assert_array_equal(got[name], value, err_msg=name)
        else:
            np.testing.assert_allclose(got[name], value, rtol=0, atol=1e-9 * np.nanmax(np.abs(value)), err_msg=name)


def test_the_fields_integral_is_the_love_weber_sum_on_a_split_pack(unsplit):
    split = _pack(0)
    stress = gs.network.stress(split, volume=1.0).values[0]  # -sum l (x) f
    np.testing.assert_allclose(_numbers(split)["fields_integral"][0], stress, rtol=1e-10, atol=1e-12 * abs(stress).max())


def test_without_the_periodic_flags_the_split_pack_is_another_pack():
    """The same positions in a bounded box: the minimum image is off and the branch vectors span the box."""
    split = _pack(0, periodic=(False, False, False))
    assert snapshot_box(split, 0).periods().tolist() == [0.0, 0.0, 0.0]
    stress = gs.network.stress(split, volume=BOX**3).values
    unsplit = gs.network.stress(_pack(), volume=BOX**3).values
    assert not np.allclose(stress, unsplit, rtol=1e-3)


def test_the_box_helper_folds_differences_and_wraps_points():
    ds = _pack(0)
    box = snapshot_box(ds, 0)
    assert box.periodic.tolist() == [True, True, True]
    np.testing.assert_allclose(box.minimum_image(np.array([[0.9 * BOX, -0.6 * BOX, 0.2 * BOX]])),
                               [[-0.1 * BOX, 0.4 * BOX, 0.2 * BOX]])
    np.testing.assert_allclose(box.minimum_image(np.array([[0.9 * BOX, 0.0]]), ("x", "z")), [[-0.1 * BOX, 0.0]])
    np.testing.assert_allclose(box.wrap(np.array([[-0.25 * BOX, 1.5 * BOX, 0.5 * BOX]])),
                               [[0.75 * BOX, 0.5 * BOX, 0.5 * BOX]])
