"""granstat.network on packs whose answers are known by hand (issue 11).

Lattices with prescribed contact forces in equilibrium: a square lattice in a
box under a uniaxial load, a periodic hexagonal (triangular) lattice under
isotropic load, a periodic simple cubic lattice in 3D, a single vertical chain
between two walls, and a lattice with planted rattlers.
"""

import math

import numpy as np
import pytest
import xarray as xr

import granstat as gs
from granstat.network import _rattler_kernels

def val(x):
    """The one number in x (a scalar, or an array or DataArray of size 1)."""
    a = np.asarray(x)
    assert a.size == 1, a.shape
    return a.item()


SQ = 4  # square lattice: SQ x SQ disks of diameter 1


def _dataset(snapshots, particles, attrs=None):
    return gs.from_snapshots(snapshots, particles=particles, source="test", attrs=attrs or {})


def _contacts(pairs, vectors=True):
    """pairs: list of (i, j, branch (3,), force on i (3,), ft) -> snapshot mapping."""
    i = np.array([p[0] for p in pairs], dtype=np.int64)
    j = np.array([p[1] for p in pairs], dtype=np.int64)
    branch = np.array([p[2] for p in pairs], dtype=float).reshape(-1, 3)
    force = np.array([p[3] for p in pairs], dtype=float).reshape(-1, 3)
    unit = branch / np.linalg.norm(branch, axis=1)[:, None]
    fn = -np.einsum("ij,ij->i", force, unit)
    ft = np.linalg.norm(force + fn[:, None] * unit, axis=1)
    snap = {"normal_force": fn, "tangential_force": ft, "particle_i": i, "particle_j": j}
    if vectors:
        for a, c in enumerate("xyz"):
            snap[f"force_{c}"] = force[:, a]
            snap[f"branch_{c}"] = branch[:, a]
    return snap


def square_lattice(fv=2.0, fh=1.0, walls=True, extra=None, vectors=True):
    """SQ x SQ disks (r = 0.5) at (col + 1/2, row + 1/2) in the x-y plane, box [0, SQ]^2.

    Vertical contacts carry fv, horizontal ones fh; the walls close the load paths.
    """
    ids = np.arange(1, SQ * SQ + 1)
    x = (ids - 1) % SQ + 0.5
    y = (ids - 1) // SQ + 0.5
    pid = lambda col, row: row * SQ + col + 1  # noqa: E731
    pairs = []
    for row in range(SQ):
        for col in range(SQ):
            if col + 1 < SQ:
                pairs.append((pid(col, row), pid(col + 1, row), (1, 0, 0), (-fh, 0, 0)))
            if row + 1 < SQ:
                pairs.append((pid(col, row), pid(col, row + 1), (0, 1, 0), (0, -fv, 0)))
    if walls:
        for k in range(SQ):
            pairs.append((pid(k, 0), -1, (0, -0.5, 0), (0, fv, 0)))
            pairs.append((pid(k, SQ - 1), -2, (0, 0.5, 0), (0, -fv, 0)))
            pairs.append((pid(0, k), -3, (-0.5, 0, 0), (fh, 0, 0)))
            pairs.append((pid(SQ - 1, k), -4, (0.5, 0, 0), (-fh, 0, 0)))
    particles = {"particle_id": ids, "radius": np.full(ids.size, 0.5), "x": x, "y": y, "z": np.zeros(ids.size)}
    pairs = [p + (0.0,) for p in pairs]
    if extra:
        extra(pairs, particles)
    snap = _contacts(pairs, vectors)
    snap["box_volume"] = (val(SQ * SQ), {"units": "m^2", "long_name": "box area"})
    snap["applied_load"] = SQ * fv
    return _dataset([snap], particles)


def hexagonal_lattice(n=6, f=1.5):
    """A periodic triangular lattice (spacing 1, n x n sites), every contact carrying f."""
    a1, a2 = np.array([1.0, 0.0, 0.0]), np.array([0.5, math.sqrt(3) / 2, 0.0])
    ids = np.arange(1, n * n + 1)
    site = lambda u, v: (v % n) * n + (u % n) + 1  # noqa: E731
    pairs = []
    for v in range(n):
        for u in range(n):
            for du, dv, vec in ((1, 0, a1), (0, 1, a2), (-1, 1, a2 - a1)):
                pairs.append((site(u, v), site(u + du, v + dv), vec, -f * vec, 0.0))
    pos = np.array([(u * a1 + v * a2) for v in range(n) for u in range(n)])
    particles = {"particle_id": ids, "radius": np.full(ids.size, 0.5), "x": pos[:, 0], "y": pos[:, 1],
                 "z": np.zeros(ids.size)}
    snap = _contacts(pairs)
    area = n * n * math.sqrt(3) / 2
    return _dataset([snap], particles), area


