"""Figures of the paper (Fig. 1, 3, 5-10) and the capture-range map.

Every function takes results (and ``ax=None``) and returns the matplotlib Figure. Trial
tables are the rows of trials.csv (dicts or a pandas DataFrame with those columns) and
may hold a ``subject`` column for the cohort figures. Plot functions never simulate: the
results they draw come from the model and fit layers. matplotlib is imported here and by
the report; the backend is left to the caller (the command line picks Agg, a notebook keeps
its own).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..model.analytic import delay_corrected_phase_deg, hold_in_halfwidth_hz
from ..study.stats import linear_fit

__all__ = ["plot_simulation", "plot_extraction", "plot_smoothed_frequency",
           "plot_phase_vs_frequency",
           "plot_amplitude_vs_frequency", "plot_phase_vs_lambda", "plot_gain",
           "plot_residual_phase", "plot_dual_frequency", "plot_capture_map", "locked_mask",
           "amplitude_column", "figure_bytes"]


def _axes(ax, size=(6.4, 4.0)):
    if ax is None:
        fig, ax = plt.subplots(figsize=size, layout="constrained")
    return ax.figure, ax


def _frame(trials) -> pd.DataFrame:
    """A trials table from what a user has at hand: a DataFrame or rows of trials.csv, a fit
    (`SubjectFit`, `CohortFit`: their ``trials``) or a `SubjectEstimate`."""
    if isinstance(trials, pd.DataFrame):
        return trials
    if isinstance(getattr(trials, "trials", None), pd.DataFrame):
        return trials.trials
    if hasattr(trials, "trial_rows"):
        return pd.DataFrame(trials.trial_rows())
    rows = list(trials)
    if rows and not isinstance(rows[0], dict):
        raise TypeError(f"trials must be a fit (SubjectFit, CohortFit), a trials.csv DataFrame "
                        f"or its rows, not a list of {type(rows[0]).__name__}")
    return pd.DataFrame(rows)


def locked_mask(df) -> np.ndarray:
    """The trials that locked, as a bool array (trials.csv writes the flag as text)."""
    col = df["locked"]
    if col.dtype != bool:
        col = col.astype(str).str.lower() == "true"
    return col.to_numpy()


def _locked(df):
    df = _frame(df)
    return df[locked_mask(df)]


def amplitude_column(trials) -> str:
    """The platform-amplitude column of trials.csv: ``A_platform_mm`` or ``A_platform_deg``."""
    return next(c for c in _frame(trials).columns if c.startswith("A_platform_"))


def plot_simulation(result, ax=None):
    """A simulation (`SimulationResult`): platform and model CoP, and F(t) on a second axis."""
    fig, ax = _axes(ax, (7.5, 3.6))
    ax.plot(result.time, result.u, lw=0.8, color="0.5", label="platform u")
    ax.plot(result.time, result.cop, lw=1.0, color="C0", label="model CoP (mm)")
    ax.set(xlabel="time (s)", ylabel="platform, CoP", title="PLL model simulation")
    right = ax.twinx()
    right.plot(result.time, result.F, lw=1.0, color="C1", label="F(t) (Hz)")
    right.set_ylabel("smoothed frequency F (Hz)")
    lines = ax.get_lines() + right.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="upper right")
    return fig


def plot_extraction(time_s, platform, cop, platform_sinusoid, cop_sinusoid, ax=None):
    """Fig. 1: CoP and platform with their extracted sinusoids; rho_max in the legend."""
    fig, ax = _axes(ax, (7.5, 3.6))
    ax.plot(time_s, cop - np.mean(cop), lw=0.6, color="0.6", label="CoP")
    ax.plot(time_s, cop_sinusoid.waveform(len(time_s)), lw=1.8, color="C0",
            label=f"CoP sinusoid ({cop_sinusoid.rho:.2f})")
    ax.plot(time_s, platform - np.mean(platform), lw=0.6, color="C3", alpha=0.5,
            label="platform")
    ax.plot(time_s, platform_sinusoid.waveform(len(time_s)), lw=1.8, color="C1",
            label=f"platform sinusoid ({platform_sinusoid.rho:.2f})")
    ax.set(xlabel="time (s)", ylabel="displacement (mm)",
           title="Extracted sinusoids (peak correlation in brackets)")
    ax.legend(fontsize=7, ncols=2, loc="upper right")
    return fig


def plot_smoothed_frequency(results, ax=None):
    """Fig. 3: F(t) = x_F / 2 pi for simulations given as (label, SimulationResult) pairs."""
    fig, ax = _axes(ax)
    for label, r in results:
        ax.plot(r.time, r.F, lw=1.0, label=str(label))
    ax.set(xlabel="time (s)", ylabel="F (Hz)", title="Smoothed PLL frequency")
    ax.legend(fontsize=7)
    return fig


def _data_and_model(trials, data_col, model_col, ylabel, title, ax):
    """Locked trials' measured and model values against platform frequency."""
    fig, ax = _axes(ax)
    df = _locked(_frame(trials)).sort_values("f_platform_hz")
    ax.plot(df["f_platform_hz"], df[data_col], "o", label="CoP")
    ax.plot(df["f_platform_hz"], df[model_col], "s-", mfc="none", label="PLL model")
    ax.set(xlabel="platform frequency (Hz)", ylabel=ylabel, title=title)
    ax.legend(fontsize=8)
    return fig


