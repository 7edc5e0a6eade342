"""States and reports kept between steps, in a format that cannot run code.

The results folder is not trusted: anyone who can write into it could plant
a file there, so nothing in it is ever unpickled.  What one step hands to
another (a resumable source's state, a fit report for the figure step) is a
NumPy ``.npz`` archive of plain arrays, read with ``allow_pickle=False``,
plus a JSON header (``__types__``) that restores Python scalars, ``None``
and lists of arrays exactly (floats bit for bit).

A *state* is a mapping ``name -> value`` whose values are NumPy arrays
(numeric, bool or string dtypes), Python or NumPy scalars, strings,
``None``, lists of equally shaped arrays, or nested dicts and lists of plain
values (stored as JSON, integers of any size and floats exactly: a NumPy
generator's ``bit_generator.state``).  Anything else (an object
array, an arbitrary object) is refused when it is written.
"""

from __future__ import annotations

import json
import os
import zipfile

import numpy as np

from granstat._output import atomic_output
from granstat.errors import InputError

__all__ = ["save_state", "load_state"]

_TYPES = "__types__"


def _encode(name: str, value, arrays: dict, types: dict) -> None:
    if value is None:
        types[name] = "none"
    elif isinstance(value, np.generic):  # before float and bool: np.float64 is a float
        types[name] = "numpy"
        arrays[name] = np.asarray(value)
    elif isinstance(value, bool):
        types[name] = "bool"
        arrays[name] = np.asarray(value)
    elif isinstance(value, int) and not isinstance(value, bool) and abs(value) < 2**63:
        types[name] = "int"
        arrays[name] = np.asarray(value, dtype=np.int64)
    elif isinstance(value, float):
        types[name] = "float"
        arrays[name] = np.asarray(value, dtype=np.float64)
    elif isinstance(value, str):
        types[name] = "str"
        arrays[name] = np.asarray(value)
    elif isinstance(value, np.ndarray):
        types[name] = "array"
        arrays[name] = value
    elif isinstance(value, (list, tuple)) and all(isinstance(v, np.ndarray) for v in value):
        types[name] = "list" if isinstance(value, list) else "tuple"
        if value:
            arrays[name] = np.stack(value)
    elif _plain(value):  # nested dicts and lists of plain values (a generator's state): exact JSON
        types[name] = "json"
        arrays[name] = np.asarray(json.dumps(value))
    else:
        raise TypeError(f"state entry {name!r}: cannot store a {type(value).__name__} without pickling it")
    if name in arrays and arrays[name].dtype == object:
        raise TypeError(f"state entry {name!r}: cannot store an object array without pickling it")


def _plain(value) -> bool:
    if value is None or isinstance(value, (str, bool, int, float)):
        return True
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in value.items())
    return False


def save_state(path: str, state: dict, *, makedirs: bool = True) -> None:
    """Write ``state`` (see the module) to ``path`` (.npz), atomically."""
    if not isinstance(state, dict) or not all(isinstance(k, str) for k in state):
        raise TypeError(f"a state must be a dict with string keys, got {type(state).__name__}")
    arrays: dict = {}
    types: dict = {}
    for name, value in state.items():
        if name == _TYPES:
            raise TypeError(f"{_TYPES} is a reserved state name")
        _encode(name, value, arrays, types)
    arrays[_TYPES] = np.asarray(json.dumps(types, sort_keys=True))
    with atomic_output(path, parameter=None, makedirs=makedirs) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)


def load_state(path: str) -> dict:
    """The state written by :func:`save_state`; never runs code (``allow_pickle=False``).

    A file that is not such an archive (a planted pickle, a truncated file)
    is an :class:`InputError` naming it.
    """
    try:
        with np.load(path, allow_pickle=False) as archive:
            if _TYPES not in archive.files:
                raise InputError("not a granstat state archive (no type header)", file=path)
            types = json.loads(str(archive[_TYPES][()]))
            state = {}
            for name, kind in types.items():
                if kind == "none":
                    state[name] = None
                    continue
                if kind in ("list", "tuple"):
                    values = list(archive[name]) if name in archive.files else []
                    state[name] = values if kind == "list" else tuple(values)
                    continue
                value = archive[name]
                if kind == "array":
                    state[name] = value
                elif kind == "numpy":
                    state[name] = value[()]
                elif kind == "bool":
                    state[name] = bool(value[()])
                elif kind == "int":
                    state[name] = int(value[()])
                elif kind == "float":
                    state[name] = float(value[()])
                elif kind == "str":
                    state[name] = str(value[()])
                elif kind == "json":
                    state[name] = json.loads(str(value[()]))
                else:
                    raise InputError(f"unknown entry type {kind!r} of {name!r}", file=path)
            return state
    except InputError:
        raise
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as error:
        raise InputError(f"cannot read the stored state: {type(error).__name__}: {error}".split("\n")[0],
                         file=path) from None


def exists(path: str) -> bool:
    return os.path.isfile(path)
