"""Figures of the paper (Fig. 1, 3, 5-10) and the capture-range map.

Every function takes results (and ``ax=None``) and returns the matplotlib Figure. Trial
tables are the rows of trials.csv (dicts or a pandas DataFrame with those columns), or a fit
(`SubjectFit`, `CohortFit`), and may hold a ``subject`` column for the cohort figures. Plot
functions never simulate: the results they draw come from the model and fit layers (the
curves of eq. 15 and eq. 23 are closed forms).

What every figure does (`pllsway.app.figstyle` has the colours and the file writers):

* axes are labelled with their units; the platform's unit (mm for a translating platform,
  deg for a tilting one) is read from the trials.csv column ``A_platform_mm`` or
  ``A_platform_deg``, and cohorts with both units get one panel per unit;
* measured values are markers: filled where the trial locked, hollow where it did not, and
  the legend counts each; the model's values at the trials (simulated) are crosses; the
  model's closed form is a continuous line, dashed outside eq. 16's hold-in range;
* a figure with nothing to draw says why in its panel (no locked trial, no model);
* trials are named by their frequency in Hz.

matplotlib is imported here and by the report; the backend is left to the caller (the
command line picks Agg, a notebook keeps its own).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.patches import Patch

from .._phase import wrap_deg
from ..model.analytic import delay_corrected_phase_deg, hold_in_halfwidth_hz
from ..model.pll import amplitude_gain
from ..study.stats import linear_fit
from .figstyle import (
    COLORS,
    NO_LOCK,
    PHASE_CMAP,
    SERIES_COLORS,
    empty_panel,
    figure_bytes,
    new_axes,
    unit_label,
)

__all__ = ["plot_simulation", "plot_extraction", "plot_smoothed_frequency",
           "plot_phase_vs_frequency", "plot_amplitude_vs_frequency", "plot_phase_vs_lambda",
           "plot_gain", "plot_residual_phase", "plot_dual_frequency", "plot_capture_map",
           "locked_mask", "amplitude_column", "platform_unit", "frequency_groups",
           "figure_bytes"]

#: lambda of the lowest-frequency locked trial under the paper's A_f rule (eq. 18-19 set
#: A_f so that this trial sits at theta_M = 45 deg): -sin(45 deg).
DESIGN_LAMBDA = -np.sin(np.pi / 4)

#: Trials whose platform frequencies differ by less than this are one frequency, Hz.
FREQUENCY_TOL_HZ = 0.01


# ------------------------------------------------------------------------------ tables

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


def amplitude_column(trials) -> str:
    """The platform-amplitude column of trials.csv: ``A_platform_mm`` or ``A_platform_deg``
    (with both, the first; `platform_unit` per row tells them apart)."""
    return next(c for c in _frame(trials).columns if c.startswith("A_platform_"))


def platform_unit(trials) -> np.ndarray:
    """Each trial's platform unit, "mm" or "deg", from the column its amplitude is in."""
    df = _frame(trials)
    unit = np.full(len(df), "mm", dtype=object)
    if "A_platform_deg" in df.columns:
        has_deg = df["A_platform_deg"].notna().to_numpy()
        if "A_platform_mm" in df.columns:
            has_deg = has_deg & df["A_platform_mm"].isna().to_numpy()
        unit[has_deg] = "deg"
    return unit


def _amplitude(df) -> np.ndarray:
    """The platform amplitude of each trial, in its own unit."""
    a = np.full(len(df), np.nan)
    for col in ("A_platform_mm", "A_platform_deg"):
        if col in df.columns:
            v = df[col].to_numpy(float)
            a = np.where(np.isnan(a), v, a)
    return a


def frequency_groups(f_hz, tol_hz: float = FREQUENCY_TOL_HZ) -> np.ndarray:
    """Label each frequency with the group of frequencies within `tol_hz` of its
    neighbours (sorted single linkage), the label being the group's median, Hz."""
    f = np.asarray(f_hz, float)
    out = np.full(f.size, np.nan)
    order = np.argsort(f)
    groups, cur = [], []
    for i in order:
        if np.isfinite(f[i]) and cur and f[i] - f[cur[-1]] >= tol_hz:
            groups.append(cur)
            cur = []
        if np.isfinite(f[i]):
            cur.append(i)
    if cur:
        groups.append(cur)
    for g in groups:
        out[g] = round(float(np.median(f[g])), 3)
    return out


