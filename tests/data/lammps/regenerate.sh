#!/bin/sh
# Regenerate the LAMMPS fixtures of granstat's tests with the real engine.
# Needs `lmp` (Debian: apt-get install lammps; made with LAMMPS 29 Sep 2021 - Update 2).
# Writes contacts.<style>.dump.gz (dump local) and atoms.<style>.dump.gz (dump custom)
# for style = granular (pair_style granular) and hooke (pair_style gran/hooke/history).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
for style in granular hooke; do
    lmp -in "$here/in.pack" -var style "$style" -log none -screen none
    for kind in contacts atoms; do
        gzip -9 -n -c "$kind.$style.dump" > "$here/$kind.$style.dump.gz"
    done
done
# one fix wall/gran ... xplane 0 W contacts for both side walls (in.xplane)
lmp -in "$here/in.xplane" -log none -screen none
for kind in contacts atoms; do
    gzip -9 -n -c "$kind.xplane.dump" > "$here/$kind.xplane.dump.gz"
done
ls -l "$here"/*.gz