def plot_phase_vs_frequency(trials, ax=None):
    """Fig. 5: measured and model phase shift against platform frequency (locked trials)."""
    return _data_and_model(trials, "theta_deg", "theta_model_deg", "phase shift (deg)",
                           "Phase shift", ax)


def plot_amplitude_vs_frequency(trials, ax=None):
    """Fig. 6: measured and model amplitude against platform frequency (locked trials)."""
    return _data_and_model(trials, "B_mm", "B_model_mm", "amplitude (mm)",
                           "Amplitude of the sinusoidal component", ax)


def _scatter_with_lines(ax, x, ys, labels):
    stats = {}
    for (y, label, marker) in zip(ys, labels, ("o", "s")):
        slope, icpt, r2 = linear_fit(x, y)
        stats[label] = (slope, icpt, r2)
        line = ax.plot(x, y, marker, mfc="none" if marker == "s" else None, ls="none",
                       label=label)[0]
        if not np.isfinite(slope):  # no two points to fit a line through
            continue
        xs = np.linspace(np.nanmin(x), np.nanmax(x), 2)
        ax.plot(xs, slope * xs + icpt, color=line.get_color(),
                label=f"{label} fit, r$^2$ = {r2:.2f}")
    ax.legend(fontsize=7)
    return stats


def plot_phase_vs_lambda(trials, ax=None):
    """Fig. 7: phase shift of data and model against the normalised frequency lambda."""
    fig, ax = _axes(ax)
    df = _locked(_frame(trials))
    fig.stats = _scatter_with_lines(ax, df["lambda"].to_numpy(float),
                                    [df["theta_deg"].to_numpy(float),
                                     df["theta_model_deg"].to_numpy(float)],
                                    ["CoP", "PLL"])
    ax.set(xlabel=r"normalised frequency $\lambda$ (eq. 29)", ylabel="phase shift (deg)",
           title="Phase shift against normalised frequency")
    return fig


def plot_gain(trials, ax=None):
    """Fig. 8: amplitude gain B/A of data and model against platform frequency."""
    fig, ax = _axes(ax)
    df = _locked(_frame(trials))
    A = df[amplitude_column(df)].to_numpy(float)
    f = df["f_platform_hz"].to_numpy(float)
    fig.stats = _scatter_with_lines(ax, f, [df["B_mm"].to_numpy(float) / A,
                                            df["B_model_mm"].to_numpy(float) / A],
                                    ["CoP", "PLL"])
    ax.set(xlabel="platform frequency (Hz)", ylabel=r"gain $\gamma = B/A$",
           title="Amplitude gain")
    return fig


