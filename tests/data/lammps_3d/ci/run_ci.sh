#!/bin/bash
# usage: ./run_ci.sh 1 2 3 4 (from this folder): one serial LAMMPS run per seed (Debian's lammps, 29 Sep 2021),
# then reduce.py keeps what the test compares (lammps.npz, lammps.json) and the dumps are deleted
cd "$(dirname "$0")"
export OMP_NUM_THREADS=1
for s in "$@"; do
  python3 gen_column.py $s
  nice -n 10 lmp -log none -in in.column_3d.lmp -var SEED $s > screen.seed$s.txt 2>&1 || exit 1
done
python3 ../reduce.py --out . --seeds "$@" --loads 0 25 100 --tag load0 load25 load100
rm -f dump.seed*.txt log.seed*.lammps screen.seed*.txt