def cubic_lattice(n=4, forces=(1.0, 2.0, 3.0)):
    """A periodic simple cubic lattice (spacing 1, r = 0.5) with force forces[a] on the bonds along axis a."""
    ids = np.arange(1, n**3 + 1)
    site = lambda a, b, c: ((c % n) * n + (b % n)) * n + (a % n) + 1  # noqa: E731
    pairs = []
    for c in range(n):
        for b in range(n):
            for a in range(n):
                for axis in range(3):
                    step = [0, 0, 0]
                    step[axis] = 1
                    vec = np.array(step, dtype=float)
                    pairs.append((site(a, b, c), site(a + step[0], b + step[1], c + step[2]), vec,
                                  -forces[axis] * vec, 0.0))
    grid = np.array([(a, b, c) for c in range(n) for b in range(n) for a in range(n)], dtype=float)
    particles = {"particle_id": ids, "radius": np.full(ids.size, 0.5), "x": grid[:, 0], "y": grid[:, 1],
                 "z": grid[:, 2]}
    snap = _contacts(pairs)
    snap["box_volume"] = (val(n**3), {"units": "m^3", "long_name": "box volume"})
    return _dataset([snap], particles)


def chain(n=5, f=2.0):
    """n spheres (d = 1) stacked on z between the bottom wall (z = 0) and the top wall (z = n)."""
    ids = np.arange(1, n + 1)
    pairs = [(k, k + 1, (0, 0, 1), (0, 0, -f), 0.0) for k in range(1, n)]
    pairs += [(1, -1, (0, 0, -0.5), (0, 0, f), 0.0), (n, -2, (0, 0, 0.5), (0, 0, -f), 0.0)]
    particles = {"particle_id": ids, "radius": np.full(n, 0.5), "x": np.zeros(n), "y": np.zeros(n),
                 "z": ids - 0.5}
    snap = _contacts(pairs)
    return _dataset([snap], particles, attrs={"spatial_axes": "x y z"})


# -- coordination and rattlers ----------------------------------------------------------

def test_square_lattice_coordination_is_four_with_walls_and_no_rattlers():
    ds = square_lattice()
    co = gs.network.coordination(ds)
    assert co["contacts"].dims == ("snapshot", "particle")
    assert np.all(co["contacts"].values == 4)
    assert val(co.z_mean) == 4.0 and val(co.z_backbone) == 4.0
    assert val(co.zmin) == 3  # frictionless (tangential forces all 0), d = 2: d + 1
    assert not co.rattler.values.any()
    assert val(co.coordination_distribution.sel(coordination_number=4)) == 1.0
    without = square_lattice(walls=False)
    z = gs.network.coordination(without)["contacts"].values[0]
    assert z.sum() == 2 * 2 * SQ * (SQ - 1)  # each pair counted on both particles
    assert sorted(set(z)) == [2, 3, 4]


def _plant(pairs, particles):
    """An isolated sphere (100), one with one contact (101 on particle 1), two touching only each other (102, 103)."""
    for name, values in (("particle_id", [100, 101, 102, 103]), ("radius", [0.5] * 4),
                         ("x", [10.0, 0.5, 20.0, 21.0]), ("y", [10.0, -0.5, 20.0, 20.0]), ("z", [0.0] * 4)):
        particles[name] = np.concatenate([particles[name], values])
    pairs.append((1, 101, (0, -1, 0), (0, 0.1, 0), 0.0))
    pairs.append((102, 103, (1, 0, 0), (-0.1, 0, 0), 0.0))


