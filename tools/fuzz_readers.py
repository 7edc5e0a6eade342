"""Mutation fuzzing of the engine readers: every outcome must be a dataset or an InputError naming its file.

Each case is a real or synthetic input (the engines' fixtures in
``tests/data`` and ``../shared/fixtures``, the benchmark's synthetic files of
``benchmarks/engines_read.py``).  A trial copies the case's folder, mutates
one of its files (cut short, a token replaced by ``nan``/``inf``/``1e999``/a
word/nothing, a number negated, zeroed or scaled by 1e-12 to 1e300, a header's
count or step off by one or a thousand, beyond 64 bits, zero or negative, a field
dropped or added, a line doubled, swapped or blanked, binary bytes, CRLF line
ends, a UTF-8 byte-order mark, a tab for a blank, blanks at a line's end,
emptied; a saved dataset's variables dropped, given NaN, inf, negative or extreme
values, other units, dtypes or strings, shuffled, or a dimension emptied), loads it with
``gs.load``, and, when that gives a dataset, fits it, summarizes its network
and writes and reads it back as netCDF.  A defect is:

* any exception other than :class:`granstat.InputError` (a crash of the
  process too: each case runs in a child process);
* an :class:`InputError` of the load (or of computing a lazy read's values) that names no file, or spans lines;
* a change that must not change the contacts (CRLF line ends, a blank line,
  a byte-order mark, a tab for a blank between fields, blanks at a line's end)
  that does, where the file still reads;
* a line of the contacts file written twice, read as one more contact (an
  engine lists each contact once; csv tables are the user's).

    python tools/fuzz_readers.py --seeds 1,2,3 --trials 30
    python tools/fuzz_readers.py --cases yade,mercury-fstat --seeds 7 --trials 100 --verbose

It prints the outcomes per case and every defect, and exits 1 if there is one.
Found so far: see docs/benchmarks/engines.md ("Mutation fuzzing").
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import traceback
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "fixtures")
DATA = os.path.join(ROOT, "tests", "data")
#: Options naming a companion file of the case's folder.
COMPANIONS = ("spheres", "particles", "bodies", "centers", "atoms")

# name -> (how the folder is made, the main file, the load options)
CASES = {
    "yade": ("synthetic", "yade", {}),
    "deme": ("synthetic", "deme", {}),
    "chrono": ("synthetic", "chrono", {}),
    "pegs2": ("synthetic", "pegs2", {}),
    "csv": ("csv", "forces.csv", {"source": "csv"}),
    "yade-fixture": (os.path.join(SHARED, "yade"), "yade_settled_s1-interactions.txt", {"source": "yade"}),
    "yade-vtk": (os.path.join(SHARED, "yade"), "yade_settled_s1-intrs-00000000.vtk", {"source": "yade"}),
    "yade-vtp": (os.path.join(SHARED, "yade"), "yade_settled_s1-vtkrec-intrs.342000.vtp",
                 {"source": "yade", "spheres": "yade_settled_s1-vtkrec-spheres.342000.vtu"}),
    "pegs2-fixture": (os.path.join(SHARED, "pegs2"), "Step09-0002_Adjacency.txt", {"source": "pegs2"}),
    "mercury-restart": (os.path.join(DATA, "mercurydpm"), "PolydisperseInsertionBoundarySelfTest.restart",
                        {"source": "mercurydpm"}),
    "mercury-fstat": (os.path.join(DATA, "mercurydpm"), "PolydisperseInsertionBoundarySelfTest.fstat",
                      {"source": "mercurydpm"}),
    "mercury-two": (os.path.join(DATA, "mercurydpm"), "two_spheres.fstat", {"source": "mercurydpm"}),
    "mercury-v014": (os.path.join(DATA, "mercurydpm"), "two_spheres_v014.restart", {"source": "mercurydpm"}),
    "mercury-v10": (os.path.join(DATA, "mercurydpm"), "two_spheres_v10.restart", {"source": "mercurydpm"}),
    "mercury-chute": (os.path.join(DATA, "mercurydpm"), "chute_periodic.restart", {"source": "mercurydpm"}),
    "lammps-granular": (("gzip", os.path.join(DATA, "lammps"), ["contacts.granular.dump", "atoms.granular.dump"]),
                        "contacts.granular.dump",
                        {"source": "lammps", "preset": "lammps-granular", "atoms": "atoms.granular.dump"}),
    "lammps-network": (("gzip", os.path.join(DATA, "lammps", "network"), ["contacts.2d.dump", "atoms.2d.dump"]),
                       "contacts.2d.dump", {"source": "lammps", "preset": "lammps-granular", "atoms": "atoms.2d.dump"}),
    "liggghts": (("gzip", os.path.join(DATA, "liggghts"), ["contacts.dump", "atoms.dump"]), "contacts.dump",
                 {"source": "lammps", "pair_gran_local": "pos id force delta", "atoms": "atoms.dump"}),
    "lammps-piston": (("gzip", os.path.join(DATA, "lammps_piston"), ["contacts.0.dump", "atoms.0.dump"]),
                      "contacts.0.dump",
                      {"source": "lammps", "pair_local": "force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12",
                       "property_local": "patom1 patom2 ptype1 ptype2", "atoms": "atoms.0.dump"}),
    "lammps-3d": (("gzip", os.path.join(DATA, "lammps", "network"), ["contacts.3d.dump", "atoms.3d.dump"]),
                  "contacts.3d.dump", {"source": "lammps", "preset": "lammps-granular", "atoms": "atoms.3d.dump"}),
    "csv-pfc": ("csv-pfc", "contacts.csv", {"source": "csv", "preset": "pfc"}),
    "mercury-cubic": (os.path.join(SHARED, "mercurydpm"), "CubicPackingSelfTest.restart", {"source": "mercurydpm"}),
    "yade-textext": (os.path.join(SHARED, "yade"), "yade_settled_s1-intrs-00000000.vtk",
                     {"source": "yade", "spheres": "yade_settled_s1-spheres-id_x_y_z_r_matId.txt"}),
    "yade-textext-bodies": (os.path.join(SHARED, "yade"), "yade_settled_s1-interactions.txt",
                            {"source": "yade", "bodies": "yade_settled_s1-spheres-id_x_y_z_r_matId.txt"}),
    # a saved granstat dataset, its variables changed (DATASET_KINDS)
    "netcdf": ("netcdf", "pack.nc", {}),
    # the DEM's initial states (``initial=`` of the dem source): read, then made a pack
    "dem-initial": (os.path.join(DATA, "lammps_piston"), "data.lattice.1", {"reader": "initial"}),
    "dem-initial3d": (os.path.join(DATA, "lammps_3d", "ci"), "data.seed1.column", {"reader": "initial3d"}),
}
#: The same cases read lazily (one dask chunk per snapshot): the readers' other path through the frames.
CASES.update({f"{name}-lazy": (CASES[name][0], CASES[name][1], {**CASES[name][2], "chunks": "snapshot"})
              for name in ("deme", "chrono", "pegs2", "yade-fixture", "pegs2-fixture", "mercury-fstat",
                           "lammps-granular", "liggghts")})
KINDS = ["header_token", "truncate", "token", "drop_token", "dup_line", "binary", "crlf", "empty", "extra_token",
         "blank_lines", "swap_lines", "scale", "bom", "tab", "trailing_blanks"]
#: What "scale" multiplies a number by: a sign flipped, zero, or far outside the file's range (still a number).
SCALES = [-1.0, 0.0, 1e-12, 1e12, 1e300, -1e300]
REPLACEMENTS = [b"nan", b"inf", b"-inf", b"1e999", b"abc", b"--1", b"1.2.3", b"0x10", b"1e", b"", b"+", b".",
                b"99999999999999999999999", b"-0", b"1,5", b"\xff\xfe", b"1e-400", b"1e19"]
#: Changes that must not change the contacts where the file still reads: line ends, blank lines, a UTF-8 byte-order
#: mark (what Windows editors write at the top), a tab for a blank between two fields, blanks at a line's end.
BENIGN = ("crlf", "blank_lines", "bom", "tab", "trailing_blanks")


def make_case(name: str, folder: str) -> tuple[str, dict]:
    """Fill ``folder`` with the case's files; its main file and load options (companions as paths)."""
    how, main, options = CASES[name]
    options = dict(options)
    if how == "synthetic":
        sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
        import numpy as np
        import engines_read
        os.makedirs(folder)
        path, options = engines_read.MAKERS[main](folder, 0.03, np.random.default_rng(0))
        return os.path.basename(path), {k: os.path.basename(v) if k in COMPANIONS else v for k, v in options.items()}
    if how == "netcdf":  # a saved granstat dataset (the benchmark's YADE pack: particles, box, vectors)
        import numpy as np
        import granstat as gs
        sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
        import engines_read
        made = os.path.join(folder, "made")
        os.makedirs(made)
        path, made_options = engines_read.MAKERS["yade"](made, 0.03, np.random.default_rng(0))
        gs.save(gs.load(path, **made_options), os.path.join(folder, main))
        shutil.rmtree(made)
        return main, options
    if how == "csv":  # an experiment's table: an id and a force (N) per row
        import numpy as np
        os.makedirs(folder)
        rng = np.random.default_rng(0)
        with open(os.path.join(folder, main), "w") as handle:
            handle.write("id,F\n" + "".join(f"{k + 1},{f:.6g}\n" for k, f in enumerate(rng.gamma(2.0, 0.5, 300))))
        return main, options
    if how == "csv-pfc":  # PFC's contact list through the pfc preset (docs/sources_engines.md): ends, forces, position
        import numpy as np
        os.makedirs(folder)
        rng = np.random.default_rng(0)
        rows = []
        for k in range(300):
            end1 = int(rng.integers(1, 120))
            end2 = int(rng.choice([-1, -3, -4])) if k % 10 == 0 else int((end1 + rng.integers(1, 119)) % 120 + 1)
            position = rng.uniform(0.0, 0.1, 3)
            rows.append(f"{end1},{end2},{rng.gamma(2.0, 0.5):.6g},{rng.gamma(1.0, 0.1):.6g},"
                        + ",".join(f"{v:.6g}" for v in position) + "\n")
        with open(os.path.join(folder, main), "w") as handle:
            handle.write("end1,end2,force_normal,force_shear,pos_x,pos_y,pos_z\n" + "".join(rows))
        return main, options
    if isinstance(how, tuple):  # gzip fixtures, unpacked to text
        _, source, files = how
        os.makedirs(folder)
        for file in files:
            with gzip.open(os.path.join(source, file + ".gz")) as handle, open(os.path.join(folder, file), "wb") as out:
                out.write(handle.read())
        return main, options
    shutil.copytree(how, folder)
    return main, options


