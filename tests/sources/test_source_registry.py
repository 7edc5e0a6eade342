import subprocess
import sys
import textwrap
import warnings

import pytest

import granstat as gs
from conftest import pip_install_throwaway
from granstat import _plugins
from granstat.sources import ForceSource, registry


def test_builtin_csv_is_discovered_through_entry_points():
    from importlib.metadata import entry_points

    names = {ep.name for ep in entry_points(group="granstat.sources")}
    assert "csv" in names
    assert "csv" in gs.sources.available()
    assert gs.sources.get_source("csv").name == "csv"


def test_available_is_cached_and_refreshable():
    first = gs.sources.available()
    assert registry._discover.cache_info().currsize == 1
    gs.sources.refresh()
    assert registry._discover.cache_info().currsize == 0
    assert gs.sources.available() == first


def test_unknown_name_lists_available():
    with pytest.raises(gs.InputError, match=r"unknown source 'nope'; available: .*csv"):
        gs.open_source("nope")


def test_missing_dependency_is_named():
    class NeedsMissing(ForceSource):
        name = "needs"
        requires = ("a_module_that_is_not_installed_xyz",)

        def __init__(self, path=None):
            super().__init__(path)

    with pytest.raises(gs.InputError, match="installed but needs a_module_that_is_not_installed_xyz"):
        gs.open_source(NeedsMissing, "x")


def test_class_is_accepted_and_options_validated(tmp_path):
    class Tiny(ForceSource):
        name = "tiny"
        file_extensions = (".tiny",)

        def __init__(self, path=None, *, scale=1.0):
            if scale <= 0:
                raise gs.InputError("scale must be positive", parameter="scale")
            super().__init__(path, scale=scale)

        def _read(self):
            values = [float(v) * self.options["scale"] for v in open(self.path).read().split()]
            return gs.from_snapshots([{"normal_force": values}], source=self.name)

    path = tmp_path / "a.tiny"
    path.write_text("1 2 3")
    ds = gs.load(path, source=Tiny, scale=2.0)
    assert ds["normal_force"].values.tolist() == [2.0, 4.0, 6.0]
    assert '"scale": 2.0' in ds.attrs["source_options"]
    with pytest.raises(gs.InputError, match=r"no option 'shift'; its options are: scale"):
        gs.load(path, source=Tiny, shift=1)
    with pytest.raises(gs.InputError, match="scale must be positive"):
        gs.load(path, source=Tiny, scale=-1)
    assert Tiny.guess_can_open("x.TINY") and not Tiny.guess_can_open("x.csv")


def test_var_keyword_init_is_refused():
    with pytest.raises(TypeError, match="explicit keyword"):

        class Loose(ForceSource):  # noqa: F841
            def __init__(self, path=None, **options):
                super().__init__(path, **options)


def test_guess_failure_lists_sources(tmp_path):
    path = tmp_path / "mystery.bin"
    path.write_bytes(b"\x00\x01")
    with pytest.raises(gs.InputError, match="no source recognises this file"):
        gs.load(path)
    with pytest.raises(gs.InputError, match="no such file"):
        gs.load(tmp_path / "missing.csv")


def test_a_file_turned_down_by_its_content_names_the_source_of_its_extension(tmp_path):
    """A .fstat whose header the sniffing turns down: the source that reads .fstat files is named, and given
    that source, the reader says what it finds wrong, at its line (it had been only "no source recognises")."""
    import os
    import shutil

    from helpers import ROOT

    shutil.copy(os.path.join(ROOT, "tests", "data", "mercurydpm", "two_spheres.data"), tmp_path / "run.data")
    fstat = tmp_path / "run.fstat"
    fstat.write_text("# 0 1\n# 0 0 0 abc 1 2\n# 0.5 0.5 0 0 0 0\n")
    with pytest.raises(gs.InputError, match="source 'mercurydpm' reads files of its extension: "
                                            "pass source='mercurydpm'") as info:
        gs.load(fstat)
    assert info.value.file == str(fstat)
    with pytest.raises(gs.InputError, match="'abc' is not a number") as info:
        gs.load(fstat, source="mercurydpm")
    assert info.value.line == 2
    shared = tmp_path / "notes.txt"  # two sources read .txt files: both named, neither chosen
    shared.write_text("1 2\n")
    with pytest.raises(gs.InputError, match="sources 'pegs2' and 'yade' read files of its extension"):
        gs.load(shared)


