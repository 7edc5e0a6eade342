"""granstat's visual language: one colour and line style per model, the data's marks, named styles.

Every figure granstat draws takes its colours from here, so a model keeps its
colour from one figure to the next (the P(f) fits, the paper's page figures,
the networks and whatever later figures add), and a reader can tell the
models apart without colour vision and in grey print:

* colours are the Okabe-Ito palette (Okabe & Ito 2008, "Color Universal
  Design"), built to stay distinct for the common colour-vision deficiencies;
* every model also has its own line style and marker (the second channel, for
  grey print and for the residual points);
* models of one family share a hue (the fractional models warm, q green,
  Mueth sky blue) and differ by line style.

:func:`model_style` gives the style of any name (a model that is not listed
gets a fixed style derived from its name, the same in every run and every
figure); :func:`register_model_style` lets a plugin give its models their own.

Named styles (:data:`STYLES`) are plain rcParams dicts: ``"paper"`` (a journal
page: 7 in wide, 8 pt text, TrueType fonts in PDF, text kept as text in SVG,
300 dpi PNG) and ``"talk"`` (slides: large text, thick lines).
:func:`style_context` applies granstat's base settings and then a style (one
of these names, any matplotlib style name, a ``.mplstyle`` path, a dict of
rcParams, or a list of them); an unknown style is an
:class:`~granstat.InputError` naming the parameter ``style``.
"""

from __future__ import annotations

import contextlib
import os
import zlib
from collections.abc import Mapping

from granstat.errors import InputError

__all__ = [
    "OKABE_ITO", "DATA", "RATTLER_COLOR", "ROSE_COLOR", "PAPER_CURVE", "MODEL_STYLES", "STYLES", "BASE",
    "SERIES", "series_style", "model_style", "paper_curve_style", "register_model_style", "style_context", "check_style",
]

#: The Okabe-Ito palette (name -> hex), black first.
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky blue": "#56B4E9",
    "bluish green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish purple": "#CC79A7",
}

_C = OKABE_ITO
#: How the data are drawn: black filled markers; single-count bins hollow;
#: empty bins as grey marks on the bottom edge.
DATA = {
    "color": "#000000",
    "ecolor": "#555555",
    "marker": "o",
    "empty_color": "#777777",
    "empty_marker": "v",
}

#: Several samples on one panel (the load steps of a pack, the runs of an experiment): sample i gets
#: ``series_style(i)``, an Okabe-Ito colour and a marker of its own (grey print keeps them apart).
SERIES = (
    {"color": "#000000", "marker": "o"},
    {"color": "#0072B2", "marker": "s"},
    {"color": "#D55E00", "marker": "^"},
    {"color": "#009E73", "marker": "D"},
    {"color": "#E69F00", "marker": "v"},
    {"color": "#CC79A7", "marker": "P"},
    {"color": "#56B4E9", "marker": "X"},
)


def series_style(index: int) -> dict:
    """``{"color", "marker"}`` of the ``index``-th sample on a panel (cycling after seven).

    Parameters
    ----------
    index : int
        The sample's position on the panel (0-based).

    Returns
    -------
    dict
    """
    return dict(SERIES[int(index) % len(SERIES)])


#: Rattlers in a force network (filled discs) and the bars of a rose diagram.
RATTLER_COLOR = _C["vermillion"]
ROSE_COLOR = _C["blue"]

#: model name -> {"color", "linestyle", "marker"}: the same in every figure.
MODEL_STYLES: dict[str, dict] = {
    "gaussian": {"color": _C["blue"], "linestyle": "-", "marker": "o"},
    "time-fractional": {"color": _C["orange"], "linestyle": "--", "marker": "s"},
    "neutral-fractional": {"color": _C["vermillion"], "linestyle": "-.", "marker": "^"},
    "space-time-fractional": {"color": _C["reddish purple"], "linestyle": (0, (3, 1, 1, 1, 1, 1)), "marker": "D"},
    "q": {"color": _C["bluish green"], "linestyle": (0, (6, 1.5)), "marker": "P"},
    "q-k3": {"color": _C["bluish green"], "linestyle": ":", "marker": "p"},
    "mueth": {"color": _C["sky blue"], "linestyle": (0, (1, 1.2)), "marker": "v"},
    "mueth-generalized": {"color": _C["sky blue"], "linestyle": "-", "marker": "X"},
    "exponential": {"color": "#555555", "linestyle": (0, (4, 1, 1, 1)), "marker": "<"},
    "stretched-exponential": {"color": "#555555", "linestyle": (0, (8, 2)), "marker": ">"},
}

