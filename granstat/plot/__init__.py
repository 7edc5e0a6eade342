"""Figures of P(f), fitted models and force networks, in the layout of the paper's Figs. 1-4.

Each snapshot of a fit is a row of three panels:

* **log-log** P(f) on the fit's bins, with 68 % Poisson (Garwood) intervals,
  which never reach zero, so no error bar falls off a log axis; bins holding
  a single contact are drawn hollow and empty bins as grey marks on the
  bottom edge (they cannot sit on a log axis, and are not hidden); zero
  forces, which no log axis shows, are counted in the legend;
* **semilog** P(f) (log P, linear f) on linear bins of its own, so weak
  contacts are not a stack of log bins at f = 0; the panel starts where the
  data have mass (leading bins that together hold less than
  ``semilog_min_share`` of the contacts are left out) and the legend says
  which share of the contacts lies below its left edge;
* **residuals** (n - mu) / sqrt(mu) of every model on the log bins, as points
  (no lines across gaps; each model its own marker), with the +-2 band; the
  symmetric range is set by a robust quantile of each model's residuals (the
  median over the models), so neither one bin nor one model far off can set
  it, and points beyond it are drawn at the edge as hollow triangles.

The legend of each row stands outside the data, to the right of the row, and
nothing is written over the data: what a panel leaves out is said in the legend.
Colours, line styles and markers come from :mod:`granstat.plot.style`, so a
model looks the same in every figure; ``style=`` applies ``"paper"``,
``"talk"`` or any matplotlib style while drawing and saving.

Every function returns the :class:`matplotlib.figure.Figure` (built without
pyplot state: any backend works and nothing opens a window), takes ``ax=`` or
``axes=`` to draw into a figure of the user's own, and writes PNG, PDF or SVG
through :func:`save_figure` (atomic; the format from the suffix or
``format=``).  Axis labels come from the variables' ``long_name``/``units``.

The package, one job per module:

* :mod:`granstat.plot.figures` -- figure files (formats, resolution, atomic
  :func:`save_figure`) and new figures;
* :mod:`granstat.plot.axes` -- what every panel shares (labels from
  attributes, log ticks, legend notes);
* :mod:`granstat.plot.distribution` -- P(f) as points with Poisson intervals,
  :func:`plot_distribution`;
* :mod:`granstat.plot.fit_report` -- :func:`plot_fit`, the rows of a fit report;
* :mod:`granstat.plot.networks` -- :func:`force_network` and :func:`rose`;
* :mod:`granstat.plot.network_statistics` -- the figures of :mod:`granstat.network`'s statistics:
  :func:`plot_chains`, :func:`plot_chain_lengths`, :func:`plot_stress_field`,
  :func:`plot_depth_profile`, :func:`plot_janssen`;
* :mod:`granstat.plot.style` -- the visual language: model colours, the
  ``"paper"`` and ``"talk"`` styles.
"""

from granstat.plot.axes import label_from_attrs
from granstat.plot.distribution import plot_distribution
from granstat.plot.figures import FIGURE_FORMATS, MAX_DPI, MIN_DPI, check_dpi, figure_format, save_figure
from granstat.plot.fit_report import plot_fit
from granstat.plot.network_statistics import (
    plot_chain_lengths,
    plot_chains,
    plot_depth_profile,
    plot_janssen,
    plot_stress_field,
)
from granstat.plot.networks import force_network, rose

__all__ = ["plot_fit", "plot_distribution", "force_network", "rose", "plot_chains", "plot_chain_lengths",
           "plot_stress_field", "plot_depth_profile", "plot_janssen", "label_from_attrs", "save_figure",
           "figure_format", "check_dpi", "FIGURE_FORMATS", "MIN_DPI", "MAX_DPI"]
