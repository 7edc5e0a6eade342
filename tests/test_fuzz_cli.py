"""A seeded round of tools/fuzz_cli.py: every command line ends with exit 0, 1 or 2 and one line for a refusal.

The tool's longer runs are recorded in docs/benchmarks/engines.md ("round 27"); this round keeps the command
line to the rule in CI, and the tests below check that the tool sees each kind of defect it names.
"""

import importlib.util
import os

import pytest

from helpers import ROOT

_spec = importlib.util.spec_from_file_location("fuzz_cli", os.path.join(ROOT, "tools", "fuzz_cli.py"))
fuzz = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzz)


def test_fuzzed_command_lines_end_cleanly():
    defects, statuses = fuzz.fuzz(2027, 40, timeout=120)
    assert defects == []
    assert sum(sum(counts.values()) for counts in statuses.values()) == 40
    # the calls reach the commands' work, not only argparse's refusals
    assert sum(counts.get(0, 0) for counts in statuses.values()) >= 5
    assert {"fit", "network", "describe"} <= set(statuses)


def test_the_tool_reads_every_command_from_the_parser():
    from granstat.cli import build_parser

    commands = fuzz.options_of(build_parser(simulator=None))
    assert set(fuzz.COMMANDS) <= set(commands)
    assert "--bootstrap" in {a.option_strings[-1] for a in commands["fit"]}


def _raises(argv):
    raise ValueError("a bug")


def test_an_exception_out_of_main_is_a_defect():
    defects, statuses = fuzz.fuzz(1, 3, main=_raises)
    assert len(defects) == 3 and all("ValueError" in problem and "a bug" in problem for _, problem in defects)


@pytest.mark.parametrize("code, stderr, before, after, words", [
    (3, "", False, False, "exit status 3"),
    (2, "Traceback (most recent call last):\n  ...\n", False, False, "traceback"),
    (2, "granstat fit: error: one\nmore\n", False, False, "one-line error"),
    (2, "", False, False, "one-line error"),
    (2, "granstat fit: error: refused\n", False, True, "left its output"),
])
def test_each_kind_of_outcome_defect_is_seen(code, stderr, before, after, words):
    problem = fuzz.defect_of(["fit", "pack.nc", "-o", "out.csv"], code, stderr, before, after)
    assert problem is not None and words in problem


@pytest.mark.parametrize("code, stderr, before, after", [
    (0, "", False, True),
    (None, "granstat fit: warning: a warning\n", False, False),
    (2, "granstat fit: error: refused\n", True, True),  # the file was there before the call
    (1, "granstat fit: error: the disk is full\n", False, False),
])
def test_clean_outcomes_are_no_defect(code, stderr, before, after):
    assert fuzz.defect_of(["fit", "pack.nc", "-o", "out.csv"], code, stderr, before, after) is None


def test_a_call_past_the_time_limit_is_a_hang():
    import time

    code, _ = fuzz.run_call(lambda argv: time.sleep(5), ["fit"], timeout=0.2)
    assert "hang" in fuzz.defect_of(["fit"], code, "", False, False)


def test_the_sweep_calls_every_simulator_option_at_every_value():
    from granstat.sources import get_source

    calls = []

    def record(argv):
        calls.append(argv)
        return 0

    assert fuzz.sweep(dimensions=(2,), main=record) == []
    names = {argv[argv.index("--option") + 1].split("=", 1)[0] for argv in calls}
    assert names == set(get_source("dem").option_names()) - set(fuzz.SWEEP_FIXED)
    assert len(calls) == len(names) * len(fuzz.SWEEP_VALUES)
    assert all(argv[:3] == ["simulate", "--particles", "20"] for argv in calls)


def test_the_reader_sweep_calls_every_reader_option_at_every_value():
    from granstat.sources import get_source

    calls = []

    def record(argv):
        calls.append(argv)
        return 0

    assert fuzz.sweep_readers(main=record, sources=("mercurydpm", "deme")) == []
    for source in ("mercurydpm", "deme"):
        mine = [argv for argv in calls if argv[3] == source]
        names = {argv[-1].split("=", 1)[0] for argv in mine}
        assert names == set(get_source(source).option_names())
        assert len(mine) == 2 * len(names) * (len(fuzz.SWEEP_VALUES) + len(fuzz.READER_VALUES))
    deme = next(argv for argv in calls if argv[3] == "deme")
    assert any(item.startswith("spheres=") for item in deme)  # the case's other options go with each call


def test_the_sweeps_report_what_main_lets_out():
    defects = fuzz.sweep(dimensions=(2,), main=_raises)
    assert len(defects) > 100 and all("ValueError" in problem for _, problem in defects)
    defects = fuzz.sweep_readers(main=_raises, sources=("csv",))
    assert defects and all("a bug" in problem for _, problem in defects)