def test_planted_rattlers_are_found_and_only_they():
    ds = square_lattice(extra=_plant)
    co = gs.network.coordination(ds)
    ids = co.particle_id.values
    rattlers = set(ids[co.rattler.values[0]])
    assert rattlers == {100, 101, 102, 103}
    assert co["contacts"].values[0][ids == 1] == 5  # 4 + the one-contact rattler
    assert co["backbone_contacts"].values[0][ids == 1] == 4
    assert val(co.z_backbone) == 4.0
    assert val(co.rattler_fraction) == pytest.approx(4 / (SQ * SQ + 4))
    n_c = val(ds.contact_count[0])
    assert val(co.rattler_contact_fraction) == pytest.approx(2 / n_c)
    assert "zmin = 3" in co.attrs["rattler_criterion"]
    # zmin = 2 (the frictional criterion): the same four
    co2 = gs.network.coordination(ds, zmin=2)
    assert set(ids[co2.rattler.values[0]]) == {100, 101, 102, 103}
    # zmin = 5: everything goes (a lattice particle has 4 contacts)
    assert gs.network.coordination(ds, zmin=5).rattler.values.all()
    # the backbone's dataset: the rattlers' contacts left out, the counts follow
    bb = gs.network.backbone(ds, zmin=3)
    assert int(bb.contact_count.sum()) == bb.sizes["contact"] < ds.sizes["contact"]
    assert not set(bb.particle_i.values) & {100, 101, 102, 103} and not set(bb.particle_j.values) & {100, 101, 102, 103}
    assert "zmin = 3" in bb.attrs["rattler_criterion"]
    # what the fit's "kept N of M contacts" counts against: the counts before, and the zmin used
    assert (bb.contact_count_with_rattlers.values == ds.contact_count.values).all()
    assert (bb.rattler_zmin.values == 3).all()
    gs.validate(bb)
    assert (gs.network.backbone(bb, zmin=3).contact_count_with_rattlers.values == ds.contact_count.values).all()


def test_rattler_removal_is_iterative_along_a_dangling_chain():
    def dangle(pairs, particles):
        for name, values in (("particle_id", [200, 201, 202]), ("radius", [0.5] * 3),
                             ("x", [-0.5, -1.5, -2.5]), ("y", [0.5] * 3), ("z", [0.0] * 3)):
            particles[name] = np.concatenate([particles[name], values])
        pairs += [(1, 200, (-1, 0, 0), (0.1, 0, 0), 0.0), (200, 201, (-1, 0, 0), (0.1, 0, 0), 0.0),
                  (201, 202, (-1, 0, 0), (0.1, 0, 0), 0.0)]
    ds = square_lattice(extra=dangle)
    co = gs.network.coordination(ds, zmin=2)
    ids = co.particle_id.values
    assert set(ids[co.rattler.values[0]]) == {200, 201, 202}  # 202 has 1 contact, then 201, then 200


def test_rattler_kernel_matches_the_reference_sweep(rng):
    for trial in range(20):
        n_p = val(rng.integers(5, 60))
        n_c = val(rng.integers(0, 3 * n_p))
        i = rng.integers(0, n_p, n_c)
        j = rng.integers(-1, n_p, n_c)
        j = np.where(j == i, -1, j)  # walls (-1) and distinct pairs
        zmin = val(rng.integers(1, 5))
        contacts = np.zeros(n_p, np.int64)
        backbone = np.zeros(n_p, np.int64)
        rattler = np.zeros(n_p, bool)
        keep = np.zeros(n_c, bool)
        _rattler_kernels.remove_rattlers(n_p, i, j, zmin, contacts, backbone, rattler, keep, np.empty(n_p, np.int64),
                                 np.empty(n_p + 1, np.int64), np.empty(2 * n_c, np.int64), np.empty(n_p, np.int64))
        ref_rattler, ref_keep = _rattler_kernels.remove_rattlers_reference(n_p, i, j, zmin)
        np.testing.assert_array_equal(rattler, ref_rattler)
        np.testing.assert_array_equal(keep, ref_keep)
        assert np.all(backbone[~rattler] >= zmin)


def test_frictional_data_default_zmin_is_two():
    ds = square_lattice()
    ds["tangential_force"].values[:] = 0.01
    co = gs.network.coordination(ds)
    assert val(co.zmin) == 2 and "2 with friction" in co.attrs["rattler_criterion"]


def test_single_chain_3d():
    ds = chain(n=5, f=2.0)
    co = gs.network.coordination(ds)
    assert np.all(co["contacts"].values == 2)
    assert val(co.zmin) == 4  # frictionless 3D: d + 1 -- a frictionless chain is all rattlers
    assert co.rattler.values.all() and np.isnan(val(co.z_backbone))
    assert not gs.network.coordination(ds, zmin=2).rattler.values.any()
    sigma = gs.network.stress(ds, volume=5.0)
    assert sigma.dims == ("snapshot", "row", "column") and list(sigma.row.values) == ["x", "y", "z"]
    assert sigma.attrs["units"] == "Pa"
    # sum l f along the chain: 4 pair contacts of length 1 and 2 wall halves of 0.5: 5 f
    assert val(sigma.sel(row="z", column="z")) == pytest.approx(5 * 2.0 / 5.0)
    assert val(abs(sigma).sum()) == pytest.approx(2.0)
    orient = gs.network.orientation(ds, bins=3, walls=True)
    assert val(orient["count"].values[0, 0]) == 6  # every contact vertical: angle 0 from the vertical


