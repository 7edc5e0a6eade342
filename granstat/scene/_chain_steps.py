"""The force-chain and coarse-grained-field outputs of a scene's ``[network]`` step (``chains``, ``fields``).

``chains = true``: :func:`granstat.network.force_chains` -> ``network/<member>-chains.nc`` and the force
network of each snapshot with its chains -> ``figures/chains/<member>.<format>``.
``fields = {kernel = "gaussian", width = 2}``: :func:`granstat.network.fields` and
:func:`granstat.network.depth_profile` (width in mean diameters) -> ``network/<member>-fields.nc`` (the
grid fields; the depth profile in the group ``depth_profile``) and the pressure map of each snapshot with
the vertical-stress profile -> ``figures/fields/<member>.<format>``.
"""

from __future__ import annotations

import os

from granstat import network
from granstat.dataset import n_snapshots, write_netcdf
from granstat.plot import plot_chain_lengths, plot_chains, plot_depth_profile, plot_stress_field, save_figure
from granstat.plot.style import style_context


def _output(step, store, suffix):
    for path in step.outputs:
        if path.endswith(suffix):
            return store.path(path)
    raise KeyError(suffix)


def chains_and_fields(step, store, ds) -> str:
    """Write what ``step.params['chains']`` / ``['fields']`` ask for; returns a note for the run's log."""
    from matplotlib.figure import Figure  # matplotlib's drawing modules load with the first figure

    params = step.params
    label = os.path.splitext(os.path.basename(step.outputs[0]))[0]
    fmt = params["format"]
    notes = []
    n = max(n_snapshots(ds), 1)
    two_d = len(network.spatial_axes(ds)) == 2

    style = params.get("style")

    def save(figure, path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        save_figure(figure, path, fmt, dpi=params["dpi"], style=style)

    if params.get("chains"):
        chains = network.force_chains(ds)
        write_netcdf(_output(step, store, f"{label}-chains.nc"), chains, parameter=None, makedirs=True)
        with style_context(style):
            figure = Figure(figsize=(4.5 * n, 4.5), layout="constrained")
            for k in range(n_snapshots(ds)):
                ax = figure.add_subplot(1, n, k + 1)
                if two_d:
                    plot_chains(ds, k, chains=chains, ax=ax)
                else:
                    plot_chain_lengths(chains, k, ax=ax)
        save(figure, _output(step, store, f"chains/{label}.{fmt}"))
        notes.append(f"chains {'/'.join(str(int(v)) for v in chains.n_chains.values)}")
    if params.get("fields"):
        kernel, width = params["fields"]
        grid = network.fields(ds, kernel=kernel, width=width)
        profile = network.depth_profile(ds, kernel=kernel, width=width)
        write_netcdf(_output(step, store, f"{label}-fields.nc"), grid, groups={"depth_profile": profile},
                     parameter=None, makedirs=True)
        with style_context(style):
            figure = Figure(figsize=(4.5 * (n + 1), 4.5), layout="constrained")
            for k in range(n_snapshots(ds)):
                plot_stress_field(grid, k, ax=figure.add_subplot(1, n + 1, k + 1))
            plot_depth_profile(profile, ax=figure.add_subplot(1, n + 1, n + 1))
        save(figure, _output(step, store, f"fields/{label}.{fmt}"))
        notes.append(f"fields ({kernel}, w = {width:g} d)")
    return ", ".join(notes)
