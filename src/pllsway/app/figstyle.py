"""How pllsway's figures look and how they are written: colours, empty panels, files.

Colours are Okabe & Ito's colour-blind-safe palette (Okabe M, Ito K, "Color universal design",
2008), in a fixed role per series so that a colour means the same thing in every figure:
CoP is blue, the platform vermillion, the model black. Phase maps use matplotlib's cyclic
"twilight" map, which is continuous across -180/180 deg; where the model does not lock the
map is hatched grey, a texture no phase colour has.

Figure files are written reproducibly (no date, no random ids): PNG at `DEFAULT_DPI`, SVG,
and one PDF of several figures, a page each, for supplementary material.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib as mpl
import matplotlib.pyplot as plt

from ..io.atomic import atomic_write_bytes

__all__ = ["COLORS", "SERIES_COLORS", "PHASE_CMAP", "NO_LOCK", "DEFAULT_DPI", "new_axes",
           "empty_panel", "corner_note", "figure_bytes", "figure_raster", "png_bytes",
           "write_figure", "pdf_bytes", "unit_label"]

#: Okabe-Ito colours by role.
COLORS = {"cop": "#0072B2", "cop_raw": "#56B4E9", "platform": "#D55E00",
          "platform_raw": "#E69F00", "model": "#000000", "green": "#009E73",
          "purple": "#CC79A7", "yellow": "#F0E442"}

#: Colours of series that have no role (subjects, frequencies, amplitudes), in order.
SERIES_COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9",
                 "#000000", "#F0E442")

#: Cyclic colour map of phase, deg (-180 and 180 get the same colour).
PHASE_CMAP = "twilight"

#: Where the model does not lock: hatched light grey (matplotlib facecolor and hatch).
NO_LOCK: dict[str, Any] = {"facecolor": "#d9d9d9", "hatch": "////", "edgecolor": "#8c8c8c"}

#: Resolution of PNG files, dots per inch: 300, what journals ask of line art's raster copy.
DEFAULT_DPI = 300


def new_axes(ax=None, size=(6.4, 4.0)):
    """`ax`'s figure and `ax`, or a new figure (constrained layout) with one axes."""
    if ax is None:
        fig, ax = plt.subplots(figsize=size, layout="constrained")
    return ax.figure, ax


#: Size of a figure whose legend stands beside its axes (`side_legend`), inches.
WIDE = (8.4, 4.0)


def side_legend(ax, **kwargs):
    """The legend of `ax` beside its axes, on the right, where it hides no data (a figure of
    `new_axes` makes room for it: constrained layout)."""
    return ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                     borderaxespad=0.0, **kwargs)


def side_note(ax, text: str, width: int = 44):
    """A small note beside `ax`, under a `side_legend` (what is missing from the figure),
    where it covers no data."""
    import textwrap

    ax.text(1.01, 0.0, textwrap.fill(text, width), transform=ax.transAxes, fontsize=7,
            color="0.3", va="bottom", ha="left")


def empty_panel(ax, title: str, reason: str):
    """Turn `ax` into a panel that says why there is nothing to draw; returns its figure."""
    ax.set(xticks=[], yticks=[], title=title)
    ax.text(0.5, 0.5, reason, transform=ax.transAxes, ha="center", va="center", wrap=True,
            fontsize=10, color="0.3")
    ax.figure.empty_reason = reason
    return ax.figure


def corner_note(ax, text: str):
    """A small note in the lower left corner of `ax` (what is missing from the figure)."""
    ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=7, color="0.3", va="bottom")


def unit_label(unit: str | None) -> str:
    """A platform unit as it reads on an axis: "mm", "deg" or "platform unit"."""
    return unit if unit in ("mm", "deg") else "platform unit"


def figure_bytes(fig, fmt: str, dpi: int = DEFAULT_DPI) -> bytes:
    """The figure as PNG, SVG or PDF bytes, the same for the same figure on every run.

    Matplotlib stamps files with the date, random element ids and its version; those are
    left out (or fixed), so figure files are reproducible like the data files.

    Parameters
    ----------
    fig : matplotlib Figure
    fmt : {"png", "svg", "pdf"}
    dpi : int, optional
        Resolution of the PNG (and of rasterised parts of SVG and PDF), dots per inch.
    """
    buf = io.BytesIO()
    meta = {"png": {"Software": None}, "svg": {"Date": None},
            "pdf": {"CreationDate": None, "Producer": None, "Creator": None}}[fmt]
    with mpl.rc_context({"svg.hashsalt": "pllsway"}):
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=meta)
    return buf.getvalue()


def figure_raster(fig, dpi: int = DEFAULT_DPI):
    """Draw `fig` once at `dpi` and return the picture (an RGB PIL Image).

    The layout is computed in this draw and then frozen (the figure's layout engine is
    set to none), so that later formats of the same figure (SVG, PDF) reuse it instead of
    laying it out again: a constrained layout costs as much as the drawing itself.
    """
    import numpy as np
    from PIL import Image

    keep = fig.dpi
    fig.set_dpi(dpi)
    try:
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        image = Image.fromarray(rgba[..., :3].copy(), "RGB")
    finally:
        fig.set_dpi(keep)
    fig.set_layout_engine("none")
    return image


def png_bytes(image, dpi: int = DEFAULT_DPI) -> bytes:
    """`image` (from `figure_raster`) as PNG bytes with its resolution recorded, the same
    bytes for the same picture (no date, no software tag)."""
    buf = io.BytesIO()
    image.save(buf, format="PNG", dpi=(dpi, dpi), compress_level=_PNG_LEVEL)
    return buf.getvalue()


#: zlib level of PNG files: 3 writes a 300-dpi figure about a quarter faster than level 6
#: (57 against 78 ms for Fig. 1), for files about 10 % larger.
_PNG_LEVEL = 3


def write_figure(fig, stem, *, dpi: int = DEFAULT_DPI, formats=("png", "svg")) -> list:
    """Write `fig` as stem.png (at `dpi`) and stem.svg, atomically; returns the paths."""
    paths = []
    for fmt in formats:
        path = Path(f"{stem}.{fmt}")  # not with_suffix: a stem may hold a dot ("S1_0.5Hz")
        atomic_write_bytes(path, figure_bytes(fig, fmt, dpi=dpi))
        paths.append(path)
    return paths


def pdf_bytes(figures) -> bytes:
    """One PDF with a page per figure, in order, reproducible (no dates)."""
    from matplotlib.backends.backend_pdf import PdfPages

    buf = io.BytesIO()
    with PdfPages(buf, metadata={"CreationDate": None, "Producer": None,
                                 "Creator": None}) as pdf:
        for fig in figures:
            pdf.savefig(fig)
    return buf.getvalue()
