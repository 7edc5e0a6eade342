"""Contact rows per second of the engine readers (yade, deme, chrono, pegs2), against the LAMMPS reader.

For each reader a synthetic file of about ``--mb`` megabytes is written in /tmp
(never in the repository), in the engine's own layout and number format:

* ``yade``: the ``O.interactions`` text (15 columns, Python ``repr``: 17
  significant digits) with its bodies table;
* ``yade-vtk``: ``export.VTKExporter.exportInteractions`` legacy VTK
  (``%g``), with its spheres file (read through the ``vtk`` package);
* ``yade-vtp``: ``VTKRecorder``'s binary ``intr`` ``.vtp`` (appended,
  zlib) with its ``spheres`` ``.vtu`` (radii and ids), written by ``vtk``'s
  XML writers;
* ``deme``: ``writeContactsAsCsv`` with the default columns
  (``contact_type,A,B,geoA,geoB,f_x,f_y,f_z,X,Y,Z`` + the Hertz model's 4
  wildcards ``delta_tan_x/y/z, delta_time``, ``%g``)
  with a ``WriteSphereFile`` CSV;
* ``chrono``: ``WriteContactInfoFile`` (``bi, bj, n_mag, fx, fy, fz, mx, my,
  mz``, ``%g``) with a ``WriteParticleFile`` CSV;
* ``pegs2``: an ``Adjacency_list.txt`` (``writematrix``: 15 significant
  digits) of 100 frames with ``particle_positions.txt``;

and the baseline, a LAMMPS ``dump local`` file of the same size
(``benchmarks/lammps_read.py``'s: 20 columns, ``%g``, 10 000 contacts a
frame) read by ``gs.load(..., source="lammps", preset="lammps-granular")``.
Each reading runs in its own fresh Python process, which reads the file once
untimed (imports, entry points, numba's kernels, the page cache) and then
once on the clock; the repetitions are interleaved; the median
rows per second of each reader and its ratio to the LAMMPS reader's (the
median of the per-repetition ratios) are printed, ``--json`` as one object.

``--ceiling`` adds, for ``yade-vtk`` and ``yade-vtp``, the ``vtk`` package's
own readers alone on the same files (``vtkGenericDataObjectReader`` with every
array, or the XML readers), counted by the rows of the reading they stand for:
the rows per second that no reader built on ``vtk`` can pass.

``--lammps-repr`` adds the LAMMPS reader on its own layout written with
17-digit numbers, the number format of YADE's text: what a reader pays for
exact decimal conversion off the fast path.  ``--compare CHECKOUT`` times
every engine reader again with another checkout's code (``git archive main
| tar -x -C /tmp/main``), interleaved with the others: before and after a
change, in the same run.

    python benchmarks/engines_read.py --mb 40 --repeat 3 --lammps-repr
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lammps_read import HEADER, make_file as make_lammps  # noqa: E402

N_PARTICLES = 20000


def _pairs(rng, n, particles=N_PARTICLES, ordered=False):
    """``n`` distinct pairs of particles 0 .. particles - 1 (i != j), in random order: an engine lists each
    interaction once (``ordered``: (i, j) and (j, i) differ, PeGS2's two fits of a pair)."""
    i = rng.integers(0, particles, n)
    j = (i + rng.integers(1, particles, n)) % particles
    while True:
        key = i * particles + j if ordered else np.minimum(i, j) * particles + np.maximum(i, j)
        _, first = np.unique(key, return_index=True)
        if first.size == n:
            return i, j
        repeat = np.setdiff1d(np.arange(n), first)  # drawn again until every pair differs
        i[repeat] = rng.integers(0, particles, repeat.size)
        j[repeat] = (i[repeat] + rng.integers(1, particles, repeat.size)) % particles


def _rows_for(target_mb: float, bytes_per_row: float) -> int:
    return max(1000, int(target_mb * 1e6 / bytes_per_row))


def make_yade(folder, target_mb, rng):
    positions = rng.uniform(0, 0.1, (N_PARTICLES, 3))
    body = "".join(f"{k + 5} Sphere {x!r} {y!r} {z!r} 0.0012 6e-06 0 0 0 0 0 0\n" for k, (x, y, z) in
                   enumerate(positions.tolist()))
    walls = "".join(f"{k} Wall 0.0 0.0 0.0 0.0 0.0 0 0 0 0 0 0\n" for k in range(5))
    with open(os.path.join(folder, "b-bodies.txt"), "w") as h:
        h.write("# bench\n# id shape x y z radius mass vx vy vz Fx Fy Fz\n" + walls + body)
    n = _rows_for(target_mb, 300)
    i, j = _pairs(rng, n)
    a, b = np.minimum(i, j) + 5, np.maximum(i, j) + 5
    normal = positions[b - 5] - positions[a - 5]
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    fn = normal * rng.gamma(2.0, 0.01, n)[:, None]
    fs = rng.normal(scale=1e-3, size=(n, 3))
    cp = (positions[a - 5] + positions[b - 5]) / 2
    depth = rng.uniform(1e-8, 1e-6, n)
    table = np.column_stack([fn, fs, cp, normal, depth])
    path = os.path.join(folder, "b-interactions.txt")
    with open(path, "w") as h:
        h.write("# bench; iter 1 time 0.5\n# id1 id2 fn_x fn_y fn_z fs_x fs_y fs_z cp_x cp_y cp_z n_x n_y n_z "
                "penetrationDepth\n")
        for k in range(n):
            h.write(f"{a[k]} {b[k]} " + " ".join(repr(float(v)) for v in table[k]) + "\n")
    return path, {"source": "yade"}


def make_yade_vtk(folder, target_mb, rng):
    positions = rng.uniform(0, 0.1, (N_PARTICLES, 3))
    with open(os.path.join(folder, "b-spheres-00000000.vtk"), "w") as h:
        h.write(f"# vtk DataFile Version 3.0.\nbench\nASCII\n\nDATASET POLYDATA\nPOINTS {N_PARTICLES} double\n")
        h.write("".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in positions))
        h.write(f"\nPOINT_DATA {N_PARTICLES}\nSCALARS radius double 1\nLOOKUP_TABLE default\n")
        h.write("0.0012\n" * N_PARTICLES)
        h.write("\nSCALARS id double 1\nLOOKUP_TABLE default\n" + "".join(f"{k}\n" for k in range(N_PARTICLES)))
    n = _rows_for(target_mb, 190)
    i, j = _pairs(rng, n)
    normal = positions[j] - positions[i]
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    fn = normal * rng.gamma(2.0, 0.01, n)[:, None]
    path = os.path.join(folder, "b-intrs-00000000.vtk")
    with open(path, "w") as h:
        h.write(f"# vtk DataFile Version 3.0.\nbench\nASCII\n\nDATASET POLYDATA\nPOINTS {2 * n} double\n")
        ends = np.empty((2 * n, 3))
        ends[0::2], ends[1::2] = positions[i], positions[j]
        h.write("".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in ends))
        h.write(f"\nLINES {n} {3 * n}\n" + "".join(f"2 {2 * k} {2 * k + 1}\n" for k in range(n)))
        h.write(f"\n\nCELL_DATA {n}\n\nVECTORS normalForce double\n" + "".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in fn))
        for name, values in (("id1", i), ("id2", j)):
            h.write(f"\nSCALARS {name} double 1\nLOOKUP_TABLE default\n" + "".join(f"{v}\n" for v in values))
    return path, {"source": "yade"}