def _tokens(line: bytes):
    return [(m.start(), m.end()) for m in re.finditer(rb"[^\s,]+", line)]


def mutate(data: bytes, rng: random.Random, kinds=KINDS) -> tuple[str, bytes]:
    """One random change of ``data`` of one of ``kinds``: (what it was, the new bytes)."""
    lines = data.split(b"\n")
    body = [k for k, line in enumerate(lines) if line and not line.startswith((b"#", b"%"))]
    kind = rng.choice(kinds)
    if kind == "truncate":
        return kind, data[:rng.randrange(max(1, len(data)))]
    if kind == "empty":
        return kind, b""
    if kind == "crlf":
        return kind, data.replace(b"\n", b"\r\n")
    if kind == "bom":
        return kind, b"\xef\xbb\xbf" + data
    if kind == "binary":
        at = rng.randrange(max(1, len(data)))
        return kind, data[:at] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 4))) + data[at:]
    if kind == "header_token":
        heads = [k for k, line in enumerate(lines) if k < 2 or line.startswith(
            (b"#", b"ITEM", b"Particles", b"Walls", b"Interactions")) or (k and lines[k - 1].startswith(b"ITEM"))]
        numbers = [(k, a, b) for k in heads for a, b in _tokens(lines[k])
                   if re.fullmatch(rb"-?\d+(\.\d*)?", lines[k][a:b])]
        if not numbers:
            return "none", data
        k, a, b = rng.choice(numbers)
        old = lines[k][a:b]
        if old.lstrip(b"-").isdigit():  # a count or a step one off, far off, beyond 64 bits, zero or negative
            new = rng.choice([str(int(old) + rng.choice([-1, 1, 1000])).encode(), b"99999999999999999999",
                              b"9223372036854775808", b"0", b"-1"])
        else:
            new = b"nan"
        lines[k] = lines[k][:a] + new + lines[k][b:]
        return f"header_token:{lines[k][:50]!r}", b"\n".join(lines)
    if not body:
        return "none", data
    k = rng.choice(body)
    line = lines[k]
    tokens = _tokens(line)
    if kind == "token" and tokens:
        a, b = rng.choice(tokens)
        new = rng.choice(REPLACEMENTS)
        lines[k] = line[:a] + new + line[b:]
        return f"token:{new.decode('latin1')}", b"\n".join(lines)
    if kind == "scale":
        numbers = [(a, b) for a, b in tokens if re.fullmatch(rb"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", line[a:b])]
        if not numbers:
            return "none", data
        a, b = rng.choice(numbers)
        factor = rng.choice(SCALES)
        lines[k] = line[:a] + repr(float(line[a:b]) * factor).encode() + line[b:]
        return f"scale:{factor:g}", b"\n".join(lines)
    if kind == "drop_token" and tokens:
        a, b = rng.choice(tokens)
        lines[k] = line[:a] + line[b:]
    elif kind == "extra_token":
        lines[k] = line + rng.choice([b" 1.0", b",1.0", b" x"])
    elif kind == "dup_line":
        lines.insert(k, line)
    elif kind == "swap_lines" and len(body) > 1:
        j = rng.choice(body)
        lines[k], lines[j] = lines[j], lines[k]
    elif kind == "blank_lines":
        lines.insert(k, b"")
    elif kind == "tab":  # one blank between two fields becomes a tab (a whitespace-separated format reads the same)
        blanks = [m.start() for m in re.finditer(rb"(?<=\S) (?=\S)", line)]
        if not blanks:
            return "none", data
        at = rng.choice(blanks)
        lines[k] = line[:at] + b"\t" + line[at + 1:]
    elif kind == "trailing_blanks":
        lines[k] = line + rng.choice([b" ", b"  ", b"\t", b" \t "])
    else:
        return "none", data
    return kind, b"\n".join(lines)


