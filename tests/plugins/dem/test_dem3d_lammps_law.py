"""granstat's 3D contact law against LAMMPS's on prescribed motions (issue 24).

``tests/data/lammps_3d/contact_law/in.contact_law.lmp`` moves five spheres with ``fix move`` (no
integration) through three contacts with the physics of the shared 3D scene (``pair granular`` and
``fix wall/gran granular``, ``hertz/material 1e9 0.5 0.3 tangential mindlin NULL 1.0 0.3 damping
tsuji``, dt = 5e-6 s) and dumps the forces and torques LAMMPS computes at each of 400 steps: a
sphere on the wall z = 0 driven into it and along it, a sphere turning about an axis near another's
centre (the contact normal turns, the history is rotated), and a sphere sliding past another; all
three stick, then slip.  Replayed through :func:`hertz_mindlin` with the positions and velocities of
the dump, granstat's forces and torques must be LAMMPS's to round-off.

LAMMPS's wall (29 Sep 2021) does not use the pair's constants: its ``hertz/material E nu`` gives
``k_n = (4/3) E / (2 (1 - nu)) a`` (not ``E / (2 (1 - nu^2))``), ``mindlin NULL`` gives
``k_t = E (2 - nu)(1 + nu) / 4 a`` (not ``8 G* a = 2 E / ((2 - nu)(1 + nu)) a``), and the torque
lever is the radius (not ``r - delta / 2``); the wall test checks those (they reproduce the dump to
round-off) and that granstat's own wall constants differ from them by the stated factors.
"""

import gzip
import math

import numpy as np
import pytest

from granstat_dem import materials
from granstat_dem._kernels.contact_law3d import hertz_mindlin
from helpers import TESTS

DUMP = TESTS / "data" / "lammps_3d" / "contact_law" / "contact_law.dump.gz"
E, NU, DENSITY, DT, MU, RESTITUTION = 1.0e9, 0.3, 2500.0, 5.0e-6, 0.3, 0.5
DIAMETER = {1: 0.010, 2: 0.010, 3: 0.009, 4: 0.010, 5: 0.011}


def _frames():
    """The dump as an array (step, atom id - 1, column): id x y z vx vy vz wx wy wz fx fy fz tx ty tz."""
    with gzip.open(DUMP, "rt") as f:
        lines = f.read().split("\n")
    frames, k = [], 0
    while k < len(lines) and lines[k].startswith("ITEM: TIMESTEP"):
        n = int(lines[k + 3])
        block = np.array([[float(v) for v in lines[k + 9 + a].split()] for a in range(n)])
        frames.append(block[np.argsort(block[:, 0])])
        k += 9 + n
    return np.array(frames)


@pytest.fixture(scope="module")
def frames():
    return _frames()


def _mass(atom):
    return DENSITY * math.pi / 6.0 * DIAMETER[atom] ** 3


def _replay_pair(frames, i, j):
    """granstat's force and torque on atom i from atom j at each step, and LAMMPS's."""
    ri, rj = DIAMETER[i] / 2, DIAMETER[j] / 2
    reff, meff = ri * rj / (ri + rj), _mass(i) * _mass(j) / (_mass(i) + _mass(j))
    estar = materials.effective_youngs_modulus(E, NU, E, NU)
    gstar = materials.effective_shear_modulus(E, NU, E, NU)
    alpha = materials.tsuji_damping_factor(RESTITUTION)
    history = (0.0, 0.0, 0.0)
    ours, theirs = [], []
    for step, frame in enumerate(frames):
        a, b = frame[i - 1], frame[j - 1]
        d = a[1:4] - b[1:4]
        dist = float(np.linalg.norm(d))
        n = d / dist
        delta = ri + rj - dist
        w = ri * a[7:10] + rj * b[7:10]
        fn, fsx, fsy, fsz, *history = hertz_mindlin(*n, delta, *(a[4:7] - b[4:7]), *w, reff, meff, estar, gstar,
                                                    MU, alpha, 1.0, 0.0 if step == 0 else DT, *history)
        shear = np.array([fsx, fsy, fsz])
        ours.append(np.concatenate([fn * n + shear, -(ri - 0.5 * delta) * np.cross(n, shear)]))
        theirs.append(a[10:16])
    return np.array(ours), np.array(theirs)


@pytest.mark.parametrize("i, j", [(2, 3), (3, 2), (4, 5)])
def test_pair_law_is_lammps_pair_granular(frames, i, j):
    ours, theirs = _replay_pair(frames, i, j)
    scale = np.abs(theirs).max(axis=0)
    assert np.abs(ours - theirs).max(axis=0)[:3].max() < 1e-12 * scale[:3].max()
    assert np.abs(ours - theirs).max(axis=0)[3:].max() < 1e-12 * scale[3:].max()
    # the run reaches the Coulomb limit: the last steps slide
    n = frames[-1, i - 1, 1:4] - frames[-1, j - 1, 1:4]
    n /= np.linalg.norm(n)
    f = theirs[-1, :3]
    assert np.linalg.norm(f - (f @ n) * n) == pytest.approx(MU * (f @ n), rel=1e-9)