def make_yade_vtp(folder, target_mb, rng):
    """VTKRecorder's binary output (its default: appended raw data, zlib-compressed, what ``ascii=False`` writes):
    ``intrs.<iter>.vtp`` (a point per body, a LINE per sphere-sphere interaction, ``forceN`` and ``absForceT``)
    with ``spheres.<iter>.vtu`` (``radii`` and ``ids``), written by the ``vtk`` package's XML writers."""
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray

    positions = rng.uniform(0, 0.1, (N_PARTICLES, 3))
    grid = vtk.vtkUnstructuredGrid()
    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(positions, deep=True))
    grid.SetPoints(points)
    cells = vtk.vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(np.arange(N_PARTICLES + 1, dtype=np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(np.arange(N_PARTICLES, dtype=np.int64), deep=True))
    grid.SetCells(vtk.VTK_VERTEX, cells)
    for name, values in (("radii", np.full(N_PARTICLES, 0.0012)), ("ids", np.arange(N_PARTICLES, dtype=float))):
        array = numpy_to_vtk(values, deep=True)
        array.SetName(name)
        grid.GetPointData().AddArray(array)
    writer = vtk.vtkXMLUnstructuredGridWriter()
    writer.SetFileName(os.path.join(folder, "b-spheres.1000.vtu"))
    writer.SetInputData(grid)
    writer.SetDataModeToAppended()
    writer.Write()
    n = _rows_for(target_mb, 52)
    i, j = _pairs(rng, n)
    poly = vtk.vtkPolyData()
    poly.SetPoints(points)
    lines = vtk.vtkCellArray()
    lines.SetData(numpy_to_vtkIdTypeArray(2 * np.arange(n + 1, dtype=np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(np.column_stack([i, j]).astype(np.int64).ravel(), deep=True))
    poly.SetLines(lines)
    for name, values in (("forceN", rng.gamma(2.0, 0.01, n)), ("absForceT", np.abs(rng.normal(scale=1e-3, size=(n, 3))))):
        array = numpy_to_vtk(values, deep=True)
        array.SetName(name)
        poly.GetCellData().AddArray(array)
    path = os.path.join(folder, "b-intrs.1000.vtp")
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName(path)
    writer.SetInputData(poly)
    writer.SetDataModeToAppended()
    writer.Write()
    return path, {"source": "yade", "spheres": os.path.join(folder, "b-spheres.1000.vtu")}


def make_deme(folder, target_mb, rng):
    positions = rng.uniform(0, 0.1, (N_PARTICLES, 3))
    spheres = os.path.join(folder, "spheres.csv")
    with open(spheres, "w") as h:
        h.write("X,Y,Z,r\n" + "".join(f"{x:g},{y:g},{z:g},0.0012\n" for x, y, z in positions))
    n = _rows_for(target_mb, 134)
    i, j = _pairs(rng, n)
    normal = positions[j] - positions[i]
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    f = -normal * rng.gamma(2.0, 0.01, n)[:, None]
    cp = (positions[i] + positions[j]) / 2
    delta_tan = rng.normal(scale=1e-5, size=(n, 3))  # the Hertz model's wildcards: tangential history, contact age
    delta_time = rng.uniform(0, 0.5, n)
    path = os.path.join(folder, "DEMdemo_contact_0001.csv")
    with open(path, "w") as h:
        h.write("contact_type,A,B,geoA,geoB,f_x,f_y,f_z,X,Y,Z,delta_tan_x,delta_tan_y,delta_tan_z,delta_time\n")
        for k in range(n):
            h.write(f"SS,{i[k]},{j[k]},{i[k]},{j[k]},{f[k, 0]:g},{f[k, 1]:g},{f[k, 2]:g},{cp[k, 0]:g},{cp[k, 1]:g},"
                    f"{cp[k, 2]:g},{delta_tan[k, 0]:g},{delta_tan[k, 1]:g},{delta_tan[k, 2]:g},{delta_time[k]:g}\n")
    return path, {"source": "deme", "spheres": spheres}


def make_chrono(folder, target_mb, rng):
    positions = rng.uniform(0, 10, (N_PARTICLES, 3))
    particles = os.path.join(folder, "step000001.csv")
    with open(particles, "w") as h:
        h.write("x,y,z,absv\n" + "".join(f"{x:g},{y:g},{z:g},0\n" for x, y, z in positions))
    n = _rows_for(target_mb, 85)
    i, j = _pairs(rng, n)
    a, b = np.minimum(i, j), np.maximum(i, j)
    values = np.column_stack([rng.gamma(2.0, 1000.0, n), rng.normal(scale=50, size=(n, 3)), np.zeros((n, 3))])
    path = os.path.join(folder, "contact000001.csv")
    with open(path, "w") as h:
        h.write("bi, bj, n_mag, fx, fy, fz, mx, my, mz\n")
        for k in range(n):
            h.write(f"{a[k]}, {b[k]}, " + ", ".join(f"{v:g}" for v in values[k]) + "\n")
    return path, {"source": "chrono", "units": "cgs", "particles": particles, "radius": 0.1}


def make_pegs2(folder, target_mb, rng):
    frames = 100
    n = _rows_for(target_mb, 55) // frames
    discs = 2000
    with open(os.path.join(folder, "particle_positions.txt"), "w") as h:
        for frame in range(1, frames + 1):
            xy = rng.uniform(0, 4000, (discs, 2))
            h.write("".join(f"{frame},{k + 1},{x:.15g},{y:.15g},51,0\n" for k, (x, y) in enumerate(xy)))
    with open(os.path.join(folder, "contactDetect_params.txt"), "w") as h:
        h.write("metersperpixel\t4.375e-05\t\n")
    path = os.path.join(folder, "Adjacency_list.txt")
    with open(path, "w") as h:
        for frame in range(1, frames + 1):
            i, j = _pairs(rng, n, discs, ordered=True)
            i, j = i + 1, j + 1  # PeGS2's ids start at 1
            ft, fn = rng.normal(scale=0.002, size=n), rng.gamma(2.0, 0.01, n)
            h.write("".join(f"{frame},{i[k]},{j[k]},{ft[k]:.15g},{fn[k]:.15g}\n" for k in range(n)))
    return path, {"source": "pegs2"}


def make_lammps_repr(path, target_mb, rng):
    """The LAMMPS baseline's layout with every number written as Python's repr (17 significant digits): the
    number format of YADE's interactions text, read by the LAMMPS reader."""
    n = 10000
    ids = rng.integers(1, 200000, size=(n, 2))
    ids[ids[:, 0] == ids[:, 1], 1] += 1
    values = np.empty((n, 17))  # the columns of lammps_read.make_file, at full precision
    values[:, 0] = rng.uniform(1.8e-3, 2.2e-3, n)
    values[:, 1] = rng.gamma(2.0, 5e-3, n)
    direction = rng.normal(size=(n, 3))
    direction[:, 2] = 0
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    values[:, 2:5] = direction * values[:, 1:2]
    values[:, 5:8] = rng.normal(scale=1e-3, size=(n, 3))
    values[:, 8] = np.linalg.norm(values[:, 5:8], axis=1)
    values[:, 9:13] = rng.normal(scale=1e-9, size=(n, 4))
    values[:, 13] = 0.0
    values[:, 14:17] = -direction * values[:, 0:1]
    block = "".join(f"{k + 1} {ids[k, 0]} {ids[k, 1]} " + " ".join(repr(float(v)) for v in values[k]) + "\n"
                    for k in range(n)).encode()
    frames = max(1, int(round(target_mb * 1e6 / len(block))))
    with open(path, "wb") as handle:
        for frame in range(frames):
            handle.write((f"ITEM: TIMESTEP\n{1000 * frame}\nITEM: NUMBER OF ENTRIES\n{n}\n"
                          "ITEM: BOX BOUNDS ff ff pp\n0 0.4\n0 0.7\n-0.001 0.001\n"
                          f"ITEM: ENTRIES {HEADER} \n").encode())
            handle.write(block)
    return path, {"source": "lammps", "preset": "lammps-granular"}


MAKERS = {"yade": make_yade, "yade-vtk": make_yade_vtk, "yade-vtp": make_yade_vtp, "deme": make_deme, "chrono": make_chrono,
          "pegs2": make_pegs2}

_RUNNER = textwrap.dedent(r"""
    import json, os, sys, time, resource
    import granstat as gs
    from granstat.sources import get_source
    kind, path, options = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
    options.pop("header", None)
    ceiling = options.pop("ceiling", None)
    ds = gs.load(path, **options)  # warm up: imports, entry points, numba kernels, the file in the page cache
    def cpu_s():
        usage = resource.getrusage(resource.RUSAGE_SELF)
        return usage.ru_utime + usage.ru_stime
    c0 = cpu_s()
    t0 = time.perf_counter()
    if ceiling:  # the vtk package's own readers alone, on the same files: what no reader built on them can beat
        import vtk
        for name in ceiling:
            reader = (vtk.vtkXMLPolyDataReader() if name.endswith(".vtp") else vtk.vtkXMLUnstructuredGridReader()
                      if name.endswith(".vtu") else vtk.vtkGenericDataObjectReader())
            if not name.endswith((".vtp", ".vtu")):
                reader.ReadAllScalarsOn()
                reader.ReadAllVectorsOn()
            reader.SetFileName(name)
            reader.Update()
    else:
        ds = gs.load(path, **options)
    elapsed = time.perf_counter() - t0
    print(json.dumps({"kind": kind, "seconds": elapsed, "cpu_seconds": cpu_s() - c0,
                      "rows": int(ds.sizes["contact"]), "snapshots": int(ds.sizes["snapshot"]),
                      "code": [os.path.dirname(os.path.dirname(m.__file__)) for m in
                               (gs, sys.modules[get_source(options["source"]).__module__])]}))
""")


def run_one(kind: str, path: str, options: dict, checkout: str | None = None) -> dict:
    env = None
    if checkout:  # another checkout's granstat and plugins first on the path (its own code, this one's entry points)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([checkout, os.path.join(checkout, "plugins")]))
    # run in the file's folder: ``python -c`` puts the working directory first on sys.path, which from the
    # repository root would import this checkout's granstat ahead of the other checkout's
    out = subprocess.run([sys.executable, "-c", _RUNNER, kind, path, json.dumps(options)], capture_output=True,
                         text=True, check=False, timeout=1800, env=env, cwd=os.path.dirname(os.path.abspath(path)))
    if out.returncode != 0:
        raise RuntimeError(f"{kind} failed:\n{out.stderr[-3000:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if checkout and not all(os.path.realpath(c).startswith(os.path.realpath(checkout)) for c in result["code"]):
        raise RuntimeError(f"{kind}: the core or the plugin did not come from {checkout}: {result['code']}")
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--mb", type=float, default=40.0, help="size of each synthetic file (MB)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--readers", default=",".join(MAKERS), help="comma-separated: " + ", ".join(MAKERS))
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--lammps-repr", action="store_true",
                        help="also time the LAMMPS reader on its layout written with 17-digit numbers (YADE's format)")
    parser.add_argument("--ceiling", action="store_true",
                        help="also time the vtk package's own readers alone on the YADE VTK files, as "
                             "'<reader>:vtk' (the contacts counted by the reading they stand for)")
    parser.add_argument("--compare", metavar="CHECKOUT",
                        help="also time every engine reader with the code of another checkout (e.g. `git archive "
                             "main` unpacked), interleaved, as '<reader>@compare'")
    args = parser.parse_args(argv)
    readers = [r for r in args.readers.split(",") if r]
    if importlib.util.find_spec("vtk") is None:
        readers = [r for r in readers if r not in ("yade-vtk", "yade-vtp")]
    folder = tempfile.mkdtemp(prefix="granstat-engines-", dir="/tmp")
    rng = np.random.default_rng(1)
    try:
        files = {}
        for reader in readers:
            sub = os.path.join(folder, reader)
            os.mkdir(sub)
            files[reader] = MAKERS[reader](sub, args.mb, rng)
        lammps_path = os.path.join(folder, "contacts.dump")
        make_lammps(lammps_path, args.mb, 10000)
        files["lammps"] = (lammps_path, {"source": "lammps", "preset": "lammps-granular", "header": HEADER})
        if args.lammps_repr:
            files["lammps-repr"] = make_lammps_repr(os.path.join(folder, "repr.dump"), args.mb, rng)
        sizes = {k: os.path.getsize(p) / 1e6 for k, (p, _) in files.items()}
        runs = [(kind, path, options, None) for kind, (path, options) in files.items()]
        if args.ceiling:
            for kind in [r for r in readers if r in ("yade-vtk", "yade-vtp")]:
                sub = os.path.join(folder, kind)
                names = sorted(os.path.join(sub, n) for n in os.listdir(sub) if n.endswith((".vtk", ".vtp", ".vtu")))
                runs.append((f"{kind}:vtk", files[kind][0], dict(files[kind][1], ceiling=names), None))
                sizes[f"{kind}:vtk"] = sizes[kind]
        if args.compare:
            runs += [(f"{kind}@compare", files[kind][0], files[kind][1], args.compare) for kind in readers]
            sizes.update({f"{kind}@compare": sizes[kind] for kind in readers})
        results = {kind: [] for kind, *_ in runs}
        for _ in range(args.repeat):
            for kind, path, options, checkout in runs:  # interleaved: the machine is shared and noisy
                results[kind].append(run_one(kind, path, dict(options), checkout))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    summary = {"file_mb": sizes, "repeat": args.repeat, "readers": {}}
    lammps = [r["rows"] / r["seconds"] for r in results["lammps"]]
    lammps_cpu = [r["rows"] / r["cpu_seconds"] for r in results["lammps"]]
    for kind, runs in results.items():
        rates = [r["rows"] / r["seconds"] for r in runs]
        cpu_rates = [r["rows"] / r["cpu_seconds"] for r in runs]
        summary["readers"][kind] = {
            "rows": runs[0]["rows"], "snapshots": runs[0]["snapshots"], "mb": sizes[kind],
            "rows_per_second": statistics.median(rates), "rows_per_cpu_second": statistics.median(cpu_rates),
            "mb_per_second": statistics.median([sizes[kind] / r["seconds"] for r in runs]),
            "ratio_to_lammps": statistics.median([a / b for a, b in zip(rates, lammps)]),
            "cpu_ratio_to_lammps": statistics.median([a / b for a, b in zip(cpu_rates, lammps_cpu)]),
        }
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(f"{'reader':12} {'MB':>6} {'rows':>9} {'rows/s':>10} {'rows/CPU-s':>11} {'MB/s':>6} {'ratio':>6} "
          f"{'CPU ratio':>9}")
    for kind, s in summary["readers"].items():
        print(f"{kind:12} {s['mb']:6.1f} {s['rows']:9d} {s['rows_per_second']:10.0f} {s['rows_per_cpu_second']:11.0f} "
              f"{s['mb_per_second']:6.1f} {s['ratio_to_lammps']:6.2f} {s['cpu_ratio_to_lammps']:9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
