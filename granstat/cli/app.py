"""The ``granstat`` program: the parser of every command, and :func:`main`, which runs one.

Every refusal of bad input is a :class:`granstat.InputError`, printed as one
line on stderr with exit status 2; an environment failure (the file system
refuses: read-only, permission denied, a file in the way, a full disk) is one
line with status 1; no output file is left behind (``docs/errors.md``).  Warnings are printed once each, as
one line, after a command succeeds.
"""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from collections.abc import Sequence

import granstat as gs
from granstat.cli.arguments import check_outputs
from granstat.cli.data_commands import (
    DEFAULT_SIMULATOR,
    add_convert_command,
    add_describe_command,
    add_simulate_command,
    add_sources_command,
    simulator_in,
)
from granstat.cli.fit_commands import add_fit_commands
from granstat.cli.network_command import add_network_command
from granstat.cli.scene_command import add_run_command
from granstat.cli.words import EXAMPLES, HelpFormatter, cli_words
from granstat.errors import InputError, OutputError, close_match

__all__ = ["main", "build_parser", "EXIT_BAD_INPUT", "EXIT_IO_ERROR"]

#: Exit status of a refusal of bad input (an :class:`InputError`, an argument error).
EXIT_BAD_INPUT = 2
#: Exit status of an environment failure: the file system or the machine refused (an :class:`OSError`:
#: a read-only or unwritable folder, a file in the way of a folder, a full disk, an I/O error; out of memory).
EXIT_IO_ERROR = 1


def build_parser(simulator: str | type | None = DEFAULT_SIMULATOR) -> argparse.ArgumentParser:
    """The parser of every ``granstat`` command.

    Parameters
    ----------
    simulator : str, ForceSource subclass or None
        The source (a registered name or a class) whose declared options (``option_help``) become the
        arguments of ``granstat simulate``; ``None`` adds none (and loads no
        plugin), as :func:`main` does for the other commands.
    """
    parser = _Parser(
        prog="granstat", description="Statistics of contact forces in static granular packs.",
        formatter_class=HelpFormatter,
        epilog="examples:\n  granstat simulate -o pack.nc && granstat fit pack.nc   # the main job\n"
               "  granstat COMMAND --help                                  # each command's options and examples",
    )
    parser.add_argument("--version", action="version", version=f"granstat {gs.__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add_sources_command(sub)
    add_convert_command(sub)
    add_describe_command(sub)
    add_simulate_command(sub, simulator)
    add_fit_commands(sub)
    add_network_command(sub)
    add_run_command(sub)
    for name, command in sub.choices.items():  # every command: defaults in its --help, and examples
        command.formatter_class = HelpFormatter
        command.epilog = EXAMPLES.get(name, command.epilog)
    parser.commands = dict(sub.choices)
    return parser


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line (``granstat CMD: error: ...``, exit 2); --help keeps the usage."""

    def error(self, message):  # noqa: D401  (argparse's hook)
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
        hint = close_match(choice.group(1), re.findall(r"'([^']*)'", choice.group(2))) if choice else ""
        message = _shorten(message) + hint
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``granstat`` command line (``argv`` without the program name; default ``sys.argv[1:]``).

    Returns the exit status: 0 on success, 2 for bad input, 1 for a failure
    of the disk, 130 when interrupted.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    simulator = simulator_in(argv)
    with warnings.catch_warnings(record=True) as building:  # a simulator plugin loads here
        warnings.simplefilter("default")
        try:
            parser = build_parser(simulator=simulator)
        except InputError as error:  # granstat simulate --source NAME, a source that does not load
            print(f"granstat simulate: error: {_one_line(error)}", file=sys.stderr)
            return EXIT_BAD_INPUT
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return int(stop.code or 0) if isinstance(stop.code, int) or stop.code is None else EXIT_BAD_INPUT
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            check_outputs(args)
            code = int(args.func(args) or 0)
        _reissue(_unique(building + caught), args.command)  # after a success only: a refusal shows nothing but itself
        return code
    except InputError as error:
        text = cli_words(_one_line(error), parser.commands.get(args.command))
        print(f"granstat {args.command}: error: {text}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # a real I/O failure (a full disk, an I/O error): still one line
        text = str(error) if isinstance(error, OutputError) else _os_error_text(error)
        print(f"granstat {args.command}: error: {_one_line(text)}", file=sys.stderr)
        return EXIT_IO_ERROR
    except MemoryError:
        print(f"granstat {args.command}: error: out of memory", file=sys.stderr)
        return EXIT_IO_ERROR
    except KeyboardInterrupt:
        print(f"granstat {args.command}: interrupted", file=sys.stderr)
        return 130


def _reissue(caught, command: str) -> None:
    """Warn again (so callers' filters and recorders see them), each printed as one line."""
    original = warnings.formatwarning
    warnings.formatwarning = lambda message, *rest, **kw: f"granstat {command}: warning: {_one_line(message)}\n"
    try:
        for item in caught:
            warnings.warn_explicit(item.message, item.category, item.filename, item.lineno)
    finally:
        warnings.formatwarning = original


def _unique(caught) -> list:
    seen, out = set(), []
    for item in caught:
        key = (item.category, str(item.message))
        if key not in seen:
            seen.add(key)
            out.append(item)
    return out


def _shorten(text: str, limit: int = 60) -> str:
    """``text`` with every word longer than ``limit`` characters cut (a 5000-digit value is not echoed whole)."""
    return " ".join(w if len(w) <= limit else f"{w[:limit // 2]}...({len(w)} characters)" for w in text.split(" "))


def _one_line(error) -> str:
    return " ".join(str(error).split())


def _os_error_text(error: OSError) -> str:
    if error.filename is not None:
        return f"{error.filename}: {error.strerror or error}"
    return str(error)
