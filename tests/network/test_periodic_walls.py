"""A pack periodic along one axis and walled along another: both halves of issue 22 at once.

The periodic kernel runs along the periodic axis and the boundary-corrected
kernel at the walls; the pack's volume takes the box along the periodic axis
and the walls along the other (``box_bounds`` reads the dataset's box); the
Janssen fit pools every side wall the data has, front and back included.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import granstat as gs

N = 12  # N x N unit disks, periodic in x (period N), bottom and top walls


def _strip(fv=2.0, fh=1.0, shift=0.0):
    """A uniform lattice: pairs across x = 0 / N joined by the period; ``shift`` moves it along x (wrapped)."""
    ids = np.arange(1, N * N + 1)
    col, row = (ids - 1) % N, (ids - 1) // N
    x = np.mod(col + 0.5 + shift, N)
    y = row + 0.5
    pid = lambda c, r: r * N + c + 1  # noqa: E731
    rows = []
    for r in range(N):
        for c in range(N):
            rows.append((pid(c, r), pid((c + 1) % N, r), (1, 0), (-fh, 0)))  # the last one across the face
            if r + 1 < N:
                rows.append((pid(c, r), pid(c, r + 1), (0, 1), (0, -fv)))
    for c in range(N):
        rows += [(pid(c, 0), -1, (0, -0.5), (0, fv)), (pid(c, N - 1), -2, (0, 0.5), (0, -fv))]
    force = np.array([r[3] for r in rows], dtype=float)
    snap = {"normal_force": np.linalg.norm(force, axis=1), "particle_i": np.array([r[0] for r in rows]),
            "particle_j": np.array([r[1] for r in rows]), "force_x": force[:, 0], "force_y": force[:, 1],
            "force_z": np.zeros(len(rows)),
            "box_lower": np.array([0.0, -5.0, np.nan]), "box_upper": np.array([float(N), N + 5.0, np.nan]),
            "box_periodic": np.array([True, False, False])}
    wall = snap["particle_j"] < 0  # the wall contacts' points: the centre plus the half-diameter
    for a, name in enumerate("xy"):
        point = np.full(len(rows), np.nan)
        centre = (x if a == 0 else y)[snap["particle_i"][wall] - 1]
        point[wall] = centre + np.array([r[2][a] for r in rows])[wall]
        snap[f"contact_{name}"] = point
    particles = {"particle_id": ids, "radius": np.full(ids.size, 0.5), "mass": np.ones(ids.size),
                 "x": x, "y": y, "z": np.zeros(ids.size)}
    return gs.from_snapshots([snap], particles=particles, source="test")


@pytest.mark.parametrize("shift", [0.0, 0.5 * N + 0.5])
@pytest.mark.parametrize("boundary", ["mirror", "truncate"])
def test_periodic_axis_and_walls_together_keep_a_uniform_field_and_its_integral(boundary, shift):
    ds = _strip(shift=shift)
    f = gs.network.fields(ds, width=1.0, boundary=boundary)
    assert f.attrs["periodic_axes"] == "x" and f.attrs["boundary"] == boundary
    np.testing.assert_allclose(f.attrs["bounds"], [0.0, 0.0, N, N], atol=1e-12)  # the box in x, the walls in y
    sigma = gs.network.stress(ds)
    assert sigma.attrs["volume"] == pytest.approx(N * N)
    assert sigma.attrs["volume_bounds"] == "x: periodic box; y: wall"
    moment = sigma.values[0] * sigma.attrs["volume"]
    total = f.stress.sum(("x", "y")).values[0] * f.attrs["cell_volume"]
    np.testing.assert_allclose(total, moment, rtol=1e-9, atol=1e-9 * np.abs(moment).max())
    np.testing.assert_allclose(f.density.sum(("x", "y")).values[0] * f.attrs["cell_volume"], N * N, rtol=1e-9)
    if boundary == "mirror":  # uniform across the periodic faces and up to the walls
        np.testing.assert_allclose(f.density.values[0], 1.0, rtol=2e-3)
        np.testing.assert_allclose(f.stress.values[0, ..., 1, 1], 2.0, rtol=1e-2)
        np.testing.assert_allclose(f.stress.values[0, ..., 0, 0], 1.0, rtol=1e-2)
    # split across the periodic face: the field of the unsplit strip, moved by the shift (13 cells of 0.5)
    unsplit = gs.network.fields(_strip(), width=1.0, boundary=boundary)
    cells = int(round(shift / f.attrs["spacing"][0]))
    for name in ("density", "stress"):
        np.testing.assert_allclose(f[name].values, np.roll(unsplit[name].values, cells, axis=1),
                                   rtol=1e-9, atol=1e-12)


def test_without_the_periodic_flag_the_strip_loses_its_images():
    ds = _strip()
    ds["box_periodic"][:] = 0
    f = gs.network.fields(ds, width=1.0, boundary="none")
    assert f.attrs["periodic_axes"] == ""
    assert f.density.values[0, 0, N // 2] < 0.75  # the kernel cut at x = 0: no images across the face


def _column(walls=("left", "right", "front", "back"), K=0.4, n_xy=4, n_z=10, mass=1.0, g=9.81):
    """A cubic column of unit spheres, vertical pair forces carrying the weight above, and side walls that
    press with K gamma h (gamma = m g per unit volume: the column fills its walls' box)."""
    ids = np.arange(1, n_xy * n_xy * n_z + 1)
    i = ids - 1
    cx, cy, cz = i % n_xy, (i // n_xy) % n_xy, i // (n_xy * n_xy)
    pos = np.stack([cx + 0.5, cy + 0.5, cz + 0.5], axis=1)
    pid = lambda a, b, c: c * n_xy * n_xy + b * n_xy + a + 1  # noqa: E731
    weight = mass * g
    rows = []  # (i, j, branch, force on i)
    for c in range(n_z - 1):
        for b in range(n_xy):
            for a in range(n_xy):
                load = (n_z - 1 - c) * weight
                rows.append((pid(a, b, c), pid(a, b, c + 1), (0, 0, 1), (0, 0, -load)))
    for b in range(n_xy):
        for a in range(n_xy):
            rows.append((pid(a, b, 0), -1, (0, 0, -0.5), (0, 0, n_z * weight)))
    side = {"left": (-3, 0, 0, (-0.5, 0, 0), (1, 0, 0)), "right": (-4, 0, n_xy - 1, (0.5, 0, 0), (-1, 0, 0)),
            "front": (-6, 1, 0, (0, -0.5, 0), (0, 1, 0)), "back": (-7, 1, n_xy - 1, (0, 0.5, 0), (0, -1, 0))}
    for name in walls:
        wid, axis, index, branch, normal = side[name]
        for k in np.flatnonzero([cx, cy][axis] == index):
            depth = n_z - pos[k, 2]  # below the top of the pack
            fn = K * weight * depth  # stress K gamma h on a unit face
            rows.append((ids[k], wid, branch, tuple(fn * np.asarray(normal))))
    branch = np.array([r[2] for r in rows], dtype=float)
    force = np.array([r[3] for r in rows], dtype=float)
    snap = {"normal_force": np.linalg.norm(force, axis=1), "particle_i": np.array([r[0] for r in rows]),
            "particle_j": np.array([r[1] for r in rows])}
    for a, name in enumerate("xyz"):
        snap[f"branch_{name}"] = branch[:, a]
        snap[f"force_{name}"] = force[:, a]
    particles = {"particle_id": ids, "radius": np.full(ids.size, 0.5), "mass": np.full(ids.size, mass),
                 "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}
    return gs.from_snapshots([snap], particles=particles, source="test")


def test_janssen_pools_the_front_and_back_walls():
    four = _column()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # lambda is not determined: K gamma h is Janssen's lambda -> infinity
        j4 = gs.network.janssen(four)
        j2 = gs.network.janssen(_column(walls=("left", "right")))
    assert j4.attrs["side_walls"] == "left, right, front, back"
    assert j2.attrs["side_walls"] == "left, right"
    assert j4.attrs["hydraulic_radius"] == pytest.approx(16.0 / (2 * (4 + 4)))  # A / P with four walls
    assert j2.attrs["hydraulic_radius"] == pytest.approx(16.0 / (2 * 4))
    assert int(j4.side_wall_contacts.values[0]) == 4 * 4 * 10
    for j in (j4, j2):
        assert j.janssen_K.values[0] == pytest.approx(0.4, rel=1e-3)
    profile = gs.network.wall_profile(four, "front")  # binned by depth, as the left wall
    left = gs.network.wall_profile(four, "left")
    np.testing.assert_allclose(profile.position.values, left.position.values)
    np.testing.assert_allclose(profile.normal_stress.values, left.normal_stress.values, rtol=1e-12)
    sigma = gs.network.stress(four)
    assert sigma.attrs["volume"] == pytest.approx(4 * 4 * 10)
    assert "y: wall" in sigma.attrs["volume_bounds"]