#: Styles given to names not in :data:`MODEL_STYLES`, chosen by a hash of the name.
_FALLBACK_COLORS = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#8C6D00", "#555555")
_FALLBACK_LINESTYLES = ("-", "--", "-.", ":", (0, (6, 1.5)), (0, (3, 1, 1, 1, 1, 1)))
_FALLBACK_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p")

#: A curve in the paper's own convention: the model's colour as a broad, pale
#: band behind the fits (distinct from every fitted line, in colour and in grey).
PAPER_CURVE = {"linestyle": "-", "linewidth_scale": 3.0, "alpha": 0.38}


def model_style(name: str) -> dict:
    """``{"color", "linestyle", "marker"}`` of a model name (a copy; fixed for unlisted names too).

    Parameters
    ----------
    name : str
        The model's name (non-empty); an unlisted name gets a style derived from it,
        the same in every run.

    Returns
    -------
    dict
    """
    if not isinstance(name, str) or not name:
        raise InputError(f"a model name must be a non-empty string, got {name!r}", parameter="name")
    if name in MODEL_STYLES:
        return dict(MODEL_STYLES[name])
    h = zlib.crc32(name.encode("utf-8"))
    return {
        "color": _FALLBACK_COLORS[h % len(_FALLBACK_COLORS)],
        "linestyle": _FALLBACK_LINESTYLES[(h // len(_FALLBACK_COLORS)) % len(_FALLBACK_LINESTYLES)],
        "marker": _FALLBACK_MARKERS[(h // 97) % len(_FALLBACK_MARKERS)],
    }


def paper_curve_style(name: str, linewidth: float | None = None) -> dict:
    """Line keywords of a model's curve drawn in the paper's convention (a pale band of its colour).

    Parameters
    ----------
    name : str
        The model's name (:func:`model_style` gives the colour).
    linewidth : float, optional
        The base line width (points; default ``lines.linewidth``), scaled by
        ``PAPER_CURVE["linewidth_scale"]``.

    Returns
    -------
    dict
        ``color``, ``linestyle``, ``linewidth``, ``alpha``, ``solid_capstyle``.
    """
    import matplotlib as mpl

    width = float(mpl.rcParams["lines.linewidth"] if linewidth is None else linewidth)
    return {"color": model_style(name)["color"], "linestyle": PAPER_CURVE["linestyle"],
            "linewidth": width * PAPER_CURVE["linewidth_scale"], "alpha": PAPER_CURVE["alpha"],
            "solid_capstyle": "butt"}


def register_model_style(name: str, *, color, linestyle="-", marker="o") -> None:
    """Give the model ``name`` its colour, line style and marker in every granstat figure.

    Parameters
    ----------
    name : str
        The model's name (non-empty).
    color
        Any matplotlib colour.
    linestyle : str
        A matplotlib line style (default ``"-"``).
    marker : str
        A matplotlib marker (default ``"o"``).
    """
    import matplotlib.colors as mcolors
    from matplotlib.lines import Line2D

    if not isinstance(name, str) or not name:
        raise InputError(f"a model name must be a non-empty string, got {name!r}", parameter="name")
    if not mcolors.is_color_like(color):
        raise InputError(f"{color!r} is not a matplotlib colour", parameter="color")
    try:
        Line2D([], [], linestyle=linestyle, marker=marker)
    except (ValueError, TypeError) as error:
        raise InputError(f"bad linestyle or marker: {error}", parameter="linestyle") from None
    MODEL_STYLES[name] = {"color": color, "linestyle": linestyle, "marker": marker}


def _cycle():
    from cycler import cycler

    colors = [c for k, c in OKABE_ITO.items() if k not in ("black", "yellow")]
    return cycler(color=colors)


#: Settings every granstat figure uses (a named style or the user's goes on top).
BASE: dict = {
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "legend.frameon": False,
    "legend.handlelength": 2.8,
    "lines.linewidth": 1.4,
    "lines.markersize": 4.0,
    "errorbar.capsize": 0.0,
    "axes.titlelocation": "left",
    "figure.figsize": (10.5, 6.0),
    "figure.dpi": 100.0,
    "savefig.dpi": 150.0,
}

#: Named styles: rcParams applied on top of :data:`BASE`.
STYLES: dict[str, dict] = {
    "paper": {
        "font.size": 8.0,
        "axes.titlesize": 8.0,
        "axes.labelsize": 8.0,
        "xtick.labelsize": 7.0,
        "ytick.labelsize": 7.0,
        "legend.fontsize": 7.0,
        "lines.linewidth": 1.0,
        "lines.markersize": 3.0,
        "axes.linewidth": 0.6,
        "xtick.major.width": 0.6,
        "ytick.major.width": 0.6,
        "xtick.minor.width": 0.4,
        "ytick.minor.width": 0.4,
        "xtick.direction": "in",
        "ytick.direction": "in",
        "figure.figsize": (7.0, 4.5),  # 7 in: a two-column journal page
        "savefig.dpi": 300.0,
        "pdf.fonttype": 42,  # TrueType in PDF: editable, accepted by journals
        "ps.fonttype": 42,
        "svg.fonttype": "none",  # text stays text in SVG
    },
    "talk": {
        "font.size": 14.0,
        "axes.titlesize": 14.0,
        "axes.labelsize": 14.0,
        "xtick.labelsize": 12.0,
        "ytick.labelsize": 12.0,
        "legend.fontsize": 12.0,
        "lines.linewidth": 2.2,
        "lines.markersize": 6.0,
        "axes.linewidth": 1.2,
        "figure.figsize": (13.33, 7.5),  # a 16:9 slide
        "savefig.dpi": 150.0,
    },
}


def resolve_style(style):
    """``style`` as something :func:`matplotlib.style.context` takes, or an InputError.

    Parameters
    ----------
    style : str, os.PathLike, dict or list, optional
        ``"paper"``, ``"talk"``, a matplotlib style name, a ``.mplstyle`` path, a
        dotted package style, a dict of rcParams, or a list of them; None is none.

    Returns
    -------
    list
    """
    import matplotlib.style as mstyle

    if style is None:
        return []
    if isinstance(style, (str, os.PathLike)):
        text = os.fspath(style)
        if text in STYLES:
            return [STYLES[text]]
        if text in mstyle.available or text == "default":
            return [text]
        if os.path.isfile(text):
            return [text]
        if "." in text and not os.path.sep in text and not text.endswith(".mplstyle"):
            return [text]  # a dotted package style, "package.style" (matplotlib >= 3.7); checked on use
        raise InputError(
            f"unknown style {text!r}: use 'paper', 'talk', a matplotlib style ({', '.join(sorted(mstyle.available))}), "
            "a .mplstyle file or a dict of rcParams", parameter="style")
    if isinstance(style, Mapping):
        import matplotlib as mpl

        bad = [key for key in style if key not in mpl.rcParams]
        if bad:
            raise InputError(f"not rcParams: {', '.join(map(str, bad))}", parameter="style")
        return [dict(style)]
    if isinstance(style, (list, tuple)):
        out = []
        for item in style:
            out.extend(resolve_style(item))
        return out
    raise InputError(f"a style is a name, a path, a dict of rcParams or a list of them; got {type(style).__name__}",
                     parameter="style")


def check_style(style) -> None:
    """Raise :class:`~granstat.InputError` (parameter ``style``) unless ``style`` can be applied.

    Parameters
    ----------
    style : str, os.PathLike, dict or list, optional
        As in :func:`resolve_style`.
    """
    with style_context(style):
        pass


@contextlib.contextmanager
def style_context(style=None):
    """Apply :data:`BASE`, then ``style`` (see the module docstring), for the duration of the block.

    Parameters
    ----------
    style : str, os.PathLike, dict or list, optional
        As in :func:`resolve_style` (default none: granstat's base settings alone).
    """
    import matplotlib as mpl
    import matplotlib.style as mstyle

    resolved = resolve_style(style)
    with mpl.rc_context({**BASE, "axes.prop_cycle": _cycle()}):
        try:
            context = mstyle.context(resolved)
            context.__enter__()
        except (OSError, ValueError, KeyError) as error:
            raise InputError(f"cannot apply style {style!r}: {error}", parameter="style") from None
        try:
            yield
        finally:
            context.__exit__(None, None, None)
