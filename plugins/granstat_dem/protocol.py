"""Load-step protocol helpers of the DEM: the linear load ramp.

:func:`ramp_load` takes the piston's load ``F`` (N) from its current value
``F_0`` to ``F_1`` linearly over ``duration`` (s) of simulated time, as a
LAMMPS user does with ``fix addforce`` and a variable ``F_0 + (F_1 - F_0)
min(1, (t - t_0) / T)``::

    F(t) = F_0 + (F_1 - F_0) min(1, (t - t_0) / T)

The load is held constant over chunks of ``duration / 250`` of simulated
time (at most 250 increments per ramp, each at the ramp's value at the
chunk's middle), which for ramps of hundreds of steps or more is
indistinguishable from a per-step ramp; the ramp ends at the first step
boundary at or after ``t_0 + T``, the load then exactly ``F_1``.  The time step
may change during the ramp (the simulation's contact time-step bound).  The
static criterion of :class:`granstat_dem.scene.Simulation` is checked only
after the ramp.
"""

from __future__ import annotations

import math

__all__ = ["ramp_load", "RAMP_INCREMENTS"]

#: largest number of load increments of one ramp
RAMP_INCREMENTS = 250


def ramp_load(sim, target: float, duration: float) -> int:
    """Ramp ``sim``'s piston load from its current value to ``target`` (N) over ``duration`` (s).

    Advances the simulation through the ramp and returns the number of
    steps run (0 when ``duration`` is 0 or the load does not change: the
    load is then set at once).
    """
    K = sim._K
    start = float(sim.wall[K.W_LOAD])
    if duration <= 0 or target == start:
        sim.wall[K.W_LOAD] = float(target)
        return 0
    t0 = sim.time
    t_end = t0 + duration
    piece = duration / RAMP_INCREMENTS
    done = 0
    while sim.time < t_end * (1.0 - 1e-12):
        sim._limit_timestep()  # the step advance() will take
        dt = sim.current_timestep
        n = max(1, int(math.ceil(min(piece, t_end - sim.time) / dt * (1.0 - 1e-9))))
        mid = (sim.time - t0 + 0.5 * n * dt) / duration
        sim.wall[K.W_LOAD] = start + (target - start) * min(1.0, mid)
        sim.advance(n)
        done += n
    sim.wall[K.W_LOAD] = float(target)
    return done
