"""Errors raised by granstat.

Every refusal of bad input is an :class:`InputError`, a :class:`ValueError`
whose message names where the problem is: the file and, where it can, the
line, column, timestep or parameter.  The command line prints it as a single
line on stderr and exits with status 2.
"""

from __future__ import annotations

import os

__all__ = ["InputError", "OutputError", "GranstatWarning", "shown"]


class InputError(ValueError):
    """Bad input: a file, a value or an option that granstat refuses.

    Parameters
    ----------
    message
        What is wrong, in words a user can act on.
    file, line, column, timestep, parameter
        Where it is wrong, as far as known.  ``line`` is 1-based.

    The rendered message puts the location first, as ``file:line``, then the
    column, the message and the timestep (the parts that are known), so
    editors and terminals can jump to it.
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
