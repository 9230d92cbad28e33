"""What every page of this layer shares: figures, their data URIs, the templates, tables.

One place for the machinery the study report, the estimate page, the
calibration page and the uncertainty page all need, so that each is done
once and alike:

* :func:`figure`: a matplotlib ``Figure`` on the Agg canvas (no pyplot state,
  safe in worker threads);
* :func:`data_uri`: a figure as a ``data:image/png;base64`` URI with no
  timestamp in the PNG (the same figure gives the same bytes);
* :func:`plain_text`: a decorator that switches mathtext off while a figure
  is drawn, since labels come from plugins and a ``$`` must print as ``$``;
* :func:`environment`: the Jinja2 environment of ``templates/`` (autoescape
  on, undefined names an error): pages are templates, never strings glued
  together;
* :func:`styled_table`: a DataFrame as escaped pandas-Styler HTML with a
  fixed id (reproducible pages).
"""

from __future__ import annotations

import base64
import functools
import io
from pathlib import Path

import jinja2
import matplotlib
from markupsafe import Markup
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: The templates of every page of this layer.
TEMPLATES = Path(__file__).resolve().parent / "templates"


def figure(width: float, height: float, nrows: int = 1, ncols: int = 1, *,
           layout: str | None = "constrained", **subplots):
    """A figure and its axes array (always 2-D) on the Agg canvas.

    Parameters
    ----------
    width, height : float
        Size in inches.
    nrows, ncols : int
        Axes grid.
    layout : str or None
        Matplotlib layout engine (``"constrained"``, ``"tight"`` or None).
    **subplots
        Passed to ``Figure.subplots`` (``sharex=True`` ...).

    Returns
    -------
    tuple of (matplotlib.figure.Figure, numpy.ndarray of Axes)
    """
    fig = Figure(figsize=(width, height), layout=layout)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, squeeze=False, **subplots)


def data_uri(fig: Figure, dpi: int = 90) -> str:
    """The figure as a ``data:image/png;base64,...`` URI (no timestamp, fixed DPI).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    dpi : int
        Resolution.

    Returns
    -------
    str
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def plain_text(draw):
    """Decorate a figure function so that it draws with mathtext off.

    Parameters
    ----------
    draw : callable
        A function that builds a figure.

    Returns
    -------
    callable
    """
    @functools.wraps(draw)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context({"text.parse_math": False}):
            return draw(*args, **kwargs)
    return wrapper


def environment() -> jinja2.Environment:
    """The Jinja2 environment of the page templates (autoescape on, strict undefined).

    Returns
    -------
    jinja2.Environment
    """
    return jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True,
                              undefined=jinja2.StrictUndefined, keep_trailing_newline=True)


def styled_table(frame, uuid: str, precision: int = 2, index: bool = False) -> Markup:
    """A DataFrame as escaped HTML (pandas Styler), numbers rounded, fixed id.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table.
    uuid : str
        Element id prefix (fixed, so the page is reproducible).
    precision : int
        Decimals of floats.
    index : bool
        Show the index.

    Returns
    -------
    markupsafe.Markup
    """
    sty = frame.style.set_uuid(uuid).format(precision=precision, escape="html")
    if not index:
        sty = sty.hide(axis="index")
    return Markup(sty.to_html())
