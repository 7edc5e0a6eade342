"""The DEM under hostile options: initial files (Latin-1, gzip, cut short), ramps that would never end,
and instabilities blamed on their actual cause."""

from __future__ import annotations

import gzip
import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.errors import InputError

from helpers import needs_jit

ATOMS = [(1, 1, 0.01, 7900, 0.01, 0.01, 0.0), (2, 1, 0.01, 7900, 0.03, 0.01, 0.0),
         (3, 1, 0.01, 7900, 0.02, 0.03, 0.0)]


def data_text(title="test", velocities=None, comment=""):
    lines = [f"{title}\n\n{len(ATOMS)} atoms\n1 atom types\n\n", "0 0.05 xlo xhi\n0 0.1 ylo yhi\n-0.5 0.5 zlo zhi\n",
             f"\nAtoms # sphere{comment}\n\n"]
    lines += [" ".join(str(v) for v in a) + "\n" for a in ATOMS]
    if velocities is not None:
        lines.append("\nVelocities\n\n")
        lines += [f"{a} 0.1 0 0 0 0 0\n" for a in velocities]
    return "".join(lines)


def _read(path):
    from granstat_dem.initial import read_initial

    return read_initial(str(path))


@pytest.mark.parametrize("where", ["title", "comment"])
def test_a_data_file_with_latin1_bytes_is_read(tmp_path, where):
    text = data_text(title="caf\xe9 pack" if where == "title" else "test", comment=" r\xe9sum\xe9" if where == "comment" else "")
    path = tmp_path / "data.pack"
    path.write_bytes(text.encode("latin-1"))
    assert _read(path).position.shape == (3, 2)


def test_a_latin1_byte_in_a_number_is_refused_with_its_line(tmp_path):
    text = data_text().replace("0.03 0.01 0.0", "0.03 0.0\xb51 0.0")
    path = tmp_path / "data.pack"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(InputError) as caught:
        _read(path)
    assert caught.value.file == str(path) and caught.value.line is not None


def test_a_gzip_data_file_is_read(tmp_path):
    path = tmp_path / "data.pack.gz"
    path.write_bytes(gzip.compress(data_text(velocities=[1, 2, 3]).encode()))
    state = _read(path)
    assert state.position.shape == (3, 2)
    np.testing.assert_allclose(state.velocity[:, 0], 0.1)


@pytest.mark.parametrize("given", [[1], [1, 2], [2, 3], [3]])
def test_a_velocities_section_cut_short_is_refused(tmp_path, given):
    path = tmp_path / "data.pack"
    path.write_text(data_text(velocities=given))
    with pytest.raises(InputError, match="Velocities section gives") as caught:
        _read(path)
    assert caught.value.file == str(path)


def test_a_velocity_given_twice_or_not_finite_is_refused(tmp_path):
    path = tmp_path / "data.pack"
    path.write_text(data_text(velocities=[1, 2, 3, 2]))
    with pytest.raises(InputError, match="second velocity"):
        _read(path)
    path.write_text(data_text(velocities=[1, 2, 3]).replace("3 0.1 0 0", "3 nan 0 0"))
    with pytest.raises(InputError, match="not finite"):
        _read(path)


@pytest.mark.parametrize("ramp", [1e10, 1e300, 1.7e308])
def test_a_ramp_that_would_never_end_is_refused_before_running(ramp):
    with pytest.raises(InputError) as caught:
        gs.open_source("dem", particles=10, loads=[0, 10], load_ramp=ramp, max_wall_time_per_load=5)
    assert caught.value.parameter == "load_ramp" and "max_steps_per_load" in str(caught.value)


@needs_jit
def test_the_wall_time_is_checked_inside_a_long_kernel_run():
    # a ramp of 10 s (3.7 million steps: one kernel call before) with a budget of 0.3 s of wall time
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError) as caught:
            gs.open_source("dem", particles=12, loads=[0, 10], load_ramp=10.0, max_steps_per_load=10**8,
                           max_wall_time_per_load=0.3).read()
    assert caught.value.parameter == "max_wall_time_per_load"


@needs_jit
@pytest.mark.parametrize("options, parameter, words", [
    (dict(wall_youngs_modulus=1e3), "wall_youngs_modulus", ["wall is soft", "overlaps the bottom wall"]),
    (dict(piston_mass=1e6), "piston_mass", ["piston's weight"]),
    (dict(piston_mass=1e6, piston="spheres"), "piston_mass", ["piston's weight"]),
    # a safety_factor above 0.5 (the contacts' bound caps the step) does not hide the heavy piston
    (dict(piston_mass=1e6, safety_factor=2), "piston_mass", ["piston's weight"]),
    (dict(loads=[0, 1e9]), "loads", ["overlaps the piston", "load"]),
])
def test_an_instability_names_its_actual_cause(options, parameter, words):
    options = {"loads": [0, 10], **options}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError) as caught:
            gs.open_source("dem", particles=30, max_wall_time_per_load=60, **options).read()
    assert caught.value.parameter == parameter, str(caught.value)
    for word in words:
        assert word in str(caught.value)
    assert "use a time step below" not in str(caught.value)


#: Found by the option sweep of round 27 (every DEM option at 0, -1, 1e-300, 1e308, nan, inf, 1e6, 0.999): each
#: of these had raised a traceback (the 3D diagnosis called the 2D contact functions: AttributeError; an
#: underflow: ZeroDivisionError), or named another option than the one at fault.
@needs_jit
@pytest.mark.parametrize("dimension, options, parameter, words", [
    (3, dict(initial_speed=1e6), "initial_speed", ["collide head-on"]),
    (3, dict(piston_mass=1e6), "piston_mass", ["piston's weight"]),
    (3, dict(tangential_damping=1e308), "tangential_damping", ["eta_t / eta_n"]),
    (2, dict(density=1e308), "density", ["far outside the steel preset's"]),
    (3, dict(density=1e308), "density", ["far outside the steel preset's"]),
    (2, dict(density=1e-300), "density", ["density = 1e-300 kg/m^3", "steps per load"]),
    (2, dict(safety_factor=1e-300), "safety_factor", ["safety_factor = 1e-300", "steps per load"]),
    (2, dict(piston_mass=1e-300), "piston_mass", ["far below a sphere's"]),
    (2, dict(tangential_damping=1e308), "tangential_damping", ["eta_t / eta_n"]),
    (2, dict(wall_youngs_modulus=1e6), "wall_youngs_modulus", ["wall is soft", "overlaps the piston"]),
    (2, dict(youngs_modulus=1e6), "youngs_modulus", ["too soft for the load 490 N"]),
    (2, dict(width_diameters=1e308), "width_diameters", ["must be <= 1e+06"]),
    (3, dict(width_diameters=1e6), "width_diameters", ["layers of about 1e+12 lattice sites"]),  # was MemoryError
    (2, dict(settled_snapshot=-1), "settled_snapshot", ["must be true or false"]),  # bool(-1): had run as True
    (2, dict(settled_snapshot=0.999), "settled_snapshot", ["must be true or false"]),
])
def test_an_extreme_option_is_refused_naming_it(dimension, options, parameter, words):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(InputError) as caught:
            gs.open_source("dem", dimension=dimension, particles=20, **options).read()
    assert caught.value.parameter == parameter, str(caught.value)
    for word in words:
        assert word in str(caught.value), str(caught.value)
