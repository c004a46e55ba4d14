"""A subject's figures: Fig. 1 (extraction), Fig. 3 (smoothed frequency), Fig. 5 and 6
(phase and amplitude against frequency, with eq. 15 and eq. 23), and a simulation.

The conventions every figure follows are in `pllsway.app.plotting`.
"""

from __future__ import annotations

import re

import matplotlib.pyplot as plt
import numpy as np

from .._phase import wrap_deg
from ..model.analytic import edge_lock_phase, hold_in_halfwidth_hz
from ..model.pll import amplitude_gain
from ..study.inclusion import model_kept
from .figstyle import (
    COLORS,
    SERIES_COLORS,
    WIDE,
    empty_panel,
    new_axes,
    side_legend,
    side_note,
    unit_label,
)
from .trial_table import (
    locked_mask,
    model_parameters,
    platform_amplitude,
    platform_unit,
    source_label,
    trials_frame,
)

__all__ = ["plot_simulation", "plot_smoothed_frequency", "plot_extraction",
           "plot_phase_vs_frequency", "plot_amplitude_vs_frequency"]


def _titled(what: str, who: str) -> str:
    return f"{what}: {who}" if who else what


def _finite(*values) -> bool:
    return all(v is not None and np.all(np.isfinite(np.asarray(v, float))) for v in values)


def plot_simulation(result, ax=None, unit: str = "mm"):
    """A simulation (`SimulationResult`): platform and model CoP, and F(t) on a second axis.

    Parameters
    ----------
    result : SimulationResult
    ax : matplotlib Axes, optional
    unit : str, optional
        The platform's unit, "mm" or "deg".
    """
    fig, ax = new_axes(ax, (7.5, 3.6))
    ax.plot(result.time, result.u, lw=0.8, color=COLORS["platform"],
            label=f"platform u ({unit_label(unit)})")
    ax.plot(result.time, result.cop, lw=1.0, color=COLORS["cop"], label="model CoP (mm)")
    ax.set(xlabel="time (s)", ylabel=f"platform ({unit_label(unit)}), CoP (mm)",
           title="PLL model simulation")
    right = ax.twinx()
    right.plot(result.time, result.F, lw=1.0, color=COLORS["green"], label="F(t) (Hz)")
    right.set_ylabel("smoothed frequency F (Hz)")
    lines = ax.get_lines() + right.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="upper right")
    return fig


