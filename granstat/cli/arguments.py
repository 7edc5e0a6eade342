"""Arguments shared by the commands: source options, the input, the outputs.

``--option KEY=VALUE`` (repeatable) passes a source option with the name of
its Python keyword argument; :func:`parse_value` reads the value as JSON
(numbers, lists, ``true``/``false``/``null``), else as a comma-separated
list, else as a string.
"""

from __future__ import annotations

import argparse
import collections.abc
import json
import os
import sys
import typing
from collections.abc import Callable, Sequence
from typing import Any

import granstat as gs
from granstat._output import check_output
from granstat.errors import InputError
from granstat.plot import figure_format

__all__ = [
    "parse_value",
    "parse_options",
    "option_converter",
    "add_source_arguments",
    "load_input",
    "input_files",
    "check_outputs",
    "add_progress_argument",
    "show_progress",
    "progress_wanted",
]


#: The most digits a whole number given on the command line may have (Python's own limit is 4300).
MAX_DIGITS = 400


def parse_value(text: str) -> Any:
    """Interpret an option value: JSON (numbers, lists, true/false/null), a comma list, or a string.

    A number of more than :data:`MAX_DIGITS` digits is an :class:`InputError` (never Python's
    int-conversion limit error, wherever the value is read).
    """
    digits = sum(ch.isdigit() for ch in text)
    if digits > MAX_DIGITS and text.strip().lstrip("+-").replace(".", "", 1).replace("e", "", 1).isdigit():
        raise InputError(f"a number of {digits} digits is not a value granstat takes (at most {MAX_DIGITS})",
                         parameter="--option")
    try:
        return json.loads(text)
    except ValueError:
        pass
    if "," in text:
        return [parse_value(part) for part in text.split(",")]
    return text


def parse_options(pairs: Sequence[str] | None) -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` -> ``{"KEY": value}`` (values as in :func:`parse_value`; hyphens in keys as underscores)."""
    options = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InputError(f"--option expects KEY=VALUE, got {pair!r}", parameter="--option")
        options[key.strip().replace("-", "_")] = parse_value(value)
    return options


def _comma_list(element: type) -> Callable[[str], list]:
    """A converter of ``"a,b,c"`` into a list of ``element`` values (an argparse type)."""
    words = {int: "whole numbers", float: "numbers"}.get(element, "values")

    def convert(text: str) -> list:
        try:
            return [element(part) for part in text.split(",") if part.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected comma-separated {words}, got {text!r}") from None

    return convert


def _boolean(text: str) -> bool:
    """``true``/``false`` (also yes/no, 1/0), as an argparse type."""
    value = text.strip().lower()
    if value in ("true", "yes", "1"):
        return True
    if value in ("false", "no", "0"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def option_converter(hint: Any) -> Callable[[str], Any]:
    """The argparse ``type`` for an option of declared type ``hint`` (see :meth:`ForceSource.option_types`).

    ``int``, ``float`` and ``str`` convert as themselves, ``bool`` from
    true/false; a sequence (``list[float]``, ``tuple[int, ...]``,
    ``Sequence[float]``) from a comma-separated list of its element type;
    anything else (no declared type, a union) as :func:`parse_value` does.
    """
    if hint in (int, float, str):
        return hint
    if hint is bool:
        return _boolean
    origin = typing.get_origin(hint)
    elements = [arg for arg in typing.get_args(hint) if arg is not Ellipsis]
    if origin in (list, tuple, collections.abc.Sequence) and len(elements) == 1 and elements[0] in (int, float, str):
        return _comma_list(elements[0])
    return parse_value


def add_source_arguments(parser: argparse.ArgumentParser) -> None:
    """``--source NAME`` and ``--option KEY=VALUE`` of a command that reads an input."""
    parser.add_argument("--source", help="source name (default: guessed from the file; granstat sources)")
    parser.add_argument(
        "--option", action="append", metavar="KEY=VALUE",
        help="an option of the source that reads the input (repeatable), named as in Python; "
             "granstat sources -v lists them; a granstat .nc dataset takes none"
    )


def load_input(args: argparse.Namespace):
    """The contact dataset of the command's input (:func:`granstat.load` with its source and options).

    A granstat netCDF dataset is read as it is: ``--option`` there is refused, since options
    are what a source needs to read another format (``granstat sources -v`` lists them).
    """
    options = parse_options(args.option)
    if options and args.source is None and _is_dataset(args.input):
        own = [f"--{key.replace('_', '-')} {value}" for key, value in options.items() if key in vars(args)]
        raise InputError(f"--option {', '.join(options)}: options apply to sources, which read other formats "
                         f"(granstat sources -v); {args.input} is a granstat netCDF dataset and is read as it is: "
                         + (f"use {' '.join(own)}" if own else "leave out --option"), file=args.input)
    return gs.load(args.input, source=args.source, **options)


def _is_dataset(path: str) -> bool:
    """A netCDF file (by its suffix or its first bytes): what granstat.save writes."""
    if str(path).endswith((".nc", ".nc4", ".netcdf")):
        return True
    try:
        with open(path, "rb") as handle:
            return handle.read(4) in (b"\x89HDF", b"CDF\x01", b"CDF\x02")
    except OSError:
        return False


def add_progress_argument(parser: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress bar (shown by default in a terminal, never when piped or in CI)."""
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bar (one is shown on stderr when it is a terminal, and never in CI)")


def show_progress(args: argparse.Namespace) -> bool:
    """Whether the command shows progress: not ``--quiet``, stderr a terminal, not under CI."""
    return not getattr(args, "quiet", True) and progress_wanted()


def progress_wanted() -> bool:
    """stderr is a terminal and the environment is not a CI run (``CI`` set) nor ``TERM=dumb``."""
    if os.environ.get("CI", "").lower() not in ("", "0", "false") or os.environ.get("TERM") == "dumb":
        return False
    stream = sys.stderr
    return bool(getattr(stream, "isatty", lambda: False)())


def input_files(args: argparse.Namespace) -> list:
    """Every file the command reads: the input (pattern) and any option value naming an existing file."""
    found = []
    if getattr(args, "input", None):
        found.append(args.input)
    try:
        options = parse_options(getattr(args, "option", None))
    except InputError:
        options = {}
    for value in options.values():
        for item in value if isinstance(value, list) else [value]:
            if isinstance(item, str) and item and (os.path.exists(item) or any(c in item for c in "*?[")):
                found.append(item)
    return found


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, an output that cannot be written or would replace an input."""
    for name in getattr(args, "outputs", ()):
        path = getattr(args, name, None)
        if path is None:
            continue
        check_output(path, inputs=input_files(args), parameter=f"--{name}")
        if args.command == "plot" and name == "output":
            figure_format(path, getattr(args, "figure_format", None))
