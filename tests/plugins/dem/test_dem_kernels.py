"""The DEM's numba kernels against plain NumPy references."""

import math

import numpy as np
import pytest

from granstat_dem import _kernels as K
from granstat_dem import materials
from granstat_dem._kernels.contact_law import BLOCK
from granstat_dem.pack import Pack
from granstat_dem.simulation import Simulation

from helpers import needs_jit  # long time loops: minutes in pure Python (the NUMBA_DISABLE_JIT=1 job skips them)


def _random_scene(seed, n=40):
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.004, 0.006, n)
    pos = np.column_stack([rng.uniform(0.0, 0.08, n), rng.uniform(0.0, 0.08, n)])
    mass = 7900 * 4 / 3 * np.pi * r**3
    scene = Pack(pos, r, mass, 0.08, materials.STEEL, materials.STEEL, 0.05)
    return scene, rng


def test_neighbour_list_matches_brute_force():
    scene, _ = _random_scene(1, n=200)
    skin = 0.002
    n = scene.n_particles
    start = np.zeros(n + 1, dtype=np.int64)
    nbr = np.zeros(10 * n, dtype=np.int64)
    head = np.zeros(16, dtype=np.int64)  # too few cells on purpose: the grid must coarsen
    nxt = np.zeros(n, dtype=np.int64)
    npairs = K.build_neighbours(scene.position, scene.radius, skin, start, nbr, head, nxt)
    got = {(i, int(j)) for i in range(n) for j in nbr[start[i]:start[i + 1]]}
    d = np.hypot(*(scene.position[:, None, :] - scene.position[None, :, :]).transpose(2, 0, 1))
    lim = scene.radius[:, None] + scene.radius[None, :] + skin
    ii, jj = np.nonzero(np.triu(d < lim, 1))
    assert npairs == ii.size
    assert got == set(zip(ii.tolist(), jj.tolist()))
    for i in range(n):  # rows sorted (needed by the history merge)
        row = nbr[start[i]:start[i + 1]]
        assert np.all(np.diff(row) > 0)
    small = np.zeros(npairs - 1, dtype=np.int64)
    assert K.build_neighbours(scene.position, scene.radius, skin, start, small, head, nxt) == -npairs