def plot_smoothed_frequency(results, ax=None, title: str | None = None):
    """Fig. 3: F(t) = x_F / 2 pi for simulations given as (label, SimulationResult) pairs.

    Labels that are numbers are read as the platform frequency, Hz.
    """
    fig, ax = new_axes(ax)
    results = list(results)
    if not results:
        return empty_panel(ax, title or "Smoothed PLL frequency", "no simulation to draw")
    # labels in order (subject S2 before S10), each series its own colour and, once the
    # palette is used up, its own line style: no two series look alike
    results = sorted(results, key=lambda lr: (isinstance(lr[0], str), _natural(lr[0])))
    styles = ("-", "--", "-.", ":")
    for k, (label, r) in enumerate(results):
        color = SERIES_COLORS[k % len(SERIES_COLORS)]
        ls = styles[(k // len(SERIES_COLORS)) % len(styles)]
        if isinstance(label, (int, float)):  # a platform frequency: F(t) locks onto it
            ax.plot(r.time, r.F, lw=1.0, color=color, ls=ls,
                    label=f"model on the platform at {label:.3g} Hz")
            ax.axhline(label, color=color, lw=0.6, ls=":",
                       label=None if k else "dotted: its platform frequency")
        else:
            ax.plot(r.time, r.F, lw=1.0, color=color, ls=ls, label=str(label))
    ax.set(xlabel="time (s)", ylabel="smoothed frequency F (Hz)",
           title=title or "Fig. 3: smoothed PLL frequency (simulated)")
    ax.legend(fontsize=7, loc="best", ncols=2 if len(results) > 4 else 1)
    return fig


def _natural(label):
    """A sort key that puts "subject S2" before "subject S10"."""
    if not isinstance(label, str):
        return [(0, float(label), "")]
    return [(0, float(t), "") if t.isdigit() else (1, 0.0, t)
            for t in re.split(r"(\d+)", label) if t]


def _envelope(ax, t, y, color, bins: int = 200):
    """A long record as the band between its minimum and maximum in `bins` time bins (what
    a line of every sample would show at this size, in far fewer points)."""
    if y.size < 2 * bins:
        ax.plot(t, y, lw=0.4, color=color)
        return
    # bins of nearly equal size that cover every sample, the last ones included
    starts = np.linspace(0, y.size, bins + 1).astype(int)[:-1]
    tb = np.add.reduceat(t, starts) / np.diff(np.r_[starts, y.size])
    ax.fill_between(tb, np.minimum.reduceat(y, starts), np.maximum.reduceat(y, starts),
                    color=color, lw=0)


def plot_extraction(time_s, platform, cop, platform_sinusoid, cop_sinusoid, *,
                    platform_unit: str = "mm", cycles: float = 4.0, title: str | None = None,
                    ax=None):
    """Fig. 1: a few cycles of CoP and platform with their extracted sinusoids, and the
    whole record below as an overview with that window marked.

    Parameters
    ----------
    time_s : ndarray
        Sample times, s.
    platform, cop : ndarray
        The records: platform (`platform_unit`) and CoP (mm).
    platform_sinusoid, cop_sinusoid : Sinusoid
        Their sinusoids (eq. 5-10); rho_max is in the legend.
    platform_unit : str, optional
        "mm" (translation) or "deg" (tilt).
    cycles : float, optional
        Platform cycles in the window, from the middle of the record.
    ax : matplotlib Axes, optional
        Draw only the window, CoP on `ax` and the platform on a second y axis.
    """
    t = np.asarray(time_s, float)
    f = platform_sinusoid.freq
    span = cycles / f if f > 0 else t[-1] - t[0]
    t0 = max(t[0], 0.5 * (t[0] + t[-1]) - span / 2)
    win = (t >= t0) & (t <= t0 + span)
    unit = unit_label(platform_unit)
    if ax is None:
        fig, (top, mid, low) = plt.subplots(
            3, 1, figsize=(7.0, 5.0), layout="constrained", height_ratios=(3, 3, 1.1))
    else:
        fig, top, mid, low = ax.figure, ax, ax.twinx(), None
    c, p = cop - np.mean(cop), platform - np.mean(platform)
    top.plot(t[win], c[win], lw=0.8, color=COLORS["cop_raw"], label="CoP")
    top.plot(t[win], cop_sinusoid.waveform(len(t))[win], lw=2.0, color=COLORS["cop"],
             label=f"CoP sinusoid, {cop_sinusoid.freq:.3g} Hz, "
                   rf"$\rho_{{max}}$ = {cop_sinusoid.rho:.2f}")
    mid.plot(t[win], p[win], lw=0.8, color=COLORS["platform_raw"], label="platform")
    mid.plot(t[win], platform_sinusoid.waveform(len(t))[win], lw=2.0, ls="--",
             color=COLORS["platform"],
             label=f"platform sinusoid, {f:.3g} Hz, "
                   rf"$\rho_{{max}}$ = {platform_sinusoid.rho:.2f}")
    top.set(ylabel="CoP (mm)", title=title or f"Fig. 1: extracted sinusoids, {f:.3g} Hz")
    mid.set(ylabel=f"platform ({unit})")
    if low is None:
        lines = top.get_lines() + mid.get_lines()
        top.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="upper right")
        top.set_xlabel("time (s)")
        return fig
    for a in (top, mid):
        a.legend(fontsize=7, loc="upper right", ncols=2)
    mid.set_xlabel("time (s)")
    _envelope(low, t, c, COLORS["cop_raw"])
    low.axvspan(t[win][0], t[win][-1], color=COLORS["yellow"], alpha=0.6, lw=0)
    low.set(xlim=(t[0], t[-1]), xlabel="time (s)", ylabel="CoP (mm)")
    low.tick_params(axis="y", labelsize=7)
    low.yaxis.set_major_locator(plt.MaxNLocator(2))
    low.set_title(f"whole record, CoP ({t[-1] - t[0]:.0f} s; shaded: the window above)",
                  fontsize=8)
    return fig


def _measured(ax, df, col, label):
    """Measured values: filled markers where locked, hollow where not, counted."""
    locked = locked_mask(df)
    f = df["f_platform_hz"].to_numpy(float)
    y = df[col].to_numpy(float)
    for mask, face, what in ((locked, COLORS["cop"], "locked"), (~locked, "none", "not locked")):
        ok = mask & np.isfinite(y)
        if ok.any():
            ax.plot(f[ok], y[ok], "o", ms=7, mfc=face, mec=COLORS["cop"], ls="none",
                    label=f"{label}, {what} ({int(ok.sum())} of {len(df)})")
    return locked


def _model_at_trials(ax, df, col):
    y = df[col].to_numpy(float) if col in df.columns else np.full(len(df), np.nan)
    ok = np.isfinite(y)
    if ok.any():
        ax.plot(df["f_platform_hz"].to_numpy(float)[ok], y[ok], "x", ms=7, mew=1.5,
                color=COLORS["model"], ls="none", label="model, simulated at each trial")


def _curve_grid(df):
    f = df["f_platform_hz"].to_numpy(float)
    lo, hi = np.nanmin(f), np.nanmax(f)
    pad = max(0.1 * (hi - lo), 0.05)
    return np.linspace(max(lo - pad, 1e-3), hi + pad, 400)


def _amplitude_levels(df):
    """The distinct trial amplitudes (to 2 significant digits) and their unit."""
    a = platform_amplitude(df)
    levels = sorted({float(f"{v:.2g}") for v in a[np.isfinite(a)]})
    return levels, unit_label(platform_unit(df)[0]) if len(df) else "mm"


def _hold_in_bar(ax, f, inside, color, row: int) -> None:
    """The hold-in range (`inside` of the grid `f`) as a bar in `color` along the bottom of
    `ax`, in row `row` (one row per amplitude, from the axis up)."""
    if not inside.any():
        return
    lo, hi = f[inside][0], f[inside][-1]
    y = 0.012 + 0.022 * row
    ax.plot([lo, hi], [y, y], color=color, lw=3.0, solid_capstyle="butt",
            transform=ax.get_xaxis_transform(), label="_hold-in")


def _model_curves(ax, df, d, y_of, equation: str):
    """`y_of(f, A)` of the model at each trial amplitude A, drawn where eq. 16 predicts a
    lock (inside the hold-in range), its range a bar of the same colour at the bottom:
    outside it the model has no steady phase or amplitude to draw."""
    f = _curve_grid(df)
    levels, unit = _amplitude_levels(df)
    for k, A in enumerate(levels):
        inside = np.abs(f - d["f_q_hz"]) <= hold_in_halfwidth_hz(A, d["A_f"])
        color = COLORS["model"] if len(levels) == 1 else SERIES_COLORS[(k + 1) % 8]
        ax.plot(f, np.where(inside, y_of(f, A), np.nan), "-", lw=1.6, color=color,
                label=f"{equation} at A = {A:g} {unit}")
        _hold_in_bar(ax, f, inside, color, k)
    ax.plot([], [], color="0.4", lw=3.0, solid_capstyle="butt",
            label="bars: hold-in range (eq. 16)\nat each A (no lock outside)")
    # room below the data for the bars, so that they cover no point or curve
    share = 0.012 + 0.022 * len(levels) + 0.01
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo - share * (hi - lo) / (1 - share), hi)


