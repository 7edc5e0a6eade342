"""Fuzzing of the ``granstat`` command line: every call ends with exit 0, 1 or 2, one line for a refusal, never a traceback.

The commands and their options are read from the program's own parser
(:func:`granstat.cli.build_parser`), so a new option is fuzzed without
changing this tool. A call is one command (``sources``, ``models``,
``describe``, ``convert``, ``fit``, ``plot``, ``network``, and ``run`` with
``--dry-run``; with ``--simulate``, also ``simulate`` with the built-in DEM's
options, on at most 40 spheres, which takes seconds a call) on one of the inputs
made in a temporary folder:

* ``pack.nc``: the LAMMPS fixture of ``tests/data/lammps`` (contacts and
  atoms), read and saved;
* ``two_spheres.fstat``: MercuryDPM's (its ``.data`` beside it);
* ``bom.csv``: a csv table that starts with a UTF-8 byte-order mark;
* ``empty.nc``, an empty file; ``folder``, a folder; ``missing.nc``, no file;
* ``scene.toml``: a small scene (for ``run``), and ``bad.toml``, one with a
  TOML error.

It takes up to three options, each with a value its type allows (a choice,
a whole number, a number, a word), or, a fifth of the time, a hostile one
(``nan``, ``inf``, ``-1``, ``1e308``, 20 digits, an empty word, words with
blanks...); then maybe a flag, and an output path (``out.nc``, ``out.png``,
a folder, ``/dev/null``, a path in a missing folder) for the commands that
write one. A defect is:

* an exception out of :func:`granstat.cli.main` (a traceback);
* an exit status other than 0, 1 or 2, or ``Traceback`` on stderr;
* a refusal (status 1 or 2) whose stderr does not end with one line
  ``granstat COMMAND: error: ...``;
* an output file left behind by a call that failed (``docs/errors.md``: no
  output file is left behind);
* a call that runs past ``--timeout`` seconds (a hang).

``--sweep`` runs instead every option of the default simulator (``granstat
sources -v``) at each of :data:`SWEEP_VALUES`, in 2D and 3D, on 20 spheres:
``granstat simulate --particles 20 --dimension D --option KEY=VALUE``, with the
same rule. Its first run found the defects that
``tests/plugins/dem/test_hostile_dem.py`` names ("the option sweep of round 27").
``--sweep-readers`` does the same for every option of every reader
(:data:`READER_CASES`: the fixtures of ``tests/data`` and the synthetic files of
``benchmarks/engines_read.py``) with ``describe`` and ``fit --models gaussian``, the values
:data:`SWEEP_VALUES` and :data:`READER_VALUES` (words, lists, paths), the other
options of the case as they are; its first run found those of
``tests/test_options.py`` ("found by sweeping every reader option").

    python tools/fuzz_cli.py --seeds 1,2 --calls 200
    python tools/fuzz_cli.py --seeds 7 --calls 50 --verbose
    python tools/fuzz_cli.py --sweep
    python tools/fuzz_cli.py --sweep-readers

It prints the exit statuses counted per command and every defect, and exits 1
if there is one.
"""

from __future__ import annotations

import argparse
import contextlib
import gzip
import io
import os
import random
import shutil
import signal
import sys
import tempfile
import traceback
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data")

#: Commands fuzzed (``run`` always with ``--dry-run``; ``simulate`` only when asked: seconds a call).
COMMANDS = ("sources", "models", "describe", "convert", "fit", "plot", "network", "run")
#: Spheres of a ``simulate`` call (a value the fuzzing does not change: 1032 would take a minute).
SIMULATE_PARTICLES = ("1", "2", "5", "20", "40")
#: How often each command is drawn, relative to the others (the ones with options most).
WEIGHTS = {"sources": 1, "models": 1, "describe": 2, "convert": 2, "fit": 4, "plot": 3, "network": 3, "run": 2,
           "simulate": 4}
#: Values no option should take without a clean refusal, or take and run with.
HOSTILE = ("0", "-1", "1", "2", "1e308", "-1e308", "1e-300", "nan", "inf", "-inf", "abc", "", " ", "1.5", "0x10",
           "99999999999999999999", "-99999999999999999999", "all", ",", "x y", "x y z w", " 3 ", "\ufeff1", "None")
