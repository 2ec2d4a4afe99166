"""The house style of every figure of a report: one width (:data:`FIG_WIDTH_IN`), one set of
colours for limits, visibility and windows, titles wrapped to the figure's width, density
plots of large subsamples (hexbin from :data:`DENSITY_FROM` points), figure legends that fit the
figure's width (:func:`figure_legend`), and the PNG and SVG files
of a figure (:func:`save_figure`).

>>> fig = _figure(3.0)
>>> tuple(fig.get_size_inches()) == (FIG_WIDTH_IN, 3.0)
True
"""

from __future__ import annotations

import textwrap

import matplotlib
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties

__all__ = ["DENSITY_FROM", "HEX_GRIDSIZE", "STYLE", "LABEL", "GREY", "LIMIT", "VISIBILITY", "WINDOW", "FIG_WIDTH_IN",
           "wrapped_title", "figure_legend", "sample_caption", "save_figure"]


#: Number of plotted points from which scatter plots switch to hexbin density.
DENSITY_FROM = 2000

#: Hexagons across the x axis of a density plot.
HEX_GRIDSIZE = 70

#: matplotlib settings of every figure (applied while drawing and saving).
STYLE = {
    "font.size": 9.5,
    "axes.titlesize": 10,
    "axes.labelsize": 9.5,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "legend.fontsize": 8,
    "legend.framealpha": 0.9,
    "figure.titlesize": 11,
    "svg.hashsalt": "safesep",  # reproducible SVG ids
    "mathtext.default": "regular",
}

#: Axis labels (mathtext), dimensional ROE in metres.
LABEL = {
    "ada": r"$a\delta a$", "adlambda": r"$a\delta\lambda$", "ade": r"$a\delta e$", "adi": r"$a\delta i$",
    "f1": r"$f_1$", "rR": r"$r_R$", "rT": r"$r_T$", "rN": r"$r_N$",
}

GREY = "0.6"
LIMIT = "#c0392b"  # safety limits
VISIBILITY = "#2471a3"  # visibility limits
WINDOW = "#1e8449"  # along-track window


#: Width of every figure [in]: at the PNG's 120 dpi, 1080 px, shown at its natural size in the
#: report's 1100 px column (fonts of 8-10 pt come out at 13-17 px).
FIG_WIDTH_IN = 9.0


def _figure(height_in):
    return Figure(figsize=(FIG_WIDTH_IN, height_in), layout="constrained")


#: Average width of a character of the figures' font, in ems (DejaVu Sans, mixed text).
_CHAR_EM = 0.56


def wrapped_title(fig, text, fontsize=None):
    """``fig.suptitle(text)`` broken into lines that fit the figure's width (a title is never
    clipped); each line of ``text`` is wrapped on its own.

    >>> fig = Figure(figsize=(4.0, 3.0))
    >>> t = wrapped_title(fig, "a title much longer than a four-inch figure is wide, in words", fontsize=11)
    >>> t.get_text().count("\\n") >= 1
    True
    """
    size = FontProperties(size=fontsize or matplotlib.rcParams["figure.titlesize"]).get_size_in_points()
    chars = max(20, int(fig.get_figwidth() * 72.0 / (_CHAR_EM * size)))
    lines = [textwrap.fill(line, chars) for line in text.split("\n")]
    return fig.suptitle("\n".join(lines), fontsize=fontsize)