def _eq15_deg(d):
    """theta(f, A) of eq. 15 with the delay, deg (outside the hold-in range, where eq. 15
    has no solution, the edge value asin(+-1), which `_model_curves` does not draw)."""
    def theta(f, A):
        rad, _ = edge_lock_phase(f, A, d["f_q_hz"], d["A_f"], d["tau_d_s"])
        th = wrap_deg(np.degrees(rad))
        th[1:][np.abs(np.diff(th)) > 180] = np.nan  # no line across the wrap
        return th
    return theta


def _eq23_mm(d):
    """B(f, A) of eq. 23, mm."""
    return lambda f, A: amplitude_gain(d["A_q_mm"], tuple(d["g"]), A,
                                       2 * np.pi * (f - d["f_q_hz"]))


def _data_and_model(trials, model, ax, *, title, data_col, model_col, ylabel, equation,
                    needs, y_of):
    """Fig. 5 or 6: one subject's measured values, the model at each trial and the model's
    closed form `y_of` at each trial amplitude (when every key in `needs` is known)."""
    fig, ax = new_axes(ax, WIDE)
    df = trials_frame(trials)
    title = _titled(title, source_label(trials))
    if not len(df):
        return empty_panel(ax, title, "no trials")
    df = df.sort_values("f_platform_hz")
    _measured(ax, df, data_col, "CoP")
    _model_at_trials(ax, df, model_col)
    d = model_parameters(trials, model)
    missing = [k for k in needs if not _finite(d.get(k))]
    if not missing:
        _model_curves(ax, df, d, y_of(d), equation)
    else:
        side_note(ax, f"no {equation} curve: {', '.join(missing)} undetermined")
    ax.set(xlabel="platform frequency (Hz)", ylabel=ylabel, title=title)
    record = getattr(trials, "record", None)
    if model is None and isinstance(record, dict) and not model_kept(record):
        verdict = (record.get("adequacy") or {}).get("verdict") or "not assessed"
        ax.set_title(title, pad=22)
        ax.text(0.5, 1.01, f"the model's adequacy is {verdict}: drawn for comparison, not\n"
                f"shown to describe the subject (left out of the cohort's analyses)",
                transform=ax.transAxes, ha="center", va="bottom", fontsize=7, color="C3")
    side_legend(ax)
    return fig