#: Words that some string options take.
WORDS = {
    "--models": ("gaussian", "paper", "gaussian,mueth", "all", "q", "time-fractional", "gaussian,nope", "nope"),
    "--style": ("paper", "talk", "default", "nope"),
    "--axes": ("x y", "x z", "y z", "x y z"),
    "--volume": ("auto", "1e-3", "voronoi", "box"),
    "--source": ("lammps", "csv", "mercurydpm", "yade", "nope"),
    "--option": ("chunks=snapshot", "preset=lammps-granular", "tensile=clip", "tensile=nope", "x=1", "=", "a",
                 "atoms=missing.dump", "workers=2", "workers=0"),
    "--scheduler": ("serial", "threads", "processes", "nope"),
    "--results": ("results", "out.nc", "folder", "missing/deeper"),
    "--material": ("steel", "elastomer", "glass", "Steel"),
    "--loads": ("0", "0,490", "0,0.5,3", "490,0", "0,,1", "1e4"),
    "--relaxation": ("quasistatic", "dynamics", "fire", "FIRE"),
    "--dimension": ("2", "3", "3", "1", "2.5"),
    "--settled-snapshot": ("true", "false", "1", "0", "yes"),
}
#: Output paths, relative to the work folder ("missing/": a folder that does not exist).
OUTPUTS = ("out.nc", "out.png", "out.svg", "out.pdf", "out.csv", "out.json", "folder", "/dev/null", "missing/out.nc")
#: The outputs each command writes (drawn three times in four; else any of :data:`OUTPUTS`).
OUTPUT_FOR = {"plot": ("out.png", "out.svg", "out.pdf"), "fit": ("out.csv", "out.json", "out.txt"),
              "convert": ("out.nc",), "simulate": ("out.nc",)}
#: Inputs, relative to the work folder.
INPUTS = ("pack.nc",) * 6 + ("two_spheres.fstat", "two_spheres.fstat", "bom.csv", "empty.nc", "folder", "missing.nc")

SCENE = """\
[scene]
name = "fuzz"

[source]
name = "lammps"
path = "{contacts}"
atoms = "{atoms}"
preset = "lammps-granular"

[fit]
models = ["gaussian", "q"]

[output]
dir = "results"
"""


#: The values of ``--sweep``: bounds, zero, a sign, beyond any material, not numbers.
SWEEP_VALUES = ("0", "-1", "1e-300", "1e308", "nan", "inf", "1e6", "0.999", "abc", "")
#: Options the sweep leaves as they are (the pack's size; a bar).
SWEEP_FIXED = ("particles", "dimension", "progress")
#: More values for the readers' options: policies, words, lists (``a,b``), files that are not the one wanted.
READER_VALUES = ("x y", "yes", "none", "raise", "drop", "clip", "snapshot", "folder", "missing.nc", "pack.nc", "0,1",
                 "1e6,1e6,1e6,1e6,1e6,1e6")
#: The readers' cases of ``--sweep-readers``: source -> (file, its other options), in the work folder
#: (``deme``, ``chrono``, ``pegs2``: made by ``benchmarks/engines_read.py``, 1000 rows).
READER_CASES = {
    "lammps": ("contacts.granular.dump", {"atoms": "atoms.granular.dump", "preset": "lammps-granular"}),
    "mercurydpm": ("two_spheres.fstat", {}),
    "yade": ("yade_settled_s1-interactions.txt", {"bodies": "yade_settled_s1-bodies.txt"}),
    "csv": ("bom.csv", {}),
    "deme": None, "chrono": None, "pegs2": None,
}


class Hang(Exception):
    """A call ran past the time limit."""


