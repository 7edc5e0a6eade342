"""One Python function compiled twice, serial and threaded, each with its own numba cache file.

numba's on-disk cache (``cache=True``) names a kernel's cache file after
its function's module, qualified name and first line, and keys the
entries inside by signature and CPU only, not by the compile options
(numba issue #6845, open).  Two dispatchers made from one function, one
with ``parallel=True``, so share one file: whichever ran first in a
cache is loaded by the other, and the "threaded" kernel runs serially
(or the serial one holds the GIL that its ``nogil`` should release).
:func:`njit_variant` compiles a copy of the function under a qualified
name of its own (``<name>__<variant>``): the same bytecode, another cache
file.
"""

from __future__ import annotations

import types

from numba import njit

__all__ = ["njit_variant"]


def njit_variant(function, variant: str, **options):
    """``njit(cache=True, **options)`` of a copy of ``function`` cached as ``<qualname>__<variant>``.

    Parameters
    ----------
    function : function
        The kernel's plain Python function (not a dispatcher).
    variant : str
        A name for these options (``"serial"``, ``"parallel"``): part of the
        cache file's name, so each set of options has its own.
    **options
        numba's options (``parallel``, ``nogil``...); ``cache`` is always True.
    """
    copy = types.FunctionType(function.__code__, function.__globals__, f"{function.__name__}__{variant}",
                              function.__defaults__, function.__closure__)
    copy.__qualname__ = f"{function.__qualname__}__{variant}"
    copy.__module__ = function.__module__
    copy.__doc__ = function.__doc__
    copy.__kwdefaults__ = function.__kwdefaults__
    return njit(cache=True, **options)(copy)
