"""The ``dem`` source: options, dataset, determinism, early stop, cheap import."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.errors import GranstatWarning, InputError
from granstat_dem.source import DEMSource

SMALL = dict(particles=60, width_diameters=10)

#: whole simulations: too slow in pure Python (the NUMBA_DISABLE_JIT=1 coverage job skips them)
from helpers import needs_jit


@pytest.fixture(scope="module")
def steel_small():
    return gs.open_source(DEMSource, material="steel", loads=[0, 490, 2000], seed=1, **SMALL).read()


@needs_jit
def test_dataset_has_one_snapshot_per_load_with_wall_contacts(steel_small):
    ds = steel_small
    gs.validate(ds)
    assert ds.sizes["snapshot"] == 3
    np.testing.assert_array_equal(ds["applied_load"].values, [0.0, 490.0, 2000.0])
    assert ds.sizes["particle"] == 60
    for k in range(3):
        c = ds.isel(contact=ds["snapshot_index"].values == k)
        ids = set(np.unique(c["particle_j"].values).tolist())
        assert {-1, -2, -3, -4} <= ids  # bottom, piston, left and right walls
        assert np.all(c["normal_force"].values >= 0)
        piston = c["normal_force"].values[c["particle_j"].values == -2].sum()
        load = ds["applied_load"].values[k] + ds.attrs["piston_mass"] * 9.81
        assert piston == pytest.approx(load, rel=2e-3)
    assert np.all(np.diff(ds["piston_position"].values) < 0)  # the piston goes down with the load
    rel = ds["mean_relative_overlap"].values
    assert np.all(np.diff(rel) > 0) and np.all(ds["max_relative_overlap"].values >= rel)
    assert ds["x"].dims == ("snapshot", "particle")
    assert np.all(ds["timestep"].values > 0) and np.all(np.diff(ds["timestep"].values) > 0)
    assert ds.attrs["source"] == "dem"


@needs_jit
def test_same_seed_same_dataset_other_seed_other_pack(steel_small):
    again = gs.open_source("dem", material="steel", loads=[0, 490, 2000], seed=1, **SMALL).read()
    for name in ("normal_force", "tangential_force", "particle_i", "particle_j", "contact_x", "z"):
        np.testing.assert_array_equal(again[name].values, steel_small[name].values)
    other = gs.open_source("dem", material="steel", loads=[0], seed=2, **SMALL).read()
    assert not np.array_equal(other["z"].values[0], steel_small["z"].values[0])


@needs_jit
def test_frictionless_elastomer_runs():
    ds = gs.open_source("dem", material="elastomer", loads=[0.5], friction=0.0,
                        relaxation="dynamics", **SMALL).read()
    assert ds.sizes["snapshot"] == 1
    assert np.all(ds["tangential_force"].values == 0.0)
    assert ds.attrs["youngs_modulus"] == pytest.approx(3.15e6)
    assert np.all(ds["converged"].values == 1)  # soft contacts: the time step follows the stiffness
    assert ds["dt"].values[0] < ds.attrs["base_dt"]


@needs_jit
def test_progress_bar_shows_the_static_criterion(capsys):
    gs.open_source("dem", loads=[0], progress=True, **SMALL).read()
    err = capsys.readouterr().err
    assert "settle" in err and "imbalance" in err


@pytest.mark.parametrize(
    "options, parameter",
    [
        (dict(material="glass"), "material"),
        (dict(loads=[0, -1]), "loads"),
        (dict(loads="1,a"), "loads"),
        (dict(particles=0), "particles"),
        (dict(particles=2.5), "particles"),
        (dict(seed=-1), "seed"),
        (dict(friction=-0.1), "friction"),
        (dict(youngs_modulus=0), "youngs_modulus"),
        (dict(relaxation="fast"), "relaxation"),
        (dict(timestep=float("nan")), "timestep"),
        (dict(restitution=1.5), "restitution"),
    ],
)
def test_bad_options_name_the_parameter(options, parameter):
    with pytest.raises(InputError) as info:
        DEMSource(**options)
    assert info.value.parameter == parameter


def test_loads_as_text_and_preset_default():
    assert DEMSource(loads="0, 490,2000").options["loads"] == [0.0, 490.0, 2000.0]
    assert DEMSource(material="elastomer").options["loads"] == [0.0, 0.5, 3.0]


@needs_jit
def test_unstable_time_step_raises_and_writes_nothing(tmp_path):
    src = DEMSource(loads=[0], timestep=2e-5, **SMALL)
    with pytest.raises(InputError) as info:
        src.read()
    assert info.value.parameter == "timestep"


@needs_jit
def test_keyboard_interrupt_keeps_finished_snapshots(monkeypatch):
    from granstat_dem.simulation import Simulation

    original = Simulation.load_step
    calls = []

    def interrupted(self, load):
        calls.append(load)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return original(self, load)

    monkeypatch.setattr(Simulation, "load_step", interrupted)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = gs.open_source("dem", loads=[0, 490, 2000], **SMALL).read()
    assert ds.sizes["snapshot"] == 1 and ds.attrs["interrupted"] == 1
    assert any(issubclass(w.category, GranstatWarning) for w in caught)


def test_importing_the_source_is_cheap():
    code = ("import sys, granstat_dem.source; "
            "print(int('granstat_dem._kernels' in sys.modules), int('granstat_dem.simulation' in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["0", "0"]


def test_registered_as_dem():
    assert gs.sources.get_source("dem") is DEMSource
    assert DEMSource.requires_path is False


@needs_jit
def test_load_steps_resume_bit_for_bit_from_a_stored_state(tmp_path):
    from granstat.scene._state import load_state, save_state

    source = gs.open_source("dem", material="steel", loads=[0, 200, 800], seed=5, **SMALL)
    whole = source.read()
    first = source.iter_steps()
    ds0, state = next(first)
    first.close()
    assert all(isinstance(v, (np.ndarray, np.generic, int, float, bool, str, list, type(None)))
               for v in state.values())  # plain arrays and numbers, no object to pickle
    save_state(str(tmp_path / "step-0.npz"), state)  # as a scene stores it between processes
    state = load_state(str(tmp_path / "step-0.npz"))
    rest = list(gs.open_source("dem", material="steel", loads=[0, 200, 800], seed=5, **SMALL).iter_steps(state))
    assert len(rest) == 2
    parts = [ds0] + [ds for ds, _ in rest]
    for k, part in enumerate(parts):
        for name in ("normal_force", "tangential_force", "particle_i", "particle_j", "contact_x"):
            sl = whole.granstat.contact_slice(k)
            assert part[name].values.tobytes() == whole[name].values[sl].tobytes(), name
        assert part["x"].values[0].tobytes() == whole["x"].values[k].tobytes()
        assert int(part["timestep"][0]) == int(whole["timestep"][k])
        assert float(part["applied_load"][0]) == float(whole["applied_load"][k])


def test_a_stored_state_that_does_not_fit_the_scene_is_refused():
    source = gs.open_source("dem", loads=[0, 200], **SMALL)
    with pytest.raises(InputError, match="does not match"):
        next(source.iter_steps({"load_index": 0, "pos": np.zeros((3, 2))}))


# -- bounds before anything is allocated, and a budget per load step ----------------------------------------


@pytest.mark.parametrize("options, parameter", [
    (dict(particles=True), "particles"),
    (dict(seed=True), "seed"),
    (dict(particles=10**9), "particles"),
    (dict(youngs_modulus=1e30), "youngs_modulus"),
    (dict(timestep=1e-12), "timestep"),
    (dict(max_steps_per_load=0), "max_steps_per_load"),
    (dict(max_wall_time_per_load=-1), "max_wall_time_per_load"),
])
def test_absurd_sizes_and_stiffnesses_are_refused_up_front(options, parameter):
    with pytest.raises(InputError) as info:
        DEMSource(**options)
    assert info.value.parameter == parameter


def test_memory_is_estimated_against_what_is_available(monkeypatch):
    from granstat_dem import options as module

    monkeypatch.setattr(module, "available_memory", lambda: 10 * 2**20)
    DEMSource(particles=1000)  # about 2 MB
    with pytest.raises(InputError, match="GiB of memory") as info:
        DEMSource(particles=100_000)
    assert info.value.parameter == "particles"


def test_youngs_modulus_message_says_what_the_time_step_becomes():
    with pytest.raises(InputError) as info:
        DEMSource(youngs_modulus=1e30)
    text = str(info.value)
    assert "time step of" in text and "max_steps_per_load" in text and "2e+11" in text


@needs_jit
@pytest.mark.parametrize("option, value", [("max_steps_per_load", 1000), ("max_wall_time_per_load", 1e-9)])
def test_a_load_step_over_its_budget_stops_with_a_message(option, value):
    # the time step can fall during a run (stiffening contacts): the budget holds whatever it becomes
    sim = gs.open_source("dem", loads=[0], **SMALL).simulation()
    setattr(sim, option, value)
    with pytest.raises(InputError) as info:
        sim.run_protocol([0.0])
    assert info.value.parameter == option and "stopped" in str(info.value) and "settle" in str(info.value)
    assert sim.step_count <= (value if option == "max_steps_per_load" else sim.check_interval)


def test_the_budget_options_reach_the_simulation():
    sim = gs.open_source("dem", loads=[0], max_steps_per_load=12_345_678, max_wall_time_per_load=60.0,
                         **SMALL).simulation()
    assert sim.max_steps_per_load == 12_345_678 and sim.max_wall_time_per_load == 60.0


@needs_jit
@pytest.mark.parametrize("options, parameter, words", [
    (dict(loads=[0], youngs_modulus=1e4), "youngs_modulus", "far outside the steel preset"),
    (dict(loads=[0, 1e13]), "loads", "overlaps the piston .*far above the steel preset's range"),
    (dict(loads=[0], timestep=2e-5), "timestep", "you set is above the stability limit"),
    # these two had been blamed on "timestep", an option the user never gave, "above the stability limit"
    # even where the step was at the bound
    (dict(loads=[0], safety_factor=100), "safety_factor", "safety_factor = 100 times the Rayleigh time"),
    (dict(loads=[0], initial_speed=1e6), "initial_speed", "collide head-on with a Hertz overlap"),
])
def test_an_unstable_run_says_what_made_it_so(options, parameter, words):
    with pytest.raises(InputError, match=words) as info:
        gs.open_source("dem", **SMALL, **options).read()
    assert info.value.parameter == parameter


def test_an_instability_no_option_explains_does_not_say_the_step_is_above_its_bound():
    from granstat_dem import stability

    sim = gs.open_source("dem", loads=[0], initial_speed=0, **SMALL).simulation()
    cause, parameter = stability.instability_cause(sim)
    assert parameter == "safety_factor" and "no option stands out" in cause and "above" not in cause
    assert stability._impact_overlap(sim) is None  # at rest


def test_the_head_on_impact_overlap_follows_hertz():
    """delta = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5): at 4x the speed, 4^(4/5) the overlap."""
    from granstat_dem import stability

    slow = gs.open_source("dem", loads=[0], initial_speed=0.1, **SMALL).simulation()
    fast = gs.open_source("dem", loads=[0], initial_speed=0.4, **SMALL).simulation()
    (a, va), (b, vb) = stability._impact_overlap(slow), stability._impact_overlap(fast)
    assert vb == pytest.approx(4 * va) and b == pytest.approx(a * 4 ** 0.8)
    assert 1e-4 < a < 1e-2  # 0.1 m/s (up to ~0.4 m/s drawn) on steel: well inside the 0.2 bound
