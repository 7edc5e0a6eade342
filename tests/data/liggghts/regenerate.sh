#!/bin/sh
# Regenerate the LIGGGHTS fixtures of granstat's tests with the real engine.
# Needs `liggghts` (Debian: apt-get install liggghts; made with LIGGGHTS-PUBLIC 3.8.0,
# Debian 12 package, about 10 s on one core).
# Writes contacts.dump.gz (dump local of compute pair/gran/local pos id force delta)
# and atoms.dump.gz (dump custom with the stored wall forces) of the true 2D pack of in.pack.
# stdbuf keeps LIGGGHTS' messages when it aborts (Open MPI drops them otherwise).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
cp "$here/piston.stl" .
# (not -screen none: the STL reader of this version writes to the screen and crashes without one)
stdbuf -o0 -e0 liggghts -in "$here/in.pack" -log none > liggghts.out 2>&1 || { tail -20 liggghts.out; exit 1; }
for kind in contacts atoms; do
    gzip -9 -n -c "$kind.dump" > "$here/.$kind.dump.gz.tmp"
    mv "$here/.$kind.dump.gz.tmp" "$here/$kind.dump.gz"   # atomic: tests never see half a file
done
ls -l "$here"/*.gz
