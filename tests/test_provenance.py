"""Every result records the platform it was computed on (issue 22: the paper's trajectories depend on the CPU)."""

import json

import numpy as np

import granstat as gs
from granstat import provenance
from granstat.provenance import platform_info

KEYS = {"cpu", "machine", "cores", "llvm_cpu", "llvm_features", "numpy_simd", "python", "numpy", "numba",
        "llvmlite", "scipy"}


def test_platform_record_names_the_cpu_and_the_versions():
    info = platform_info()
    assert KEYS <= set(info)
    assert info["numpy"] == np.__version__
    import numba

    assert info["numba"] == numba.__version__
    assert info["cpu"] and info["llvm_cpu"]


def test_platform_follows_numba_cpu_name(monkeypatch):
    monkeypatch.setenv("NUMBA_CPU_NAME", "generic")
    assert platform_info()["llvm_cpu"] == "generic"


def test_source_read_and_fit_record_the_platform(tmp_path):
    path = tmp_path / "forces.csv"
    rng = np.random.default_rng(0)
    path.write_text("F\n" + "\n".join(f"{v:.6g}" for v in rng.exponential(1.0, 400)) + "\n")
    ds = gs.load(str(path), source="csv")
    recorded = json.loads(ds.attrs["platform"])
    assert recorded == json.loads(json.dumps(platform_info()))
    gs.save(ds, tmp_path / "pack.nc")
    assert json.loads(gs.load_dataset(tmp_path / "pack.nc").attrs["platform"]) == recorded
    report = gs.fit(ds, models="gaussian")
    assert json.loads(report.attrs["platform"])["numba"] == recorded["numba"]
    assert "platform" in report.to_xarray().attrs


def test_platform_without_llvmlite_or_numpy_simd(monkeypatch):
    """Without llvmlite's binding (numba not importable) or NumPy's CPU table, the record says None there."""
    monkeypatch.delenv("NUMBA_CPU_NAME", raising=False)  # CI's NUMBA_CPU_NAME=generic would name the CPU
    provenance._static.cache_clear()
    monkeypatch.setattr(provenance, "llvm", None)
    monkeypatch.setattr(provenance, "NUMPY_CPU_FEATURES", None)
    try:
        info = provenance.platform_info()
        assert info["llvm_cpu"] is None and info["llvm_features"] is None and info["numpy_simd"] is None
        assert info["numpy"] == np.__version__
    finally:
        provenance._static.cache_clear()
