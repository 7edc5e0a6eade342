"""What the content hash of the scene cache costs: a run that finds everything up to date, with and without it.

Runs a scene once (its outputs into a temporary folder), then times the
check of a second run, "is every step up to date?" (``Store.is_fresh`` over
the whole plan), against the baseline measured in the same run: the same
check with the content hash left out (size and modification time only, what
the cache did before).  Both are repeated and interleaved; the page cache is
warm (the files were just written), the usual case of a re-run.  Also
prints the bytes hashed and the time of the first, computing run.

    python benchmarks/scene_cache.py [SCENE.toml] [--repeats N]

Default scene: docs/examples/scenes/steel_small.toml (2 DEM members of 120
spheres, 2 loads, 5 models).  Results: docs/benchmarks/scene_cache.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import pathlib
import platform
import shutil
import tempfile
import time

from granstat.scene import read_scene, run
from granstat.scene._plan import plan
from granstat.scene._store import Store

ROOT = pathlib.Path(__file__).resolve().parents[1]


def check(steps, fresh) -> float:
    started = time.perf_counter()
    results = [fresh(step) for step in steps]
    seconds = time.perf_counter() - started
    assert all(results), "the second run should find every step up to date"
    return seconds


def size_and_time_only(store: Store):
    """The baseline: the freshness check of the cache before content hashes (size and mtime only)."""
    def fresh(step) -> bool:
        manifest = store.manifest(step.id)
        if not manifest or manifest.get("hash") != step.hash:
            return False
        for relative, info in manifest["outputs"].items():
            stat = os.stat(store.path(relative))
            if stat.st_size != info["size"] or stat.st_mtime_ns != info["mtime_ns"]:
                return False
        return True

    return fresh


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scene", nargs="?", default=str(ROOT / "docs/examples/scenes/steel_small.toml"))
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    work = tempfile.mkdtemp(prefix="granstat-cache-bench-")
    try:
        scene = read_scene(args.scene)
        scene = dataclasses.replace(scene, output=dataclasses.replace(scene.output, dir=os.path.join(work, "out")))
        started = time.perf_counter()
        run(scene, scheduler="serial", out=lambda text: None)
        computing = time.perf_counter() - started
        steps = [step for step in plan(scene) if step.kind != "post"]
        store = Store(scene.output.dir)
        n_bytes = sum(os.path.getsize(store.path(o)) for step in steps for o in step.outputs)
        n_files = sum(len(step.outputs) for step in steps)
        with_hash, without = [], []
        baseline = size_and_time_only(store)
        for _ in range(args.repeats):
            without.append(check(steps, baseline))
            with_hash.append(check(steps, store.is_fresh))
        best_with, best_without = min(with_hash), min(without)
        print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, {platform.python_version()}, "
              f"load average {os.getloadavg()[0]:.2f}")
        print(f"scene {os.path.relpath(args.scene, ROOT)}: {len(steps)} steps, {n_files} outputs, "
              f"{n_bytes / 1e6:.2f} MB; the computing run took {computing:.1f} s")
        print(f"up-to-date check, best of {args.repeats}: size+mtime only (baseline) {best_without * 1e3:.2f} ms, "
              f"with content hashes {best_with * 1e3:.2f} ms: {best_with / best_without:.1f}x the baseline, "
              f"+{(best_with - best_without) * 1e3:.2f} ms "
              f"({(best_with - best_without) / computing * 100:.3f} % of the computing run); "
              f"hashing {n_bytes / 1e6 / max(best_with - best_without, 1e-9):.0f} MB/s")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