def figure_legend(fig, handles, labels, ncols):
    """``fig.legend`` below the axes ("outside lower center") in at most ``ncols`` columns, fewer
    where that many would be wider than the figure: constrained layout does not narrow a figure
    legend, and an entry past the figure's edge is clipped (a mission's longer label, a longer
    number, moves it there).

    >>> fig = Figure(figsize=(4.0, 3.0), layout="constrained")
    >>> lines = fig.add_subplot().plot([0, 1], [0, 1], [0, 1], [1, 0], [0, 1], [0.5, 0.5])
    >>> labels = ["a label long enough to fill most of the figure", "b label", "c label"]
    >>> bool(fig.legend(lines, labels, ncols=3).get_window_extent().width > fig.bbox.width)   # clipped
    True
    >>> fig.legends.clear()
    >>> bool(figure_legend(fig, lines, labels, 3).get_window_extent().width <= fig.bbox.width)
    True
    """
    width = fig.bbox.width
    for n in range(max(1, int(ncols)), 0, -1):
        leg = fig.legend(handles, labels, loc="outside lower center", ncols=n)
        if n == 1 or bool(leg.get_window_extent().width <= width):
            return leg
        leg.remove()


def sample_caption(result, shown, method="hexbin"):
    """Which samples a scatter plot shows, e.g. 'every 1st of 20000 samples (20000 shown),
    hexbin density (log count)'.

    >>> class R: samples, subsample_stride = 100000, 1
    >>> sample_caption(R, 100000)
    'all 100000 samples, hexbin density (log count)'
    >>> R.subsample_stride = 5
    >>> sample_caption(R, 20000, method="points")
    'every 5th of 100000 samples (20000 shown), small translucent points'
    """
    stride = int(result.subsample_stride)
    which = (f"all {int(result.samples)} samples" if stride == 1 else
             f"every {_ordinal(stride)} of {int(result.samples)} samples ({int(shown)} shown)")
    if method == "points":
        how = "small translucent points"
    else:
        how = "hexbin density (log count)" if shown >= DENSITY_FROM else "points"
    return f"{which}, {how}"


def _ordinal(k):
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _density(fig, ax, x, y, colorbar=True, method="hexbin"):
    """Hexbin density (log counts) from DENSITY_FROM points on, else points; ``method=
    "points"`` always draws small translucent points (for samples along a curve). Returns
    ``(number of finite points drawn, the hexbin collection or None)``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    spread = x.size and np.ptp(x) > 0 and np.ptp(y) > 0
    hb = None
    if method == "hexbin" and x.size >= DENSITY_FROM and spread:
        hb = ax.hexbin(x, y, gridsize=HEX_GRIDSIZE, mincnt=1, cmap="viridis", norm=LogNorm(vmin=1))
        if colorbar:
            fig.colorbar(hb, ax=ax, label="samples per cell", pad=0.01, fraction=0.05)
    elif x.size:
        alpha = 0.6 if x.size < DENSITY_FROM else max(0.05, min(0.6, 300.0 / x.size))
        ax.scatter(x, y, s=3, color="k", alpha=alpha, linewidths=0, rasterized=x.size >= DENSITY_FROM)
    return int(x.size), hb


def _sub(result, key):
    return np.asarray(result.subsample.get(key, np.zeros(0)), dtype=float)


# ---------------------------------------------------------------------------------------------
# Figure 3


def _without_layout_engine(fig):
    """Drop ``fig``'s layout engine, keeping the layout it computed: savefig then draws the figure
    once (with an engine, even matplotlib's placeholder left by ``set_layout_engine("none")`` or
    ``tight_layout()``, it draws it a second time first, to lay it out); the same bytes."""
    with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)


def save_figure(fig, stem, png=None, svg=None):
    """Write ``stem``.png (120 dpi) and ``stem``.svg (or into the binary files ``png`` and ``svg``);
    returns the PNG bytes. The figure's layout is frozen after the PNG (a figure laid out
    already, ``tight_layout()``, before it)."""
    import io

    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    with matplotlib.rc_context(STYLE):
        if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
            _without_layout_engine(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120, metadata={"Software": None})
        data = buf.getvalue()
        if png is None:
            with open(f"{stem}.png", "wb") as fh:
                fh.write(data)
        else:
            png.write(data)
        _without_layout_engine(fig)  # keep the layout just computed (sizes are in points)
        fig.savefig(f"{stem}.svg" if svg is None else svg, format="svg", metadata={"Date": None, "Creator": None})
    return data
