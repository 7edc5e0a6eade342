# -*- coding: utf-8 -*-
# yade_live_check.py -- a small YADE scene, seen through granstat_yade.live.collect and through
# the interactions/bodies text files, with YADE's own numbers on the same state.
#
# Run inside YADE (Debian yade 2023.02a), from any folder:
#   OUT=/tmp/check PLUGINS=/path/to/granstat/plugins yade -j1 -n -x tools/yade_live_check.py
# It writes OUT-walls.json (a box with walls, 60 spheres, a top wall pressing on them) and
# OUT-periodic.json (a periodic cell, 60 spheres squeezed together), each holding what
# collect(O) returns and YADE's getStress, fabricTensor, avgNumInteractions and wall forces, and
# OUT-walls-interactions.txt / OUT-walls-bodies.txt in the layout of make_yade_pack.py.
# It needs nothing beyond YADE itself: collect() uses only YADE's API and plain lists.
# Fifty steps after swelling the spheres into each other, about a second: the states are not settled, and need not be (YADE's
# numbers are taken on the very state that is exported).
import json, os, sys
from yade import pack, utils

sys.path.insert(0, os.environ['PLUGINS'])
from granstat_yade.live import collect

OUT = os.environ['OUT']
L = 0.02


def reference():
    h = max(b.state.pos[2] + b.shape.radius for b in O.bodies if isinstance(b.shape, Sphere))
    V = O.cell.volume if O.periodic else L * L * h
    stress = utils.getStress(V)
    fabric = utils.fabricTensor()[0]
    return {
        'volume': V,
        'getStress': [[stress[r, c] for c in range(3)] for r in range(3)],
        'fabricTensor': [[fabric[r, c] for c in range(3)] for r in range(3)],
        'avgNumInteractions': utils.avgNumInteractions(),
        'nBodies': len(O.bodies),
        'wallForces': {str(b.id): list(O.forces.f(b.id)) for b in O.bodies if isinstance(b.shape, Wall)},
        'wallPositions': {str(b.id): list(b.state.pos) for b in O.bodies if isinstance(b.shape, Wall)},
    }


def grow(factor=1.3):
    """Swell the spheres of the cloud so that they overlap at once: contacts from the first step."""
    for b in O.bodies:
        if isinstance(b.shape, Sphere):
            b.shape.radius *= factor


def still():
    """One more step with the integrator off: forces on the positions exported (normals along the branches)."""
    O.engines[-1].dead = True
    O.run(1, True)


def engines():
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.4),
    ]


# 1. a box: bottom, four sides and a top wall placed into the cloud's top layer
mat = O.materials.append(FrictMat(young=5e6, poisson=0.3, frictionAngle=0.5, density=2600))
for position, axis in ((0, 2), (0, 0), (L, 0), (0, 1), (L, 1)):
    O.bodies.append(utils.wall(position, axis=axis, material=mat))
sp = pack.SpherePack()
sp.makeCloud((0, 0, 0), (L, L, 0.02), rMean=0.0015, rRelFuzz=0.3, num=60, seed=3)
ids = sp.toSimulation(material=mat)
grow()
ztop = max(O.bodies[i].state.pos[2] + O.bodies[i].shape.radius for i in ids)
O.bodies.append(utils.wall(ztop - 0.0008, axis=2, sense=-1, material=mat))  # the top wall, pressing down
engines()
O.dt = 0.3 * utils.PWaveTimeStep()
O.run(50, True)
still()
state = collect(O)
state['reference'] = reference()
json.dump(state, open(OUT + '-walls.json', 'w'))
with open(OUT + '-walls-interactions.txt', 'w') as f:
    f.write('# yade_live_check walls; iter %d time %r\n' % (O.iter, O.time))
    f.write('# id1 id2 fn_x fn_y fn_z fs_x fs_y fs_z cp_x cp_y cp_z n_x n_y n_z penetrationDepth\n')
    for i in O.interactions:
        if not i.isReal:
            continue
        values = [i.id1, i.id2] + list(i.phys.normalForce) + list(i.phys.shearForce) + \
            list(i.geom.contactPoint) + list(i.geom.normal) + [i.geom.penetrationDepth]
        f.write(' '.join(repr(v) for v in values) + '\n')
with open(OUT + '-walls-bodies.txt', 'w') as f:
    f.write('# yade_live_check walls; iter %d\n# id shape x y z radius mass\n' % O.iter)
    for b in O.bodies:
        r = b.shape.radius if isinstance(b.shape, Sphere) else 0.0
        f.write(' '.join([str(b.id), type(b.shape).__name__] + [repr(v) for v in b.state.pos] +
                         [repr(r), repr(b.state.mass)]) + '\n')

# 2. a periodic cell squeezed a little, so that pairs cross its boundaries
O.reset()
O.periodic = True
O.cell.hSize = Matrix3(L, 0, 0, 0, L, 0, 0, 0, L)
mat = O.materials.append(FrictMat(young=5e6, poisson=0.3, frictionAngle=0.5, density=2600))
sp = pack.SpherePack()
sp.makeCloud((0, 0, 0), (L, L, L), rMean=0.002, rRelFuzz=0.2, num=60, periodic=True, seed=5)
sp.toSimulation(material=mat)
grow()
engines()
O.engines[-1].gravity = (0, 0, 0)
O.cell.velGrad = Matrix3(-0.5, 0, 0, 0, -0.5, 0, 0, 0, -0.5)
O.dt = 0.3 * utils.PWaveTimeStep()
O.run(50, True)
still()
state = collect(O)
state['reference'] = reference()
json.dump(state, open(OUT + '-periodic.json', 'w'))
print('yade_live_check: done', OUT)
