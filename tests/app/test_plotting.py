"""The figures read on their own: axes labelled with units (mm or deg from the data), the
series the legend names, measured points as markers and the model as a line (eq. 15 and
eq. 23 checked against the formulas here), unlocked trials hollow and counted, frequencies
from the data, panels that say why when there is nothing to draw, no "nan" anywhere, no
warning; figure files at 300 dpi, reproducible, and one PDF of several figures."""

import io
import re
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import pllsway
from pllsway import PLLModel, extract_sinusoid
from pllsway.model.capture import capture_map
from pllsway.model.dual import dual_frequency_response

FS = 100.0
MODEL = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                 g=(1.0, 0.2, 0.0))


@pytest.fixture(scope="module")
def fit(demo_fit):
    return pllsway.read_fit(demo_fit / "fit")


def texts(fig) -> list:
    """Every text a reader sees: titles, axis labels, legend entries, annotations."""
    out = []
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        out += [t.get_text() for t in ax.texts]
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    return [t for t in out if t]


def no_nan_text(fig):
    bad = [t for t in texts(fig) if re.search(r"\bnan\b", t, re.I)]
    assert not bad, bad


def markers(ax):
    """Lines drawn as markers only (measured or simulated points)."""
    return [ln for ln in ax.lines if ln.get_linestyle() == "None"]


def curves(ax):
    """Lines drawn as lines without markers (model curves, fitted lines)."""
    return [ln for ln in ax.lines if ln.get_linestyle() != "None" and ln.get_marker() in
            ("None", "", None) and len(ln.get_xdata()) > 2]


def trials_frame(f, A, locked, *, unit="mm", subject="s", theta=None, B=None):
    n = len(f)
    df = pd.DataFrame({"subject": subject, "trial": [str(i + 1) for i in range(n)],
                       "f_platform_hz": f, f"A_platform_{unit}": A, "locked": locked,
                       "theta_deg": theta if theta is not None else np.linspace(-20, -100, n),
                       "B_mm": B if B is not None else np.linspace(0.5, 1.5, n)})
    df["theta_model_deg"] = df["theta_deg"] - 5
    df["B_model_mm"] = df["B_mm"] * 1.1
    df["lambda"] = np.linspace(-0.8, 0.8, n)
    return df


def test_fig5_draws_eq15_at_the_trial_amplitude(fit):
    s1 = fit.subjects["S1"]
    fig = s1.plot_phase()
    ax = fig.axes[0]
    assert ax.get_xlabel() == "platform frequency (Hz)" and "(deg)" in ax.get_ylabel()
    assert "subject S1" in ax.get_title() and "method paper" in ax.get_title()
    pts = markers(ax)
    measured = [ln for ln in pts if ln.get_marker() == "o"]
    assert sum(len(ln.get_xdata()) for ln in measured) == len(s1.trials)
    assert any(ln.get_marker() == "x" for ln in pts)  # the model simulated at each trial
    # one eq. 15 curve per distinct amplitude; at a trial of that amplitude it equals
    # -asin(2 (w - w_q) / (A A_f)) - w tau_d (written out here, not taken from the package)
    rec = s1.record
    lines = curves(ax)
    assert lines and all(ln.get_marker() in ("None", "") for ln in lines)
    for _, trial in s1.trials.iterrows():
        A = float(f"{trial['A_platform_mm']:.2g}")
        line = next(ln for ln in lines if f"A = {A:g} mm" in ln.get_label())
        w, wq = 2 * np.pi * trial["f_platform_hz"], 2 * np.pi * rec["f_q_hz"]
        expect = np.degrees(-np.arcsin(2 * (w - wq) / (A * rec["A_f"])) - w * rec["tau_d_s"])
        got = np.interp(trial["f_platform_hz"], line.get_xdata(), line.get_ydata())
        assert got == pytest.approx((expect + 180) % 360 - 180, abs=0.5)  # 400-point grid
    no_nan_text(fig)