def _who(trials) -> str:
    """"subject S1, method paper" as far as `trials` tells."""
    parts = []
    sid = getattr(trials, "subject", None)
    if sid is None and isinstance(trials, pd.DataFrame) and "subject" in trials.columns:
        ids = trials["subject"].unique()
        sid = ids[0] if len(ids) == 1 else None
    if sid is not None:
        parts.append(f"subject {sid}")
    method = getattr(trials, "method", None)
    if method is not None:
        parts.append(f"method {method}")
    return ", ".join(parts)


def _titled(what: str, who: str) -> str:
    return f"{what}: {who}" if who else what


def _record(trials, model) -> dict:
    """The model's parameters (model.json contents or a PLLModel's fields), or {}."""
    if model is None:
        model = getattr(trials, "record", None)
    if model is None:
        return {}
    if isinstance(model, dict):
        return model
    return {k: getattr(model, k, None) for k in ("tau_d_s", "f_q_hz", "A_f", "A_q_mm", "g")}


def _finite(*values) -> bool:
    return all(v is not None and np.all(np.isfinite(np.asarray(v, float))) for v in values)


# ----------------------------------------------------------------------- simulations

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
    for k, (label, r) in enumerate(results):
        color = SERIES_COLORS[k % len(SERIES_COLORS)]
        if isinstance(label, (int, float)):  # a platform frequency: F(t) locks onto it
            ax.plot(r.time, r.F, lw=1.0, color=color, label=f"platform {label:.3g} Hz")
            ax.axhline(label, color=color, lw=0.6, ls=":")
        else:
            ax.plot(r.time, r.F, lw=1.0, color=color, label=str(label))
    ax.set(xlabel="time (s)", ylabel="smoothed frequency F (Hz)",
           title=title or "Fig. 3: smoothed PLL frequency")
    ax.legend(fontsize=7, loc="best", ncols=2 if len(results) > 4 else 1)
    return fig


# ---------------------------------------------------------------------------- Fig. 1

