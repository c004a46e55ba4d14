"""`pllsway.app.plot_subject`: a subject's figures draw the values they are given. A
simulation's platform, CoP and F(t) (Fig. 3's F = x_F / 2 pi); Fig. 1 on the caller's axes
(the CoP and its sinusoid A cos(2 pi f k / fs + phi) in the window, the platform on a twin
axis) and its overview; Fig. 5 and 6: the measured points at their frequencies, and eq. 15
and eq. 23 written out here, solid inside eq. 16's hold-in range and dashed outside, in the
platform's unit (deg for a tilting platform)."""

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from pllsway import PLLModel, extract_sinusoid
from pllsway.app.plot_subject import (
    plot_amplitude_vs_frequency,
    plot_extraction,
    plot_phase_vs_frequency,
    plot_simulation,
    plot_smoothed_frequency,
)
from pllsway.model.pll import SimulationResult

matplotlib.use("Agg")

FS = 100.0


def simulation(n=500, f_hz=0.5, F_hz=0.55):
    """A SimulationResult built here: u = sin, cop = 2 cos, x_F = 2 pi F_hz rising to it."""
    t = np.arange(n) / FS
    u = np.sin(2 * np.pi * f_hz * t)
    x_F = 2 * np.pi * F_hz * (1 - np.exp(-t))
    z = np.zeros(n)
    return SimulationResult(fs=FS, time=t, u=u, u_delayed=u, x_d=z, x_f=z, omega=z, phase=z,
                            x_p=z, x_F=x_F, x_A=z, a=z, cop=2 * np.cos(2 * np.pi * f_hz * t))


def trials(f, A, theta, *, unit="mm", locked=None, subject="s"):
    n = len(f)
    return pd.DataFrame({"subject": subject, "trial": [str(i) for i in range(n)],
                         "f_platform_hz": f, f"A_platform_{unit}": A,
                         "locked": [True] * n if locked is None else locked,
                         "theta_deg": theta, "theta_model_deg": np.asarray(theta) + 3.0,
                         "B_mm": np.linspace(1.0, 2.0, n), "B_model_mm": np.linspace(1.1, 2.1, n)})


def lines_labelled(ax, text):
    return [ln for ln in ax.lines if text in ln.get_label()]


def wrap(deg):
    return (np.asarray(deg) + 180) % 360 - 180


def test_simulation_draws_platform_cop_and_F_with_the_platform_unit():
    r = simulation()
    fig, ax = plt.subplots()
    assert plot_simulation(r, ax=ax, unit="deg") is fig
    u_line, cop_line = ax.lines
    np.testing.assert_array_equal(u_line.get_xydata(), np.column_stack([r.time, r.u]))
    np.testing.assert_array_equal(cop_line.get_xydata(), np.column_stack([r.time, r.cop]))
    assert u_line.get_label() == "platform u (deg)" and cop_line.get_label() == "model CoP (mm)"
    assert ax.get_ylabel() == "platform (deg), CoP (mm)" and ax.get_xlabel() == "time (s)"
    (right,) = [a for a in fig.axes if a is not ax]
    np.testing.assert_allclose(right.lines[0].get_ydata(), r.x_F / (2 * np.pi), rtol=1e-15)
    assert right.get_ylabel() == "smoothed frequency F (Hz)"
    # one legend for both axes
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "platform u (deg)", "model CoP (mm)", "F(t) (Hz)"]


def test_smoothed_frequency_marks_each_platform_frequency_and_keeps_text_labels():
    sims = [(0.5, simulation(F_hz=0.5)), ("quiet standing", simulation(F_hz=0.62))]
    fig = plot_smoothed_frequency(sims, title="Fig. 3: subject S1")
    ax = fig.axes[0]
    assert ax.get_title() == "Fig. 3: subject S1"
    F0, ref, F1 = ax.lines  # F(t) of the first, its platform frequency, F(t) of the second
    np.testing.assert_allclose(F0.get_ydata(), sims[0][1].x_F / (2 * np.pi), rtol=1e-15)
    np.testing.assert_allclose(F1.get_ydata(), sims[1][1].x_F / (2 * np.pi), rtol=1e-15)
    assert set(ref.get_ydata()) == {0.5}  # F(t) locks onto the platform: a line there
    assert F1.get_label() == "quiet standing"