def _replay_wall(frames, estar, gstar, lever_delta):
    r, m = DIAMETER[1] / 2, _mass(1)
    alpha = materials.tsuji_damping_factor(RESTITUTION)
    history = (0.0, 0.0, 0.0)
    ours = []
    for step, frame in enumerate(frames):
        a = frame[0]
        delta = r - a[3]
        fn, fsx, fsy, fsz, *history = hertz_mindlin(0.0, 0.0, 1.0, delta, *a[4:7], *(r * a[7:10]), r, m, estar,
                                                    gstar, MU, alpha, 1.0, 0.0 if step == 0 else DT, *history)
        shear = np.array([fsx, fsy, fsz])
        lever = r - 0.5 * delta if lever_delta else r
        ours.append(np.concatenate([shear + [0.0, 0.0, fn], -lever * np.cross([0.0, 0.0, 1.0], shear)]))
    return np.array(ours)


def test_wall_law_is_lammps_fix_wall_gran_with_its_own_constants(frames):
    theirs = frames[:, 0, 10:16]
    lammps = _replay_wall(frames, E / (2.0 * (1.0 - NU)), E * (2.0 - NU) * (1.0 + NU) / 32.0, lever_delta=False)
    assert np.abs(lammps - theirs).max() < 1e-12 * np.abs(theirs).max()
    # granstat's wall of the grains' material: E* = E / (2 (1 - nu^2)), 8 G* = 2 E / ((2 - nu)(1 + nu))
    estar = materials.effective_youngs_modulus(E, NU, E, NU)
    gstar = materials.effective_shear_modulus(E, NU, E, NU)
    ours = _replay_wall(frames, estar, gstar, lever_delta=True)
    assert ours[0, 2] / theirs[0, 2] == pytest.approx((1.0 - NU) / (1.0 - NU * NU), rel=1e-12)  # static Hertz
    assert 8.0 * gstar / (E * (2.0 - NU) * (1.0 + NU) / 4.0) == pytest.approx(1.638, abs=1e-3)
    assert np.abs(ours - theirs).max() > 0.1 * np.abs(theirs).max()


def _kernel_replay(frames, wall_law):
    """The five spheres of the dump in a Simulation3D (bottom wall only), moved as LAMMPS moved them; its forces."""
    from granstat_dem.pack3d import Pack3D
    from granstat_dem.simulation3d import Simulation3D

    grain = materials.Material("grain", DENSITY, E, NU, MU, RESTITUTION, 0.01)
    shift = np.array([0.05, 0.05, 0.0])  # LAMMPS's box is [-0.05, 0.05]^2 in x, y; granstat's column [0, 0.1]^2
    radius = np.array([DIAMETER[a] / 2 for a in range(1, 6)])
    pack = Pack3D(position=frames[0, :, 1:4] + shift, radius=radius, mass=np.array([_mass(a) for a in range(1, 6)]),
                  box=(0.1, 0.1), periodic=(False, False), material=grain, wall_material=grain, piston_mass=1.0,
                  piston="plate")
    sim = Simulation3D(pack, gravity=0.0, walls=("bottom",), relaxation="dynamics", timestep=DT, wall_law=wall_law)
    sim.rebuild_neighbours()
    forces, torques = [], []
    for step, frame in enumerate(frames):
        sim.pos[:] = frame[:, 1:4] + shift
        sim.vel[:] = frame[:, 4:7]
        sim.omega[:] = frame[:, 7:10]
        if step == 0:
            sim.refresh_forces()
        else:
            sim.compute_forces()
        forces.append(sim.force.copy())
        torques.append(sim.torque.copy())
    return np.array(forces), np.array(torques)


def test_the_3d_kernel_with_wall_law_lammps_computes_lammps_forces(frames):
    forces, torques = _kernel_replay(frames, "lammps")
    for atom in range(5):
        f, t = frames[:, atom, 10:13], frames[:, atom, 13:16]
        assert np.abs(forces[:, atom] - f).max() < 1e-12 * np.abs(f).max(), atom + 1
        assert np.abs(torques[:, atom] - t).max() < 1e-12 * np.abs(t).max(), atom + 1
    # the default wall mixes the materials as a pair (LAMMPS's pair_coeff): only the wall's sphere differs
    forces_hertz, torques_hertz = _kernel_replay(frames, "hertz")
    np.testing.assert_array_equal(forces_hertz[:, 1:], forces[:, 1:])
    np.testing.assert_array_equal(torques_hertz[:, 1:], torques[:, 1:])
    assert forces_hertz[0, 0, 2] / frames[0, 0, 12] == pytest.approx((1.0 - NU) / (1.0 - NU * NU), rel=1e-12)


def test_wall_law_is_checked_and_recorded():
    import granstat as gs
    from granstat import InputError

    for options in ({"dimension": 3, "wall_law": "liggghts"}, {"dimension": 2, "wall_law": "lammps"}):
        with pytest.raises(InputError) as err:
            gs.open_source("dem", **options)
        assert err.value.parameter == "wall_law"
    assert gs.open_source("dem", dimension=3, wall_law="lammps").options["wall_law"] == "lammps"
    assert gs.open_source("dem").options["wall_law"] == "hertz"
