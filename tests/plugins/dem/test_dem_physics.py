"""Validation of the DEM against known answers (tiny scenes; the long checks live in benchmarks/)."""

import math

import numpy as np
import pytest

from granstat.errors import InputError
from granstat_dem import _kernels as K
from granstat_dem import materials
from granstat_dem.pack import Pack
from granstat_dem.simulation import Simulation

#: long time loops: minutes in pure Python (the NUMBA_DISABLE_JIT=1 coverage job skips them)
from helpers import needs_jit

GLASS = materials.Material("glass", 2800.0, 4.8e10, 0.2, 0.0, 1.0, 0.02)
ALUMINIUM = materials.Material("Al alloy", 2699.0, 7.0e10, 0.3, 0.0, 1.0, 0.2)
RIGID = materials.Material("rigid", 1.0, math.inf, 0.3, 0.0, 1.0, 1.0)


def _two_body(material, wall_material, position, velocity, timestep, walls):
    r = 0.5 * material.diameter
    n = position.shape[0]
    mass = np.full(n, material.density * 4.0 / 3.0 * math.pi * r**3)
    scene = Pack(position, np.full(n, r), mass, 10.0, material, wall_material, 1.0)
    sim = Simulation(scene, friction=0.0, restitution=1.0, gravity=0.0, timestep=timestep,
                     walls=walls, relaxation="dynamics", max_relative_overlap=0.5)
    sim.set_velocities(velocity)
    return sim


def _impact(sim, overlap, force, max_steps):
    """Step one by one through a collision: (max overlap m, max force N, contact time s)."""
    dmax = fmax = 0.0
    steps_in_contact = 0
    for _ in range(max_steps):
        sim.advance(1)
        d = overlap(sim)
        if d > 0:
            steps_in_contact += 1
            dmax = max(dmax, d)
            fmax = max(fmax, force(sim))
        elif steps_in_contact:
            break
    return dmax, fmax, steps_in_contact * sim.timestep


def _chung_ooi_1(steps_per_contact):
    r = 0.01
    pos = np.array([[1.0, 1.0], [1.0 + 2 * r + 1e-9, 1.0]])
    sim = _two_body(GLASS, GLASS, pos, np.array([[10.0, 0.0], [-10.0, 0.0]]),
                    40.3e-6 / steps_per_contact, walls=())
    return _impact(sim, lambda s: 2 * r - (s.pos[1, 0] - s.pos[0, 0]), lambda s: s.normal_pair[0],
                   4 * steps_per_contact)


def _chung_ooi_2(steps_per_contact):
    r = 0.1
    pos = np.array([[1.0, r + 1e-9]])
    sim = _two_body(ALUMINIUM, RIGID, pos, np.array([[0.0, -0.2]]), 732e-6 / steps_per_contact,
                    walls=("bottom",))
    return _impact(sim, lambda s: r - s.pos[0, 1], lambda s: s.normal_wall[0, K.WALL_BOTTOM],
                   4 * steps_per_contact)


def _hertz_impact(m_eff, e_eff, r_eff, v):
    """Analytic Hertz impact: max overlap, max force, contact time (2.9432 delta_max / v)."""
    dmax = (15.0 * m_eff * v * v / (16.0 * e_eff * math.sqrt(r_eff))) ** 0.4
    fmax = 4.0 / 3.0 * e_eff * math.sqrt(r_eff) * dmax**1.5
    return dmax, fmax, 2.9432 * dmax / v


@needs_jit
def test_sphere_at_rest_on_bottom_wall():
    steel = materials.STEEL
    r = 0.5 * steel.diameter
    m = steel.density * 4.0 / 3.0 * math.pi * r**3
    scene = Pack(np.array([[0.1, r]]), np.array([r]), np.array([m]), 0.2, steel, steel, 1.0)
    sim = Simulation(scene, walls=("bottom",), relaxation="quasistatic")
    sim.advance(40000)
    e_star = materials.effective_youngs_modulus(steel.youngs_modulus, steel.poisson_ratio,
                                                steel.youngs_modulus, steel.poisson_ratio)
    expected = (3.0 * m * 9.81 / (4.0 * e_star * math.sqrt(r))) ** (2.0 / 3.0)
    overlap = r - sim.pos[0, 1]
    assert overlap == pytest.approx(expected, rel=1e-6)
    assert sim.normal_wall[0, K.WALL_BOTTOM] == pytest.approx(m * 9.81, rel=1e-6)
    snap = sim.snapshot()
    assert list(snap["particle_j"]) == [-1]
    assert snap["normal_force"][0] == pytest.approx(m * 9.81, rel=1e-6)