def test_smoothed_frequency_with_many_runs_has_two_legend_columns():
    sims = [(f, simulation(F_hz=f)) for f in (0.3, 0.4, 0.5, 0.6, 0.7)]
    fig = plot_smoothed_frequency(sims)
    fig.canvas.draw()
    texts = fig.axes[0].get_legend().get_texts()
    # one entry a simulation and one that says what the dotted platform lines are
    assert len(texts) == 6 and texts[1].get_text() == "dotted: its platform frequency"
    assert len({round(t.get_window_extent().x0) for t in texts}) == 2  # entries in 2 columns


def test_extraction_on_given_axes_draws_the_window_and_the_sinusoids():
    t = np.arange(3000) / FS  # 30 s
    u = np.sin(2 * np.pi * 0.5 * t)
    y = 2 * np.cos(2 * np.pi * 0.5 * t - 0.7) + 5.0  # an offset the figure removes
    ps, cs = extract_sinusoid(u, FS, band=(0.05, 5)), extract_sinusoid(y, FS)
    fig, ax = plt.subplots()
    assert plot_extraction(t, u, y, ps, cs, ax=ax, platform_unit="deg") is fig
    assert len(fig.axes) == 2  # ax and the platform's twin, no overview
    twin = fig.axes[1]
    raw, sine = ax.lines
    # four cycles of the platform's frequency (8 s) centred on the record's middle, 14.995 s
    mid, half = (t[0] + t[-1]) / 2, 2 / ps.freq
    win = (t >= mid - half) & (t <= mid + half)
    assert win.sum() == 800
    np.testing.assert_allclose(raw.get_xydata(), np.column_stack([t[win], (y - y.mean())[win]]),
                               atol=1e-12)  # the mean subtracted in another order
    k = np.flatnonzero(win)
    expect = cs.amplitude * np.cos(2 * np.pi * cs.freq * k / FS + cs.phase)
    np.testing.assert_allclose(sine.get_ydata(), expect, rtol=1e-12)
    assert [ln.get_xdata()[0] for ln in twin.lines] == [t[win][0]] * 2
    assert ax.get_ylabel() == "CoP (mm)" and twin.get_ylabel() == "platform (deg)"
    assert ax.get_xlabel() == "time (s)"
    assert len(ax.get_legend().get_texts()) == 4  # one legend for both axes


def test_extraction_overview_shows_the_end_of_the_record():
    t = np.arange(3150) / FS  # 3150 = 15 x 200 + 150 samples
    u = np.sin(2 * np.pi * 0.5 * t)
    y = np.cos(2 * np.pi * 0.5 * t)
    y[-50:] += 40.0  # a step in the last half second
    fig = plot_extraction(t, u, y, extract_sinusoid(u, FS, band=(0.05, 5)),
                          extract_sinusoid(y, FS))
    overview = fig.axes[2]
    band = np.vstack([p.vertices for p in overview.collections[0].get_paths()])
    assert band[:, 1].max() == pytest.approx((y - y.mean()).max())