#: The changes of a saved dataset (a ``.nc`` file), made on its variables through xarray and written back.
DATASET_KINDS = ["drop_variable", "nan", "inf", "negative", "extreme", "units", "dtype", "shuffle", "drop_attribute",
                 "empty_dimension", "strings"]


def mutate_dataset(path: str, rng: random.Random) -> str:
    """One random change of the dataset saved at ``path``, written back there: what it was ("none" where the change
    does not apply or netCDF cannot hold it)."""
    import numpy as np
    import xarray as xr
    ds = xr.load_dataset(path)
    name = rng.choice(sorted(ds.variables))
    kind = rng.choice(DATASET_KINDS)
    variable = ds[name]
    numeric = variable.dtype.kind in "fiu" and variable.size > 0
    if kind == "drop_variable":
        ds = ds.drop_vars(name)
    elif kind in ("nan", "inf", "negative", "extreme") and numeric:
        values = variable.values.astype(np.float64) if kind in ("nan", "inf") else variable.values.copy()
        flat = values.reshape(-1)
        at = rng.randrange(flat.size)
        extreme = np.iinfo(values.dtype).max if values.dtype.kind in "iu" else 1e300
        flat[at] = {"nan": np.nan, "inf": np.inf, "negative": -abs(flat[at]) - 1, "extreme": extreme}[kind]
        ds[name] = (variable.dims, values, variable.attrs)
    elif kind == "units":
        ds[name].attrs["units"] = rng.choice(["furlong", "", "kN", "mm", "N m"])
    elif kind == "dtype" and numeric:
        ds[name] = variable.astype(rng.choice([np.int8, np.float32, np.uint64, np.int64]))
    elif kind == "shuffle" and variable.ndim == 1 and variable.size > 1:
        values = variable.values.copy()
        np.random.default_rng(rng.randrange(2**32)).shuffle(values)
        ds[name] = (variable.dims, values, variable.attrs)
    elif kind == "drop_attribute" and ds.attrs:
        ds.attrs.pop(rng.choice(sorted(ds.attrs)))
    elif kind == "empty_dimension":
        ds = ds.isel({rng.choice(sorted(ds.dims)): slice(0, 0)})
    elif kind == "strings" and variable.ndim == 1:
        ds[name] = (variable.dims, np.array(["x"] * variable.size), variable.attrs)
    else:
        return "none"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds.to_netcdf(path + ".new")
    except Exception:  # netCDF cannot hold it (an index of another length, say): not a test of granstat
        return "none"
    os.replace(path + ".new", path)
    return f"{kind}:{name}"


