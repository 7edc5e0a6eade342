"""Material presets of the paper's Table I and the effective contact moduli.

Table I of Vargas et al. (2003) gives density, Poisson ratio, friction and
particle diameter unambiguously; the Young's moduli and the damping
coefficient are garbled in the OCR.  The choices made here, all exposed as
options of the ``dem`` source:

* **steel** Young's modulus ``E = 2.0e11 Pa`` (real steel).  The OCR reads
  "103" GPa; steel is 190-210 GPa, and the LAMMPS user's reference runs
  use 2e11 Pa.  With this stiffness the mean relative overlap at 2000 N is
  ~1e-4, far below the paper's quoted 0.5-2.5 % "degree of deformation": the
  paper's figure is reproduced only with a ~100x softer steel
  (``youngs_modulus=2e9``), which the option allows.
* **elastomer** ``E = 3.15e6 Pa`` (3.15 MPa, a soft rubber).  The OCR reads
  "3.15x10^-6" GPa = 3.15 kPa, which would make a 1 cm bead collapse under
  the pack's own weight (relative overlaps > 50 %); 3.15 MPa is the physically
  sound reading.
* **damping**: the paper's "damping coefficient 1.8e-4" has no recoverable
  units.  We use the Tsuji et al. (1992) viscous law parametrised by a
  coefficient of restitution ``e`` (default 0.5 for both materials: a
  moderately dissipative value common in packing studies; measured steel
  impacts give e ~ 0.9 but the static state does not depend on it).
* **walls** are steel (``E = 2e11 Pa``, ``nu = 0.29``, ``mu = 0.29``) for both
  materials, as in the paper.

Effective moduli (Hertz-Mindlin, as in LAMMPS ``hertz/material`` +
``mindlin``)::

    1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2
    1/G* = 2 (2 - nu1)(1 + nu1)/E1 + 2 (2 - nu2)(1 + nu2)/E2
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from granstat.errors import InputError

__all__ = [
    "Material",
    "PRESETS",
    "WALL_STEEL",
    "get_material",
    "effective_youngs_modulus",
    "effective_shear_modulus",
    "tsuji_damping_factor",
    "rayleigh_timestep",
]


@dataclass(frozen=True)
class Material:
    """Elastic and frictional properties of one species of spheres.

    Attributes
    ----------
    name : str
    density : float
        kg/m^3.
    youngs_modulus : float
        Pa.
    poisson_ratio : float
        1.
    friction : float
        Coulomb friction coefficient mu (1) against other particles and walls.
    restitution : float
        Normal coefficient of restitution e (1) of the Tsuji damping law.
    diameter : float
        Particle diameter d (m).
    loads : tuple of float
        The paper's load sequence (N) for this material.
    """

    name: str
    density: float
    youngs_modulus: float
    poisson_ratio: float
    friction: float
    restitution: float
    diameter: float
    loads: tuple = field(default=(0.0,))

    def with_options(self, **changes) -> "Material":
        """Copy with some properties replaced (``None`` values are ignored)."""
        changes = {k: v for k, v in changes.items() if v is not None}
        return replace(self, **changes)

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) (Pa)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


STEEL = Material(
    name="steel",
    density=7900.0,
    youngs_modulus=2.0e11,
    poisson_ratio=0.29,
    friction=0.29,
    restitution=0.5,
    diameter=0.01,
    loads=(0.0, 490.0, 2000.0),
)

ELASTOMER = Material(
    name="elastomer",
    density=1250.0,
    youngs_modulus=3.15e6,
    poisson_ratio=0.36,
    friction=0.29,
    restitution=0.5,
    diameter=0.01,
    loads=(0.0, 0.5, 3.0),
)

#: The walls (bottom, sides, piston) are steel for every material.
WALL_STEEL = STEEL

PRESETS = {"steel": STEEL, "elastomer": ELASTOMER}


def get_material(name: str) -> Material:
    """Return the preset called ``name`` (``steel`` or ``elastomer``)."""
    try:
        return PRESETS[str(name).lower()]
    except KeyError:
        raise InputError(
            f"unknown material {name!r}; available: {', '.join(sorted(PRESETS))}",
            parameter="material",
        ) from None


def effective_youngs_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2) (Pa); ``E2 = inf`` is a rigid body."""
    return 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)


def effective_shear_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """G* = 1 / (2(2 - nu1)(1 + nu1)/E1 + 2(2 - nu2)(1 + nu2)/E2) (Pa)."""
    return 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / e1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / e2)


def tsuji_damping_factor(restitution: float) -> float:
    """alpha(e) of the Tsuji et al. (1992) damping law, eta_n = alpha sqrt(m* k_n).

    The polynomial fit used by LAMMPS ``damping tsuji``::

        alpha = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4
                - 18.022 e^5 + 4.8218 e^6

    with ``k_n = (4/3) E* sqrt(R* delta)``; alpha(1) = 0 (elastic).
    """
    e = float(restitution)
    return (
        1.2728 - 4.2783 * e + 11.087 * e**2 - 22.348 * e**3 + 27.467 * e**4
        - 18.022 * e**5 + 4.8218 * e**6
    )


def rayleigh_timestep(radius: float, density: float, youngs_modulus: float, poisson_ratio: float) -> float:
    """Rayleigh-wave time step (s): T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766).

    The time a Rayleigh wave takes to cross a particle (Li et al. 2005); DEM
    codes use a fraction (the safety factor) of it.
    """
    g = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    return math.pi * radius * math.sqrt(density / g) / (0.1631 * poisson_ratio + 0.8766)