def _reference_forces(sim, history_pair, history_wall):
    """NumPy re-implementation of the Hertz-Mindlin law of the kernels' docstring."""
    p = sim.params
    pos, vel, om, r, m = sim.pos, sim.vel, sim.omega, sim.radius, sim.mass
    n = r.size
    force = np.zeros((n, 2))
    torque = np.zeros(n)
    hist = {}
    dt = p[K.P_DT]

    def law(delta, reff, meff, estar, gstar, mu, rv, nvec, spin, old):
        a = math.sqrt(reff * delta)
        kn = 4 / 3 * estar * a
        eta = p[K.P_ALPHA] * math.sqrt(meff * kn)
        vn = rv @ nvec
        fn = max(kn * delta - eta * vn, 0.0)
        t = np.array([-nvec[1], nvec[0]])
        vt = rv @ t - spin
        spring = old + 8 * gstar * a * vt * dt
        ft = spring + p[K.P_TDAMP] * eta * vt
        if abs(ft) > mu * fn:
            ft = math.copysign(mu * fn, ft)
            spring = ft - p[K.P_TDAMP] * eta * vt
        return fn, ft, spring, t

    for i in range(n):
        for j in range(i + 1, n):
            dvec = pos[j] - pos[i]
            dist = np.hypot(*dvec)
            delta = r[i] + r[j] - dist
            if delta <= 0:
                continue
            nvec = dvec / dist
            fn, ft, spring, t = law(delta, r[i] * r[j] / (r[i] + r[j]), m[i] * m[j] / (m[i] + m[j]),
                                    p[K.P_EPP], p[K.P_GPP], p[K.P_MUPP], vel[j] - vel[i], nvec,
                                    om[i] * r[i] + om[j] * r[j], history_pair.get((i, j), 0.0))
            f = -fn * nvec + ft * t
            force[i] += f
            force[j] -= f
            torque[i] += r[i] * ft
            torque[j] += r[j] * ft
            hist[(i, j)] = spring
    w = sim.wall
    walls = [(0, r - (pos[:, 0] - w[K.W_LEFT]), (-1.0, 0.0), 0.0),
             (1, r - (w[K.W_RIGHT] - pos[:, 0]), (1.0, 0.0), 0.0),
             (2, r - (pos[:, 1] - w[K.W_BOTTOM]), (0.0, -1.0), 0.0),
             (3, r - (w[K.W_PISTON] - pos[:, 1]), (0.0, 1.0), w[K.W_PVEL])]
    wall_hist = np.zeros((n, K.N_WALL_SLOTS))
    piston = 0.0
    if sim.piston_x.size:  # the piston's spheres (R* and m* of two bodies, history column 3 + k % 2)
        walls = walls[:3]
        rp = w[K.W_PRADIUS]
        centre = w[K.W_PISTON] + rp
        for i in range(n):
            for k, xk in enumerate(sim.piston_x):
                dvec = np.array([xk, centre]) - pos[i]
                dist = np.hypot(*dvec)
                delta = r[i] + rp - dist
                if delta <= 0:
                    continue
                nvec = dvec / dist
                slot = 3 + k % 2
                fn, ft, spring, t = law(delta, r[i] * rp / (r[i] + rp), m[i] * w[K.W_PMASS] / (m[i] + w[K.W_PMASS]),
                                        p[K.P_EPW], p[K.P_GPW], p[K.P_MUPW], np.array([0.0, w[K.W_PVEL]]) - vel[i],
                                        nvec, om[i] * r[i], history_wall[i, slot])
                f = -fn * nvec + ft * t
                force[i] += f
                torque[i] += r[i] * ft
                wall_hist[i, slot] = spring
                piston -= f[1]
    for b, overlap, nvec, vz in walls:
        nvec = np.array(nvec)
        for i in np.flatnonzero(overlap > 0):
            fn, ft, spring, t = law(overlap[i], r[i], m[i], p[K.P_EPW], p[K.P_GPW], p[K.P_MUPW],
                                    np.array([0.0, vz]) - vel[i], nvec, om[i] * r[i], history_wall[i, b])
            f = -fn * nvec + ft * t
            force[i] += f
            torque[i] += r[i] * ft
            wall_hist[i, b] = spring
            if b == 3:
                piston -= f[1]
    return force, torque, hist, wall_hist, piston


