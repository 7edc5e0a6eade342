"""The DEM plugin's layout: one bound per option, the kernels' small helpers, the deprecated names."""

import ast
import os
import warnings

import numpy as np
import pytest
from helpers import TESTS

import granstat as gs
from granstat.dataset import WALL_IDS
from granstat.errors import InputError
from granstat_dem import _kernels as K, materials
from granstat_dem.options import BOUNDS, check
from granstat_dem.pack import Pack
from granstat_dem.source import DEMSource

PLUGIN = os.path.join(TESTS, "..", "plugins", "granstat_dem")


# -- options: every bound written once, the same refusal whichever way a value arrives ------------------------


@pytest.mark.parametrize("name, bad, good", [
    ("vacancy_fraction", 0.9, 0.895),
    ("size_spread", 0.5, 0.495),
    ("lattice_spacing", 10.0, 1.5),
    ("initial_speed", -1e-3, 0.0),
    ("width_diameters", 1.9, 2.5),
])
def test_the_lattice_builder_and_the_source_share_each_bound(name, bad, good):
    with pytest.raises(InputError) as direct:
        Pack.hexagonal(materials.STEEL, 10, **{name: bad})
    with pytest.raises(InputError) as source:
        DEMSource(particles=10, **{name: bad})
    assert direct.value.parameter == source.value.parameter == name
    Pack.hexagonal(materials.STEEL, 10, **{name: good})
    assert DEMSource(particles=10, **{name: good}).options[name] == good


@pytest.mark.parametrize("name, bad", [("local_damping", 1.0), ("ke_threshold", 0.0), ("balance_tolerance", -1.0),
                                       ("load_ramp", float("nan")), ("restitution", 0.0)])
def test_the_simulation_and_the_source_share_each_bound(name, bad):
    from granstat_dem.simulation import Simulation

    pack = Pack.hexagonal(materials.STEEL, 10, seed=1, width_diameters=6)
    with pytest.raises(InputError) as direct:
        Simulation(pack, **{name: bad})
    with pytest.raises(InputError) as source:
        DEMSource(**{name: bad})
    assert direct.value.parameter == source.value.parameter == name


def test_bounds_refuse_booleans_and_accept_none_only_where_optional():
    with pytest.raises(InputError, match="must be a number"):
        check("friction", True)
    assert check("friction", None) is None and BOUNDS["friction"].optional
    with pytest.raises(InputError):
        check("load_ramp", None)


def test_unknown_choices_list_the_available_ones():
    with pytest.raises(InputError, match="available: dynamics, quasistatic") as info:
        DEMSource(relaxation="fast")
    assert info.value.parameter == "relaxation"
    with pytest.raises(InputError, match="available: plate, spheres"):
        Pack.hexagonal(materials.STEEL, 10, piston="cone")


# -- the kernels' helpers against plain NumPy --------------------------------------------------------------


def test_cundall_damping_helper_is_the_local_damping_law():
    from numba import njit

    @njit
    def apply(a, v, c):
        out = np.empty_like(a)
        for k in range(a.size):
            out[k] = K.cundall_damped(a[k], v[k], c)
        return out

    rng = np.random.default_rng(3)
    a = rng.normal(size=200)
    v = rng.normal(size=200)
    v[::7] = 0.0
    for c in (0.0, 0.3, 0.9):
        np.testing.assert_array_equal(apply(a, v, c), a - c * np.abs(a) * np.sign(v))


def test_kernel_wall_numbers_map_to_the_datasets_wall_ids():
    from granstat_dem.snapshot import KERNEL_WALL_IDS

    assert KERNEL_WALL_IDS[K.WALL_LEFT] == WALL_IDS["left"] and KERNEL_WALL_IDS[K.WALL_RIGHT] == WALL_IDS["right"]
    assert KERNEL_WALL_IDS[K.WALL_BOTTOM] == WALL_IDS["bottom"] and KERNEL_WALL_IDS[K.WALL_PISTON] == WALL_IDS["top"]


def _modules():
    """{dotted name relative to the plugin: path} of every module of granstat_dem, the kernels' package included."""
    found = {}
    for folder, _, files in os.walk(PLUGIN):
        for name in files:
            if name.endswith(".py"):
                rel = os.path.relpath(os.path.join(folder, name), PLUGIN)[:-3].replace(os.sep, ".")
                found[rel.removesuffix(".__init__")] = os.path.join(folder, name)
    return found


def test_every_kernel_is_cached():
    decorated = 0
    for name, path in _modules().items():
        if not name.startswith("_kernels"):
            continue
        for node in ast.parse(open(path).read()).body:
            if isinstance(node, ast.FunctionDef):
                for dec in node.decorator_list:
                    assert isinstance(dec, ast.Call) and any(
                        kw.arg == "cache" and kw.value.value is True for kw in dec.keywords), node.name
                    decorated += 1
    assert decorated >= 10


def test_no_private_name_is_imported_across_modules():
    modules = _modules()
    assert {"_kernels", "_kernels.integrator", "options", "pack", "simulation", "protocol", "balance"} <= set(modules)
    for name, path in sorted(modules.items()):
        for node in ast.walk(ast.parse(open(path).read())):
            if isinstance(node, ast.ImportFrom):
                for alias in node.names:
                    private_module = f"{node.module}.{alias.name}".removeprefix("granstat_dem.") in modules
                    assert private_module or not alias.name.startswith("_"), \
                        f"{name} imports {alias.name} from {node.module}"


def test_the_old_names_are_gone():
    import importlib

    from granstat_dem import initial, placement
    from granstat_dem.simulation import Simulation

    for old in ("granstat_dem.scene", "granstat_dem.packing"):  # the shim, and packing's old name (placement)
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(old)
    assert not hasattr(placement, "poured_scene") and not hasattr(initial, "scene_from_state")
    assert not hasattr(Simulation, "scene")


def test_simulation_keeps_its_pack_out_of_the_state():
    from granstat_dem.simulation import Simulation

    pack = Pack.hexagonal(materials.STEEL, 10, seed=1, width_diameters=6)
    sim = Simulation(pack)
    assert sim.pack is pack
    assert "pack" not in sim.get_state() and "scene" not in sim.get_state()


def test_particles_true_is_not_one_particle():
    with pytest.raises(gs.InputError, match="particles must be an integer") as info:
        gs.open_source("dem", particles=True)
    assert info.value.parameter == "particles"