def test_fig5_draws_eq15_in_deg_inside_the_hold_in_range_and_marks_the_range():
    # tilting platform, A = 2 deg, A_f = 1 rad/s per deg: half-width 2 / (4 pi) = 0.159 Hz
    model = {"tau_d_s": 0.1, "f_q_hz": 0.5, "A_f": 1.0}
    df = trials([0.4, 0.5, 0.6, 0.8], [2.0] * 4, [-10.0, -20.0, -40.0, -90.0], unit="deg")
    fig, ax = plt.subplots()
    assert plot_phase_vs_frequency(df, ax=ax, model=model) is fig
    (solid,) = lines_labelled(ax, "eq. 15 at A = 2 deg")
    f = solid.get_xdata()
    w, wq = 2 * np.pi * f, 2 * np.pi * 0.5
    lam = 2 * (w - wq) / (2.0 * 1.0)
    inside = np.abs(lam) <= 1
    expect = wrap(np.degrees(-np.arcsin(np.clip(lam, -1, 1)) - 0.1 * w))
    ys = solid.get_ydata()
    assert np.isfinite(ys[inside]).all() and np.isnan(ys[~inside]).all()
    np.testing.assert_allclose(ys[inside], expect[inside], atol=1e-9)  # same formula
    # outside eq. 16's range no phase is drawn (there is none); a bar of the curve's
    # colour marks the range, 0.5 +- 2 / (4 pi) Hz within the drawn frequencies, to the
    # grid's resolution
    (bar,) = [ln for ln in ax.lines if ln.get_label() == "_hold-in"]
    assert bar.get_color() == solid.get_color()
    edges = [max(0.5 - 1 / (2 * np.pi), f[0]), min(0.5 + 1 / (2 * np.pi), f[-1])]
    np.testing.assert_allclose(bar.get_xdata(), edges, atol=np.diff(f)[0])
    assert not [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert ax.get_ylabel() == r"phase shift $\theta$ (deg)"


def test_fig5_points_are_the_trials_sorted_by_frequency_with_the_model_crosses():
    df = trials([0.7, 0.3, 0.5], [1.0] * 3, [-80.0, -10.0, -40.0], locked=[False, True, True])
    ax = plot_phase_vs_frequency(df, model={"tau_d_s": None}).axes[0]
    filled, hollow, crosses = (ln for ln in ax.lines if ln.get_linestyle() == "None")
    np.testing.assert_array_equal(filled.get_xydata(), [[0.3, -10.0], [0.5, -40.0]])
    np.testing.assert_array_equal(hollow.get_xydata(), [[0.7, -80.0]])
    assert hollow.get_markerfacecolor() == "none" and crosses.get_marker() == "x"
    np.testing.assert_array_equal(crosses.get_xydata(), [[0.3, -7.0], [0.5, -37.0],
                                                         [0.7, -77.0]])


def test_fig5_curve_breaks_where_the_phase_wraps():
    # tau_d = 1 s: -360 f deg of delay crosses -180 deg inside the grid
    model = {"tau_d_s": 1.0, "f_q_hz": 0.5, "A_f": 20.0}
    df = trials([0.3, 0.5, 0.7], [1.0] * 3, [-100.0, -170.0, 110.0])
    ax = plot_phase_vs_frequency(df, model=model).axes[0]
    (solid,) = lines_labelled(ax, "eq. 15 at A = 1 mm")
    y = solid.get_ydata()
    assert np.isnan(y).any() and np.nanmin(y) < -150 and np.nanmax(y) > 150  # both sides
    steps = np.abs(np.diff(y))
    assert np.nanmax(steps) < 10  # no segment drawn across the wrap (grid steps ~0.5 deg)


def test_fig6_draws_eq23_at_each_distinct_amplitude():
    model = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                     g=(1.0, 0.2, 0.1))
    # 1.0 and 1.04 are one amplitude to two significant digits; 2.0 is another
    df = trials([0.4, 0.5, 0.6, 0.7], [1.0, 1.04, 2.0, 2.0], [-10.0] * 4)
    ax = plot_amplitude_vs_frequency(df, model=model).axes[0]
    curves = {A: lines_labelled(ax, f"eq. 23 at A = {A:g} mm") for A in (1.0, 2.0)}
    assert all(len(c) == 1 for c in curves.values())
    assert not lines_labelled(ax, "A = 1.04")
    half = {A: A * 4.0 / (4 * np.pi) for A in (1.0, 2.0)}  # eq. 16, Hz
    for A, (line,) in curves.items():
        f, y = line.get_xdata(), line.get_ydata()
        dw = 2 * np.pi * (f - 0.6)
        expect = 0.5 + 1.0 * A + 0.2 * dw + 0.1 * A * dw  # eq. 23
        inside = np.abs(f - 0.6) <= half[A]
        np.testing.assert_allclose(y[inside], expect[inside], rtol=1e-12)
        assert np.isnan(y[~inside]).all()
    assert curves[1.0][0].get_color() != curves[2.0][0].get_color()
    assert ax.get_ylabel() == "CoP amplitude B (mm)"


def test_fig6_without_g_says_so_and_draws_no_curve():
    model = {"tau_d_s": 0.2, "f_q_hz": 0.6, "A_f": 4.0, "A_q_mm": 0.5, "g": None}
    ax = plot_amplitude_vs_frequency(trials([0.4, 0.6], [1.0, 1.0], [-10.0, -30.0]),
                                     model=model).axes[0]
    # the note names what is missing, and only that (wrapped beside the axes)
    assert ["no eq. 23 curve: g undetermined"] == [" ".join(t.get_text().split())
                                                   for t in ax.texts]
    assert not lines_labelled(ax, "eq. 23")
    measured = [ln for ln in ax.lines if ln.get_marker() == "o"]
    np.testing.assert_array_equal(measured[0].get_xydata(), [[0.4, 1.0], [0.6, 2.0]])


def test_fig5_title_names_the_one_subject_of_a_frame():
    ax = plot_phase_vs_frequency(trials([0.4, 0.6], [1.0, 1.0], [-10.0, -30.0]),
                                 model={}).axes[0]
    assert ax.get_title() == "Fig. 5: phase shift: subject s"