def test_chung_ooi_test1_two_glass_spheres():
    dmax, fmax, tc = _chung_ooi_1(200)
    # published values (Chung & Ooi 2011, Test 1)
    assert dmax == pytest.approx(274e-6, rel=0.01)
    assert fmax == pytest.approx(10.70e3, rel=0.01)
    assert tc == pytest.approx(40.3e-6, rel=0.01)
    m = GLASS.density * 4.0 / 3.0 * math.pi * 0.01**3
    e_star = materials.effective_youngs_modulus(4.8e10, 0.2, 4.8e10, 0.2)
    da, fa, ta = _hertz_impact(0.5 * m, e_star, 0.005, 20.0)
    assert dmax == pytest.approx(da, rel=1e-4)
    assert fmax == pytest.approx(fa, rel=1e-4)
    assert tc == pytest.approx(ta, rel=2e-3)


def test_chung_ooi_test2_sphere_on_rigid_wall():
    dmax, fmax, tc = _chung_ooi_2(200)
    assert dmax == pytest.approx(49.7e-6, rel=0.01)
    assert fmax == pytest.approx(11.37e3, rel=0.01)
    assert tc == pytest.approx(732e-6, rel=0.01)
    m = ALUMINIUM.density * 4.0 / 3.0 * math.pi * 0.1**3
    e_star = 7.0e10 / (1 - 0.3**2)
    da, fa, ta = _hertz_impact(m, e_star, 0.1, 0.2)
    assert dmax == pytest.approx(da, rel=1e-4)
    assert fmax == pytest.approx(fa, rel=1e-4)


@needs_jit
def test_impact_time_step_convergence_is_second_order():
    m = GLASS.density * 4.0 / 3.0 * math.pi * 0.01**3
    e_star = materials.effective_youngs_modulus(4.8e10, 0.2, 4.8e10, 0.2)
    da, fa, _ = _hertz_impact(0.5 * m, e_star, 0.005, 20.0)
    errors = []
    for steps in (20, 40, 80):
        dmax, fmax, _ = _chung_ooi_1(steps)
        errors.append((abs(dmax - da) / da, abs(fmax - fa) / fa))
    errors = np.array(errors)
    order = np.log2(errors[:-1] / errors[1:])
    assert np.all(order > 1.8), order
    assert np.all(order < 2.6), order


def _small_pack(friction, load, *, n=45, width=9, seed=2):
    scene = Pack.hexagonal(materials.STEEL.with_options(friction=friction), n, seed=seed,
                            width_diameters=width)
    sim = Simulation(scene, friction=friction, check_interval=2000)
    sim.settle()
    return sim, sim.load_step(load)


@needs_jit
@pytest.mark.parametrize("friction", [0.0, 0.29])
def test_static_force_balance_of_a_loaded_pack(friction):
    """A finished load step balances the pack and every load-bearing particle, on any CPU.

    The step ends only when the stop criterion holds (module docstring of
    granstat_dem.balance): every particle with at least zmin contacts (3 without
    friction, 2 with) after the iterative removal of rattlers has a net force below
    ``balance_tolerance`` (1e-4) of the force per particle, and the pack's
    vertical balance holds to the same fraction.  So the checks below follow
    from the criterion, not from the trajectory one CPU happened to take
    (which decides only how many steps it takes to get there).  The rattlers
    are named by that rule and left out of the per-particle check only.
    """
    load = 20.0
    sim, snap = _small_pack(friction, load)
    assert snap["converged"][0] == 1
    fn = snap["normal_force"]
    pj = snap["particle_j"]
    weight = float(sim.mass.sum() * 9.81)
    piston_weight = sim.pack.piston_mass * 9.81
    piston = fn[pj == -2].sum()
    bottom = fn[pj == -1].sum()
    assert piston == pytest.approx(load + piston_weight, rel=1e-3)
    tolerance = sim.balance_tolerance
    assert tolerance == 1e-4
    # the pack balances to 1e-4 of what it carries (the rattlers included)
    assert snap["vertical_force_residual"][0] < tolerance
    carried = weight + piston
    if friction == 0.0:
        assert np.all(snap["tangential_force"] == 0.0)
        assert sim.tangential_pair is None
        assert np.all(sim.omega == 0.0)
        assert bottom == pytest.approx(weight + piston, abs=tolerance * carried)
    else:
        # the side walls carry part of the weight through friction (vertical tangential force)
        side = np.isin(pj, (-3, -4))
        assert np.any(side)
        i = snap["particle_i"][side] - 1
        w = np.where(pj[side] == -3, K.WALL_LEFT, K.WALL_RIGHT)
        # upward friction from the walls on the particles (t_z = n_x for n = -x / +x)
        side_up = float(np.sum(sim.tangential_wall[i, w] * np.where(w == K.WALL_LEFT, -1.0, 1.0)))
        assert bottom + side_up == pytest.approx(weight + piston, abs=tolerance * carried)
        assert abs(side_up) > 1e-3 * weight  # the friction test is not vacuous
    # every load-bearing particle is balanced to 1e-4 of the force per particle; the rule that
    # names the rattlers: fewer than zmin contacts once the other rattlers' contacts are gone
    rattler = sim.rattlers()
    assert sim.backbone_contacts == (2 if friction else 3)
    counts = sim.contact_counts()
    assert np.all(counts[~rattler] >= sim.backbone_contacts) and rattler.sum() < 10
    unit = carried / sim.pack.n_particles
    assert sim.reference_force() == pytest.approx(unit, rel=1e-3)
    net = np.hypot(*sim.net_forces().T)
    if friction:
        net = np.maximum(net, np.abs(sim.torque) / sim.radius)
    assert np.all(net[~rattler] < tolerance * sim.reference_force())
    assert snap["max_force_imbalance"][0] == pytest.approx(net[~rattler].max() / sim.reference_force())
    assert snap["unbalanced_force_ratio"][0] < tolerance
    # the criterion is not vacuous: the load-bearing particles carry far more than the tolerance
    assert np.count_nonzero(~rattler) > 30