def test_contact_forces_match_numpy_reference():
    scene, rng = _random_scene(3)
    sim = Simulation(scene, restitution=0.6, friction=0.4)
    sim.wall[K.W_PISTON] = 0.075
    sim.wall[K.W_PVEL] = -0.3
    sim.params[K.P_WALLS] = 15
    sim.vel[:] = rng.normal(0, 0.5, sim.vel.shape)
    sim.omega[:] = rng.normal(0, 50.0, sim.omega.shape)
    # a random history (large enough that some contacts slide)
    start, nbr = sim.nbr_start, sim.nbr_j
    history_pair = {}
    for i in range(scene.n_particles):
        for k in range(start[i], start[i + 1]):
            sim.tangential_pair[k] = rng.normal(0, 2.0)
            history_pair[(i, int(nbr[k]))] = sim.tangential_pair[k]
    sim.tangential_wall[:] = rng.normal(0, 2.0, sim.tangential_wall.shape)
    history_wall = sim.tangential_wall.copy()
    force, torque, hist, wall_hist, piston = _reference_forces(sim, history_pair, history_wall)
    sim.compute_forces()
    np.testing.assert_allclose(sim.force, force, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(sim.torque, torque, rtol=1e-10, atol=1e-12)
    assert sim.wall[K.W_PFORCE] == pytest.approx(piston, rel=1e-12)
    for i in range(scene.n_particles):
        for k in range(start[i], start[i + 1]):
            assert sim.tangential_pair[k] == pytest.approx(hist.get((i, int(nbr[k])), 0.0), abs=1e-9)
    np.testing.assert_allclose(sim.tangential_wall[:, :4], wall_hist[:, :4], atol=1e-9)
    assert len(hist) > 20 and np.count_nonzero(wall_hist) > 5  # the test covers many contacts


def _contact_by_contact(sim):
    """The pair loop as the kernels computed it before the blocks, contact by contact, in Python floats.

    The same operations in the same order (IEEE doubles, sqrt and division correctly rounded in both),
    so the kernel's blocks must give these values bit for bit.  Returns (force, torque, springs,
    normal forces, max delta/(r_i + r_j), contacts that slide).
    """
    p = sim.params
    epp, gpp, alpha, tdamp, mu, dt = (float(p[K.P_EPP]), float(p[K.P_GPP]), float(p[K.P_ALPHA]),
                                      float(p[K.P_TDAMP]), float(p[K.P_MUPP]), float(p[K.P_DT]))
    pos, vel, omega, radius, mass = (a.tolist() for a in (sim.pos, sim.vel, sim.omega, sim.radius, sim.mass))
    start, nbr = sim.nbr_start.tolist(), sim.nbr_j.tolist()
    n = len(radius)
    force = [[0.0, 0.0] for _ in range(n)]
    torque = [0.0] * n
    spring_out = sim.tangential_pair.tolist()
    normal_out = sim.normal_pair.tolist()
    rel_max = 0.0
    slides = 0
    for i in range(n):
        xi, zi = pos[i]
        ri, mi = radius[i], mass[i]
        fxi = fzi = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j][0] - xi
            dz = pos[j][1] - zi
            rsum = ri + radius[j]
            d2 = dx * dx + dz * dz
            if d2 >= rsum * rsum:
                normal_out[k] = 0.0
                spring_out[k] = 0.0
                continue
            dist = math.sqrt(d2)
            nx, nz = dx / dist, dz / dist
            delta = rsum - dist
            rel_max = max(rel_max, delta / rsum)
            reff = ri * radius[j] / rsum
            meff = mi * mass[j] / (mi + mass[j])
            a = math.sqrt(reff * delta)
            kn = (4.0 / 3.0) * epp * a
            eta = alpha * math.sqrt(meff * kn)
            rvx = vel[j][0] - vel[i][0]
            rvz = vel[j][1] - vel[i][1]
            fn = max(kn * delta - eta * (rvx * nx + rvz * nz), 0.0)
            normal_out[k] = fn
            vt = rvx * -nz + rvz * nx - (omega[i] * ri + omega[j] * radius[j])
            spring = spring_out[k] + 8.0 * gpp * a * vt * dt
            ft = spring + tdamp * eta * vt
            lim = mu * fn
            if ft > lim or ft < -lim:
                ft = lim if ft > lim else -lim
                spring = ft - tdamp * eta * vt
                slides += 1
            spring_out[k] = spring
            fx = -fn * nx + ft * -nz
            fz = -fn * nz + ft * nx
            torque[i] += ri * ft
            torque[j] += radius[j] * ft
            fxi += fx
            fzi += fz
            force[j][0] -= fx
            force[j][1] -= fz
        force[i][0] += fxi
        force[i][1] += fzi
    return np.array(force), np.array(torque), np.array(spring_out), np.array(normal_out), rel_max, slides


