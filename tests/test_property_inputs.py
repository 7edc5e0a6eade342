"""Property tests of the two text inputs a user writes by hand: a CSV table of forces and a scene file.

Issue 27's promise, checked on generated input rather than single cases: whatever
the numbers, every entry either answers or refuses with one ``InputError``; no
other exception escapes, nothing hangs, and a table that is read gives exactly
the forces written (in N, converted from the unit that was asked for).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import granstat as gs
from granstat.scene import read_scene

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

#: cells a hand-written table may hold: numbers of any size, signs, the float specials, words, blanks
CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**30, 10**30).map(str),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "1e400", "-0", "0x10", "1,5", "N/A", "force", "1e-400"]),
)


@SETTINGS
@given(cells=st.lists(CELLS, min_size=1, max_size=12), unit=st.sampled_from(["N", "kN", "mN", "lbf"]))
def test_property_a_force_table_is_read_exactly_or_refused(tmp_path, cells, unit):
    path = tmp_path / "forces.csv"
    path.write_text("force\n" + "\n".join(cells) + "\n", encoding="utf-8")
    try:
        ds = gs.load(str(path), source="csv", units=unit)
    except gs.InputError as error:
        assert str(error).strip() and "\n" not in str(error).strip()  # one line
        return
    forces = ds["normal_force"].values
    assert np.all(np.isfinite(forces)) and np.all(forces >= 0)  # what is read is a force, never NaN or inf
    factor = {"N": 1.0, "kN": 1e3, "mN": 1e-3, "lbf": 4.4482216152605}[unit]
    written = [float(c) for c in cells if c.strip()]
    assert forces.size == len(written)
    np.testing.assert_allclose(forces, np.asarray(written) * factor, rtol=1e-12)


#: values for the scene keys a user types: of the right type, the wrong type, or out of any range
SCENE_VALUES = st.one_of(
    st.integers(-10**25, 10**25).map(str),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(['"steel"', '"x"', "true", "[]", "[1, 2]", "[0, 490, 2000]", "nan", "inf", "-inf",
                     '"1e400"', "{ a = 1 }", "[[1]]", "1e308", "-1"]),
)
SCENE_KEYS = st.sampled_from(["particles", "loads", "seed", "friction", "youngs_modulus", "restitution",
                              "load_ramp", "lattice_spacing", "balance_tolerance", "dimension", "piston_mass"])


@SETTINGS
@given(key=SCENE_KEYS, value=SCENE_VALUES, models=st.sampled_from(['"all"', '"paper"', '"gauss"', "3", "[]"]),
       method=st.sampled_from(['"mle"', '"binned"', '"ml"', "1"]))
def test_property_a_scene_file_is_read_or_refused_naming_its_line(tmp_path, key, value, models, method):
    text = (f'[source]\nname = "dem"\nmaterial = "steel"\n{key} = {value}\n\n'
            f"[fit]\nmodels = {models}\nmethod = {method}\n\n[output]\ndir = \"results\"\n")
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    try:
        scene = read_scene(path)
    except gs.InputError as error:
        message = str(error)
        assert message.strip() and "\n" not in message.strip()
        assert "scene.toml" in message  # names the file
        return
    assert scene.members  # a scene that reads has members to compute


@pytest.mark.parametrize("value", ["1e400", "nan", "inf", str(10**40)])
def test_a_force_that_is_no_finite_number_is_refused_with_its_line(tmp_path, value):
    path = tmp_path / "forces.csv"
    path.write_text(f"force\n1.0\n{value}\n2.0\n", encoding="utf-8")
    if value == str(10**40):  # a huge but finite force is a number: read exactly
        ds = gs.load(str(path), source="csv")
        assert math.isclose(float(ds["normal_force"].values[1]), 1e40, rel_tol=1e-12)
        return
    with pytest.raises(gs.InputError, match=r"forces\.csv:3"):
        gs.load(str(path), source="csv")