def _load(folder: str, main: str, options: dict):
    """The case's dataset (``gs.load``), or for a ``reader`` case the DEM's initial state of the file."""
    import granstat as gs
    options = {k: os.path.join(folder, v) if k in COMPANIONS else v for k, v in options.items()}
    reader = options.pop("reader", None)
    if reader == "initial":
        from granstat_dem.initial import read_initial
        return read_initial(os.path.join(folder, main))
    if reader == "initial3d":
        from granstat_dem.initial3d import read_lammps_data3d
        return read_lammps_data3d(os.path.join(folder, main))
    return gs.load(os.path.join(folder, main), **options)


def _forces(loaded):
    """What a case's outcome is compared by: the sorted normal forces, or an initial state's sorted radii."""
    import numpy as np
    values = loaded["normal_force"].values if hasattr(loaded, "data_vars") else loaded.radius
    return np.sort(np.asarray(values, dtype=np.float64).reshape(-1))


def _use(loaded, work: str) -> None:
    """What a user does next with a read dataset (fit, network summary, netCDF round trip); an initial state is
    made the DEM's pack.  Either way, numbers a reader let through must be finite (and radii, masses positive)."""
    import numpy as np
    import granstat as gs
    if not hasattr(loaded, "data_vars"):  # a DEM initial state
        for name in ("position", "radius", "mass"):
            if not np.isfinite(getattr(loaded, name)).all():
                raise AssertionError(f"the initial state's {name} is not finite")
        if not ((loaded.radius > 0).all() and (loaded.mass > 0).all()):
            raise AssertionError("the initial state has a radius or mass <= 0")
        if hasattr(loaded, "width"):
            from granstat_dem.initial import pack_from_state
            from granstat_dem.materials import STEEL
            pack_from_state(loaded, STEEL)
        return
    loaded.load()
    if not np.isfinite(loaded["normal_force"].values).all():  # the contract (granstat.dataset.validate)
        raise AssertionError("a normal force is not finite")
    for name in ("force_x", "force_y", "force_z", "branch_x", "branch_y", "branch_z"):  # NaN: unknown; never inf
        if name in loaded and np.isinf(loaded[name].values).any():
            raise AssertionError(f"{name} is infinite")
    if int(loaded.contact_count.sum()):
        gs.fit(loaded, models=["gaussian"], snapshot=int(np.argmax(loaded.contact_count.values)))
    gs.network.summary(loaded)
    gs.save(loaded, os.path.join(work, "out.nc"))
    gs.load_dataset(os.path.join(work, "out.nc"))


