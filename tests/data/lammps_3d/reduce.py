#!/usr/bin/env python3
"""LAMMPS's 3D-scene dumps -> what granstat's comparison reads: lammps.npz (forces) and lammps.json (scalars).

    python3 reduce.py --dumps DIR --out DIR --seeds 1 2 --loads 0 100 400 --tag load0 load100 load400

For each seed and snapshot (``dump.seed<S>.<tag>.contacts.txt``, ``dump.seed<S>.<tag>.atom.txt`` of
``in.snapshot_3d.lmp``): the grain-grain normal forces ``F . n`` (N; ``n = del / |del|`` from the
``pair granular`` ``single`` output p10-p12, contacts of two type-1 atoms with a positive normal force)
go to ``s<S>_L<load>`` in lammps.npz; lammps.json gets, per seed and load, the number of those contacts,
their mean, the bottom wall's normal load (sum of ``f_wb[4]``), the side walls' normal load (``|f_wx[2]|``
+ ``|f_wy[3]|``) and their vertical friction (``f_wx[4] + f_wy[4]``), the grains' weight, the piston's
contacts and the number of grains.
"""
import argparse
import json
import os

import numpy as np


def read_dump(path):
    """(column names, table) of a LAMMPS dump of one frame."""
    with open(path) as f:
        lines = f.read().splitlines()
    head = next(k for k, x in enumerate(lines) if x.startswith("ITEM: ATOMS") or x.startswith("ITEM: ENTRIES"))
    names = lines[head].split()[2:]
    rows = [x.split() for x in lines[head + 1:] if x.strip()]
    return names, np.array(rows, dtype=float).reshape(len(rows), len(names))


def reduce_snapshot(dumps, seed, tag):
    names, c = read_dump(os.path.join(dumps, f"dump.seed{seed}.{tag}.contacts.txt"))
    col = {n: k for k, n in enumerate(names)}
    t1, t2 = c[:, col["c_prl[3]"]], c[:, col["c_prl[4]"]]
    force = c[:, [col["c_pl[3]"], col["c_pl[4]"], col["c_pl[5]"]]]
    delta = c[:, [col["c_pl[15]"], col["c_pl[16]"], col["c_pl[17]"]]]
    fn = np.sum(force * delta, axis=1) / np.linalg.norm(delta, axis=1)
    grains = (t1 == 1) & (t2 == 1) & (fn > 0)
    names, a = read_dump(os.path.join(dumps, f"dump.seed{seed}.{tag}.atom.txt"))
    col = {n: k for k, n in enumerate(names)}
    g = a[:, col["type"]] == 1
    scalars = {
        "grain_contacts": int(grains.sum()), "mean_force": float(fn[grains].mean()),
        "bottom_load": float(a[g, col["f_wb[4]"]].sum()),
        "side_load": float(np.abs(a[g, col["f_wx[2]"]]).sum() + np.abs(a[g, col["f_wy[3]"]]).sum()),
        "side_friction_z": float(a[g, col["f_wx[4]"]].sum() + a[g, col["f_wy[4]"]].sum()),
        "weight": float(a[g, col["mass"]].sum() * 9.81),
        "piston_contacts": int(((t1 == 2) ^ (t2 == 2)).sum()), "grains": int(g.sum()),
    }
    return fn[grains], scalars


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dumps", default=".")
    p.add_argument("--out", default=".")
    p.add_argument("--seeds", type=int, nargs="+", required=True)
    p.add_argument("--loads", type=float, nargs="+", required=True)
    p.add_argument("--tag", nargs="+", required=True)
    args = p.parse_args()
    arrays, table = {}, {}
    for seed in args.seeds:
        for load, tag in zip(args.loads, args.tag):
            fn, scalars = reduce_snapshot(args.dumps, seed, tag)
            arrays[f"s{seed}_L{load:g}"] = fn
            table[f"s{seed}_L{load:g}"] = scalars
    np.savez_compressed(os.path.join(args.out, "lammps.npz"), **arrays)
    with open(os.path.join(args.out, "lammps.json"), "w") as f:
        json.dump({"seeds": args.seeds, "loads": args.loads, "snapshots": table}, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
