"""Deprecated: the names this module held now live in modules of one job each.

``granstat_dem.scene`` mixed the pack's set-up, the simulation and the load
protocol, and its ``Scene`` class shared a name with granstat's unrelated
scene files (:mod:`granstat.scene`).  Its names still work, with a
:class:`DeprecationWarning` naming the new home:

=========================  =============================================
old name                   new name
=========================  =============================================
``Scene``                  :class:`granstat_dem.pack.Pack`
``piston_sphere_positions`` :func:`granstat_dem.pack.piston_sphere_positions`
``PISTONS``                :data:`granstat_dem.options.PISTONS`
``RELAXATION_MODES``       :data:`granstat_dem.options.RELAXATION_MODES`
``Simulation``             :class:`granstat_dem.simulation.Simulation`
``SimulationInterrupted``  :class:`granstat_dem.protocol.SimulationInterrupted`
``WALL_ID``                :data:`granstat_dem.snapshot.KERNEL_WALL_IDS`
=========================  =============================================
"""

from __future__ import annotations

import importlib
import warnings

#: old name -> (module, new name)
MOVED = {
    "Scene": ("granstat_dem.pack", "Pack"),
    "piston_sphere_positions": ("granstat_dem.pack", "piston_sphere_positions"),
    "PISTONS": ("granstat_dem.options", "PISTONS"),
    "RELAXATION_MODES": ("granstat_dem.options", "RELAXATION_MODES"),
    "Simulation": ("granstat_dem.simulation", "Simulation"),
    "SimulationInterrupted": ("granstat_dem.protocol", "SimulationInterrupted"),
    "WALL_ID": ("granstat_dem.snapshot", "KERNEL_WALL_IDS"),
}

__all__: list[str] = []


def __getattr__(name):
    try:
        module, new = MOVED[name]
    except KeyError:
        raise AttributeError(f"module 'granstat_dem.scene' has no attribute {name!r}") from None
    warnings.warn(f"granstat_dem.scene.{name} is deprecated; use {module}.{new}", DeprecationWarning,
                  stacklevel=2)
    return getattr(importlib.import_module(module), new)


def __dir__():
    return sorted(MOVED)