def test_fig5_fig6_unlocked_hollow_and_counted_and_curves_inside_hold_in():
    # half-width of the hold-in range A A_f / (4 pi) = 0.32 Hz at A = 1: 1.1 Hz is outside
    df = trials_frame([0.4, 0.6, 1.1], [1.0, 1.0, 1.0], [True, True, False])
    for plot in (pllsway.plotting.plot_phase_vs_frequency,
                 pllsway.plotting.plot_amplitude_vs_frequency):
        ax = plot(df, model=MODEL).axes[0]
        hollow = [ln for ln in markers(ax) if ln.get_markerfacecolor() == "none"]
        assert len(hollow) == 1 and hollow[0].get_xdata().tolist() == [1.1]
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any("not locked (1 of 3)" in lb for lb in labels)
        assert any("locked (2 of 3)" in lb for lb in labels)
        # the curve stops at the hold-in edge, 0.6 + 0.32 Hz at most; a bar marks the range
        curve = [ln for ln in ax.lines if ln.get_label().startswith("eq. ")][0]
        x = curve.get_xdata()[np.isfinite(curve.get_ydata())]
        assert x.max() <= MODEL.f_q_hz + 0.32 + 0.01
        assert [ln for ln in ax.lines if ln.get_label() == "_hold-in"]
        assert any("hold-in range (eq. 16)" in lb for lb in labels)
    ylabel = pllsway.plotting.plot_amplitude_vs_frequency(df, model=MODEL).axes[0].get_ylabel()
    assert ylabel == "CoP amplitude B (mm)"


def test_fig6_curve_is_eq23():
    df = trials_frame([0.4, 0.8], [2.0, 2.0], [True, True])
    ax = pllsway.plotting.plot_amplitude_vs_frequency(df, model=MODEL).axes[0]
    line = curves(ax)[0]
    f = 0.7
    dw = 2 * np.pi * (f - MODEL.f_q_hz)
    g1, g2, g3 = MODEL.g
    expect = MODEL.A_q_mm + g1 * 2.0 + g2 * dw + g3 * 2.0 * dw  # eq. 23
    assert np.interp(f, line.get_xdata(), line.get_ydata()) == pytest.approx(expect, abs=1e-3)


def test_empty_cases_draw_a_panel_that_says_why_and_warn_nothing():
    unlocked = trials_frame([0.4, 0.6], [1.0, 1.0], [False, False])
    unlocked["lambda"] = np.nan
    no_model = {"tau_d_s": None, "f_q_hz": None, "A_f": None, "A_q_mm": None, "g": None}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an All-NaN RuntimeWarning would fail here
        f7 = pllsway.plotting.plot_phase_vs_lambda(unlocked)
        f8 = pllsway.plotting.plot_gain(unlocked)
        f9 = pllsway.plotting.plot_residual_phase(unlocked, {"s": 0.2})
        f5 = pllsway.plotting.plot_phase_vs_frequency(unlocked, model=no_model)
        f0 = pllsway.plotting.plot_phase_vs_frequency(unlocked.iloc[:0], model=MODEL)
        f3 = pllsway.plotting.plot_smoothed_frequency([])
    for fig, why in ((f7, "lambda needs F_q and A_f"), (f8, "no locked trial"),
                     (f9, "no locked trial"), (f0, "no trials"), (f3, "no simulation")):
        assert why in " ".join(texts(fig)), texts(fig)
        assert not fig.axes[0].lines  # a panel with a reason, not empty axes
    # unlocked trials are still drawn (hollow), and the missing model is said
    assert "no eq. 15 curve: tau_d_s, f_q_hz, A_f undetermined" in " ".join(
        " ".join(t.split()) for t in texts(f5))
    legend = [t.get_text() for t in f5.axes[0].get_legend().get_texts()]
    assert not any("eq. 15" in t for t in legend)  # no legend entry without a curve
    for fig in (f5, f7, f8, f9):
        no_nan_text(fig)


def test_tilt_trials_are_in_degrees_and_units_never_share_an_axis():
    tilt = trials_frame([0.1, 0.2, 0.4], [1.0, 2.0, 3.0], [True] * 3, unit="deg",
                        subject="t")
    f8 = pllsway.plotting.plot_gain(tilt)
    assert f8.axes[0].get_ylabel().endswith("(mm/deg)")
    f9 = pllsway.plotting.plot_residual_phase(tilt, {"t": 0.1})
    assert f9.axes[0].get_xlabel() == "platform amplitude A (deg)"
    both = pd.concat([tilt, trials_frame([0.5, 0.75], [1.0, 1.2], [True, True])],
                     ignore_index=True)
    f8 = pllsway.plotting.plot_gain(both)
    assert {ax.get_ylabel().split()[-1] for ax in f8.axes} == {"(mm/deg)", "(mm/mm)"}
    assert set(f8.stats) == {"mm", "deg"}


