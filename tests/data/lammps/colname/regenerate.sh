#!/bin/sh
# Regenerate the `dump_modify colname` fixture of granstat's tests with a real LAMMPS that
# has the colname keyword and the GRANULAR package (the Debian 12 package, 29 Sep 2021,
# lacks colname).  Made with LAMMPS 22 Jul 2025 - Update 4 from PyPI, in a throwaway venv:
#     python3 -m venv /tmp/lmpvenv
#     /tmp/lmpvenv/bin/pip install lammps==2025.7.22.4.0 mpich      # mpich 5.0.2 gives libmpi.so.12
#     LD_LIBRARY_PATH=/tmp/lmpvenv/lib \
#         LMP=/tmp/lmpvenv/lib/python3.11/site-packages/lammps/lmp ./regenerate.sh
# (about 7 s on one core).  Writes contacts.dump.gz, atoms.dump.gz and lammps-version.txt.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
LMP=${LMP:-lmp}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$LMP" -in "$here/in.colname" -var style granular -log log.lammps -screen none
grep -q "^snapshot 1: piston load" log.lammps
head -1 log.lammps > "$here/lammps-version.txt"
"$LMP" -h | grep "^Git info" >> "$here/lammps-version.txt" || true
grep "^snapshot 1: piston load" log.lammps >> "$here/lammps-version.txt"
for kind in contacts atoms; do
    gzip -9 -n -c "$kind.granular.dump" > "$here/.$kind.dump.gz.tmp"
    mv "$here/.$kind.dump.gz.tmp" "$here/$kind.dump.gz"
done
ls -l "$here"/*.gz
