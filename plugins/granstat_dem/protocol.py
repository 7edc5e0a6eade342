"""The load protocol of the DEM: settle, place the piston, ramp and hold each load until static.

The paper's protocol (:func:`run_protocol`):

1. *settle* (:func:`settle`): the pack falls under gravity onto the bottom
   wall, the piston held out of the way;
2. for each load ``F`` (N; :func:`load_step`): the piston (a rigid plate of
   mass ``M``, or with ``Pack.piston = "spheres"`` a rigid row of spheres
   moving vertically) is put on top of the pack (first step,
   :func:`place_piston`) and pushed down by ``F + M g``, the load approached
   linearly from the previous one over ``load_ramp`` seconds
   (:func:`ramp_load`; 0: at once); each step continues from the previous
   state and runs until it is *static* (:func:`relax`, the criterion of
   :mod:`granstat_dem.balance`), then one snapshot is taken.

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
static criterion is checked only after the ramp.

Every function takes a :class:`granstat_dem.simulation.Simulation` ``sim``
and advances it.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from granstat.errors import GranstatWarning, InputError
from granstat_dem import _kernels as K, balance

__all__ = ["SimulationInterrupted", "ramp_load", "RAMP_INCREMENTS", "relax", "settle", "place_piston",
           "static_snapshot", "settled_snapshot", "load_step", "run_protocol"]

#: largest number of load increments of one ramp
RAMP_INCREMENTS = 250


class SimulationInterrupted(Exception):
    """Raised (with ``snapshots``) when a run was stopped by KeyboardInterrupt."""

    def __init__(self, snapshots):
        super().__init__(f"DEM run interrupted after {len(snapshots)} finished snapshot(s)")
        self.snapshots = snapshots


def ramp_load(sim, target: float, duration: float) -> int:
    """Ramp ``sim``'s piston load from its current value to ``target`` (N) over ``duration`` (s).

    Advances the simulation through the ramp and returns the number of
    steps run (0 when ``duration`` is 0 or the load does not change: the
    load is then set at once).
    """
    start = float(sim.wall[K.W_LOAD])
    if duration <= 0 or target == start:
        sim.wall[K.W_LOAD] = float(target)
        return 0
    t0 = sim.time
    t_end = t0 + duration
    piece = duration / RAMP_INCREMENTS
    done = 0
    while sim.time < t_end * (1.0 - 1e-12):
        sim.limit_timestep()  # the step advance() will take
        dt = sim.current_timestep
        n = max(1, int(math.ceil(min(piece, t_end - sim.time) / dt * (1.0 - 1e-9))))
        mid = (sim.time - t0 + 0.5 * n * dt) / duration
        sim.wall[K.W_LOAD] = start + (target - start) * min(1.0, mid)
        sim.advance(n)
        done += n
    sim.wall[K.W_LOAD] = float(target)
    return done


def relax(sim, label: str) -> dict:
    """Run ``sim`` until the step is static (:mod:`granstat_dem.balance`) or ``max_time_per_load`` has passed.

    Returns ``{"steps": steps run, "converged": bool}``; an unfinished step
    warns (:class:`granstat.errors.GranstatWarning`) with the measures it reached.
    """
    grav0 = sim.gravity_work
    piston0 = sim.wall[K.W_PWORK]
    t_end = sim.time + sim.max_time_per_load
    steps = 0
    bar = getattr(sim, "progress_bar", None)  # run_protocol's bar over the load steps
    if bar is not None:
        bar.set_description(label, refresh=False)
    converged = False
    static_checks = 0
    try:
        while sim.time < t_end:
            n = sim.check_interval
            sim.advance(n)
            steps += n
            work = (sim.gravity_work - grav0) + (sim.wall[K.W_PWORK] - piston0)
            ref = max(abs(work), sim.elastic_energy())
            rattler = balance.rattlers(sim)
            ke = balance.load_bearing_kinetic_energy(sim, rattler)
            imbalance = balance.max_force_imbalance(sim, rattler)
            if bar is not None:  # the static criterion's progress: the worst imbalance against its tolerance
                bar.set_postfix_str(f"imbalance {imbalance:.2g} (static below {sim.balance_tolerance:g}), "
                                    f"t = {sim.max_time_per_load - (t_end - sim.time):.3g} of "
                                    f"{sim.max_time_per_load:g} s")
            static = (ref > 0 and ke < sim.ke_threshold * ref
                      and imbalance < sim.balance_tolerance
                      and balance.vertical_force_residual(sim) < sim.balance_tolerance
                      and balance.piston_balanced(sim))
            static_checks = static_checks + 1 if static else 0
            if static_checks >= 2:
                converged = True
                break
    finally:
        if bar is not None:
            bar.update(1)
    if not converged:
        warnings.warn(
            f"DEM {label} not static after {sim.max_time_per_load:g} s of simulated time "
            f"(largest net force on a load-bearing particle {balance.max_force_imbalance(sim):.3g} of the "
            f"force per particle, vertical balance {balance.vertical_force_residual(sim):.3g}, "
            f"tolerance {sim.balance_tolerance:g}; kinetic energy {sim.last_ke:.3g} J); "
            f"the snapshot is taken anyway, marked converged = 0",
            GranstatWarning,
            stacklevel=4,
        )
    return {"steps": steps, "converged": converged}


def settle(sim) -> dict:
    """Let the pack fall under gravity onto the bottom wall (piston held away) until static: :func:`relax`.

    The outcome is kept on ``sim`` (scalars, so that a scene's stored state keeps them):
    ``settle_converged`` (1 static, 0 stopped at ``max_time_per_load``), ``settle_steps`` and
    ``settle_time`` (s of simulated time); the datasets of :class:`granstat_dem.source.DEMSource` record them.
    """
    t0 = sim.time
    info = relax(sim, "settle")
    sim.settle_converged = int(info["converged"])
    sim.settle_steps = int(info["steps"])
    sim.settle_time = float(sim.time - t0)
    return info


def place_piston(sim) -> None:
    """Put the piston on top of the pack, at rest, and make it force-controlled (nothing without a piston)."""
    if not sim.wall_mask & 8:
        return
    sim.wall[K.W_PISTON] = float(np.max(sim.pos[:, 1] + sim.radius))
    sim.wall[K.W_PVEL] = 0.0
    sim.wall[K.W_PFREE] = 1.0
    sim.params[K.P_WALLS] = sim.wall_mask
    sim.refresh_forces()


def static_snapshot(sim, info: dict) -> dict:
    """``sim.snapshot()`` with ``converged`` (from :func:`relax`'s ``info``) and the static criterion's measures."""
    snap = sim.snapshot()
    snap["converged"] = (np.int8(info["converged"]), {"units": "1",
                                                      "long_name": "load step reached the static criterion"})
    snap["max_force_imbalance"] = (balance.max_force_imbalance(sim), {
        "units": "1", "long_name": "largest net force on a load-bearing particle over (weight + piston force) / N"})
    snap["unbalanced_force_ratio"] = (balance.unbalanced_force_ratio(sim), {
        "units": "1", "long_name": "mean net force on the load-bearing particles over the mean contact force"})
    snap["vertical_force_residual"] = (balance.vertical_force_residual(sim), {
        "units": "1", "long_name": "|bottom + side walls - weight - piston| / (weight + piston)"})
    return snap


def settled_snapshot(sim) -> dict:
    """Settle ``sim`` (:func:`settle`) and return the snapshot of the settled pack, before any piston.

    What a LAMMPS user writes after the settling run: the grains under their
    own weight only (``applied_load`` 0, ``piston_position`` NaN).  The
    snapshot taken at 0 N of :func:`load_step` carries the piston's weight.
    """
    return static_snapshot(sim, settle(sim))


def load_step(sim, load: float) -> dict:
    """Apply ``load`` (N) on the piston (ramped over ``sim.load_ramp``), relax, and return the snapshot.

    The snapshot (``sim.snapshot()``: :func:`granstat_dem.snapshot.take_snapshot`
    in 2D) also records ``converged`` and the static criterion's measures it
    reached (:func:`static_snapshot`).
    """
    if load < 0 or not math.isfinite(load):
        raise InputError(f"loads must be finite and >= 0 N, got {load}", parameter="loads")
    if sim.wall[K.W_PFREE] < 0.5:
        sim.place_piston()
    ramp_load(sim, float(load), sim.load_ramp)
    return static_snapshot(sim, relax(sim, f"load {load:g} N"))


def run_protocol(sim, loads, *, settle=True, settled=False) -> list:
    """Settle, then one load step per entry of ``loads`` (N); returns the snapshots.

    ``settled=True`` adds the snapshot of the settled pack first (:func:`settled_snapshot`).

    Ctrl-C (KeyboardInterrupt) stops the run: :class:`SimulationInterrupted`
    is raised carrying the snapshots finished so far.
    """
    snapshots = []
    if sim.progress:  # one bar over the stages (settling, then each load), the static criterion in its text
        from tqdm.auto import tqdm

        sim.progress_bar = tqdm(total=int(bool(settle)) + len(loads), desc="DEM", unit="stage", mininterval=0.5)
    try:
        if settle:
            sim.start_budget("settle")
            if settled:
                snapshots.append(settled_snapshot(sim))
            else:
                sim.settle()
        for load in loads:
            sim.start_budget(f"load {float(load):g} N")
            snapshots.append(sim.load_step(float(load)))
    except KeyboardInterrupt:
        raise SimulationInterrupted(snapshots) from None
    finally:
        bar = sim.__dict__.pop("progress_bar", None)
        if bar is not None:
            bar.close()
    return snapshots
