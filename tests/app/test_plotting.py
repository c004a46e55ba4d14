"""The figures: cohort and subject figures' series and r2 against scipy, the capture map with
the measured trials, reproducible figure files."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from pllsway import PLLModel, extract_sinusoid
from pllsway.model.capture import capture_map
from pllsway.model.dual import dual_frequency_response

FS = 100.0


@pytest.fixture(scope="module")
def demo_trials(demo_fit):
    """Every trial of the demo fit (trials.csv of each subject), with its subject."""
    frames = []
    for sub in sorted((demo_fit / "fit").iterdir()):
        if (sub / "trials.csv").is_file():
            df = pd.read_csv(sub / "trials.csv")
            df["subject"] = sub.name
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def n_series(fig):
    ax = fig.axes[0]
    return len(ax.lines) + len(ax.collections)


def test_cohort_figures_have_their_series_and_r2(demo_trials):
    from pllsway.app import plotting

    trials = demo_trials
    locked = trials[trials["locked"]]
    f7 = plotting.plot_phase_vs_lambda(trials)
    assert len(f7.axes[0].lines) == 4  # data and model points, and their two lines
    for label, col in (("CoP", "theta_deg"), ("PLL", "theta_model_deg")):
        ok = np.isfinite(locked["lambda"]) & np.isfinite(locked[col])
        ref = stats.linregress(locked["lambda"][ok], locked[col][ok])
        assert f7.stats[label][2] == pytest.approx(ref.rvalue ** 2, rel=1e-9)
    f8 = plotting.plot_gain(trials)
    assert len(f8.axes[0].lines) == 4
    ok = np.isfinite(locked["B_model_mm"])
    ref = stats.linregress(locked["f_platform_hz"][ok],
                           (locked["B_model_mm"] / locked["A_platform_mm"])[ok])
    assert f8.stats["PLL"][2] == pytest.approx(ref.rvalue ** 2, rel=1e-9)
    taus = {s: 0.25 for s in trials["subject"].unique()}
    f9 = plotting.plot_residual_phase(trials, taus)
    assert set(f9.stats) == {0.5, 0.75}
    assert len(f9.axes[0].lines) == 5  # two point sets, two fit lines, the zero line


def test_subject_figures(demo_trials):
    from pllsway.app import plotting

    trials = demo_trials
    one = trials[trials["subject"] == "S1"]
    assert n_series(plotting.plot_phase_vs_frequency(one)) == 2
    assert n_series(plotting.plot_amplitude_vs_frequency(one)) == 2
    t = np.arange(3000) / FS
    u = np.sin(2 * np.pi * 0.5 * t)
    y = 2 * np.cos(2 * np.pi * 0.5 * t) + 0.1 * t
    f1 = plotting.plot_extraction(t, u, y, extract_sinusoid(u, FS, band=(0.05, 5)),
                                  extract_sinusoid(y, FS))
    labels = [ln.get_label() for ln in f1.axes[0].lines]
    assert len(labels) == 4 and any("(1.00)" in lb for lb in labels)  # rho in the legend
    m = PLLModel(tau_d_s=0.18, f_q_hz=0.62, A_q_mm=0.6, phi_q_rad=0, tau_f_s=0.19, A_f=2.9,
                 g=(0, 0, 0))
    f3 = plotting.plot_smoothed_frequency([("a", m.simulate(u, FS)), ("b", m.simulate(u, FS))])
    assert len(f3.axes[0].lines) == 2
    dual = plotting.plot_dual_frequency(dual_frequency_response(m, duration_s=100))
    assert len(dual.axes[0].lines) == 3


def test_capture_map_shows_the_measured_trials():
    from pllsway.app import plotting

    m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                 g=(1.0, 0.0, 0.0))
    cmap = capture_map(m, np.linspace(0.2, 1.0, 9), np.linspace(0.25, 2.0, 3), duration_s=20)
    trials = pd.DataFrame({"f_platform_hz": [0.5, 0.7, 0.95], "A_platform_mm": [1.0, 1.2, 0.4],
                           "locked": ["True", "True", "False"]})
    ax = plotting.plot_capture_map(cmap, trials=trials).axes[0]
    # two hold-in edges, then the locked trials (filled) and the one that did not lock (open)
    assert len(ax.lines) == 4
    locked, unlocked = ax.lines[2], ax.lines[3]
    np.testing.assert_array_equal(locked.get_xdata(), [0.5, 0.7])
    np.testing.assert_array_equal(unlocked.get_ydata(), [0.4])
    assert unlocked.get_markerfacecolor() == "none"


def test_figure_files_are_reproducible():
    from pllsway.app import plotting

    m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                 g=(1.0, 0.0, 0.0))
    svgs = [plotting.figure_bytes(plotting.plot_dual_frequency(
        dual_frequency_response(m, duration_s=60)), "svg") for _ in range(2)]
    pngs = [plotting.figure_bytes(plotting.plot_dual_frequency(
        dual_frequency_response(m, duration_s=60)), "png") for _ in range(2)]
    # matplotlib would stamp the date and draw random element ids: reruns would differ
    assert svgs[0] == svgs[1] and b"<dc:date>" not in svgs[0]
    assert pngs[0] == pngs[1] and pngs[0][:8] == b"\x89PNG\r\n\x1a\n"
