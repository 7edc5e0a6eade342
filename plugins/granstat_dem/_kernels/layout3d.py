"""Layout of the 3D kernels' state arrays: the 2D indices plus the front and back walls, periodicity, rolling.

The 3D kernels (:mod:`granstat_dem._kernels.contact_law3d`,
:mod:`granstat_dem._kernels.neighbours3d`,
:mod:`granstat_dem._kernels.integrator3d`) read the same ``wall``,
``params`` and ``diag`` entries as the 2D ones (:mod:`granstat_dem._kernels.layout`:
``W_LOAD``, ``P_DT``, ``D_KE``, ...), so that the load protocol and the static
criterion drive both, and these more:

- ``wall[W_FRONT]``, ``wall[W_BACK]``: the walls ``y = 0`` and ``y = L_y``;
- ``params[P_PERIODIC]``: bit 1 periodic in x, bit 2 in y (those side walls
  are then absent); ``params[P_BOX_X]``, ``params[P_BOX_Y]``: the box's
  lengths L_x, L_y (m);
- ``params[P_ROLLING]``: the rolling-friction coefficient mu_r (0: none);
- ``params[P_GRAVITY_X]``: gravity's component along +x (m/s^2, 0 by default;
  with it the bottom wall is an incline of ``tan(theta) = g_x / g``);
- ``params[P_EPS]``, ``params[P_GPS]``: E* and G* (Pa) of a grain against a
  piston sphere (the grains' and the walls' materials mixed, as a pair);
  ``params[P_EPW]``, ``params[P_GPW]`` are then the flat walls' (the plate's
  too), which ``wall_law = "lammps"`` sets to LAMMPS's ``fix wall/gran`` values;
- ``params[P_WALL_LEVER]``: a flat wall's torque lever is ``r - P_WALL_LEVER delta``
  (0.5: to the middle of the overlap, as a pair; 0: the radius, as LAMMPS's wall);
- wall mask bits 16 (front) and 32 (back) beside 1 left, 2 right, 4 bottom, 8 piston.

The per-particle wall histories have :data:`N_WALL_SLOTS3` columns: left,
right, bottom, four piston slots (the plate uses the first; a grain under the
square grid of a sphere piston touches at most a 2 x 2 block of it, one
sphere of each parity ``(a % 2, b % 2)``), front, back.
"""

from granstat_dem._kernels.layout import (  # noqa: F401  the shared indices, re-exported
    D_GRAV_WORK, D_KE, D_KE_MAX, D_OVERLAP_MAX, D_REBUILDS, D_STEPS, N_DIAG, NEED_CAPACITY, OK, P_ALPHA, P_DT,
    P_EPP, P_EPW, P_GPP, P_GPW, P_GRAVITY, P_LOCAL, P_MUPP, P_MUPW, P_OVERLAP, P_SKIN, P_TDAMP, P_WALLS,
    UNSTABLE, W_BOTTOM, W_LEFT, W_LOAD, W_PFORCE, W_PFREE, W_PISTON, W_PMASS, W_PRADIUS, W_PVEL, W_PWORK,
    W_RIGHT, WALL_BOTTOM, WALL_LEFT, WALL_PISTON, WALL_RIGHT,
)
from granstat_dem._kernels.layout import N_PARAMS as _N_PARAMS_2D
from granstat_dem._kernels.layout import N_WALL as _N_WALL_2D

__all__ = ["W_FRONT", "W_BACK", "N_WALL3", "P_PERIODIC", "P_BOX_X", "P_BOX_Y", "P_ROLLING", "P_GRAVITY_X", "N_PARAMS3",
           "P_EPS", "P_GPS", "P_WALL_LEVER",
           "WALL_FRONT", "WALL_BACK", "N_PISTON_SLOTS", "N_WALL_SLOTS3", "WALL_BITS3",
           "D_GRAV_WORK", "D_KE", "D_KE_MAX", "D_OVERLAP_MAX", "D_REBUILDS", "D_STEPS", "N_DIAG", "NEED_CAPACITY",
           "OK", "P_ALPHA", "P_DT", "P_EPP", "P_EPW", "P_GPP", "P_GPW", "P_GRAVITY", "P_LOCAL", "P_MUPP",
           "P_MUPW", "P_OVERLAP", "P_SKIN", "P_TDAMP", "P_WALLS", "UNSTABLE", "W_BOTTOM", "W_LEFT", "W_LOAD",
           "W_PFORCE", "W_PFREE", "W_PISTON", "W_PMASS", "W_PRADIUS", "W_PVEL", "W_PWORK", "W_RIGHT",
           "WALL_BOTTOM", "WALL_LEFT", "WALL_PISTON", "WALL_RIGHT"]

# indices into the 3D ``wall`` array, after the 2D ones
W_FRONT = _N_WALL_2D  # y of the front wall (m)
W_BACK = _N_WALL_2D + 1  # y of the back wall (m)
N_WALL3 = _N_WALL_2D + 2

# indices into the 3D ``params`` array, after the 2D ones
P_PERIODIC = _N_PARAMS_2D  # bit 1: periodic in x, bit 2: periodic in y
P_BOX_X = _N_PARAMS_2D + 1  # L_x (m)
P_BOX_Y = _N_PARAMS_2D + 2  # L_y (m)
P_ROLLING = _N_PARAMS_2D + 3  # rolling friction coefficient mu_r (1); 0: no rolling resistance
P_GRAVITY_X = _N_PARAMS_2D + 4  # gravity's x component (m/s^2; 0 but for a tilted column, e.g. an incline)
P_EPS = _N_PARAMS_2D + 5  # E* of a grain and a piston sphere (Pa)
P_GPS = _N_PARAMS_2D + 6  # G* of a grain and a piston sphere (Pa)
P_WALL_LEVER = _N_PARAMS_2D + 7  # a flat wall's torque lever r - P_WALL_LEVER delta (0.5 or 0)
N_PARAMS3 = _N_PARAMS_2D + 8

#: columns of the 3D wall histories: left 0, right 1, bottom 2, piston 3..6, front 7, back 8
N_PISTON_SLOTS = 4
WALL_FRONT = WALL_PISTON + N_PISTON_SLOTS
WALL_BACK = WALL_FRONT + 1
N_WALL_SLOTS3 = WALL_BACK + 1

#: bit of each wall in ``params[P_WALLS]``
WALL_BITS3 = {"left": 1, "right": 2, "bottom": 4, "piston": 8, "front": 16, "back": 32}
