"""
Photoelastic forces from PeGS2
==============================

PeGS2 (the Daniels lab's photoelastic grain solver) turns images of a 2D
pack of photoelastic discs into contact forces.  Its sample data
(``Adjacency_list.txt``, ``particle_positions.txt``, a 29-disc pack in three
frames) are CC BY-NC-SA 4.0, so granstat does not ship them: this example
reads them from ``../shared/fixtures/pegs2`` beside the repository when that
folder is there, and says so and stops otherwise.  The two fits of a contact,
one on each disc, are kept as two measurements, or averaged
(``pairs="mean"``) with their disagreement reported.
"""

import pathlib

import matplotlib.pyplot as plt
import numpy as np

import granstat as gs

try:
    here = pathlib.Path(__file__).resolve().parent
except NameError:  # run in a notebook from docs/examples
    here = pathlib.Path.cwd()
fixtures = here.parents[2] / "shared" / "fixtures" / "pegs2"
adjacency = fixtures / "Adjacency_list.txt"

if not adjacency.is_file():
    print(f"PeGS2's sample data are not here ({fixtures}): nothing to show")
else:
    #
    # Read and describe: both fits of each pair
    both = gs.load(adjacency)
    print(both.attrs["pegs2_positions"], both.attrs["pegs2_meters_per_pixel"], "m per pixel")
    print(both.contact_count.values, "rows per frame")
    #
    # One contact per pair: the mean of the two fits, and how far they disagree
    mean = gs.load(adjacency, pairs="mean")
    gap = mean.fit_disagreement.values
    fn = mean.normal_force.values
    twice = np.isfinite(gap)
    print(f"{twice.sum()} pairs fitted twice; median |Fn_ij - Fn_ji| / mean = "
          f"{np.median(gap[twice] / np.maximum(fn[twice], 1e-12)):.2f}")
    #
    # P(f) of every measurement, and the network of the averaged contacts
    report = gs.fit(both, models=["gaussian", "q"], method="mle")
    print(report.table[["snapshot", "model", "aic", "ks_stat"]].to_string(index=False))
    print(gs.network.summary(mean)[["z_mean", "rattler_fraction", "load_bottom", "load_top"]]
          .to_dataframe().round(4).T)
    fig = gs.plot.plot_fit(report, snapshot=0)
    fig.suptitle("PeGS2's sample pack, the first frame: P(f) of both fits of every pair")
    fig, ax = plt.subplots(figsize=(4.5, 4), layout="constrained")
    ax.scatter(fn[twice], gap[twice], s=12)
    ax.set(xlabel="mean of the two fits, Fn [N]", ylabel="|Fn_ij - Fn_ji| [N]", title="PeGS2: the two fits of a pair")
    plt.show()