PLUGIN_SETUP = """
[build-system]
requires = ["setuptools"]
build-backend = "setuptools.build_meta"

[project]
name = "granstat-photoelastic-test"
version = "0.0.1"

[project.entry-points."granstat.sources"]
photoelastic = "photoelastic_test.source:PhotoelasticSource"
brokenplugin = "photoelastic_test.broken:Nothing"
"""

PLUGIN_SOURCE = '''
import numpy as np
import granstat as gs
from granstat.sources import ForceSource


class PhotoelasticSource(ForceSource):
    name = "photoelastic"
    description = "G^2 photoelastic force estimates (test plugin)"
    file_extensions = (".g2",)

    def __init__(self, path=None, *, calibration=1.0):
        super().__init__(path, calibration=calibration)

    def _read(self):
        g2 = np.loadtxt(self.path, ndmin=1)
        return gs.from_snapshots(
            [{"normal_force": g2 * self.options["calibration"]}], source=self.name
        )
'''


@pytest.fixture(scope="module")
def third_party_site(tmp_path_factory):
    """pip-install a throwaway third-party package (offline) into its own folder."""
    return pip_install_throwaway(
        tmp_path_factory.mktemp("thirdparty"), PLUGIN_SETUP, "photoelastic_test",
        {"source": PLUGIN_SOURCE, "broken": "raise ImportError('this plugin is broken on purpose')\n"},
    )


def test_third_party_plugin_and_broken_plugin(third_party_site, tmp_path):
    data = tmp_path / "run.g2"
    data.write_text("1.0\n2.0\n4.0\n")
    script = textwrap.dedent(
        f"""
        import warnings, json
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import granstat as gs
            names = gs.sources.available()
        ds = gs.load({str(data)!r}, source="photoelastic", calibration=0.5)
        guessed = gs.load({str(data)!r})
        print(json.dumps({{
            "names": names,
            "forces": ds["normal_force"].values.tolist(),
            "guessed": guessed.attrs["source"],
            "warnings": [str(w.message) for w in caught],
            "broken": gs.sources.broken(),
        }}))
        """
    )
    import json
    import os

    env = dict(os.environ, PYTHONPATH=str(third_party_site))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert "photoelastic" in result["names"] and "csv" in result["names"]
    assert "brokenplugin" not in result["names"]
    assert result["forces"] == [0.5, 1.0, 2.0]
    assert result["guessed"] == "photoelastic"
    assert any("brokenplugin" in w and "broken on purpose" in w for w in result["warnings"])
    assert "broken on purpose" in result["broken"]["brokenplugin"]
    # the broken one gives a clear error when asked for by name
    script2 = "import granstat as gs\ntry:\n    gs.open_source('brokenplugin', 'x')\nexcept gs.InputError as e:\n    print(e)\n"
    out2 = subprocess.run([sys.executable, "-W", "ignore", "-c", script2], env=env, capture_output=True, text=True, check=True)
    assert "installed but cannot be used" in out2.stdout and "broken on purpose" in out2.stdout


def test_broken_plugin_warning_in_process(monkeypatch):
    class FakeEP:
        def __init__(self, name, value, target=None, error=None):
            self.name, self.value, self._target, self._error = name, value, target, error

        def load(self):
            if self._error:
                raise self._error
            return self._target

    csv_cls = gs.sources.get_source("csv")
    fakes = [FakeEP("csv", "granstat_csv.source:CSVSource", csv_cls),
             FakeEP("zzz", "zzz:Z", error=RuntimeError("boom")),
             FakeEP("csv", "other:CSV", csv_cls)]
    monkeypatch.setattr(_plugins, "entry_points", lambda group: fakes)
    registry.refresh()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            names = gs.sources.available()
        assert names == ["csv"]
        messages = [str(w.message) for w in caught]
        assert any("'zzz'" in m and "boom" in m for m in messages)
        assert any("registered twice" in m for m in messages)
    finally:
        monkeypatch.undo()
        registry.refresh()