# -- stress ------------------------------------------------------------------------------

def test_square_lattice_stress_is_the_applied_load():
    fv, fh = 2.0, 1.0
    ds = square_lattice(fv, fh)
    sigma = gs.network.stress(ds)
    assert sigma.attrs["units"] == "N/m" and list(sigma.row.values) == ["x", "y"]
    s = sigma.values[0]
    # sigma_yy = load on the top wall / width = SQ fv / SQ; sigma_xx = fh
    assert s[1, 1] == pytest.approx(val(ds.applied_load[0]) / SQ)
    assert s[0, 0] == pytest.approx(fh)
    assert s[0, 1] == 0.0 and s[1, 0] == 0.0
    pairs = gs.network.stress(ds, walls=False).values[0]
    assert pairs[1, 1] == pytest.approx(fv * (SQ - 1) / SQ)
    p = gs.network.principal_stresses(sigma)
    assert val(p.pressure) == pytest.approx((fv + fh) / 2)
    assert val(p.q_over_p) == pytest.approx((fv - fh) / (fv + fh))
    np.testing.assert_allclose(np.abs(p.principal_direction.values[0, 0]), [0, 1])  # most compressive: y


def test_stress_with_tangential_forces_and_without_vectors():
    ds = square_lattice()
    # a frictionless dataset without force vectors: made from -F_n l/|l|
    bare = square_lattice(vectors=False)
    np.testing.assert_allclose(gs.network.stress(bare).values, gs.network.stress(ds).values, atol=1e-12)
    # tangential forces: a shear on the horizontal contacts (force on i along -y) adds sigma_xy
    sheared = ds.copy(deep=True)
    horizontal = sheared.branch_x.values > 0.5
    sheared.force_y.values[horizontal] = -0.25
    sheared.tangential_force.values[horizontal] = 0.25
    s = gs.network.stress(sheared, walls=False).values[0]
    n_h = SQ * (SQ - 1)
    assert s[0, 1] == pytest.approx(-(1.0 * -0.25) * n_h / SQ**2)  # -(1/V) sum l_x f_y
    assert s[1, 0] == 0.0
    # without the vectors, tangential forces cannot be placed
    bare_t = square_lattice(vectors=False)
    bare_t.tangential_force.values[:] = 0.1
    with pytest.raises(gs.InputError, match="force_x"):
        gs.network.stress(bare_t)


def test_hexagonal_lattice_isotropic_fabric_and_pressure():
    f = 1.5
    ds, area = hexagonal_lattice(f=f)
    co = gs.network.coordination(ds)
    assert np.all(co["contacts"].values == 6)
    fab = gs.network.fabric(ds).values[0]
    np.testing.assert_allclose(fab, np.eye(2) / 2, atol=1e-12)
    assert np.trace(fab) == pytest.approx(1.0)
    sigma = gs.network.stress(ds, volume=area).values[0]
    np.testing.assert_allclose(sigma, math.sqrt(3) * f * np.eye(2), atol=1e-12)
    an = gs.network.anisotropy(ds)
    assert val(an.anisotropy_contact) == pytest.approx(0.0, abs=1e-12)
    assert val(an.stress_force_fabric_error) == pytest.approx(0.0, abs=1e-12)