def test_pair_blocks_are_the_contact_by_contact_loop_bit_for_bit():
    """Several blocks of BLOCK contacts, rows split between blocks, sliding and sticking contacts, gaps."""
    rng = np.random.default_rng(11)
    n = 400
    r = rng.uniform(0.004, 0.006, n)
    pos = np.column_stack([rng.uniform(0.0, 0.2, n), rng.uniform(0.0, 0.2, n)])
    scene = Pack(pos, r, 7900 * 4 / 3 * np.pi * r**3, 0.2, materials.STEEL, materials.STEEL, 0.05)
    sim = Simulation(scene, restitution=0.6, friction=0.4)
    sim.params[K.P_WALLS] = 0  # the pairs alone
    sim.vel[:] = rng.normal(0, 0.5, sim.vel.shape)
    sim.omega[:] = rng.normal(0, 50.0, sim.omega.shape)
    normal = _contact_by_contact(sim)[3][: sim.n_pairs]  # springs of the size of mu F_n: some slide, some stick
    sim.tangential_pair[: sim.n_pairs] = rng.normal(0, 0.6, sim.n_pairs) * sim.params[K.P_MUPP] * normal
    force, torque, spring, normal, rel_max, slides = _contact_by_contact(sim)
    contacts = np.count_nonzero(normal[: sim.n_pairs])
    assert contacts > 3 * BLOCK and contacts % BLOCK  # several blocks and a partial one
    assert 10 < slides < contacts - 10  # some contacts slide, some stick
    assert np.count_nonzero(normal[: sim.n_pairs] == 0.0) > 20  # pairs of the list out of contact
    got = sim.compute_forces()
    assert got == rel_max
    np.testing.assert_array_equal(sim.force, force)
    np.testing.assert_array_equal(sim.torque, torque)
    np.testing.assert_array_equal(sim.tangential_pair, spring)
    np.testing.assert_array_equal(sim.normal_pair, normal)