def plot_phase_vs_frequency(trials, ax=None, *, model=None):
    """Fig. 5: measured phase shift against platform frequency, with the model.

    Parameters
    ----------
    trials : SubjectFit or DataFrame
        One subject's trials.csv.
    ax : matplotlib Axes, optional
    model : PLLModel or dict, optional
        The fitted model (default: the fit's own). Its eq. 15 (with the delay) is drawn at
        each trial amplitude inside its hold-in range (eq. 16), which a bar of the same
        colour marks at the bottom: outside it no lock, and so no phase, is predicted.
    """
    return _data_and_model(trials, model, ax, title="Fig. 5: phase shift",
                           data_col="theta_deg", model_col="theta_model_deg",
                           ylabel=r"phase shift $\theta$ (deg)", equation="eq. 15",
                           needs=("tau_d_s", "f_q_hz", "A_f"), y_of=_eq15_deg)


def plot_amplitude_vs_frequency(trials, ax=None, *, model=None):
    """Fig. 6: measured CoP amplitude against platform frequency, with the model's eq. 23
    at each trial amplitude inside its hold-in range (a bar at the bottom). Parameters as
    `plot_phase_vs_frequency`."""
    return _data_and_model(trials, model, ax, title="Fig. 6: CoP amplitude",
                           data_col="B_mm", model_col="B_model_mm",
                           ylabel="CoP amplitude B (mm)", equation="eq. 23",
                           needs=("A_q_mm", "g", "f_q_hz", "A_f"), y_of=_eq23_mm)
