"""The pool step: the members of a group that differ only in the pooled
coordinates, snapshot by snapshot, in one dataset -> ``pooled/<group>.nc``."""

from __future__ import annotations

import json
import os

import numpy as np

from granstat.dataset import CONTACT_VARIABLES, contact_slice, from_snapshots, load_dataset, normal_forces, save, wall_mask
from granstat.errors import InputError
from granstat.scene._store import Step, Store

__all__ = ["FORCE_VARIABLES", "pool"]

#: contact variables that are forces (N): rescaled together by the member normalization
FORCE_VARIABLES = ("normal_force", "tangential_force", "force_x", "force_y", "force_z")


def pool(step: Step, store: Store) -> str:
    """Snapshot k of the group = the contacts of snapshot k of every member, one after the other.

    ``normalize = "member"`` (the default, the paper's way): each member's forces of snapshot k
    are multiplied by <F>_pooled / <F>_member, so that the fit's normalization of the pooled
    snapshot by its mean gives every contact f = F / <F>_member, each member normalized by its own
    mean (the pooled mean is unchanged by that rescaling).  The means are those the fit takes
    (wall contacts left out with ``exclude_walls``).  ``"pooled"``: the raw forces, all members
    divided by the pooled mean.
    """
    datasets = [load_dataset(store.path(p)) for p in step.context["datasets"]]
    members = step.params["members"]
    counts = {int(ds.sizes.get("snapshot", 0)) for ds in datasets}
    if len(counts) != 1:
        raise InputError(
            f"cannot pool {', '.join(members)}: they have different numbers of snapshots "
            f"({', '.join(str(int(ds.sizes.get('snapshot', 0))) for ds in datasets)})",
            parameter="pool",
        )
    n_snapshots = counts.pop()
    shared = [name for name in CONTACT_VARIABLES if all(name in ds.variables for ds in datasets)]
    # particle ids made distinct per member (member m's ids + m * stride; walls keep their negative ids),
    # so the pooled contact network is the members' disjoint union (rattlers, coordination stay per pack)
    stride = 1 + max((int(max(ds[n].values.max(initial=0) for n in ("particle_i", "particle_j")))
                      for ds in datasets if "particle_i" in ds.variables), default=0)
    normalize = step.params.get("normalize", "pooled")
    exclude_walls = bool(step.params.get("exclude_walls", False))
    snapshots = []
    factors = []
    for k in range(n_snapshots):
        snapshot = {}
        if normalize == "member":
            used = [normal_forces(ds, k)[~wall_mask(ds, k)] if exclude_walls
                    else normal_forces(ds, k) for ds in datasets]
            means = np.array([u.mean() if u.size else np.nan for u in used])
            sizes = np.array([u.size for u in used])
            if np.any(~(means > 0) & (sizes > 0)):
                raise InputError(f"cannot normalize the members of group {step.params['group']!r} at snapshot {k}: "
                                 f"a member's mean normal force is not positive", parameter="pool_normalize")
            pooled_mean = float(np.sum(np.nan_to_num(means) * sizes) / max(sizes.sum(), 1))
            scale = np.where(sizes > 0, pooled_mean / np.where(means > 0, means, 1.0), 1.0)
        else:
            scale = np.ones(len(datasets))
        factors.append([float(v) for v in scale])
        for name in shared:
            parts = [ds[name].values[contact_slice(ds, k)] for ds in datasets]
            if name in ("particle_i", "particle_j"):
                parts = [np.where(part > 0, part + m * stride, part) for m, part in enumerate(parts)]
            if name in FORCE_VARIABLES and normalize == "member":
                parts = [part * factor for part, factor in zip(parts, scale)]
            snapshot[name] = np.concatenate(parts)
        if all("applied_load" in ds.variables for ds in datasets):
            loads = np.array([ds["applied_load"].values[k] for ds in datasets])
            if np.all(loads == loads[0]):
                snapshot["applied_load"] = float(loads[0])
        snapshots.append(snapshot)
    attrs = {
        "scene_group": step.params["group"],
        "pooled_members": json.dumps(members),
        "pooled_over": json.dumps(step.params["pooled_over"]),
        "pooling": ("snapshot k holds the contacts of snapshot k of every member; "
                    + ("each member's forces times <F>_pooled / <F>_member (member_scale), so that f = F/<F> "
                       "of the pooled snapshot is each member's own F/<F>_member" if normalize == "member"
                       else "raw forces (N), normalized by the pooled mean")),
        "pool_normalize": normalize,
        "member_scale": json.dumps(factors),
    }
    for key in ("material",):
        values = {ds.attrs.get(key) for ds in datasets}
        if len(values) == 1 and None not in values:
            attrs[key] = values.pop()
    options = {"members": {m: json.loads(ds.attrs.get("source_options", "{}")) for m, ds in zip(members, datasets)}}
    pooled = from_snapshots(snapshots, source=datasets[0].attrs.get("source", ""), source_options=options,
                            attrs=attrs)
    path = store.path(step.outputs[0])
    os.makedirs(os.path.dirname(path), exist_ok=True)
    save(pooled, path)
    return f"{len(members)} member(s), {n_snapshots} snapshot(s), {pooled.sizes.get('contact', 0)} contacts"