def test_sphere_piston_and_wall_material_match_numpy_reference():
    """The piston's spheres (pair law against a moving rigid row) and a wall material of its own."""
    scene, rng = _random_scene(5, n=60)
    scene.piston = "spheres"
    scene.wall_material = materials.STEEL.with_options(youngs_modulus=3e9, poisson_ratio=0.2)
    scene.piston_mass = 0.3
    sim = Simulation(scene, restitution=0.6, friction=0.4, wall_friction=0.15)
    assert sim.piston_x.size == int(0.08 / (2 * scene.radius.mean())) and sim.params[K.P_MUPW] == 0.15
    assert sim.piston_x[0] == pytest.approx(scene.radius.mean()) and np.ptp(np.diff(sim.piston_x)) < 1e-12
    assert sim.params[K.P_EPW] == pytest.approx(materials.effective_youngs_modulus(2e11, 0.29, 3e9, 0.2))
    sim.wall[K.W_PISTON] = 0.070
    sim.wall[K.W_PVEL] = -0.3
    sim.params[K.P_WALLS] = 15
    sim.vel[:] = rng.normal(0, 0.5, sim.vel.shape)
    sim.omega[:] = rng.normal(0, 50.0, sim.omega.shape)
    sim.tangential_wall[:] = rng.normal(0, 0.5, sim.tangential_wall.shape)
    history_wall = sim.tangential_wall.copy()
    start, nbr = sim.nbr_start, sim.nbr_j
    history_pair = {(i, int(nbr[k])): sim.tangential_pair[k] for i in range(scene.n_particles)
                    for k in range(start[i], start[i + 1])}
    force, torque, _, wall_hist, piston = _reference_forces(sim, history_pair, history_wall)
    sim.compute_forces()
    np.testing.assert_allclose(sim.force, force, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(sim.torque, torque, rtol=1e-10, atol=1e-12)
    assert sim.wall[K.W_PFORCE] == pytest.approx(piston, rel=1e-12)
    slots = sim.tangential_wall[:, 3:]
    np.testing.assert_allclose(slots, wall_hist[:, 3:], atol=1e-9)
    touching = np.count_nonzero(wall_hist[:, 3:])
    assert touching >= 3 and abs(piston) > 0  # some particles touch the piston's spheres
    # the snapshot's contacts with the piston are those of the reference, with wall id -2
    contacts = sim.contacts()
    top = contacts["particle_j"] == -2
    assert np.count_nonzero(top) == touching
    np.testing.assert_allclose(np.sort(contacts["normal_force"][top]),
                               np.sort(sim.normal_wall[:, 3:][sim.normal_wall[:, 3:] > 0]))


def test_frictionless_kernels_carry_no_history():
    scene, rng = _random_scene(4)
    sim = Simulation(scene, friction=0.0, restitution=0.6)
    assert sim.tangential_pair is None and sim.tangential_wall is None
    sim.vel[:] = rng.normal(0, 0.5, sim.vel.shape)
    sim.compute_forces()
    force, torque, *_ = _reference_forces(sim, {}, np.zeros((scene.n_particles, 4)))
    np.testing.assert_allclose(sim.force, force, rtol=1e-10, atol=1e-9)
    pack = Simulation(Pack.hexagonal(materials.STEEL, 40, seed=1, width_diameters=8), friction=0.0)
    pack.advance(200)
    assert np.all(pack.omega == 0.0) and np.any(pack.vel != 0.0)


@needs_jit
def test_history_survives_neighbour_list_rebuilds():
    scene = Pack.hexagonal(materials.STEEL, 60, seed=3, width_diameters=10)
    sim = Simulation(scene, skin=0.02)  # a thin skin: many rebuilds while settling
    sim.advance(20000)
    assert sim.rebuilds > 5
    before = dict()
    start, nbr = sim.nbr_start, sim.nbr_j
    for i in range(scene.n_particles):
        for k in range(start[i], start[i + 1]):
            before[(i, int(nbr[k]))] = (sim.tangential_pair[k], sim.normal_pair[k])
    npairs = sim.rebuild_neighbours()
    assert npairs > 0
    for i in range(scene.n_particles):
        for k in range(start[i], start[i + 1]):
            key = (i, int(nbr[k]))
            if key in before:
                assert (sim.tangential_pair[k], sim.normal_pair[k]) == before[key]
    assert any(v[0] != 0 for v in before.values())


def test_neighbour_capacity_grows_on_demand():
    scene = Pack.hexagonal(materials.STEEL, 50, seed=1, width_diameters=10)
    sim = Simulation(scene)
    expected = sim.nbr_j[: sim.n_pairs].copy()
    sim._allocate_pairs(4)
    sim.nbr_start[:] = 0
    sim.rebuild_neighbours()  # NEED_CAPACITY: reallocates and builds again
    assert sim.nbr_j.size >= sim.n_pairs > 4
    np.testing.assert_array_equal(sim.nbr_j[: sim.n_pairs], expected)


def _sliding_scene(seed, n=400):
    """A touching lattice numbered at random (not in the cells' order), the spheres in motion."""
    rng = np.random.default_rng(seed)
    lattice = Pack.hexagonal(materials.STEEL, n, seed=seed, width_diameters=20, initial_speed=0.0)
    shuffle = rng.permutation(n)
    scene = Pack(lattice.position[shuffle], lattice.radius[shuffle], lattice.mass[shuffle], lattice.width,
                 materials.STEEL, materials.STEEL, lattice.piston_mass)
    vel = rng.normal(0, 0.05, (n, 2))
    omega = rng.normal(0, 5.0, n)
    return scene, vel, omega


def test_renumbered_list_is_the_list_of_the_renumbered_particles():
    scene, vel, omega = _sliding_scene(12)
    sim = Simulation(scene, restitution=0.6, friction=0.4)
    n, npairs = scene.n_particles, sim.n_pairs
    rng = np.random.default_rng(3)
    sim.tangential_pair[:npairs] = rng.normal(0, 1.0, npairs)
    sim.normal_pair[:npairs] = rng.uniform(0, 1.0, npairs)
    before = [a[: npairs].copy() for a in (sim.nbr_j, sim.tangential_pair, sim.normal_pair)] + [sim.nbr_start.copy()]
    pairs = {(i, int(sim.nbr_j[k])): (sim.tangential_pair[k], sim.normal_pair[k])
             for i in range(n) for k in range(sim.nbr_start[i], sim.nbr_start[i + 1])}
    order = rng.permutation(n)
    new_index = np.empty_like(order)
    new_index[order] = np.arange(n)
    scratch = np.empty_like(sim.normal_pair)
    assert K.renumber_pairs(new_index, sim.nbr_start, sim.nbr_j, sim.tangential_pair, sim.normal_pair,
                            sim.tmp_start, sim.tmp_j, sim.tmp_t, scratch) == npairs
    # the list that the renumbered particles build, rows sorted by j ...
    start = np.zeros(n + 1, dtype=np.int64)
    nbr = np.zeros(sim.nbr_j.size, dtype=np.int64)
    K.build_neighbours(scene.position[order], scene.radius[order], sim.params[K.P_SKIN], start, nbr,
                       np.zeros(4 * n, dtype=np.int64), np.zeros(n, dtype=np.int64))
    np.testing.assert_array_equal(sim.nbr_start, start)
    np.testing.assert_array_equal(sim.nbr_j[:npairs], nbr[:npairs])
    # ... each pair with its own histories
    for (i, j), values in pairs.items():
        a, b = sorted((new_index[i], new_index[j]))
        k = sim.nbr_start[a] + int(np.searchsorted(sim.nbr_j[sim.nbr_start[a]:sim.nbr_start[a + 1]], b))
        assert sim.nbr_j[k] == b and (sim.tangential_pair[k], sim.normal_pair[k]) == values
    # and numbered back, the list is the old one bit for bit
    K.renumber_pairs(order, sim.nbr_start, sim.nbr_j, sim.tangential_pair, sim.normal_pair,
                     sim.tmp_start, sim.tmp_j, sim.tmp_t, scratch)
    after = [a[: npairs] for a in (sim.nbr_j, sim.tangential_pair, sim.normal_pair)] + [sim.nbr_start]
    for x, y in zip(before, after):
        np.testing.assert_array_equal(x, y)


def test_sort_by_cell_changes_only_the_summation_order():
    """A kernel call on the cell-sorted particles: the same state, to rounding, in the pack's order."""
    from granstat_dem.simulation import SORT_MIN_STEPS

    runs = []
    for sort in (False, True):
        scene, vel, omega = _sliding_scene(13)
        sim = Simulation(scene, restitution=0.6, friction=0.4, gravity=9.81, sort_by_cell=sort)
        sim.set_velocities(vel, omega)
        sim.advance(SORT_MIN_STEPS + 16)
        runs.append(sim)
    plain, sorted_ = runs
    assert not np.array_equal(plain.force, sorted_.force)  # another summation order: not bit for bit ...
    np.testing.assert_allclose(sorted_.pos, plain.pos, rtol=1e-13)  # ... but the same state, in the pack's order
    np.testing.assert_allclose(sorted_.vel, plain.vel, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sorted_.omega, plain.omega, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(sorted_.force, plain.force, rtol=1e-8, atol=1e-9 * np.abs(plain.force).max())
    np.testing.assert_array_equal(sorted_.radius, plain.radius)
    np.testing.assert_array_equal(sorted_.nbr_start, plain.nbr_start)
    np.testing.assert_array_equal(sorted_.nbr_j[: plain.n_pairs], plain.nbr_j[: plain.n_pairs])
    np.testing.assert_allclose(sorted_.tangential_pair, plain.tangential_pair, rtol=1e-8, atol=1e-12)
    a, b = plain.contacts(), sorted_.contacts()
    np.testing.assert_array_equal(a["particle_i"], b["particle_i"])
    np.testing.assert_array_equal(a["particle_j"], b["particle_j"])
    assert np.count_nonzero(a["normal_force"]) > 100
