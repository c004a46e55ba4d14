"""`pllsway.app.figstyle`: the palette (Okabe & Ito's eight colours, a cyclic phase map),
the axes helpers (new axes or the caller's, a panel that says why it is empty, a corner
note, the platform unit on an axis) and the file writers (PNG at the dpi asked, no date or
software stamp, a raster drawn once and a layout frozen after it, files at stem.png/.svg)."""

import io

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.layout_engine import ConstrainedLayoutEngine
from PIL import Image

from pllsway.app.figstyle import (
    COLORS,
    NO_LOCK,
    PHASE_CMAP,
    SERIES_COLORS,
    corner_note,
    empty_panel,
    figure_bytes,
    figure_raster,
    new_axes,
    pdf_bytes,
    png_bytes,
    unit_label,
    write_figure,
)

matplotlib.use("Agg")

#: Okabe M, Ito K, "Color universal design" (2008): the eight colour-blind-safe colours.
OKABE_ITO = {"#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00",
             "#CC79A7"}


def small_figure(color=(1.0, 0.0, 0.0)):
    """A 2 x 1 inch figure of one plain colour and nothing on it."""
    fig = plt.figure(figsize=(2.0, 1.0))
    fig.patch.set_facecolor(color)
    return fig


def test_palette_is_okabe_ito_with_fixed_roles():
    assert set(SERIES_COLORS) == OKABE_ITO and len(SERIES_COLORS) == 8  # each once
    assert set(COLORS.values()) <= OKABE_ITO
    # the roles the module docstring promises: CoP blue, platform vermillion, model black
    assert (COLORS["cop"], COLORS["platform"], COLORS["model"]) == ("#0072B2", "#D55E00",
                                                                   "#000000")


def test_phase_map_is_cyclic_and_no_lock_is_hatched_grey():
    cmap = matplotlib.colormaps[PHASE_CMAP]
    # -180 and 180 deg are one phase: the two ends get the same colour (within one 8-bit step)
    np.testing.assert_allclose(cmap(0.0)[:3], cmap(1.0)[:3], atol=1 / 255)
    assert NO_LOCK["hatch"]
    r, g, b = to_rgb(NO_LOCK["facecolor"])
    assert r == g == b  # grey: a colour no series has


def test_new_axes_uses_the_callers_axes_or_makes_a_constrained_figure():
    fig, ax = plt.subplots()
    assert new_axes(ax) == (fig, ax)
    fig2, ax2 = new_axes(size=(3.0, 2.0))
    assert fig2 is not fig and ax2.figure is fig2 and fig2.axes == [ax2]
    assert tuple(fig2.get_size_inches()) == (3.0, 2.0)
    assert isinstance(fig2.get_layout_engine(), ConstrainedLayoutEngine)


def test_empty_panel_says_why_in_the_middle_without_ticks():
    fig, ax = plt.subplots()
    out = empty_panel(ax, "Fig. 9", "no locked trial")
    assert out is fig and fig.empty_reason == "no locked trial"
    assert ax.get_title() == "Fig. 9"
    assert list(ax.get_xticks()) == [] and list(ax.get_yticks()) == []
    (text,) = ax.texts
    assert text.get_text() == "no locked trial"
    assert text.get_position() == (0.5, 0.5) and text.get_transform() == ax.transAxes


def test_corner_note_is_in_the_lower_left_in_axes_coordinates():
    fig, ax = plt.subplots()
    corner_note(ax, "g undetermined")
    (text,) = ax.texts
    assert text.get_text() == "g undetermined" and text.get_transform() == ax.transAxes
    x, y = text.get_position()
    assert x < 0.1 and y < 0.1 and text.get_va() == "bottom"


@pytest.mark.parametrize(("unit", "label"), [("mm", "mm"), ("deg", "deg"),
                                             (None, "platform unit"),
                                             ("cm", "platform unit")])
def test_unit_label_names_mm_or_deg_and_nothing_else(unit, label):
    assert unit_label(unit) == label


def test_png_has_the_dpi_asked_and_no_software_stamp():
    fig = small_figure()
    png = figure_bytes(fig, "png", dpi=50)
    image = Image.open(io.BytesIO(png))
    assert image.size == (100, 50)  # 2 x 1 inch at 50 dpi
    assert "Software" not in image.info
    # the whole figure is its facecolour, red, to the pixel
    rgb = np.asarray(image.convert("RGB"))
    assert (rgb == [255, 0, 0]).all()


def test_pdf_and_svg_carry_no_date_or_producer():
    fig = small_figure()
    pdf = figure_bytes(fig, "pdf")
    assert pdf.startswith(b"%PDF") and b"/CreationDate" not in pdf and b"/Producer" not in pdf
    svg = figure_bytes(fig, "svg")
    assert svg.lstrip().startswith(b"<?xml") and b"<dc:date>" not in svg
    book = pdf_bytes([fig])
    assert b"/CreationDate" not in book and b"/Producer" not in book


def test_raster_is_rgb_at_the_dpi_keeps_the_figure_dpi_and_freezes_the_layout():
    fig, ax = plt.subplots(figsize=(2.0, 1.0), layout="constrained")
    fig.patch.set_facecolor((0.0, 0.0, 1.0))
    ax.set_visible(False)
    keep = fig.dpi
    image = figure_raster(fig, dpi=40)
    assert image.mode == "RGB" and image.size == (80, 40)  # 2 x 1 inch at 40 dpi
    assert (np.asarray(image) == [0, 0, 255]).all()
    assert fig.dpi == keep
    # the layout is frozen, so that a later SVG does not lay the figure out again
    assert not isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)


def test_png_bytes_keep_the_pixels_and_record_the_dpi():
    image = Image.fromarray(np.arange(24, dtype=np.uint8).reshape(2, 4, 3), "RGB")
    data = png_bytes(image, dpi=200)
    assert data == png_bytes(image, dpi=200)  # reproducible
    back = Image.open(io.BytesIO(data))
    np.testing.assert_array_equal(np.asarray(back), np.asarray(image))
    # PNG stores pixels per metre as an integer: 200 dpi -> 7874 px/m -> 199.9996 dpi
    assert back.info["dpi"] == pytest.approx((200, 200), abs=0.01)


def test_write_figure_writes_stem_png_and_svg_as_figure_bytes(tmp_path):
    fig = small_figure()
    paths = write_figure(fig, tmp_path / "fig5", dpi=30)
    assert paths == [tmp_path / "fig5.png", tmp_path / "fig5.svg"]
    assert paths[0].read_bytes() == figure_bytes(fig, "png", dpi=30)
    assert paths[1].read_bytes() == figure_bytes(fig, "svg", dpi=30)
    assert write_figure(fig, tmp_path / "only", formats=("pdf",)) == [tmp_path / "only.pdf"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig5.png", "fig5.svg", "only.pdf"]


def test_write_figure_keeps_a_stem_with_a_dot(tmp_path):
    paths = write_figure(small_figure(), tmp_path / "S1_0.5Hz", dpi=20)
    assert [p.name for p in paths] == ["S1_0.5Hz.png", "S1_0.5Hz.svg"]
