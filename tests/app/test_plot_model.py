"""`pllsway.app.plot_model`: Fig. 10 draws the PSDs it is given, labelled by input, with
the platform frequencies marked and the amplitude in the platform's unit; the capture map
draws the grid's phases (NaN where the model did not lock), eq. 16's hold-in edges
f_q +- A A_f / (4 pi) written out here, the trials, a count of the grid points that slip
inside the edges, and a unit and title from its arguments. Results are built in memory."""

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from pllsway.app.plot_model import plot_capture_map, plot_dual_frequency
from pllsway.model.capture import CaptureMap
from pllsway.model.dual import DualFrequencyResponse

matplotlib.use("Agg")

F = np.linspace(0.3, 0.9, 7)
A = np.array([1.0, 2.0, 3.0])
F_Q, A_F = 0.6, 2.0


def capture(slip=None):
    """A map that locks exactly inside eq. 16's edges, except the grid point `slip`."""
    inside = np.abs(F[None, :] - F_Q) <= A[:, None] * A_F / (4 * np.pi)
    locked = inside.copy()
    if slip is not None:
        locked[slip] = False
    theta = np.where(locked, -30.0 * (F[None, :] - F_Q) / 0.1 - A[:, None], np.nan)
    return CaptureMap(freqs_hz=F, amplitudes=A, locked=locked, theta_deg=theta,
                      mean_freq_hz=np.where(locked, F[None, :], F_Q), f_q_hz=F_Q, A_f=A_F,
                      tau_d_s=0.1)


def response():
    f = np.linspace(0, 5, 501)
    peak = {k: 1.0 / (1 + ((f - f0) / 0.02) ** 2) for k, f0 in (("0.5 Hz", 0.5),
                                                                   ("0.9 Hz", 0.9))}
    psd = {**{k: s * h for (k, s), h in zip(peak.items(), (2.0, 1.0))},
           "dual": peak["0.5 Hz"] + 0.5 * peak["0.9 Hz"]}
    return DualFrequencyResponse(freqs_hz=f, psd=psd, f1_hz=0.5, f2_hz=0.9, amplitude=1.5)


def test_fig10_draws_each_psd_labelled_by_its_input():
    r = response()
    fig, ax = plt.subplots()
    assert plot_dual_frequency(r, ax=ax, unit="deg") is fig
    psds = [ln for ln in ax.lines if len(ln.get_xdata()) > 2]
    assert [ln.get_label() for ln in psds] == ["platform at 0.5 Hz", "platform at 0.9 Hz",
                                              "both (0.5 + 0.9 Hz)"]
    for line, p in zip(psds, r.psd.values()):
        np.testing.assert_array_equal(line.get_xydata(), np.column_stack([r.freqs_hz, p]))
    assert ax.get_yscale() == "log"
    assert "A = 1.5 deg each" in ax.get_title()
    assert ax.get_ylabel() == r"PSD of the model CoP (mm$^2$/Hz)"  # CoP is mm on any platform
    marks = [ln for ln in ax.lines if len(ln.get_xdata()) == 2]
    assert sorted(set(m.get_xdata()[0] for m in marks)) == [0.5, 0.9]
    # every peak is inside the axes
    lo, hi = ax.get_ylim()
    assert hi > 2.0 and lo < min(np.max(p) for p in r.psd.values())


def test_capture_map_draws_the_grid_phases_and_masks_no_lock():
    cmap = capture()
    fig, ax = plt.subplots()
    assert plot_capture_map(cmap, ax=ax) is fig
    (mesh,) = ax.collections
    got = mesh.get_array()
    assert got.shape == (3, 7)
    np.testing.assert_array_equal(np.ma.getmaskarray(got), ~cmap.locked)
    np.testing.assert_array_equal(got.compressed(), cmap.theta_deg[cmap.locked])
    assert mesh.get_clim() == (-180, 180)  # the whole cycle, so colour means one phase
    assert ax.get_xlim() == (0.3, 0.9) and ax.get_ylim() == (1.0, 3.0)


def test_capture_map_edges_are_eq16():
    ax = plot_capture_map(capture()).axes[0]
    left, right = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    a = left.get_ydata()
    assert a.min() == 1.0 and a.max() == 3.0
    half = a * A_F / (4 * np.pi)  # eq. 16: |omega - omega_q| <= A A_f / 2, in Hz
    np.testing.assert_allclose(left.get_xdata(), F_Q - half, rtol=1e-14)
    np.testing.assert_allclose(right.get_xdata(), F_Q + half, rtol=1e-14)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels.count("hold-in edge (eq. 16)") == 1 and "no lock (simulated)" in labels


def test_capture_map_counts_slips_inside_the_edges():
    assert not plot_capture_map(capture()).axes[0].texts
    ax = plot_capture_map(capture(slip=(2, 3))).axes[0]  # A = 3 at F_q: inside the edges
    (note,) = ax.texts
    assert note.get_text().startswith("1 grid point(s) inside the hold-in edges do not lock")


def test_capture_map_unit_and_title_come_from_the_arguments():
    fig = plot_capture_map(capture(), unit="deg", who="subject S1, method paper")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_ylabel() == "platform amplitude A (deg)"
    assert ax.get_title() == "subject S1, method paper: where the model locks (F_q = 0.6 Hz)"
    ax = plot_capture_map(capture()).axes[0]
    assert ax.get_ylabel() == "platform amplitude A (mm)"  # no trials: mm
    assert ax.get_title() == "Where the model locks (F_q = 0.6 Hz)"


def test_capture_map_draws_the_trials_where_they_were_measured():
    tr = pd.DataFrame({"f_platform_hz": [0.4, 0.6, 0.85], "A_platform_mm": [1.0, 2.5, 1.5],
                       "locked": [True, True, False]}, index=[10, 11, 12])
    ax = plot_capture_map(capture(), trials=tr).axes[0]
    (done,) = [ln for ln in ax.lines if ln.get_label() == "trial, locked (2)"]
    (missed,) = [ln for ln in ax.lines if ln.get_label() == "trial, not locked (1)"]
    np.testing.assert_array_equal(done.get_xydata(), [[0.4, 1.0], [0.6, 2.5]])
    np.testing.assert_array_equal(missed.get_xydata(), [[0.85, 1.5]])
    assert missed.get_markerfacecolor() == "none"
    assert ax.get_ylabel() == "platform amplitude A (mm)"


@pytest.mark.parametrize("amplitudes", [[2.0], [2.0, 2.0]])
def test_capture_map_of_one_amplitude_shows_its_row(amplitudes):
    a = np.array(amplitudes)
    locked = np.ones((a.size, F.size), bool)
    cmap = CaptureMap(freqs_hz=F, amplitudes=a, locked=locked,
                      theta_deg=np.zeros((a.size, F.size)),
                      mean_freq_hz=np.tile(F, (a.size, 1)), f_q_hz=F_Q, A_f=10.0, tau_d_s=0.0)
    ax = plot_capture_map(cmap).axes[0]
    assert ax.get_ylim() == (1.0, 3.0)  # half the amplitude either side


def test_trials_off_the_map_are_not_counted_as_drawn():
    """A trial at 3.9 deg on a 1-3 grid is not on the map: the legend counts the trials it
    draws and says how many it left off."""
    tr = pd.DataFrame({"f_platform_hz": [0.4, 0.6, 0.6], "A_platform_mm": [1.0, 2.5, 3.9],
                       "locked": [True, True, True]})
    ax = plot_capture_map(capture(), trials=tr).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "trial, locked (2)" in labels
    assert "1 trial(s) off the map's grid, not drawn" in labels