def run_case(name: str, seed: int, trials: int, verbose: bool = False, kinds=KINDS) -> dict:
    """The trials of one case (changes of ``kinds``): {"outcomes": {outcome: count}, "defects": [...]}."""
    import numpy as np
    import granstat as gs
    rng = random.Random(f"{name}:{seed}")
    base = tempfile.mkdtemp(prefix="granstat-fuzz-")
    outcomes, defects = {}, []
    try:
        folder = os.path.join(base, "case")
        main, options = make_case(name, folder)
        try:
            expected = _forces(_load(folder, main, options))
        except Exception as error:  # the case itself must read
            return {"outcomes": {}, "defects": [f"{name}: the unchanged case fails: {error!r}"]}
        files = sorted(f for f in os.listdir(folder) if os.path.isfile(os.path.join(folder, f))
                       and not f.endswith((".md", ".py", ".json", ".mat", ".txt.gz")))
        for trial in range(trials):
            work = os.path.join(base, f"trial{trial}")
            shutil.copytree(folder, work)
            target = main if rng.random() < 0.6 else rng.choice(files)
            if target.endswith(".nc"):  # a saved dataset: its variables changed, not its bytes
                kind = mutate_dataset(os.path.join(work, target), rng)
            else:
                with open(os.path.join(work, target), "rb") as handle:
                    data = handle.read()
                kind, changed = mutate(data, rng, kinds)
                with open(os.path.join(work, target), "wb") as handle:
                    handle.write(changed)
            what = f"{name} {target} {kind}"
            if verbose:
                print("TRY", what, flush=True)
            stage = "load"
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    loaded = _load(work, main, options)
                    stage = "compute"  # a lazy read's values, computed: its refusals name the file as the load's do
                    if hasattr(loaded, "data_vars"):
                        loaded.load()
                    stage = "use"
                    _use(loaded, work)
                outcome = "read"
                if kind in BENIGN and not np.array_equal(_forces(loaded), expected):
                    defects.append(f"{what}: a change that must not change the forces did")
                if kind == "dup_line" and target == main and options.get("source") != "csv" \
                        and _forces(loaded).size > expected.size:  # (a csv table's rows are the user's to repeat)
                    defects.append(f"{what}: a contact line written twice was read as two contacts")
            except gs.InputError as error:
                outcome = "refused" if stage == "load" else "refused later"
                text = str(error)
                if stage in ("load", "compute") and (error.file is None or "\n" in text.strip()):
                    defects.append(f"{what}: an InputError without its file{' (computed)' * (stage == 'compute')}: "
                                   f"{text[:300]}")
            except Exception as error:
                outcome = type(error).__name__
                where = traceback.extract_tb(error.__traceback__)[-1]
                defects.append(f"{what}: {type(error).__name__}: {str(error)[:300]} "
                               f"({os.path.basename(where.filename)}:{where.lineno})")
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
            shutil.rmtree(work)
    finally:
        shutil.rmtree(base, ignore_errors=True)
    return {"outcomes": outcomes, "defects": defects}