def _envelope(ax, t, y, color, bins: int = 200):
    """A long record as the band between its minimum and maximum in `bins` time bins (what
    a line of every sample would show at this size, in far fewer points)."""
    n = (y.size // bins) * bins
    if n < bins:
        ax.plot(t, y, lw=0.4, color=color)
        return
    shape = (bins, n // bins)
    tb = t[:n].reshape(shape).mean(axis=1)
    ax.fill_between(tb, y[:n].reshape(shape).min(axis=1), y[:n].reshape(shape).max(axis=1),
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
    low.set(xlim=(t[0], t[-1]), yticks=[], xlabel="time (s)")
    low.set_title(f"whole record, CoP ({t[-1] - t[0]:.0f} s; shaded: the window above)",
                  fontsize=8)
    return fig


# ---------------------------------------------------------------------- Fig. 5 and 6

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
    a = _amplitude(df)
    levels = sorted({float(f"{v:.2g}") for v in a[np.isfinite(a)]})
    return levels, unit_label(platform_unit(df)[0]) if len(df) else "mm"


def _hold_in_split(ax, f, y, inside, color, label):
    """y(f) as a line, solid inside eq. 16's hold-in range and dashed outside it; True
    when some of it is outside."""
    solid = np.where(inside, y, np.nan)
    dashed = np.where(~inside, y, np.nan)
    for i in np.flatnonzero(np.diff(inside.astype(int)) != 0):  # join the parts at the edges
        dashed[i:i + 2] = y[i:i + 2]
    ax.plot(f, solid, "-", lw=1.6, color=color, label=label)
    if np.isfinite(dashed).any():
        ax.plot(f, dashed, "--", lw=1.0, color=color)
        return True
    return False


def _outside_legend(ax, any_outside: bool):
    if any_outside:
        ax.plot([], [], "--", color="0.4", lw=1.0,
                label="dashed: outside the hold-in range (eq. 16), no lock predicted")


def _no_model_note(ax, reason):
    ax.text(0.02, 0.02, reason, transform=ax.transAxes, fontsize=7, color="0.3",
            va="bottom")


def _phase_curves(ax, df, d):
    """Eq. 15 with the delay at each trial amplitude; False when the model lacks a part."""
    if not _finite(d.get("tau_d_s"), d.get("f_q_hz"), d.get("A_f")):
        return False
    f = _curve_grid(df)
    levels, unit = _amplitude_levels(df)
    outside = False
    for k, A in enumerate(levels):
        half = hold_in_halfwidth_hz(A, d["A_f"])
        inside = np.abs(f - d["f_q_hz"]) <= half
        # outside the hold-in range eq. 15 has no solution: the dashed line is the edge
        # value, asin(+-1), continued (where the model predicts no lock)
        lam = np.clip(2 * (f - d["f_q_hz"]) / (2 * half), -1, 1)
        th = np.degrees(-np.arcsin(lam) - 2 * np.pi * f * d["tau_d_s"])
        th = wrap_deg(th)
        th[1:][np.abs(np.diff(th)) > 180] = np.nan  # no line across the wrap
        color = COLORS["model"] if len(levels) == 1 else SERIES_COLORS[(k + 1) % 8]
        outside |= _hold_in_split(ax, f, th, inside, color, f"eq. 15 at A = {A:g} {unit}")
    _outside_legend(ax, outside)
    return True


def plot_phase_vs_frequency(trials, ax=None, *, model=None):
    """Fig. 5: measured phase shift against platform frequency, with the model.

    Parameters
    ----------
    trials : SubjectFit or DataFrame
        One subject's trials.csv.
    ax : matplotlib Axes, optional
    model : PLLModel or dict, optional
        The fitted model (default: the fit's own). Its eq. 15 (with the delay) is drawn at
        each trial amplitude, dashed outside the hold-in range of eq. 16.
    """
    fig, ax = new_axes(ax)
    df = _frame(trials).sort_values("f_platform_hz")
    title = _titled("Fig. 5: phase shift", _who(trials))
    if not len(df):
        return empty_panel(ax, title, "no trials")
    _measured(ax, df, "theta_deg", "CoP")
    _model_at_trials(ax, df, "theta_model_deg")
    if not _phase_curves(ax, df, _record(trials, model)):
        _no_model_note(ax, "no eq. 15 curve: tau_d, F_q or A_f undetermined")
    ax.set(xlabel="platform frequency (Hz)", ylabel=r"phase shift $\theta$ (deg)",
           title=title)
    ax.legend(fontsize=7, loc="best")
    return fig


def _amplitude_curves(ax, df, d):
    if not _finite(d.get("f_q_hz"), d.get("A_f"), d.get("A_q_mm")) or d.get("g") is None \
            or not _finite(d["g"]):
        return False
    f = _curve_grid(df)
    levels, unit = _amplitude_levels(df)
    outside = False
    for k, A in enumerate(levels):
        inside = np.abs(f - d["f_q_hz"]) <= hold_in_halfwidth_hz(A, d["A_f"])
        B = amplitude_gain(d["A_q_mm"], tuple(d["g"]), A, 2 * np.pi * (f - d["f_q_hz"]))
        color = COLORS["model"] if len(levels) == 1 else SERIES_COLORS[(k + 1) % 8]
        outside |= _hold_in_split(ax, f, B, inside, color, f"eq. 23 at A = {A:g} {unit}")
    _outside_legend(ax, outside)
    return True


def plot_amplitude_vs_frequency(trials, ax=None, *, model=None):
    """Fig. 6: measured CoP amplitude against platform frequency, with the model's eq. 23
    at each trial amplitude (dashed outside the hold-in range). Parameters as
    `plot_phase_vs_frequency`."""
    fig, ax = new_axes(ax)
    df = _frame(trials).sort_values("f_platform_hz")
    title = _titled("Fig. 6: CoP amplitude", _who(trials))
    if not len(df):
        return empty_panel(ax, title, "no trials")
    _measured(ax, df, "B_mm", "CoP")
    _model_at_trials(ax, df, "B_model_mm")
    if not _amplitude_curves(ax, df, _record(trials, model)):
        _no_model_note(ax, "no eq. 23 curve: A_q, g, F_q or A_f undetermined")
    ax.set(xlabel="platform frequency (Hz)", ylabel="CoP amplitude B (mm)", title=title)
    ax.legend(fontsize=7, loc="best")
    return fig


# ---------------------------------------------------------------------- Fig. 7 and 8

def _scatter_with_lines(ax, x, y_data, y_model):
    """Data (filled circles) and model (crosses) with their least-squares lines; returns
    {"CoP": (slope, intercept, r2), "PLL": ...}."""
    stats = {}
    for y, key, label, marker, color in ((y_data, "CoP", "CoP", "o", COLORS["cop"]),
                                         (y_model, "PLL", "PLL model", "x", COLORS["model"])):
        slope, icpt, r2 = linear_fit(x, y)
        stats[key] = (slope, icpt, r2)
        ok = np.isfinite(x) & np.isfinite(y)
        if not ok.any():
            _no_model_note(ax, f"{label}: no values (its parameters are undetermined)")
            continue
        ax.plot(x[ok], y[ok], marker, color=color, ms=6, ls="none",
                label=f"{label} ({int(ok.sum())} locked trials)")
        if np.isfinite(slope):
            xs = np.linspace(np.min(x[ok]), np.max(x[ok]), 2)
            ax.plot(xs, slope * xs + icpt, color=color, lw=1.2,
                    ls="-" if marker == "o" else "--",
                    label=f"{label} least-squares line, r$^2$ = {r2:.2f}")
    return stats


def _by_unit(trials, ax, title, draw):
    """One panel per platform unit of the locked trials (`draw(ax, df, unit)` fills it)."""
    df = _frame(trials)
    df = df[locked_mask(df)] if len(df) else df
    units = sorted(set(platform_unit(df))) if len(df) else []
    if ax is not None or len(units) <= 1:
        fig, ax = new_axes(ax)
        if not units:
            return empty_panel(ax, title, "no locked trial: nothing the model describes")
        fig.stats = draw(ax, df[platform_unit(df) == units[0]], units[0])
        return fig
    fig, axes = plt.subplots(1, len(units), figsize=(6.4 * len(units), 4.0),
                             layout="constrained")
    fig.stats = {}
    for a, unit in zip(axes, units):
        fig.stats[unit] = draw(a, df[platform_unit(df) == unit], unit)
    return fig


def plot_phase_vs_lambda(trials, ax=None):
    """Fig. 7: phase shift of data and model against the normalised frequency lambda (eq. 29)
    of the locked trials.

    Under the paper's A_f rule (eq. 18-19) each subject's lowest-frequency locked trial sits
    at lambda = -sin 45 deg = -0.707 by construction; such a column is marked.
    """
    title = "Fig. 7: phase shift against normalised frequency"
    fig, ax = new_axes(ax)
    df = _frame(trials)
    df = df[locked_mask(df)] if len(df) else df
    lam = df["lambda"].to_numpy(float) if len(df) else np.array([])
    if not np.isfinite(lam).any():
        return empty_panel(ax, title, "no locked trial with a model: lambda needs F_q and A_f")
    fig.stats = _scatter_with_lines(ax, lam, df["theta_deg"].to_numpy(float),
                                    df["theta_model_deg"].to_numpy(float))
    n_design = int(np.sum(np.abs(lam - DESIGN_LAMBDA) < 1e-6))
    if n_design >= 2:
        ax.axvline(DESIGN_LAMBDA, color="0.5", lw=0.8, ls=":",
                   label=f"$\\lambda$ = -0.707: {n_design} trials placed there by the A_f "
                         f"rule (eq. 18-19)")
    ax.set(xlabel=r"normalised frequency $\lambda$ (eq. 29, dimensionless)",
           ylabel=r"phase shift $\theta$ (deg)", title=title)
    ax.legend(fontsize=7, loc="best")
    return fig


def _draw_gain(ax, df, unit):
    A = _amplitude(df)
    f = df["f_platform_hz"].to_numpy(float)
    stats = _scatter_with_lines(ax, f, df["B_mm"].to_numpy(float) / A,
                                df["B_model_mm"].to_numpy(float) / A)
    ax.set(xlabel="platform frequency (Hz)",
           ylabel=rf"gain $\gamma = B/A$ (mm/{unit_label(unit)})",
           title=f"Fig. 8: amplitude gain ({unit_label(unit)} platform)")
    ax.legend(fontsize=7, loc="best")
    return stats


def plot_gain(trials, ax=None):
    """Fig. 8: amplitude gain B/A of data and model against platform frequency (locked
    trials; a panel per platform unit, since mm/mm and mm/deg do not share an axis)."""
    return _by_unit(trials, ax, "Fig. 8: amplitude gain", _draw_gain)


# ---------------------------------------------------------------------------- Fig. 9

def _draw_residual(ax, df, unit, taus):
    tau = df["subject"].map(taus).astype(float).to_numpy()
    res = delay_corrected_phase_deg(df["theta_deg"].to_numpy(float),
                                    df["f_platform_hz"].to_numpy(float), tau)
    A = _amplitude(df)
    groups = frequency_groups(df["f_platform_hz"])
    ok = np.isfinite(res) & np.isfinite(A)
    stats = {}
    if not ok.any():
        empty_panel(ax, "Fig. 9: residual phase", "no locked trial with a determined tau_d")
        return stats
    shared = [g for g in np.unique(groups[ok]) if np.sum(ok & (groups == g)) >= 2]
    # a line needs three trials to say anything (two always fit, r^2 = 1)
    for k, f0 in enumerate(shared):
        sel = ok & (groups == f0)
        color = SERIES_COLORS[k % len(SERIES_COLORS)]
        slope, icpt, r2 = linear_fit(A[sel], res[sel])
        stats[float(f0)] = (slope, icpt, r2)
        ax.plot(A[sel], res[sel], "osD^v"[k % 5], color=color, ls="none",
                label=f"{f0:g} Hz ({int(sel.sum())} trials)")
        if np.isfinite(slope) and sel.sum() >= 3:
            xs = np.linspace(A[sel].min(), A[sel].max(), 2)
            ax.plot(xs, slope * xs + icpt, color=color, lw=1.0,
                    label=f"{f0:g} Hz line, r$^2$ = {r2:.2f}")
    lone = ok & ~np.isin(groups, shared)
    if lone.any():
        ax.plot(A[lone], res[lone], ".", color="0.5", ls="none",
                label=f"frequencies with one trial ({int(lone.sum())})")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set(xlabel=f"platform amplitude A ({unit_label(unit)})",
           ylabel=r"residual phase $\theta + \omega\tau_d$ (deg)",
           title=r"Fig. 9: residual phase $\theta + \omega\tau_d$ (observations C, D)")
    ax.legend(fontsize=7, loc="best")
    return stats


def plot_residual_phase(trials, tau_d_by_subject: dict | None = None, ax=None):
    """Fig. 9: residual phase theta + omega tau_d of the locked trials against platform
    amplitude, one series per platform frequency shared by two or more trials.

    Parameters
    ----------
    trials : CohortFit or DataFrame
        Every subject's trials, with a ``subject`` column.
    tau_d_by_subject : dict, optional
        tau_d of each subject, s (default: the CohortFit's table).
    ax : matplotlib Axes, optional
    """
    if tau_d_by_subject is None:
        table = getattr(trials, "table", None)
        if table is None:
            raise TypeError("tau_d_by_subject is needed unless trials is a CohortFit")
        tau_d_by_subject = table["tau_d_s"].to_dict()
    taus = {k: (np.nan if v is None else v) for k, v in tau_d_by_subject.items()}
    return _by_unit(trials, ax, "Fig. 9: residual phase",
                    lambda a, df, unit: _draw_residual(a, df, unit, taus))


# --------------------------------------------------------------------------- Fig. 10

def plot_dual_frequency(response, ax=None, unit: str = "mm"):
    """Fig. 10: Welch PSD of a model's response to single and dual inputs.

    Parameters
    ----------
    response : DualFrequencyResponse
        From `pllsway.model.dual.dual_frequency_response`.
    ax : matplotlib Axes, optional
    unit : str, optional
        The platform's unit, "mm" or "deg".
    """
    fig, ax = new_axes(ax)
    top = 0.0
    for k, (label, p) in enumerate(response.psd.items()):
        ax.semilogy(response.freqs_hz, p, color=SERIES_COLORS[k], lw=1.2,
                    label={"dual": f"both ({response.f1_hz:g} + {response.f2_hz:g} Hz)"}
                    .get(label, f"platform at {label}"))
        top = max(top, float(np.nanmax(p)))
    for f0 in (response.f1_hz, response.f2_hz):
        ax.axvline(f0, color="0.7", lw=0.6, ls=":")
    ax.set(xlim=(0, 2), ylim=(top * 1e-5, top * 3), xlabel="frequency (Hz)",
           ylabel=r"PSD of the model CoP (mm$^2$/Hz)",
           title=f"Fig. 10: single and dual inputs, A = {response.amplitude:g} "
                 f"{unit_label(unit)} each (no superposition)")
    ax.legend(fontsize=8)
    return fig


# ----------------------------------------------------------------------- capture map

def plot_capture_map(cmap, ax=None, trials=None, unit: str | None = None):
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
    unit : str, optional
        The platform's unit (default: the trials', else mm).
    """
    fig, ax = new_axes(ax, (7.0, 4.2))
    F, A = cmap.freqs_hz, cmap.amplitudes
    trials = None if trials is None else _frame(trials)
    if unit is None:
        unit = platform_unit(trials)[0] if trials is not None and len(trials) else "mm"
    ax.add_patch(plt.Rectangle((0, 0), 1, 1, transform=ax.transAxes, zorder=0, **NO_LOCK))
    th = np.ma.masked_invalid(cmap.theta_deg)
    mesh = ax.pcolormesh(F, A, th, shading="nearest", cmap=PHASE_CMAP, vmin=-180, vmax=180,
                         zorder=1)
    fig.colorbar(mesh, ax=ax, label=r"steady-state phase shift $\theta$ (deg)",
                 ticks=[-180, -90, 0, 90, 180])
    a = np.linspace(A.min(), A.max(), 100)
    half = hold_in_halfwidth_hz(a, cmap.A_f)
    ax.plot(cmap.f_q_hz - half, a, "k--", lw=1.2, label="hold-in edge (eq. 16)", zorder=2)
    ax.plot(cmap.f_q_hz + half, a, "k--", lw=1.2, zorder=2)
    handles = [Patch(label="no lock (simulated)", **NO_LOCK)]
    ax.set(xlim=(F.min(), F.max()), ylim=(A.min(), A.max()), xlabel="platform frequency (Hz)",
           ylabel=f"platform amplitude A ({unit_label(unit)})",
           title=f"Where the model locks (F_q = {cmap.f_q_hz:.3g} Hz)")
    if trials is not None and len(trials):
        amp = _amplitude(trials)
        locked = locked_mask(trials)
        halo = [patheffects.withStroke(linewidth=3.5, foreground="white")]
        for mask, face, label in ((locked, "k", "trial, locked"),
                                  (~locked, "none", "trial, not locked")):
            if mask.any():  # a white halo: the markers show on dark and light phases alike
                ax.plot(trials.loc[mask, "f_platform_hz"], amp[mask], "o",
                        mfc=face, mec="k", mew=1.5, ms=7, ls="none", path_effects=halo,
                        label=f"{label} ({int(mask.sum())})", zorder=3)
    slips = int(np.sum(~cmap.locked & cmap.hold_in()))
    if slips:  # tests/model/test_capture.py shows what these are
        ax.text(0.01, 0.01, f"{slips} grid point(s) inside the hold-in edges do not lock: the "
                            f"simulated loop slips cycles\n(eq. 16 neglects the 2$\\omega$ "
                            f"ripple, which grows with A A_f)", transform=ax.transAxes,
                fontsize=6.5, va="bottom", zorder=4,
                bbox={"facecolor": "white", "alpha": 0.85, "lw": 0})
    lines = ax.get_lines()
    ax.legend([*lines[:1], *lines[2:], *handles],
              [ln.get_label() for ln in (*lines[:1], *lines[2:])] + [h.get_label()
                                                                      for h in handles],
              fontsize=7, loc="upper right", framealpha=0.9)
    return fig