def test_square_lattice_fabrics_and_anisotropies():
    fv, fh = 2.0, 1.0
    ds = square_lattice(fv, fh)
    np.testing.assert_allclose(gs.network.fabric(ds).values[0], np.eye(2) / 2, atol=1e-12)
    chi_n = gs.network.fabric(ds, kind="normal_force").values[0]
    np.testing.assert_allclose(chi_n, np.diag([fh, fv]) / (fv + fh), atol=1e-12)
    np.testing.assert_allclose(gs.network.fabric(ds, kind="tangential_force").values[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(gs.network.fabric(ds, kind="branch").values[0], np.eye(2) / 2, atol=1e-12)
    an = gs.network.anisotropy(ds)
    assert val(an.anisotropy_contact) == pytest.approx(0.0, abs=1e-12)
    assert val(an.anisotropy_normal_force) == pytest.approx(2 * (fv - fh) / (fv + fh))
    assert val(an.direction_normal_force) == pytest.approx(90.0)
    # first-order q/p from the anisotropies equals the pairs' q/p here
    pairs = gs.network.principal_stresses(gs.network.stress(ds, walls=False))
    assert val(an.q_over_p_fabric) == pytest.approx(val(pairs.q_over_p))
    with pytest.raises(gs.InputError, match="kind"):
        gs.network.fabric(ds, kind="stress")


def test_cubic_lattice_3d_stress_fabric_and_particle_stress():
    forces = (1.0, 2.0, 3.0)
    ds = cubic_lattice(forces=forces)
    assert gs.network.spatial_axes(ds) == ("x", "y", "z")
    np.testing.assert_allclose(gs.network.fabric(ds).values[0], np.eye(3) / 3, atol=1e-12)
    sigma = gs.network.stress(ds)
    assert sigma.attrs["units"] == "Pa"
    np.testing.assert_allclose(sigma.values[0], np.diag(forces), atol=1e-12)
    ps = gs.network.particle_stress(ds)
    assert ps.dims == ("snapshot", "particle", "row", "column")
    vp = 4 / 3 * math.pi * 0.5**3
    np.testing.assert_allclose(ps.values[0, 0], np.diag(forces) * 2 * 0.5 / vp, atol=1e-12)
    # sum_p V_p sigma_p = sigma V (no walls, no body forces)
    np.testing.assert_allclose((ps.values[0] * vp).sum(axis=0), sigma.values[0] * 64, atol=1e-9)
    p = gs.network.principal_stresses(sigma)
    q = math.sqrt(1.5 * np.sum((np.diag(forces) - 2.0 * np.eye(3)) ** 2))
    assert val(p.deviatoric_stress) == pytest.approx(q)
    orient = gs.network.orientation(ds, bins=2)
    assert orient.attrs["angle_convention"].startswith("angle from the vertical")
    # a third of the bonds point up (bin near 0 deg), two thirds lie flat (bin near 90 deg)
    np.testing.assert_allclose(orient.contact_fraction.values[0], [1 / 3, 2 / 3])


def test_particle_stress_2d_sums_to_the_pack_stress_with_walls():
    ds = square_lattice()
    ps = gs.network.particle_stress(ds)
    assert ps.attrs["units"] == "N/m"
    area = math.pi * 0.25
    total = (ps.values[0] * area).sum(axis=0)
    np.testing.assert_allclose(total, gs.network.stress(ds).values[0] * SQ * SQ, atol=1e-12)


# -- strong/weak, orientation, walls, mobilization ----------------------------------------

def test_strong_and_weak_networks_of_the_square_lattice():
    fv, fh = 2.0, 1.0
    sw = gs.network.strong_weak(square_lattice(fv, fh))
    strong, weak = sw.sel(network="strong"), sw.sel(network="weak")
    assert val(strong.contact_fraction) == 0.5 and val(weak.contact_fraction) == 0.5
    assert val(strong.pressure_share) == pytest.approx(fv / (fv + fh))
    assert val(strong.pressure_share + weak.pressure_share) == pytest.approx(1.0)
    assert val(strong.q_over_p) == pytest.approx(1.0)  # uniaxial: only vertical contacts
    assert val(strong.anisotropy_contact) == pytest.approx(2.0)  # all contacts along one direction
    assert val(strong.direction_contact) == pytest.approx(90.0)
    np.testing.assert_allclose(strong.fabric.values[0], [[0, 0], [0, 1]], atol=1e-12)  # all vertical
    np.testing.assert_allclose(weak.fabric.values[0], [[1, 0], [0, 0]], atol=1e-12)  # all horizontal


def test_principal_directions_of_particle_stresses():
    """What the force chains build on: the most compressive direction of each particle's stress."""
    ps = gs.network.particle_stress(square_lattice(2.0, 1.0))
    principal = gs.network.principal_stresses(ps)
    assert principal.principal_stress.dims == ("snapshot", "particle", "principal")
    assert "particle_id" in principal.coords
    np.testing.assert_allclose(np.abs(principal.principal_direction.values[0, :, 0]), [[0, 1]] * SQ * SQ,
                               atol=1e-12)
    area = math.pi * 0.25
    # each particle: two vertical contacts of fv at lever 0.5, two horizontal of fh
    np.testing.assert_allclose(principal.principal_stress.values[0], [[2 * 0.5 * 2.0 / area,
                                                                        2 * 0.5 * 1.0 / area]] * SQ * SQ)


def test_orientation_of_the_square_lattice():
    ds = square_lattice(2.0, 1.0)
    orient = gs.network.orientation(ds, bins=4)
    # bins [0,45) [45,90) [90,135) [135,180): horizontal contacts at 0, vertical ones at 90
    np.testing.assert_array_equal(orient["count"].values[0], [SQ * (SQ - 1), 0, SQ * (SQ - 1), 0])
    assert orient.mean_normal_force.values[0, 0] == pytest.approx(1.0)
    assert orient.mean_normal_force.values[0, 2] == pytest.approx(2.0)
    assert orient.contact_density.attrs["units"] == "1/degree"
    density = orient.force_density.values[0, 2]
    assert np.nansum(density * np.diff(np.linspace(0, 4, 17))) == pytest.approx(1.0)


def test_walls_carry_the_load():
    fv, fh = 2.0, 1.0
    w = gs.network.walls(square_lattice(fv, fh))
    assert list(w.wall.values) == ["bottom", "top", "left", "right", "front", "back", "other"]
    np.testing.assert_array_equal(w.contacts.values[0], [SQ, SQ, SQ, SQ, 0, 0, 0])
    np.testing.assert_allclose(w.normal_load.values[0], [SQ * fv, SQ * fv, SQ * fh, SQ * fh, 0, 0, 0])
    assert val(w.force_y.sel(wall="bottom")) == pytest.approx(SQ * fv)  # pushes the particles up
    assert val(w.force_y.sel(wall="top")) == pytest.approx(-SQ * fv)
    assert val(w.force_x.sel(wall="left")) == pytest.approx(SQ * fh)
    assert np.all(w.force_z.values == 0.0)


def test_friction_mobilization():
    ds = square_lattice()
    ratio = np.tile([0.0, 0.5, 1.0], ds.sizes["contact"] // 3 + 1)[: ds.sizes["contact"]]
    ds["tangential_force"].values[:] = ratio * 0.3 * ds.normal_force.values
    mob = gs.network.mobilization(ds, mu=0.3)
    np.testing.assert_allclose(mob.mobilization.values, ratio)
    assert val(mob.sliding_fraction) == pytest.approx(np.mean(ratio == 1.0))
    assert val(mob.mean_mobilization) == pytest.approx(ratio.mean())
    with pytest.raises(gs.InputError, match="mu"):
        gs.network.mobilization(ds)  # no friction attribute
    ds.attrs["friction"] = 0.3
    assert val(gs.network.mobilization(ds).sliding_fraction) == val(mob.sliding_fraction)


# -- the small-force exponent --------------------------------------------------------------

@pytest.mark.parametrize("theta", [0.0, 0.5, 1.5])
def test_small_force_exponent_recovers_a_power_law(theta, rng):
    f = 2.0 * rng.uniform(size=40000) ** (1 / (1 + theta))  # P(f) ~ f^theta on [0, 2]
    est = gs.network.power_law_exponent(f, fraction=0.1)
    assert est["n_used"] == 4000
    assert abs(est["theta"] - theta) < 4 * est["theta_stderr"]
    assert est["theta_stderr"] == pytest.approx((1 + theta) / math.sqrt(4000), rel=0.1)
    # a fixed range gives the same within errors
    fixed = gs.network.power_law_exponent(f, fmax=0.5)
    assert abs(fixed["theta"] - theta) < 4 * fixed["theta_stderr"]


def test_small_force_exponent_dataset_and_empty_input():
    est = gs.network.power_law_exponent(np.array([1.0, 2.0]))
    assert math.isnan(est["theta"]) and est["n_used"] == 0
    out = gs.network.small_force_exponent(square_lattice(extra=_plant), fmax=2.0, min_forces=3)
    assert out.theta.attrs["units"] == "1" and "zmin" in out.attrs["rattler_criterion"]


# -- summary, bad input, empty snapshots ---------------------------------------------------

def test_summary_of_the_square_lattice():
    fv, fh = 2.0, 1.0
    s = gs.network.summary(square_lattice(fv, fh))
    assert val(s.z_mean) == 4.0 and val(s.rattler_fraction) == 0.0
    assert val(s.pressure) == pytest.approx((fv + fh) / 2)
    assert val(s.q_over_p) == pytest.approx((fv - fh) / (fv + fh))
    assert val(s.strong_contact_fraction) == 0.5
    assert val(s.load_top) == pytest.approx(SQ * fv)
    for name, variable in s.data_vars.items():
        assert "units" in variable.attrs and "long_name" in variable.attrs, name
    assert "friction" in s.attrs["skipped"]
    assert "sliding_fraction" not in s


def test_empty_and_wall_only_snapshots_give_nan_and_zero_counts():
    ds = square_lattice()
    empty = {"normal_force": np.zeros(0), "particle_i": np.zeros(0, np.int64), "particle_j": np.zeros(0, np.int64),
             "box_volume": (16.0, {"units": "m^2", "long_name": "box area"})}
    for c in "xyz":
        empty[f"force_{c}"] = np.zeros(0)
        empty[f"branch_{c}"] = np.zeros(0)
    wall_only = {"normal_force": np.array([1.0]), "particle_i": np.array([1]), "particle_j": np.array([-1]),
                 "box_volume": (16.0, {"units": "m^2", "long_name": "box area"}),
                 "force_x": np.zeros(1), "force_y": np.ones(1), "force_z": np.zeros(1),
                 "branch_x": np.zeros(1), "branch_y": np.array([-0.5]), "branch_z": np.zeros(1)}
    first = {name: ds[name].values for name in ds.data_vars if ds[name].dims == ("contact",)
             and name != "snapshot_index"}
    first["box_volume"] = (16.0, {"units": "m^2", "long_name": "box area"})
    particles = {"particle_id": ds.particle_id.values, "radius": ds.radius.values, "x": ds.x.values,
                 "y": ds.y.values, "z": ds.z.values}
    both = gs.from_snapshots([first, empty, wall_only], particles=particles, source="test")
    s = gs.network.summary(both)
    assert list(s.contact_count.values) == [ds.sizes["contact"], 0, 1]
    assert np.isnan(val(s.pressure[1])) and np.isnan(val(s.anisotropy_contact[1]))
    assert np.isnan(val(s.anisotropy_contact[2]))  # no particle pair
    assert val(s.pressure[0]) == pytest.approx(1.5)
    co = gs.network.coordination(both)
    assert np.all(co["contacts"].values[1] == 0) and co.rattler.values[1].all()
    assert np.isnan(gs.network.stress(both, walls=False).values[2]).all()
    assert np.isnan(gs.network.fabric(both).values[1]).all()


def test_bad_input_names_what_is_missing():
    no_positions = square_lattice(vectors=False).drop_vars(["x", "y", "z"])
    with pytest.raises(gs.InputError, match="branch"):
        gs.network.stress(no_positions)
    ds = square_lattice()
    for volume in (0.0, -1.0, np.inf):
        with pytest.raises(gs.InputError, match="volume"):
            gs.network.stress(ds, volume=volume)
    with pytest.raises(gs.InputError, match="box_volume"):
        gs.network.stress(ds.drop_vars("box_volume"), volume="box")
    with pytest.raises(gs.InputError, match="volume"):
        gs.network.stress(ds, volume="convex")
    nan_force = ds.copy(deep=True)
    nan_force.force_x.values[3] = np.nan
    with pytest.raises(gs.InputError, match="NaN force"):
        gs.network.stress(nan_force)
    with pytest.raises(gs.InputError, match="particle ids"):
        gs.network.coordination(ds.drop_vars(["particle_i", "particle_j"]).drop_vars("particle_id"))
    with pytest.raises(gs.InputError, match="radius"):
        gs.network.particle_stress(ds.drop_vars("radius"))
    with pytest.raises(gs.InputError, match="zmin"):
        gs.network.coordination(ds, zmin=1.5)
    ids_only = square_lattice(vectors=False).drop_vars(["x", "y", "z"])  # frictionless, dimension unknown
    with pytest.raises(gs.InputError, match="give zmin"):
        gs.network.coordination(ids_only)
    assert gs.network.coordination(ids_only, zmin=3)["contacts"].values.min() == 4
    s = gs.network.summary(no_positions, zmin=3)  # what can be computed is, the rest is named
    assert "z_mean" in s and "pressure" not in s and "branch" in s.attrs["skipped"]


def test_validate_refuses_half_vectors_and_infinities():
    ds = square_lattice()
    with pytest.raises(gs.InputError, match="force_z"):
        gs.validate(ds.drop_vars("force_z"))
    bad = ds.copy(deep=True)
    bad.branch_x.values[0] = np.inf
    with pytest.raises(gs.InputError, match="infinite"):
        gs.validate(bad)
    bad = ds.copy(deep=True)
    bad["box_volume"].values[0] = -1.0
    with pytest.raises(gs.InputError, match="box_volume"):
        gs.validate(bad)


def test_network_outputs_round_trip_through_netcdf(tmp_path):
    s = gs.network.summary(square_lattice())
    s.to_netcdf(tmp_path / "summary.nc")
    back = xr.open_dataset(tmp_path / "summary.nc").load()
    xr.testing.assert_allclose(back, s)


def test_csv_vector_columns(tmp_path):
    """The csv source reads force_x/y/z (in `units`) and branch_x/y/z (m): the square lattice's contacts."""
    ds = square_lattice()
    lines = ["F,particle_i,particle_j,fx,fy,fz,branch_x,branch_y,branch_z"]
    for c in range(ds.sizes["contact"]):
        row = [ds[n].values[c] for n in ("normal_force", "particle_i", "particle_j", "force_x", "force_y",
                                          "force_z", "branch_x", "branch_y", "branch_z")]
        lines.append(",".join(str(v) for v in row))
    path = tmp_path / "lattice.csv"
    path.write_text("\n".join(lines) + "\n")
    read = gs.load(path, source="csv", units="kN")
    np.testing.assert_allclose(read.force_y.values, 1000 * ds.force_y.values)
    np.testing.assert_allclose(read.branch_x.values, ds.branch_x.values)
    sigma = gs.network.stress(read, volume=SQ * SQ)
    assert val(sigma.sel(row="y", column="y")) == pytest.approx(1000 * 2.0)  # 2 kN per unit length
    half = tmp_path / "half.csv"
    half.write_text("F,fx,fy\n1,0,1\n")
    with pytest.raises(gs.InputError, match="force_z"):
        gs.load(half, source="csv")


def test_find_rattlers_on_bare_arrays_matches_the_reference_sweep():
    from granstat.network._rattler_kernels import remove_rattlers_reference

    rng = np.random.default_rng(3)
    for _ in range(10):
        n = 40
        i = rng.integers(0, n, 90)
        j = np.where(rng.random(90) < 0.2, -1, rng.integers(0, n, 90))
        j = np.where(j == i, -1, j)
        rattler, keep = gs.network.find_rattlers(n, i, j, 3)
        expected, expected_keep = remove_rattlers_reference(n, i, j, 3)
        np.testing.assert_array_equal(rattler, expected)
        np.testing.assert_array_equal(keep, expected_keep)
    with pytest.raises(gs.InputError, match="particle rows"):
        gs.network.find_rattlers(3, np.array([0]), np.array([5]), 2)
    with pytest.raises(gs.InputError, match="same length"):
        gs.network.find_rattlers(3, np.array([0, 1]), np.array([2]), 2)


def test_a_snapshot_without_contacts_in_a_series_has_its_chains_and_summary():
    """Found by running every network function on a series whose middle snapshot has no contact: force_chains (and
    `granstat network --chains`) reached its numba kernel with object arrays (a TypingError)."""
    rng = np.random.default_rng(0)
    n = 30
    snapshots = []
    for k, m in enumerate([40, 0, 40]):
        i = rng.integers(1, n, m)
        j = np.where(i % (n - 1) + 1 == i, (i + 1) % (n - 1) + 1, i % (n - 1) + 1)
        snapshots.append({"normal_force": rng.exponential(1.0, m), "particle_i": i, "particle_j": j,
                          "applied_load": 10.0 * k})
    particles = {"particle_id": np.arange(1, n + 1), "radius": np.full(n, 0.005), "x": rng.random((3, n)),
                 "y": rng.random((3, n)), "z": np.zeros((3, n))}
    ds = gs.from_snapshots(snapshots, source="test", particles=particles)
    chains = gs.network.force_chains(ds)
    assert chains.n_chains.values[1] == 0 and chains.n_chains.values[0] >= 1
    summary = gs.network.summary(ds, chains=True)
    assert summary.sizes["snapshot"] == 3


def test_the_sample_and_tensor_functions_refuse_a_dataset_by_name():
    ds = gs.from_snapshots([{"normal_force": np.ones(20), "particle_i": np.arange(1, 21),
                             "particle_j": np.arange(2, 22)}], source="test")
    with pytest.raises(gs.InputError, match="not a contact dataset: pass ds.normal_force.values"):
        gs.network.power_law_exponent(ds)
    with pytest.raises(gs.InputError, match="fraction must be a number"):
        gs.network.power_law_exponent(np.ones(50), fraction="a")
    with pytest.raises(gs.InputError, match=r"tensor must be a DataArray .* got Dataset"):
        gs.network.principal_stresses(ds)