def test_rattlers_are_removed_iteratively():
    """Hand-made network (the DEM's criterion uses gs.network.find_rattlers): walls never removed."""
    from granstat.network import find_rattlers

    def rattlers(i, j, walls, zmin):
        rows = np.repeat(np.arange(walls.size), walls)  # one wall contact (j = -1) per count
        return find_rattlers(walls.size, np.concatenate([i, rows]), np.concatenate([j, -np.ones(rows.size, int)]),
                             zmin)[0]

    # 0-1-2-3 a triangle 0,1,2 plus 3 touching only 2; 4 touching only the bottom wall;
    # 5-6 touching only each other; 7 touching nothing
    i = np.array([0, 1, 2, 2, 5])
    j = np.array([1, 2, 0, 3, 6])
    walls = np.array([1, 1, 0, 0, 1, 0, 0, 0])
    got = rattlers(i, j, walls, zmin=2)
    assert got.tolist() == [False, False, False, True, True, True, True, True]
    # zmin = 3: 2 has 3 contacts but loses 3; then 2 has only 2 (0, 1): removed, and so on
    got3 = rattlers(i, j, walls, zmin=3)
    assert got3.tolist() == [True] * 8
    # walls keep a particle: 0 and 1 with 2 wall contacts each survive zmin = 3 with their bond
    got_walls = rattlers(np.array([0]), np.array([1]), np.array([2, 2, 0]), zmin=3)
    assert got_walls.tolist() == [False, False, True]


def test_balance_tolerance_is_validated():
    scene = Pack.hexagonal(materials.STEEL, 10, seed=1, width_diameters=6)
    for bad in (0.0, -1e-4, math.nan, math.inf):
        with pytest.raises(InputError) as info:
            Simulation(scene, balance_tolerance=bad)
        assert info.value.parameter == "balance_tolerance"


@needs_jit
def test_energy_conserved_without_damping_and_friction():
    scene = Pack.hexagonal(materials.STEEL, 30, seed=4, width_diameters=8, vacancy_fraction=0.4)
    drifts = []
    for factor in (0.2, 0.1):
        sim = Simulation(scene, friction=0.0, restitution=1.0, relaxation="dynamics",
                         safety_factor=factor, walls=("left", "right", "bottom"))
        rng = np.random.default_rng(5)
        sim.set_velocities(rng.normal(0.0, 0.3, size=(30, 2)))
        e0 = sim.total_energy()
        steps = int(round(0.03 / sim.timestep))
        worst = 0.0
        collided = np.zeros(30, dtype=bool)
        for _ in range(60):
            v = sim.vel.copy()
            sim.advance(steps // 60)
            collided |= np.hypot(*(sim.vel - v).T) > 0.05
            worst = max(worst, abs(sim.total_energy() - e0))
        assert collided.all()  # every particle collided (many collisions in all)
        drifts.append(worst / sim.kinetic_energy())
    # the energy error is small and second order in dt
    assert drifts[0] < 2e-4
    assert 3.0 < drifts[0] / drifts[1] < 8.0


def test_too_large_a_time_step_is_detected():
    scene = Pack.hexagonal(materials.STEEL, 40, seed=1, width_diameters=8)
    sim = Simulation(scene, timestep=4.0 * materials.rayleigh_timestep(0.005, 7900.0, 2e11, 0.29))
    with pytest.raises(InputError) as info:
        sim.settle()
    assert info.value.parameter == "timestep"
    assert "unstable" in str(info.value)


def test_contact_time_step_bound_follows_hertz_stiffness():
    scene = Pack.hexagonal(materials.ELASTOMER, 20, seed=1, width_diameters=6)
    sim = Simulation(scene)
    # omega ~ a^(1/2) ~ delta^(1/4): 16x the overlap halves the bound
    assert sim.contact_timestep(0.0016) == pytest.approx(0.5 * sim.contact_timestep(0.0001), rel=1e-12)
    assert sim.contact_timestep(0.0) == math.inf
    sim.max_overlap_seen = 0.05
    sim.limit_timestep()
    assert sim.current_timestep == pytest.approx(sim.contact_timestep(0.06)) and sim.current_timestep < sim.timestep
