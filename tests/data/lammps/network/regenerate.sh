#!/bin/sh
# Regenerate the LAMMPS fixtures of tests/network/test_network_lammps.py with the real engine.
# Needs `lmp` (Debian: apt-get install lammps; made with LAMMPS 29 Sep 2021 - Update 2).
# Writes contacts.<d>d.dump.gz, atoms.<d>d.dump.gz and pressure.<d>d.txt for d = 2, 3.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
for dim in 2 3; do
    lmp -in "$here/in.network" -var dim "$dim" -log log.$dim
    for kind in contacts atoms; do
        gzip -9 -n -c "$kind.${dim}d.dump" > "$here/$kind.${dim}d.dump.gz"
    done
    cp "pressure.${dim}d.txt" "$here/"
done
ls -l "$here"
