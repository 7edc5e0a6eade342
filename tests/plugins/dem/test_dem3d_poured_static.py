"""A poured column of glass-like spheres reaches granstat's static criterion in every stage (the 10k benchmark's grains).

``benchmarks/dem3d_column10k.py`` builds its 10,000-sphere column of these grains
(9-11 mm, E = 1e9 Pa, friction 0.3, no rolling resistance) and needs each stage
static.  With ``rolling_friction = 0.1`` (the Mueth scene's) the same
300-sphere column's settle is not static after 2 s in any of seeds 1-3 (the
constant-torque rolling resistance vanishes at rest, and the spheres keep
turning: docs/benchmarks/dem3d.md), so the benchmark runs without it.
"""

import pytest

import granstat as gs

from helpers import needs_jit

GLASS = dict(dimension=3, piston="plate", relaxation="quasistatic", material="steel", density=2500.0,
             poisson_ratio=0.22, youngs_modulus=1e9, friction=0.3, restitution=0.5, rolling_friction=0.0,
             wall_youngs_modulus=1e9, wall_poisson_ratio=0.22, wall_friction=0.3, size_spread=0.1)


@needs_jit
def test_a_poured_glass_column_is_static_after_the_settle_and_each_load():
    # 300 spheres, 6 diameters wide (about 8 layers), 10 and 40 kPa on the piston; each stage needs well under
    # 1 s of its 2 s (85,500 steps of 1.9e-5 s for all three with seed 2, 94,000 and 120,500 with seeds 1 and 3)
    source = gs.open_source("dem", particles=300, width_diameters=6, initial="poured", seed=2,
                            max_time_per_load=2.0, loads=[36.0, 144.0], **GLASS)
    sim = source.simulation()
    assert sim.settle()["converged"]
    for load in (36.0, 144.0):
        snap = sim.load_step(load)
        assert snap["converged"][0] == 1
        assert snap["max_force_imbalance"][0] < sim.balance_tolerance
        assert snap["vertical_force_residual"][0] < sim.balance_tolerance
    assert sim.step_count * sim.timestep < 4.0  # of the 6 s the three stages may take