def make_inputs(folder: str) -> None:
    """The inputs of the calls (module docstring), written into ``folder``."""
    import granstat as gs

    for name in ("contacts.granular.dump", "atoms.granular.dump"):
        with gzip.open(os.path.join(DATA, "lammps", name + ".gz"), "rb") as source, \
                open(os.path.join(folder, name), "wb") as target:
            shutil.copyfileobj(source, target)
    contacts, atoms = (os.path.join(folder, n) for n in ("contacts.granular.dump", "atoms.granular.dump"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gs.save(gs.load(contacts, source="lammps", preset="lammps-granular", atoms=atoms),
                os.path.join(folder, "pack.nc"))
    for name in ("two_spheres.fstat", "two_spheres.data"):
        shutil.copy(os.path.join(DATA, "mercurydpm", name), folder)
    with open(os.path.join(folder, "bom.csv"), "w", encoding="utf-8-sig") as handle:
        handle.write("particle_i,particle_j,normal_force\n1,2,0.5\n2,3,1.5\n1,3,1.0\n3,4,0.25\n")
    open(os.path.join(folder, "empty.nc"), "wb").close()
    os.mkdir(os.path.join(folder, "folder"))
    with open(os.path.join(folder, "scene.toml"), "w") as handle:
        handle.write(SCENE.format(contacts=contacts, atoms=atoms))
    with open(os.path.join(folder, "bad.toml"), "w") as handle:
        handle.write("[source\nname = 'lammps'\n")


def options_of(parser) -> dict[str, list]:
    """Each command's optional arguments (argparse actions), help left out."""
    out = {}
    for name, command in parser.commands.items():
        out[name] = [a for a in command._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]
    return out


def good_value(action, rng: random.Random) -> str:
    """A value of the action's own kind: a choice, a small whole number, a number, a word the option takes."""
    if action.choices:
        return str(rng.choice(list(action.choices)))
    name = action.option_strings[-1]
    if name in WORDS:
        return rng.choice(WORDS[name])
    if action.type is int:
        return str(rng.choice((0, 1, 2, 3, 5, 10, 30)))
    if action.type is float:
        return rng.choice(("0.1", "0.5", "1", "1.5", "2", "72", "150", "1e-6"))
    return rng.choice(HOSTILE)


def draw_call(commands: dict, rng: random.Random, hostile: float = 0.2, simulate: bool = False) -> list[str]:
    """One command line (without the program's name); each option's value is hostile with probability ``hostile``."""
    names = [c for c in COMMANDS + (("simulate",) if simulate else ()) if c in commands]
    name = rng.choices(names, weights=[WEIGHTS[c] for c in names])[0]
    actions = commands[name]
    argv = [name]
    if name == "run":
        argv.append(rng.choice(("scene.toml", "scene.toml", "bad.toml", "missing.toml", "folder", "pack.nc")))
        argv.append("--dry-run")
    elif name == "simulate":
        argv += ["--particles", rng.choice(SIMULATE_PARTICLES), "--quiet"]
    elif name not in ("sources", "models"):
        argv.append(rng.choice(INPUTS))
    valued = [a for a in actions if a.nargs != 0 and a.option_strings[-1] not in ("--output", "--particles")]
    flags = [a for a in actions if a.nargs == 0 and a.option_strings[-1] != "--dry-run"]
    for _ in range(rng.randint(0, min(3, len(valued)))):
        action = rng.choice(valued)
        if action.option_strings[-1] in ("--source", "--option") and rng.random() < 0.6:
            continue  # how the input is read: mostly left to detection, so that calls reach the command's work
        value = rng.choice(HOSTILE) if rng.random() < hostile else good_value(action, rng)
        argv += [action.option_strings[-1], value]
    if flags and rng.random() < 0.5:
        argv.append(rng.choice(flags).option_strings[-1])
    if any(a.option_strings[-1] == "--output" for a in actions) and (name == "convert" or rng.random() < 0.8):
        fitting = OUTPUT_FOR.get(name)
        argv += ["-o", rng.choice(fitting if fitting and rng.random() < 0.75 else OUTPUTS)]
    return argv


def _output_of(argv: list[str]) -> str | None:
    for flag in ("-o", "--output"):
        if flag in argv[:-1]:
            return argv[argv.index(flag) + 1]
    return None


def run_call(main, argv: list[str], timeout: float) -> tuple[object, str]:
    """``main(argv)`` with stdout and stderr caught: (its status, or the exception it let out; stderr)."""
    out, err = io.StringIO(), io.StringIO()

    def _alarm(signum, frame):
        raise Hang(f"more than {timeout:g} s")

    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            code = main(argv)
    except SystemExit as stop:
        code = stop.code
    except BaseException as error:  # noqa: BLE001  (the defect itself: whatever main let out)
        code = error
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return code, err.getvalue()


def defect_of(argv: list[str], code, stderr: str, output_before: bool, output_after: bool) -> str | None:
    """What is wrong with the outcome of one call (module docstring), or None."""
    if isinstance(code, Hang):
        return f"hang: {code}"
    if isinstance(code, BaseException):
        where = traceback.extract_tb(code.__traceback__)[-1] if code.__traceback__ else None
        place = f" at {os.path.relpath(where.filename, ROOT)}:{where.lineno}" if where else ""
        return f"{type(code).__name__}{place}: {str(code)[:300]}"
    if code is None:
        code = 0
    if code not in (0, 1, 2):
        return f"exit status {code!r}"
    if "Traceback" in stderr:
        return "a traceback on stderr: " + stderr[-300:]
    if code != 0:
        last = stderr.rstrip("\n").split("\n")[-1] if stderr.strip() else ""
        if not (last.startswith(f"granstat {argv[0]}: error: ") or last.startswith("granstat: error: ")):
            return f"exit {code} without its one-line error: {stderr[-300:]!r}"
        path = _output_of(argv)
        if path is not None and output_after and not output_before:
            return f"exit {code} left its output {path} behind"
    return None


@contextlib.contextmanager
def work_folder(prefix: str):
    """A fresh temporary folder, the working directory while the block runs, removed after it."""
    home = os.getcwd()
    folder = tempfile.mkdtemp(prefix=prefix)
    try:
        os.chdir(folder)
        yield folder
    finally:
        os.chdir(home)
        shutil.rmtree(folder, ignore_errors=True)


def fuzz(seed: int, calls: int, *, timeout: float = 120.0, verbose: bool = False, main=None,
         simulate: bool = False) -> tuple[list, dict]:
    """Run ``calls`` calls drawn with ``seed`` in a fresh folder: (the defects, the exit statuses per command)."""
    from granstat.cli import build_parser
    if main is None:
        from granstat.cli import main
    rng = random.Random(seed)
    commands = options_of(build_parser())  # the default simulator's options on simulate
    defects, statuses = [], {}
    with work_folder("granstat-fuzz-cli-") as folder:
        make_inputs(folder)
        for _ in range(calls):
            argv = draw_call(commands, rng, simulate=simulate)
            output = _output_of(argv)
            if output and output not in ("folder", "/dev/null") and os.path.isfile(output):
                os.remove(output)  # each call starts without its output
            before = bool(output) and os.path.isfile(output)
            if verbose:
                print("call", argv, flush=True)
            code, stderr = run_call(main, argv, timeout)
            after = bool(output) and os.path.isfile(output)
            problem = defect_of(argv, code, stderr, before, after)
            key = code if isinstance(code, int) or code is None else type(code).__name__
            statuses.setdefault(argv[0], {}).setdefault(0 if key is None else key, 0)
            statuses[argv[0]][0 if key is None else key] += 1
            if problem:
                defects.append((argv, problem))
                print(f"DEFECT seed {seed}: {argv}: {problem}", flush=True)
    return defects, statuses


def checked_call(main, argv: list[str], timeout: float, defects: list, *, output: str | None = None,
                 label: str | None = None) -> None:
    """One call of a sweep (no output there before it): its defect, if any, appended to ``defects`` and printed;
    with a ``label``, the call's status and last line of stderr printed too."""
    code, stderr = run_call(main, argv, timeout)
    problem = defect_of(argv, code, stderr, False, output is not None and os.path.isfile(output))
    if label is not None:
        last = stderr.strip().split("\n")[-1][:200] if stderr.strip() else ""
        print(f"{label}: {code if isinstance(code, int) else code!r} {last}", flush=True)
    if problem:
        defects.append((argv, problem))
        print(f"DEFECT {argv}: {problem}", flush=True)


def sweep(*, timeout: float = 300.0, verbose: bool = False, main=None, dimensions=(2, 3)) -> list:
    """Every option of the default simulator at each of :data:`SWEEP_VALUES` (module docstring): the defects."""
    from granstat.cli.data_commands import DEFAULT_SIMULATOR
    from granstat.sources import get_source
    if main is None:
        from granstat.cli import main
    names = [n for n in get_source(DEFAULT_SIMULATOR).option_names() if n not in SWEEP_FIXED]
    defects = []
    with work_folder("granstat-sweep-"):
        for dimension in dimensions:
            for name in names:
                for value in SWEEP_VALUES:
                    argv = ["simulate", "--particles", "20", "--dimension", str(dimension), "--option",
                            f"{name}={value}", "--quiet", "-o", "out.nc"]
                    if os.path.isfile("out.nc"):
                        os.remove("out.nc")
                    checked_call(main, argv, timeout, defects, output="out.nc",
                                 label=f"{dimension}D {name}={value!r}" if verbose else None)
    return defects


def reader_cases(folder: str) -> dict:
    """:data:`READER_CASES` with their files in ``folder`` (after :func:`make_inputs`): source -> (file, options)."""
    import numpy as np

    sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
    import engines_read

    for name in os.listdir(os.path.join(DATA, "yade")):
        if name.startswith("yade_settled_s1-") and name.endswith(".txt"):
            shutil.copy(os.path.join(DATA, "yade", name), folder)
    cases = {}
    for source, case in READER_CASES.items():
        if case is None:
            sub = os.path.join(folder, source)
            os.mkdir(sub)
            path, options = engines_read.MAKERS[source](sub, 0.01, np.random.default_rng(1))
            case = (path, {k: v for k, v in options.items() if k != "source"})
        cases[source] = case
    return cases


def sweep_readers(*, timeout: float = 120.0, verbose: bool = False, main=None, sources=None) -> list:
    """Every option of every reader at each of :data:`SWEEP_VALUES` and :data:`READER_VALUES` (module docstring)."""
    from granstat.sources import get_source
    if main is None:
        from granstat.cli import main
    defects = []
    with work_folder("granstat-sweep-readers-") as folder:
        make_inputs(folder)
        for source, (path, others) in reader_cases(folder).items():
            if sources is not None and source not in sources:
                continue
            for name in get_source(source).option_names():
                for value in SWEEP_VALUES + READER_VALUES:
                    for command in ("describe", "fit"):
                        argv = [command, path, "--source", source]
                        if command == "fit":  # one model: the options' handling is what is swept, not the fits
                            argv += ["--models", "gaussian"]
                        for key, given in others.items():
                            if key != name:
                                argv += ["--option", f"{key}={given}"]
                        argv += ["--option", f"{name}={value}"]
                        checked_call(main, argv, timeout, defects,
                                     label=f"{source} {name}={value!r} {command}" if verbose else None)
    return defects


def main_(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", default="1", help="comma-separated integers")
    parser.add_argument("--calls", type=int, default=100, help="calls per seed")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds a call may take (a hang is a defect)")
    parser.add_argument("--verbose", action="store_true", help="print each call before it runs")
    parser.add_argument("--simulate", action="store_true", help="also fuzz granstat simulate (small packs, seconds a call)")
    parser.add_argument("--sweep", action="store_true",
                        help="every simulator option at each extreme value, 2D and 3D, instead of random calls")
    parser.add_argument("--sweep-readers", action="store_true",
                        help="every reader option at each extreme value, word and list, instead of random calls")
    args = parser.parse_args(argv)
    if args.sweep_readers:
        defects = sweep_readers(timeout=args.timeout, verbose=args.verbose)
        print(f"sweep of the readers: {len(defects)} defects", flush=True)
        return 1 if defects else 0
    if args.sweep:
        defects = sweep(timeout=args.timeout, verbose=args.verbose)
        print(f"sweep: {len(defects)} defects", flush=True)
        return 1 if defects else 0
    found = 0
    for seed in [int(s) for s in args.seeds.split(",") if s.strip()]:
        defects, statuses = fuzz(seed, args.calls, timeout=args.timeout, verbose=args.verbose, simulate=args.simulate)
        found += len(defects)
        counts = ", ".join(f"{name} {dict(sorted(c.items(), key=str))}" for name, c in sorted(statuses.items()))
        print(f"seed {seed}: {args.calls} calls, {len(defects)} defects; exit statuses: {counts}", flush=True)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main_())
