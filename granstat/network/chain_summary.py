"""The force-chain, Janssen and correlation scalars that :func:`granstat.network.summary` adds.

Kept apart from ``summary.py`` so that each statistic's rules live with it:
what cannot be computed (no radii for the chains, no side-wall contacts or no
masses for Janssen, no positions for the correlations) is left out, and the
summary's ``skipped`` attribute says what and why.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat.network.chains import force_chains
from granstat.network.correlations import force_correlation
from granstat.network.janssen import janssen

__all__ = ["CHAIN_SUMMARY_VARIABLES", "add_chain_statistics"]

#: name -> (units, long_name)
CHAIN_SUMMARY_VARIABLES = {
    "n_chains": ("1", "number of force chains (Peters et al. 2005)"),
    "mean_chain_length": ("1", "mean force-chain length (particles)"),
    "chain_force_fraction": ("1", "share of sum F_n carried by the force chains"),
    "janssen_K": ("1", "Janssen ratio K of the side walls"),
    "janssen_K_stderr": ("1", "standard error of the Janssen ratio K"),
    "janssen_wall_coupling": ("1", "Janssen wall coupling R_h / lambda (NaN: not determined)"),
    "janssen_wall_coupling_stderr": ("1", "standard error of the Janssen wall coupling"),
    "saturation_length": ("m", "Janssen saturation length (NaN: not determined)"),
    "side_wall_share": ("1", "side walls' share of weight + piston"),
    "correlation_length": ("m", "correlation length of the normal forces"),
}


class _Skip(Exception):
    pass


def add_chain_statistics(ds: xr.Dataset, out: xr.Dataset) -> xr.Dataset:
    """``out`` (a summary) with the variables of :data:`CHAIN_SUMMARY_VARIABLES` that ``ds`` allows."""
    skipped = [] if out.attrs.get("skipped", "nothing") == "nothing" else [out.attrs["skipped"]]
    values = {}
    try:
        ch = force_chains(ds)
        values["n_chains"] = ch.n_chains.values
        values["mean_chain_length"] = ch.mean_chain_length.values
        values["chain_force_fraction"] = ch.chain_force_fraction.values
    except InputError as error:
        skipped.append(f"force chains: {error.message}")
    ends = np.concatenate([np.asarray(ds["particle_i"].values), np.asarray(ds["particle_j"].values)]) \
        if "particle_i" in ds.variables else np.zeros(0, dtype=np.int64)
    try:
        if not np.isin(ends, (-3, -4)).any():  # nothing to fit: say so without the work
            skipped.append("Janssen fit: no side-wall contacts")
            raise _Skip
        j = janssen(ds)
        if int(j.side_wall_contacts.sum()) == 0:
            skipped.append("Janssen fit: no side-wall contacts")
        elif np.isnan(j.weight.values).all():
            skipped.append("Janssen fit: no particle masses (mass), so no bulk unit weight")
        else:
            values["janssen_K"] = j.janssen_K.values
            values["janssen_K_stderr"] = j.janssen_K_stderr.values
            values["janssen_wall_coupling"] = j.wall_coupling.values
            values["janssen_wall_coupling_stderr"] = j.wall_coupling_stderr.values
            values["saturation_length"] = j.saturation_length.values
            undetermined = [str(k) for k, text in enumerate(j.janssen_not_determined.values) if text]
            if undetermined:
                skipped.append(f"Janssen fit: the saturation length and the wall coupling are not determined in "
                               f"snapshot(s) {', '.join(undetermined)}: the side walls' stress profile does not "
                               "bound lambda (gs.network.janssen(ds).janssen_not_determined says why per snapshot)")
        values["side_wall_share"] = j.side_wall_share.values
    except _Skip:
        pass
    except InputError as error:
        skipped.append(f"Janssen fit: {error.message}")
    try:
        values["correlation_length"] = force_correlation(ds).correlation_length.values
    except InputError as error:
        skipped.append(f"correlation length: {error.message}")
    for name, array in values.items():
        units, long_name = CHAIN_SUMMARY_VARIABLES[name]
        out[name] = ("snapshot", np.asarray(array), {"units": units, "long_name": long_name})
    out.attrs["skipped"] = "; ".join(skipped) if skipped else "nothing"
    return out
