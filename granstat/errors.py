"""Errors raised by granstat.

Every refusal of bad input is an :class:`InputError`, a :class:`ValueError`
whose message names where the problem is: the file and, where it can, the
line, column, timestep or parameter.  The command line prints it as a single
line on stderr and exits with status 2.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable

__all__ = ["InputError", "OutputError", "GranstatWarning", "close_match", "shown"]


def close_match(word: str, choices: Iterable[str]) -> str:
    """``" (did you mean 'gaussian'?)"`` for the name in ``choices`` nearest to a typo ``word``, or ``""``.

    The nearest by :func:`difflib.get_close_matches` (ratio >= 0.6), else the
    first choice that starts with ``word`` (``gauss`` -> ``gaussian``).
    """
    choices = [str(c) for c in choices]
    found = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.6)
    if not found:
        found = [c for c in choices if str(word) and c.startswith(str(word))][:1]
    return f" (did you mean {found[0]!r}?)" if found else ""


class InputError(ValueError):
    """Bad input: a file, a value or an option that granstat refuses.

    The rendered message puts the location first, as ``file:line``, then the
    column, the message and the timestep (the parts that are known), so
    editors and terminals can jump to it.

    Parameters
    ----------
    message : str
        What is wrong, in words a user can act on.
    file : str or os.PathLike, optional
        The file that is wrong.
    line : int, optional
        Its 1-based line.
    column : str or int, optional
        The column (a name, or a 1-based position).
    timestep : int, optional
        The timestep of the snapshot that is wrong.
    parameter : str, optional
        The option or keyword argument that is wrong.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | os.PathLike | None = None,
        line: int | None = None,
        column: str | int | None = None,
        timestep: int | None = None,
        parameter: str | None = None,
    ) -> None:
        self.message = str(message)
        self.file = None if file is None else os.fspath(file)
        self.line = line
        self.column = column
        self.timestep = timestep
        self.parameter = parameter
        super().__init__(self._render())

    def _render(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file if self.line is None else f"{self.file}:{self.line}")
        elif self.line is not None:
            where.append(f"line {self.line}")
        if self.column is not None:
            where.append(f"column {self.column!r}" if isinstance(self.column, str) else f"column {self.column}")
        if self.parameter is not None:
            where.append(f"parameter {self.parameter!r}")
        text = ": ".join(where + [self.message]) if where else self.message
        if self.timestep is not None:
            text += f" (timestep {self.timestep})"
        return text

    def __reduce__(self):  # keep keyword context through pickling (dask workers)
        return (
            _rebuild_input_error,
            (self.message, self.file, self.line, self.column, self.timestep, self.parameter),
        )


def _rebuild_input_error(message, file, line, column, timestep, parameter):
    return InputError(
        message, file=file, line=line, column=column, timestep=timestep, parameter=parameter
    )


class OutputError(OSError):
    """A real failure to write an output (a full disk, a file-size limit, an I/O error).

    The message names the file; the old file, if any, is unchanged and no
    temporary file is left (see :mod:`granstat._output`).  The command line
    prints it as one line and exits with status 1.

    Parameters
    ----------
    message : str
        What failed.
    file : str or os.PathLike, optional
        The output that could not be written.
    """

    def __init__(self, message: str, *, file: str | os.PathLike | None = None) -> None:
        self.message = str(message)
        self.file = None if file is None else os.fspath(file)
        super().__init__(f"{self.file}: {self.message}" if self.file else self.message)

    def __str__(self) -> str:
        return self.args[0]

    def __reduce__(self):
        return (_rebuild_output_error, (self.message, self.file))


def _rebuild_output_error(message, file):
    return OutputError(message, file=file)


class GranstatWarning(UserWarning):
    """Something granstat did on the user's behalf that they should know about."""


def shown(value, limit: int = 60) -> str:
    """``repr(value)`` for an error message, short: a huge integer as its size (``repr`` of an int of more
    than 4300 digits is itself an error in Python), a long text cut."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        digits = int(value.bit_length() * 0.30103) + 1
        return f"an integer of about {digits} digits"
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 20]}... ({type(value).__name__})"
