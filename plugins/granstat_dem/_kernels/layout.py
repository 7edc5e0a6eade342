"""Layout of the kernels' state arrays: indices into ``wall``, ``params`` and ``diag``, status codes, walls.

The kernels read and write plain float arrays; these module-level integers
name their entries (numba freezes them at compile time: they are constants,
never changed at run time).
"""

__all__ = ['W_LEFT', 'W_RIGHT', 'W_BOTTOM', 'W_PISTON', 'W_PVEL', 'W_PFORCE', 'W_PMASS', 'W_LOAD', 'W_PFREE', 'W_PWORK', 'W_PRADIUS', 'N_WALL', 'P_DT', 'P_GRAVITY', 'P_EPP', 'P_GPP', 'P_EPW', 'P_GPW', 'P_ALPHA', 'P_TDAMP', 'P_MUPP', 'P_MUPW', 'P_SKIN', 'P_LOCAL', 'P_OVERLAP', 'P_WALLS', 'N_PARAMS', 'D_STEPS', 'D_KE_MAX', 'D_KE', 'D_OVERLAP_MAX', 'D_REBUILDS', 'D_GRAV_WORK', 'N_DIAG', 'OK', 'NEED_CAPACITY', 'UNSTABLE', 'WALL_LEFT', 'WALL_RIGHT', 'WALL_BOTTOM', 'WALL_PISTON', 'N_WALL_SLOTS']

# indices into the ``wall`` state array
W_LEFT = 0
W_RIGHT = 1
W_BOTTOM = 2
W_PISTON = 3
W_PVEL = 4
W_PFORCE = 5  # upward force of the particles on the piston (N)
W_PMASS = 6
W_LOAD = 7
W_PFREE = 8
W_PWORK = 9  # work (J) done on the piston by gravity and load, accumulated
W_PRADIUS = 10  # radius (m) of the piston's spheres (with a sphere piston)
N_WALL = 11

# indices into the ``params`` array
P_DT = 0
P_GRAVITY = 1
P_EPP = 2  # E* particle-particle (Pa)
P_GPP = 3  # G* particle-particle (Pa)
P_EPW = 4  # E* particle-wall
P_GPW = 5
P_ALPHA = 6  # Tsuji damping factor alpha(e)
P_TDAMP = 7  # eta_t / eta_n
P_MUPP = 8
P_MUPW = 9
P_SKIN = 10
P_LOCAL = 11  # Cundall local damping coefficient
P_OVERLAP = 12  # bound on delta / (r_i + r_j) beyond which the run is unstable
P_WALLS = 13  # bit mask of active walls: 1 left, 2 right, 4 bottom, 8 piston
N_PARAMS = 14

# indices into the ``diag`` output array
D_STEPS = 0  # steps done in the last call
D_KE_MAX = 1  # maximum kinetic energy over the call (J)
D_KE = 2  # kinetic energy at the end (J)
D_OVERLAP_MAX = 3  # maximum relative overlap delta/(r_i + r_j) seen
D_REBUILDS = 4
D_GRAV_WORK = 5  # work done by gravity on the particles during the call (J)
N_DIAG = 6

# status codes
OK = 0
NEED_CAPACITY = 1
UNSTABLE = 2

WALL_LEFT = 0
WALL_RIGHT = 1
WALL_BOTTOM = 2
WALL_PISTON = 3
#: columns of the per-particle wall histories: the four walls and the second piston-sphere slot
N_WALL_SLOTS = 5
