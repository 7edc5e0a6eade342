"""Figures that show themselves in Jupyter without ``%matplotlib inline``.

granstat builds its figures outside pyplot (:func:`granstat.plot.figures.new_figure`), so that any
backend works and nothing opens a window.  IPython displays a pyplot figure through its inline
backend only; a figure outside pyplot would print as ``<Figure size 1050x346 with 3 Axes>``.
:class:`NotebookFigure` is a :class:`matplotlib.figure.Figure` that also answers IPython's rich-display
protocol: ``_repr_png_`` (the PNG at the figure's dpi, as ``savefig`` writes it) and
``_repr_html_`` (the same PNG inline, so HTML front ends and nbconvert's HTML show it too).
"""

from __future__ import annotations

import base64
import io

from matplotlib.figure import Figure

__all__ = ["NotebookFigure"]


class NotebookFigure(Figure):
    """A matplotlib Figure with a PNG and an HTML representation for Jupyter (no magic needed)."""

    def _png_bytes(self) -> bytes | None:
        if self.canvas.manager is not None:  # a pyplot figure: the inline backend shows it already
            return None
        buffer = io.BytesIO()
        self.savefig(buffer, format="png", bbox_inches="tight")
        return buffer.getvalue()

    def _repr_png_(self) -> bytes | None:
        """The figure as PNG bytes (IPython's ``image/png``); None for a figure pyplot manages."""
        return self._png_bytes()

    def _repr_html_(self) -> str | None:
        """The figure as an ``<img>`` with the PNG inline (IPython's ``text/html``)."""
        data = self._png_bytes()
        if data is None:
            return None
        width = int(round(self.get_figwidth() * self.dpi))
        return (f"<img src='data:image/png;base64,{base64.b64encode(data).decode('ascii')}' "
                f"style='max-width: 100%; width: {width}px' alt='granstat figure'/>")