def test_cohort_figures_have_their_series_and_r2(fit):
    trials = fit.trials
    locked = trials[trials["locked"]]
    # the model values (and lambda, which needs the model) of the subjects whose model the
    # adequacy verdict keeps (docs/figures.md); the measured values of all
    kept = [sid for sid, sf in fit.subjects.items()
            if sf.record["adequacy"]["verdict"] in ("adequate", "indistinguishable")]
    assert 0 < len(kept) < len(fit.subjects)  # the demo has both
    modelled = locked[locked["subject"].isin(kept)]
    f7 = pllsway.plotting.plot_phase_vs_lambda(fit)
    ax = f7.axes[0]
    assert [ln.get_marker() for ln in markers(ax)] == ["o", "x"]  # data and model points
    for label, col in (("CoP", "theta_deg"), ("PLL", "theta_model_deg")):
        ok = np.isfinite(modelled["lambda"]) & np.isfinite(modelled[col])
        ref = stats.linregress(modelled["lambda"][ok], modelled[col][ok])
        assert f7.stats[label][2] == pytest.approx(ref.rvalue ** 2, rel=1e-9)
    # the paper's A_f rule puts each subject's lowest locked trial at lambda = -sin 45 deg
    n_design = int(np.sum(np.abs(modelled["lambda"] + np.sin(np.pi / 4)) < 1e-6))
    assert n_design >= 2 and any(f"{n_design} trials placed there by the A_f rule" in t
                                 for t in texts(f7))
    assert "(eq. 29, dimensionless)" in ax.get_xlabel()
    f8 = pllsway.plotting.plot_gain(fit)
    ok = np.isfinite(modelled["B_model_mm"])
    ref = stats.linregress(modelled["f_platform_hz"][ok],
                           (modelled["B_model_mm"] / modelled["A_platform_mm"])[ok])
    assert f8.stats["PLL"][2] == pytest.approx(ref.rvalue ** 2, rel=1e-9)
    assert f8.axes[0].get_ylabel().endswith("(mm/mm)")
    for fig in (f7, f8):
        no_nan_text(fig)


def test_fig9_takes_its_frequencies_from_the_data():
    df = pd.concat([trials_frame([0.2] * 3 + [0.3] * 3 + [0.45], [1, 2, 3, 1, 2, 3, 2],
                                 [True] * 7, subject="a")], ignore_index=True)
    fig = pllsway.plotting.plot_residual_phase(df, {"a": 0.1})
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert set(fig.stats) == {0.2, 0.3}
    assert any(lb.startswith("0.2 Hz (3 trials)") for lb in labels)
    assert any("one trial (1)" in lb for lb in labels)  # 0.45 Hz, drawn and counted
    assert not any("0.5" in lb or "0.75" in lb for lb in labels)
    # the fitted line of 0.2 Hz is that of scipy through the residual phases
    res = (df["theta_deg"] + 360 * df["f_platform_hz"] * 0.1 + 180) % 360 - 180
    sel = df["f_platform_hz"] == 0.2
    ref = stats.linregress(df.loc[sel, "A_platform_mm"], res[sel])
    assert fig.stats[0.2][0] == pytest.approx(ref.slope, rel=1e-9)
    assert fig.axes[0].get_xlabel() == "platform amplitude A (mm)"
    no_nan_text(fig)


def test_fig1_shows_a_window_of_a_few_cycles_and_the_whole_record():
    t = np.arange(12000) / FS
    u = np.sin(2 * np.pi * 0.5 * t)
    y = 2 * np.cos(2 * np.pi * 0.5 * t) + 0.01 * t
    fig = pllsway.plotting.plot_extraction(t, u, y, extract_sinusoid(u, FS, band=(0.05, 5)),
                                           extract_sinusoid(y, FS), platform_unit="deg")
    cop_ax, plat_ax, overview = fig.axes
    span = np.ptp(cop_ax.lines[0].get_xdata())
    assert span == pytest.approx(4 / 0.5, abs=0.02)  # four platform cycles
    assert np.ptp(overview.get_xlim()) == pytest.approx(t[-1])  # the whole record
    assert cop_ax.get_ylabel() == "CoP (mm)" and plat_ax.get_ylabel() == "platform (deg)"
    labels = [ln.get_label() for ln in cop_ax.lines + plat_ax.lines]
    assert any(r"$\rho_{max}$ = 1.00" in lb and "0.5 Hz" in lb for lb in labels)
    colours = {ln.get_color() for ln in cop_ax.lines + plat_ax.lines}
    assert len(colours) == 4  # raw and sinusoid of each signal, all distinct
    assert [len(cop_ax.lines), len(plat_ax.lines)] == [2, 2]
    no_nan_text(fig)