def plot_residual_phase(trials, tau_d_by_subject: dict | None = None, freqs_hz=(0.5, 0.75),
                        ax=None, tol_hz=0.01):
    """Fig. 9: residual phase theta + omega tau_d against platform amplitude, per frequency.

    Parameters
    ----------
    trials : CohortFit or DataFrame
        Every subject's trials, with a ``subject`` column.
    tau_d_by_subject : dict, optional
        tau_d of each subject, s (default: the CohortFit's table).
    """
    if tau_d_by_subject is None:
        table = getattr(trials, "table", None)
        if table is None:
            raise TypeError("tau_d_by_subject is needed unless trials is a CohortFit")
        tau_d_by_subject = table["tau_d_s"].to_dict()
    fig, ax = _axes(ax)
    df = _locked(_frame(trials))
    A_col = amplitude_column(df)
    fig.stats = {}
    for k, f0 in enumerate(freqs_hz):
        sel = df[np.abs(df["f_platform_hz"].astype(float) - f0) < tol_hz]
        tau = sel["subject"].map(tau_d_by_subject).astype(float).to_numpy()
        res = delay_corrected_phase_deg(sel["theta_deg"].to_numpy(float),
                                        sel["f_platform_hz"].to_numpy(float), tau)
        A = sel[A_col].to_numpy(float)
        slope, icpt, r2 = linear_fit(A, res)
        fig.stats[f0] = (slope, icpt, r2)
        pts = ax.plot(A, res, "os"[k % 2], ls="none", label=f"F = {f0:g} Hz")[0]
        if np.isfinite(slope):
            xs = np.linspace(np.nanmin(A), np.nanmax(A), 2)
            ax.plot(xs, slope * xs + icpt, color=pts.get_color(), label=f"{f0:g} Hz fit")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set(xlabel="platform amplitude", ylabel="residual phase (deg)",
           title=r"Residual phase $\theta + \omega\tau_d$ (observations C, D)")
    ax.legend(fontsize=7)
    return fig


def plot_dual_frequency(response, ax=None):
    """Fig. 10: Welch PSD of a model's response to single and dual inputs.

    Parameters
    ----------
    response : DualFrequencyResponse
        From `pllsway.model.dual.dual_frequency_response`.
    ax : matplotlib Axes, optional
    """
    fig, ax = _axes(ax)
    for label, p in response.psd.items():
        ax.semilogy(response.freqs_hz, p, label=label)
    ax.set(xlim=(0, 2), xlabel="frequency (Hz)", ylabel="PSD (mm$^2$/Hz)",
           title="Single- and dual-frequency responses (no superposition)")
    ax.legend(fontsize=8)
    return fig


def figure_bytes(fig, fmt: str, dpi: int = 110) -> bytes:
    """The figure as PNG or SVG bytes, the same for the same figure on every run.

    Matplotlib stamps SVGs with the date and random element ids and PNGs with its version;
    those are left out (or fixed), so figure files are reproducible like the data files.
    """
    import io

    import matplotlib as mpl

    buf = io.BytesIO()
    meta = {"Date": None} if fmt == "svg" else {"Software": None}
    with mpl.rc_context({"svg.hashsalt": "pllsway"}):
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=meta)
    return buf.getvalue()


def plot_capture_map(cmap, ax=None, trials=None):
    """Capture-range map: steady phase where the model locks, eq. 16's hold-in edges.

    Parameters
    ----------
    cmap : CaptureMap
        From `pllsway.model.capture.capture_map`.
    ax : matplotlib Axes, optional
    trials : DataFrame, optional
        A subject's trials.csv: each trial is drawn at its platform frequency and amplitude,
        filled where the data locked, open where they did not, so the model's predicted
        lock region can be compared with what was measured.
    """
    fig, ax = _axes(ax)
    F, A = cmap.freqs_hz, cmap.amplitudes
    th = np.ma.masked_invalid(cmap.theta_deg)
    mesh = ax.pcolormesh(F, A, th, shading="nearest", cmap="twilight", vmin=-180, vmax=180)
    fig.colorbar(mesh, ax=ax, label="steady-state phase (deg)")
    a = np.linspace(A.min(), A.max(), 100)
    half = hold_in_halfwidth_hz(a, cmap.A_f)
    ax.plot(cmap.f_q_hz - half, a, "k--", lw=1, label="hold-in edge (eq. 16)")
    ax.plot(cmap.f_q_hz + half, a, "k--", lw=1)
    ax.set(xlim=(F.min(), F.max()), xlabel="platform frequency (Hz)",
           ylabel="platform amplitude", title="Where the model locks (grey: no lock)")
    trials = None if trials is None else _frame(trials)
    if trials is not None and len(trials):
        amp_col = amplitude_column(trials)
        locked = locked_mask(trials)
        for mask, face, label in ((locked, "k", "trial, locked"),
                                  (~locked, "none", "trial, not locked")):
            if mask.any():
                ax.plot(trials.loc[mask, "f_platform_hz"], trials.loc[mask, amp_col], "o",
                        mfc=face, mec="k", ms=6, ls="none", label=label)
    ax.set_facecolor("0.85")
    ax.legend(fontsize=7, loc="upper right")
    return fig
