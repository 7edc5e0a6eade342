"""The ``granstat`` command line: parses, calls the public API, prints; no science in it.

One module per group of commands, each adding its subcommands with an
``add_..._command(sub)`` function that :func:`build_parser` calls:

* :mod:`granstat.cli.arguments`: the arguments the commands share
  (``--source``, ``--option KEY=VALUE``, the input, the outputs);
* :mod:`granstat.cli.data_commands`: ``sources``, ``convert``, ``describe``,
  ``simulate`` (whose arguments come from the simulator's declared
  ``option_help``);
* :mod:`granstat.cli.fit_commands`: ``models``, ``fit``, ``plot``;
* :mod:`granstat.cli.network_command`: ``network``;
* :mod:`granstat.cli.scene_command`: ``run``;
* :mod:`granstat.cli.app`: :func:`build_parser` and :func:`main`, which runs
  a command and turns every refusal into one line on stderr.
"""

from granstat.cli.app import EXIT_BAD_INPUT, EXIT_IO_ERROR, build_parser, main
from granstat.cli.arguments import parse_options, parse_value

__all__ = ["main", "build_parser", "parse_options", "parse_value", "EXIT_BAD_INPUT", "EXIT_IO_ERROR"]
