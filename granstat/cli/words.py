"""The command line's words: help that shows defaults and examples, errors in option names, typo hints.

The library speaks Python (``zmin``, ``pass mu=``, ``parameter 'atoms'``); a
user of ``granstat`` types ``--zmin``, ``--mu`` and ``--option atoms=FILE``.
:func:`cli_words` rewrites a refusal's message into the options of the
command that printed it; :func:`close_match` suggests the nearest name of a
typo (``gauss`` -> ``gaussian``), as :func:`difflib.get_close_matches` finds it.
"""

from __future__ import annotations

import argparse
import re

from granstat.errors import close_match

__all__ = ["HelpFormatter", "cli_words", "close_match", "plural", "EXAMPLES"]


class HelpFormatter(argparse.HelpFormatter):
    """argparse's help with every default shown (``(default: 30)``) and the epilog's examples kept as written.

    A default is not shown where the help already says it, for a flag (whose
    default is off) and where it is ``None`` (the help then says what happens
    without the option).
    """

    def _fill_text(self, text, width, indent):
        if text.startswith("examples:"):  # the epilog: lines as written
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)

    def _get_help_string(self, action):
        text = action.help or ""
        if (not action.option_strings or "default" in text
                or any(action.default is nothing for nothing in (None, False, argparse.SUPPRESS))
                or isinstance(action, (argparse._HelpAction, argparse._VersionAction))):
            return text
        return f"{text} (default: %(default)s)" if text else "(default: %(default)s)"


def plural(count: int, word: str) -> str:
    """``1 snapshot``, ``3 snapshots``."""
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


def _flags(parser: argparse.ArgumentParser | None) -> dict[str, str]:
    """dest -> the long option of every option of a command's parser (``zmin`` -> ``--zmin``)."""
    flags = {}
    for action in getattr(parser, "_actions", ()):
        longs = [s for s in action.option_strings if s.startswith("--")]
        if longs and action.dest not in ("help", "option"):
            for name in (action.dest, *(s[2:].replace("-", "_") for s in longs)):  # dest and spelling
                flags.setdefault(name, longs[0])
    if "models" in flags:
        flags.setdefault("model", flags["models"])
    return flags


#: The library's names of the input file: a refusal there names the file itself.
INPUT_NAMES = ("path", "paths", "input")


def cli_words(message: str, parser: argparse.ArgumentParser | None) -> str:
    """``message`` with the library's keyword names turned into the command's options.

    ``parameter 'zmin'`` -> ``--zmin``; ``pass mu=`` -> ``use --mu`` where the
    command has that option, else ``use --option mu=``; a keyword with an
    underscore that the command has as an option (``exclude_rattlers``) ->
    its option (``--exclude-rattlers``); ``source=`` -> ``--source``.
    """
    flags = _flags(parser)

    def parameter(match):
        name = match.group(1)
        if name.startswith("--"):  # already an option
            return name
        if name in flags:
            return flags[name]
        if name in INPUT_NAMES:  # the file the message names already
            return "input"
        return f"--option {name}"

    message = re.sub(r"parameter '(--[a-z][\w-]*|[A-Za-z_][\w]*)'", parameter, message)

    def keyword(match):
        verb, name = match.group(1), match.group(2)
        verb = "use" if verb == "pass" else verb
        if name in flags:
            return f"{verb} {flags[name]} "
        return f"{verb} --option {name}="

    message = re.sub(r"\b(pass|give|use|with|or) ([a-z][a-z0-9_]*)=", keyword, message)
    for name, option in flags.items():
        if "_" in name:
            message = re.sub(rf"(?<![\w-]){re.escape(name)}\b(?!=)", option, message)
    return re.sub(r"\s+", " ", message).strip()


#: The "examples" epilog of each command: real invocations that run from a source checkout.
EXAMPLES = {
    "sources": """\
examples:
  granstat sources                  # the registered sources and the files each reads
  granstat sources -v               # with every source's options (for --option KEY=VALUE)
""",
    "convert": """\
examples:
  granstat convert granstat/data/synthetic_forces.csv --option run_column=run -o forces.nc
  granstat convert granstat/data/lammps/contacts.granular.dump.gz --option preset=lammps-granular \\
      --option atoms=granstat/data/lammps/atoms.granular.dump.gz -o lammps.nc
""",
    "describe": """\
examples:
  granstat describe pack.nc                         # a dataset that granstat wrote
  granstat describe pack.nc --format json           # the same, for a script
  granstat describe granstat/data/synthetic_forces.csv --option run_column=run
""",
    "simulate": """\
examples:
  granstat simulate -o pack.nc                        # 1032 steel spheres, loads 0,490,2000 N
  granstat simulate --material elastomer --loads 0,0.5,3 -o soft.nc
  granstat simulate --particles 300 --seed 2 --quiet -o small.nc      # no progress bar
""",
    "models": """\
examples:
  granstat models                   # names, free parameters and equations
  granstat models -v                # with descriptions and bounds
""",
    "fit": """\
examples:
  granstat fit pack.nc                                        # every model, every snapshot
  granstat fit pack.nc --models paper --snapshot 1 --bootstrap 200 -o fit.csv
  granstat fit pack.nc --exclude-rattlers --wide              # the backbone only, every column
""",
    "plot": """\
examples:
  granstat plot pack.nc -o fit.png                            # the paper's six models
  granstat plot pack.nc --snapshot 2 --models q,mueth --style paper -o fit.pdf
""",
    "network": """\
examples:
  granstat network pack.nc                                    # Z, rattlers, stress, fabric, theta per snapshot
  granstat network pack.nc --mu 0.3 --zmin 3 --format csv
  granstat network pack.nc --chains                           # also force chains and Janssen's K mu
""",
    "run": """\
examples:
  granstat run docs/examples/scenes/paper.toml --dry-run      # what would be computed
  granstat run docs/examples/scenes/paper.toml --results /tmp/paper-results
""",
}