def test_fig3_names_trials_by_frequency_and_fig10_states_its_stimulus():
    t = np.arange(3000) / FS
    sims = [(f, MODEL.simulate(np.sin(2 * np.pi * f * t), FS)) for f in (0.5, 0.7)]
    fig = pllsway.plotting.plot_smoothed_frequency(sims)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["model on the platform at 0.5 Hz", "dotted: its platform frequency",
                      "model on the platform at 0.7 Hz"]
    assert "(simulated)" in fig.axes[0].get_title()
    assert fig.axes[0].get_ylabel() == "smoothed frequency F (Hz)"
    resp = dual_frequency_response(MODEL, duration_s=100)
    ax = pllsway.plotting.plot_dual_frequency(resp).axes[0]
    assert f"A = {resp.amplitude:g} mm each" in ax.get_title()
    assert ax.get_xlabel() == "frequency (Hz)" and ax.get_ylabel().endswith("(mm$^2$/Hz)")
    no_nan_text(ax.figure)
    no_nan_text(fig)
    lo, hi = ax.get_ylim()
    assert lo >= hi * 1e-6  # the log axis shows what matters, not 1e-8 of the peak
    assert len(curves(ax)) == 3


def test_capture_map_shows_units_trials_and_a_distinct_no_lock():
    cmap = capture_map(MODEL, np.linspace(0.2, 1.0, 9), np.linspace(0.25, 2.0, 3),
                       duration_s=20)
    trials = pd.DataFrame({"f_platform_hz": [0.5, 0.7, 0.95], "A_platform_deg": [1.0, 1.2, 0.4],
                           "locked": ["True", "True", "False"]})
    fig = pllsway.plotting.plot_capture_map(cmap, trials=trials)
    ax = fig.axes[0]
    assert ax.get_ylabel() == "platform amplitude A (deg)"
    pts = markers(ax)
    np.testing.assert_array_equal(pts[0].get_xdata(), [0.5, 0.7])
    np.testing.assert_array_equal(pts[1].get_ydata(), [0.4])
    assert pts[1].get_markerfacecolor() == "none"
    # no lock is hatched (no phase colour is), and the legend says so
    assert any(p.get_hatch() for p in ax.patches)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "no lock (simulated)" in labels and "trial, not locked (1)" in labels
    assert fig.axes[1].get_ylabel().endswith("(deg)")  # the colour bar
    assert ax.get_xlabel() == "platform frequency (Hz)"
    no_nan_text(fig)


def test_a_capture_map_of_one_amplitude_draws_its_row_without_a_warning():
    """One amplitude (or one repeated) set identical y limits: matplotlib printed a
    UserWarning on stderr (an error here: the suite turns warnings into errors)."""
    for amps in ([1.0], [1.0, 1.0, 1.0]):
        cmap = capture_map(MODEL, np.linspace(0.4, 0.9, 6), amps, duration_s=20)
        ax = pllsway.plotting.plot_capture_map(cmap).axes[0]
        assert ax.get_ylim() == (0.5, 1.5)


def test_figure_files_are_300_dpi_reproducible_and_one_pdf():
    from PIL import Image

    from pllsway.app.figstyle import DEFAULT_DPI, figure_bytes, pdf_bytes

    def draw():
        return pllsway.plotting.plot_dual_frequency(dual_frequency_response(MODEL,
                                                                            duration_s=60))

    assert DEFAULT_DPI == 300
    fig = draw()
    png = figure_bytes(fig, "png")
    w, h = Image.open(io.BytesIO(png)).size
    assert (w, h) == (round(fig.get_figwidth() * 300), round(fig.get_figheight() * 300))
    svgs = [figure_bytes(draw(), "svg") for _ in range(2)]
    assert svgs[0] == svgs[1] and b"<dc:date>" not in svgs[0]
    assert figure_bytes(draw(), "png") == png
    pdfs = [pdf_bytes([draw(), draw(), draw()]) for _ in range(2)]
    assert pdfs[0] == pdfs[1] and pdfs[0].startswith(b"%PDF")
    assert len(re.findall(rb"/Type /Page\b", pdfs[0])) == 3


def _hidden_points(fig) -> list:
    """The data points (markers) of each axes of `fig` that its legend's box covers."""
    fig.canvas.draw()
    hidden = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        box = leg.get_window_extent()
        for ln in markers(ax):
            xy = ax.transData.transform(np.column_stack([ln.get_xdata(), ln.get_ydata()]))
            xy = xy[np.isfinite(xy).all(axis=1)]
            hidden += [(ln.get_label(), tuple(p)) for p in xy if box.contains(*p)]
    return hidden


def test_no_legend_hides_a_data_point(fit):
    # on the demo, S3's Fig. 5 legend covered its curves and Fig. 9's a trial: legends
    # now stand beside the axes
    figs = [fit.subjects["S3"].plot_phase(), fit.subjects["S3"].plot_amplitude(),
            pllsway.plotting.plot_phase_vs_lambda(fit), pllsway.plotting.plot_gain(fit),
            pllsway.plotting.plot_residual_phase(fit)]
    for fig in figs:
        assert _hidden_points(fig) == [], fig.axes[0].get_title()
