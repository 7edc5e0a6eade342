"""A simulation's state as plain arrays and numbers, and back: how a scene resumes a DEM member.

:func:`simulation_state` returns every evolving attribute of a
:class:`granstat_dem.simulation.Simulation` (arrays copied, scalars, lists of
arrays); scenes store it as ``.npz`` (never pickled) after each load step.
:func:`restore_state` puts it into a simulation built from the same options,
which then continues bit for bit as the uninterrupted run would.
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError

__all__ = ["CONFIGURATION", "simulation_state", "restore_state"]

#: attributes rebuilt from the options, never stored in a state
CONFIGURATION = ("pack", "progress")
#: attributes that states written by earlier versions hold and this one rebuilds (ignored on restore)
_OLD_CONFIGURATION = ("_K", "scene")


def simulation_state(sim) -> dict:
    """Every evolving attribute of ``sim`` as arrays and scalars: ``{name: value}``.

    Arrays are copied; scalars keep their Python or NumPy type and lists of
    arrays (the snapshots' positions) stay lists, so that
    :func:`restore_state` on a simulation built from the same options
    continues bit for bit.  The pack is configuration (:data:`CONFIGURATION`):
    it comes from the options, not from the state.
    """
    state = {}
    for name, value in sim.__dict__.items():
        if name in CONFIGURATION:
            continue
        if isinstance(value, np.ndarray):
            state[name] = value.copy()
        elif value is None or isinstance(value, (bool, int, float, str, np.generic)):
            state[name] = value
        elif isinstance(value, list) and all(isinstance(v, np.ndarray) for v in value):
            state[name] = [v.copy() for v in value]
        elif isinstance(value, tuple) and all(isinstance(v, str) for v in value):
            continue  # configuration tuples (e.g. wall names) come from the options
        else:
            raise TypeError(f"Simulation.{name} ({type(value).__name__}) has no array form for a state")
    return state


def restore_state(sim, state: dict) -> None:
    """Continue ``sim`` from :func:`simulation_state` of a simulation built with the same options.

    A state whose positions do not fit the pack is refused with an InputError (``particles``).
    """
    n = sim.pack.n_particles
    pos = state.get("pos")
    if not isinstance(pos, np.ndarray) or pos.shape != (n, sim.pos.shape[1]):
        raise InputError(f"the stored state does not match this scene ({n} particles)", parameter="particles")
    for name, value in state.items():
        if name in CONFIGURATION or name in _OLD_CONFIGURATION:
            continue
        if isinstance(value, np.ndarray):
            value = np.ascontiguousarray(value)
        setattr(sim, name, value)