def source_folder(name: str) -> str | None:
    """The folder a case's files come from (None: made by the benchmark's writers)."""
    how = CASES[name][0]
    return None if how in ("synthetic", "csv", "csv-pfc", "netcdf") else how[1] if isinstance(how, tuple) else how


def available_cases() -> list[str]:
    """The cases whose files are here (the ../shared fixtures may be absent)."""
    return [name for name in CASES if source_folder(name) is None or os.path.isdir(source_folder(name))]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default=",".join(available_cases()), help="comma-separated: " + ", ".join(CASES))
    parser.add_argument("--seeds", default="1", help="comma-separated integers")
    parser.add_argument("--trials", type=int, default=20, help="mutations per case and seed")
    parser.add_argument("--verbose", action="store_true", help="print each trial before it runs")
    parser.add_argument("--timeout", type=float, default=900, help="seconds a case may take (a hang is a finding)")
    parser.add_argument("--kinds", default=",".join(KINDS), help="the changes tried, comma-separated: "
                        + ", ".join(KINDS))
    parser.add_argument("--child", nargs=2, metavar=("CASE", "SEED"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    kinds = args.kinds.split(",")
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        parser.error(f"unknown kinds {', '.join(unknown)} (known: {', '.join(KINDS)})")
    if args.child:
        print(json.dumps(run_case(args.child[0], int(args.child[1]), args.trials, args.verbose, kinds)))
        return 0
    failed = False
    for seed in [int(s) for s in args.seeds.split(",")]:
        for name in args.cases.split(","):
            # the child prints each trial before it runs it: the last one names a crash's or a hang's input
            command = [sys.executable, __file__, "--child", name, str(seed), "--trials", str(args.trials), "--verbose",
                       "--kinds", args.kinds]
            try:
                child = subprocess.run(command, capture_output=True, text=True, timeout=args.timeout)
                output, ended = child.stdout, child.returncode
            except subprocess.TimeoutExpired as stopped:  # a reader (or a library under it) that never returns
                output = stopped.stdout.decode() if isinstance(stopped.stdout, bytes) else stopped.stdout or ""
                ended = None
            lines = output.strip().splitlines()
            tried = [line for line in lines if line.startswith("TRY")]
            if args.verbose:
                print("\n".join(tried))
            if ended != 0 or not lines or not lines[-1].startswith("{"):
                why = f"stopped after {args.timeout:g} s" if ended is None else f"the child process ended with {ended}"
                print(f"{name} seed {seed}: {why}{' in ' + tried[-1][4:] if tried else ''}"
                      f"{': ' + child.stderr.strip()[-500:] if ended is not None else ''}")
                failed = True
                continue
            result = json.loads(lines[-1])
            print(f"{name} seed {seed}: " + ", ".join(f"{k} {v}" for k, v in sorted(result["outcomes"].items())))
            for defect in result["defects"]:
                print("  DEFECT", defect)
            failed |= bool(result["defects"])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
