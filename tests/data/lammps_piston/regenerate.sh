#!/bin/sh
# Regenerate the LAMMPS pack with a piston of particles (tests/plugins/lammps/test_piston.py) with the real engine.
# Needs `lmp` (Debian: apt-get install lammps; made with LAMMPS 29 Sep 2021 - Update 2) and granstat
# installed (the lattice comes from benchmarks/dem_lammps_scene.py: 300 spheres, 15.5 d wide, 21 rows,
# seed 1; its piston: a rigid row of 15 spheres, atom type 2).
# Writes data.lattice.1, piston.in, contacts.<load>.dump.gz, atoms.<load>.dump.gz, log.lammps.gz.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python - "$work" <<PY
import sys, types
sys.path.insert(0, "$root/benchmarks")
import dem_lammps_scene as scene
args = types.SimpleNamespace(particles=300, width=15.5, rows=21)
data, piston, width, npist = scene.write_inputs(sys.argv[1], 1, args)
open(sys.argv[1] + "/vars", "w").write(f"{width!r} {npist}\n")
PY
read width npist < "$work/vars"
cd "$work"
OMP_NUM_THREADS=1 lmp -in "$here/in.piston" -log log.lammps -echo none -nocite \
    -var data data.lattice.1 -var piston piston.in -var E 1e9 -var nu 0.29 -var e 0.5 -var mu 0.29 \
    -var Ew 1e9 -var nuw 0.29 -var muw 0.29 -var width "$width" -var dt 2e-5 -var ramp 0.05 \
    -var settle 0.05 -var kestop 1e-9 -var npist "$npist" -var maxsteps 500000 -var diam 0.01 -var rho 7900.0
cp data.lattice.1 piston.in "$here/"
for load in 0 490; do
    for kind in contacts atoms; do
        gzip -9 -n -c "$kind.$load.dump" > "$here/$kind.$load.dump.gz"
    done
done
gzip -9 -n -c log.lammps > "$here/log.lammps.gz"
grep STAGE log.lammps
ls -l "$here"
