"""The cohort's figures: Fig. 7 (phase against lambda), Fig. 8 (gain), Fig. 9 (residual
phase against amplitude), drawn from every subject's locked trials.

The conventions every figure follows are in `pllsway.app.plotting`. Given a fit
(`CohortFit`), a figure uses what `pllsway.study.inclusion` allows: the model's values (and
lambda, which needs its F_q and A_f) only of subjects whose model is kept by its adequacy
verdict, tau_d only where it is not flagged; the figure says under its title what it left
out (``fig.left_out`` holds the line).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..model.analytic import delay_corrected_phase_deg
from ..study.inclusion import left_out_text, model_trials
from ..study.stats import linear_fit
from .figstyle import (
    COLORS,
    SERIES_COLORS,
    WIDE,
    corner_note,
    empty_panel,
    new_axes,
    side_legend,
    unit_label,
)
from .trial_table import (
    frequency_groups,
    locked_mask,
    platform_amplitude,
    platform_unit,
    trials_frame,
)

__all__ = ["plot_phase_vs_lambda", "plot_gain", "plot_residual_phase", "plot_level_responses",
           "DESIGN_LAMBDA"]

#: lambda of the lowest-frequency locked trial under the paper's A_f rule (eq. 18-19 set
#: A_f so that this trial sits at theta_M = 45 deg): -sin(45 deg).
DESIGN_LAMBDA = -np.sin(np.pi / 4)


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
            corner_note(ax, f"{label}: no values (its parameters are undetermined)")
            continue
        ax.plot(x[ok], y[ok], marker, color=color, ms=6, ls="none",
                label=f"{label} ({int(ok.sum())} locked trials)")
        if np.isfinite(slope):
            xs = np.linspace(np.min(x[ok]), np.max(x[ok]), 2)
            ax.plot(xs, slope * xs + icpt, color=color, lw=1.2,
                    ls="-" if marker == "o" else "--",
                    label=f"{label} least-squares line, {_r2_text(r2)}")
    return stats


def _r2_text(r2: float) -> str:
    """r^2 of a line for a legend; undefined (0/0) when the values do not vary at all."""
    return f"r$^2$ = {r2:.2f}" if np.isfinite(r2) else "r$^2$ undefined (no spread)"


def _cohort_trials(trials):
    """The trials of `trials` (`trials_frame`), with the model's columns blanked for the
    subjects of a fit whose model is not kept, and the line that says so."""
    df = trials_frame(trials)
    subjects = getattr(trials, "subjects", None)
    if not isinstance(subjects, dict) or not len(df):
        return df, ""
    df, dropped = model_trials(df, {sid: sf.record for sid, sf in subjects.items()})
    return df, left_out_text(dropped)


def _say_left_out(fig, ax, text: str):
    """The line of what a cohort figure left out, under its title (where it hides no data),
    and as ``fig.left_out``."""
    fig.left_out = text
    if text:
        ax.set_title(ax.get_title(), pad=14)
        ax.text(0.5, 1.01, text, transform=ax.transAxes, ha="center", va="bottom",
                fontsize=6.5, color="0.3", wrap=True)


def _by_unit(trials, ax, title, draw, left_out=None):
    """One panel per platform unit of the locked trials (`draw(ax, df, unit)` fills it);
    `left_out` says what the figure left out (None: the model values `_cohort_trials`
    blanks, for a figure that draws them)."""
    df, dropped = _cohort_trials(trials)
    dropped = dropped if left_out is None else left_out
    df = df[locked_mask(df)] if len(df) else df
    units = sorted(set(platform_unit(df))) if len(df) else []
    if ax is not None or len(units) <= 1:
        fig, ax = new_axes(ax, WIDE)
        if not units:
            return empty_panel(ax, title, "no locked trial: nothing the model describes")
        stats = draw(ax, df[platform_unit(df) == units[0]], units[0])
        other = int((platform_unit(df) != units[0]).sum())
        if other:  # one axis holds one unit: say, under the title, what is not on it
            dropped = "; ".join(t for t in (
                f"{other} locked trial(s) in {', '.join(units[1:])} not drawn on this axis "
                f"(without ax=, a panel per unit)", dropped) if t)
        _say_left_out(fig, ax, dropped)
        fig.stats = stats
        return fig
    fig, axes = plt.subplots(1, len(units), figsize=(WIDE[0] * len(units), WIDE[1]),
                             layout="constrained")
    stats = {unit: draw(a, df[platform_unit(df) == unit], unit) for a, unit in zip(axes, units)}
    fig.stats = stats  # type: ignore[attr-defined]
    fig.left_out = dropped  # type: ignore[attr-defined]
    if dropped:
        fig.suptitle(dropped, fontsize=7, color="0.3")
    return fig


def plot_phase_vs_lambda(trials, ax=None):
    """Fig. 7: phase shift of data and model against the normalised frequency lambda (eq. 29)
    of the locked trials.

    Under the paper's A_f rule (eq. 18-19) each subject's lowest-frequency locked trial sits
    at lambda = -sin 45 deg = -0.707 by construction; such a column is marked.
    """
    title = "Fig. 7: phase shift against normalised frequency"
    fig, ax = new_axes(ax, WIDE)
    df, dropped = _cohort_trials(trials)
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
    _say_left_out(fig, ax, dropped.replace("model values", "lambda and model values")
                  if dropped else "")
    side_legend(ax)
    return fig


def _draw_gain(ax, df, unit):
    A = platform_amplitude(df)
    f = df["f_platform_hz"].to_numpy(float)
    stats = _scatter_with_lines(ax, f, df["B_mm"].to_numpy(float) / A,
                                df["B_model_mm"].to_numpy(float) / A)
    ax.set(xlabel="platform frequency (Hz)",
           ylabel=rf"gain $\gamma = B/A$ (mm/{unit_label(unit)})",
           title=f"Fig. 8: amplitude gain ({unit_label(unit)} platform)")
    side_legend(ax)
    return stats


def plot_gain(trials, ax=None):
    """Fig. 8: amplitude gain B/A of data and model against platform frequency (locked
    trials; a panel per platform unit, since mm/mm and mm/deg do not share an axis)."""
    return _by_unit(trials, ax, "Fig. 8: amplitude gain", _draw_gain)


def _draw_residual(ax, df, unit, taus):
    tau = df["subject"].map(taus).astype(float).to_numpy()
    res = delay_corrected_phase_deg(df["theta_deg"].to_numpy(float),
                                    df["f_platform_hz"].to_numpy(float), tau)
    A = platform_amplitude(df)
    groups = frequency_groups(df["f_platform_hz"])
    ok = np.isfinite(res) & np.isfinite(A)
    stats: dict = {}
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
                    label=f"{f0:g} Hz line, {_r2_text(r2)}")
    lone = ok & ~np.isin(groups, shared)
    if lone.any():
        ax.plot(A[lone], res[lone], ".", color="0.5", ls="none",
                label=f"frequencies with one trial ({int(lone.sum())})")
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set(xlabel=f"platform amplitude A ({unit_label(unit)})",
           ylabel=r"residual phase $\theta + \omega\tau_d$ (deg)",
           title=r"Fig. 9: residual phase $\theta + \omega\tau_d$ (observations C, D)")
    side_legend(ax)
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
        tau_d_by_subject = table["tau_d_s"].to_dict()  # flagged values masked
    taus = {k: (np.nan if v is None else v) for k, v in tau_d_by_subject.items()}
    missing = sorted(str(k) for k, v in taus.items() if not np.isfinite(v))
    note = (f"trials of {len(missing)} subject(s) left out, their tau_d undetermined or "
            f"flagged ({', '.join(missing)})" if missing else "")
    return _by_unit(trials, ax, "Fig. 9: residual phase",
                    lambda a, df, unit: _draw_residual(a, df, unit, taus), left_out=note)


def plot_level_responses(table, *, by: str = "condition", unit: str | None = None, ax=None):
    """Gain and phase against platform frequency, one series per level, with Student's 95 %
    intervals over participants (`pllsway.CohortFit.responses`): the figure a
    comparison of conditions or groups prints.

    Parameters
    ----------
    table : DataFrame
        `pllsway.study.compare.level_responses` (level, f_hz, gain, gain_lo, gain_hi,
        phase_deg, phase_lo_deg, phase_hi_deg, n).
    by : str
        What the levels are, for the legend.
    unit : str, optional
        The platform's unit ("mm" or "deg"), for the gain's axis.
    ax : (Axes, Axes), optional
        The gain and the phase panel (default: a new figure with both).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        fig, ax = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True, layout="constrained")
    gain_ax, phase_ax = ax
    fig = gain_ax.figure
    if table is None or len(table) == 0:
        return empty_panel(gain_ax, "response per frequency", f"no trial has a {by}")
    levels = sorted(table["level"].unique())
    width = 0.012 * (len(levels) - 1)
    for i, (lev, color) in enumerate(zip(levels, SERIES_COLORS)):
        d = table[table["level"] == lev].sort_values("f_hz")
        f = d["f_hz"].to_numpy(float) * (1 + width * (i - (len(levels) - 1) / 2))
        g, p = d["gain"].to_numpy(float), d["phase_deg"].to_numpy(float)
        label = f"{by} {lev} (n = {int(d['n'].max())} participants)"
        gain_ax.errorbar(f, g, yerr=[g - d["gain_lo"], d["gain_hi"] - g], fmt="o-",
                         color=color, capsize=3, label=label)
        phase_ax.errorbar(f, p, yerr=[p - d["phase_lo_deg"], d["phase_hi_deg"] - p],
                          fmt="o-", color=color, capsize=3, label=label)
    _response_axes(gain_ax, phase_ax, table, by, unit)
    return fig


def _response_axes(gain_ax, phase_ax, table, by: str, unit) -> None:
    """Labels, plain numbers on the log gain axis, and limits around the estimates (an
    interval from two participants can span decades: it runs off the axis, and a note
    says where intervals are missing)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    g, p = table["gain"].to_numpy(float), table["phase_deg"].to_numpy(float)
    gain_ax.set(yscale="log", ylabel=f"gain B/A (mm/{unit_label(unit)})",
                title=f"response per frequency and {by}\n(geometric and circular means, 95 % "
                      f"intervals over participants)")
    gain_ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    gain_ax.yaxis.set_minor_formatter(NullFormatter())
    gain_ax.set_ylim(np.nanmin(g) / 4, np.nanmax(g) * 4)
    phase_ax.set(xlabel="platform frequency (Hz)", ylabel="phase (deg; < 0: CoP lags)",
                 ylim=(np.nanmin(p) - 90, np.nanmax(p) + 90))
    phase_ax.axhline(0, color="0.7", lw=0.8)
    gain_ax.legend(fontsize=7)
    if table[["gain_lo", "phase_lo_deg"]].isna().any(axis=None):
        corner_note(phase_ax, "no interval where a level has one participant, or where the "
                              "phase's would go round the circle")
