"""The source contract declared on ForceSource: file options, keywords, list options, steps, checked at class time."""

import numpy as np
import pytest

import granstat as gs
from granstat import ForceSource, InputError, SteppedSource
from granstat.scene._source_options import expects_list, file_options, is_file_option, steps_option


def test_the_base_declares_the_whole_contract_with_defaults():
    assert ForceSource.file_options == ()
    assert ForceSource.option_keywords == {}
    assert ForceSource.list_options == ()
    assert ForceSource.steps_option is None
    assert ForceSource.several_paths is False and ForceSource.option_help == {}


def test_each_builtin_plugin_declares_its_own_file_options():
    csv, lammps, dem = (gs.sources.get_source(n) for n in ("csv", "lammps", "dem"))
    assert file_options(csv) == ("path", "calibration", "metadata")
    assert file_options(lammps) == ("path", "atoms")
    assert is_file_option(dem, "initial", "pack.data") and not is_file_option(dem, "initial", "poured")
    assert not is_file_option(csv, "units", "kN")
    assert steps_option(dem) == "loads" and steps_option(csv) is None
    assert expects_list(dem, "loads") and not expects_list(csv, "units")


@pytest.mark.parametrize("attribute, value", [("file_options", ("missing",)), ("list_options", ("missing",)),
                                              ("option_keywords", {"missing": ("x",)})])
def test_a_declared_name_that_init_does_not_take_is_refused_when_the_class_is_defined(attribute, value):
    with pytest.raises(TypeError, match=f"{attribute} names missing"):
        type("Bad", (ForceSource,), {attribute: value, "__init__": lambda self, path=None, *, table=None: None})


def test_keywords_belong_to_a_file_option_and_steps_need_iter_steps():
    def init(self, path=None, *, table=None, loads=(1,)):
        super(type(self), self).__init__(path, table=table, loads=loads)

    with pytest.raises(TypeError, match="not one of its file_options"):
        type("Bad", (ForceSource,), {"option_keywords": {"table": ("none",)}, "__init__": init})
    with pytest.raises(TypeError, match="does not implement iter_steps"):
        type("Bad", (ForceSource,), {"steps_option": "loads", "__init__": init})
    with pytest.raises(TypeError, match="sets no steps_option"):
        type("Bad", (SteppedSource,), {"__init__": init})
    with pytest.raises(TypeError, match="steps_option names heights"):
        type("Bad", (SteppedSource,), {"steps_option": "heights", "__init__": init})


class Spring:
    """A chain of grains pressed by a load: the force is the load, the state its step count."""

    def __init__(self):
        self.steps = 0
        self.history = np.zeros(0)

    def get_state(self):
        return {"steps": self.steps, "history": self.history.copy()}

    def set_state(self, state):
        self.steps = int(state["steps"])
        self.history = np.asarray(state["history"], dtype=float)


class Chain(SteppedSource):
    name = "chain"
    requires_path = False
    steps_option = "loads"

    def __init__(self, path=None, *, loads=(1.0, 2.0, 3.0), grains: int = 4):
        super().__init__(path, loads=list(loads), grains=grains)

    def simulator(self):
        return Spring()

    def advance(self, spring, load):
        spring.steps += 1
        spring.history = np.append(spring.history, load)
        force = np.full(self.options["grains"], float(load)) * (1 + 0.1 * np.arange(self.options["grains"]))
        return {"normal_force": force, "applied_load": float(load), "timestep": spring.steps}


def test_a_stepped_source_reads_and_resumes_its_steps_from_a_state():
    whole = Chain().read()
    assert whole.sizes["snapshot"] == 3 and list(whole.timestep.values) == [1, 2, 3]
    steps = Chain().iter_steps()
    first, state = next(steps)
    steps.close()
    assert state["step_index"] == 0 and state["steps"] == 1
    rest = list(Chain().iter_steps(state))
    assert [int(ds.timestep[0]) for ds, _ in rest] == [2, 3]
    assert np.array_equal(rest[-1][0].normal_force.values, whole.normal_force.values[-4:])
    assert list(rest[-1][1]["history"]) == [1.0, 2.0, 3.0]
    with pytest.raises(InputError, match="no step_index"):
        next(Chain().iter_steps({"steps": 1}))


def test_a_file_source_does_not_run_steps(tmp_path):
    (tmp_path / "x.csv").write_text("normal_force\n1.0\n")
    with pytest.raises(NotImplementedError, match="does not run step by step"):
        gs.open_source("csv", tmp_path / "x.csv").iter_steps()
