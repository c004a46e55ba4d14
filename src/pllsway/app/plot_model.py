"""Figures of a model on its own: Fig. 10 (single and dual-frequency responses) and the
capture-range map.

The conventions every figure follows are in `pllsway.app.plotting`.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import patheffects
from matplotlib.patches import Patch

from ..model.analytic import hold_in_halfwidth_hz
from .figstyle import NO_LOCK, PHASE_CMAP, SERIES_COLORS, new_axes, unit_label
from .trial_table import locked_mask, platform_amplitude, platform_unit, trials_frame

__all__ = ["plot_dual_frequency", "plot_capture_map"]


def plot_dual_frequency(response, ax=None, unit: str = "mm", who: str | None = None):
    """Fig. 10: Welch PSD of a model's response to single and dual inputs.

    Parameters
    ----------
    response : DualFrequencyResponse
        From `pllsway.model.dual.dual_frequency_response`.
    ax : matplotlib Axes, optional
    unit : str, optional
        The platform's unit, "mm" or "deg".
    who : str, optional
        Whose model ("subject S1"), said in the title.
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
           title=f"Fig. 10{' (' + who + ')' if who else ''}: single and dual inputs,\n"
                 f"A = {response.amplitude:g} {unit_label(unit)} each (no superposition)")
    ax.legend(fontsize=8)
    return fig


def plot_capture_map(cmap, ax=None, trials=None, unit: str | None = None,
                     who: str | None = None):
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
    who : str, optional
        Whose model, for the title ("subject S1, method paper").
    """
    fig, ax = new_axes(ax, (7.0, 4.2))
    F, A = cmap.freqs_hz, cmap.amplitudes
    trials = None if trials is None else trials_frame(trials)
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
    # one amplitude (or the same one repeated) is a row: show it with half its value around
    a_lim = (A.min(), A.max()) if A.max() > A.min() else (0.5 * A.min(), 1.5 * A.max())
    ax.set(xlim=(F.min(), F.max()), ylim=a_lim, xlabel="platform frequency (Hz)",
           ylabel=f"platform amplitude A ({unit_label(unit)})",
           title=f"{who + ': w' if who else 'W'}here the model locks "
                 f"(F_q = {cmap.f_q_hz:.3g} Hz)")
    if trials is not None and len(trials):
        amp = platform_amplitude(trials)
        f = trials["f_platform_hz"].to_numpy(float)
        locked = locked_mask(trials)
        # only the trials on the map count in its legend; the others are said below it
        on_map = ((f >= F.min()) & (f <= F.max()) & (amp >= a_lim[0]) & (amp <= a_lim[1]))
        halo = [patheffects.withStroke(linewidth=3.5, foreground="white")]
        for mask, face, label in ((locked & on_map, "k", "trial, locked"),
                                  (~locked & on_map, "none", "trial, not locked")):
            if mask.any():  # a white halo: the markers show on dark and light phases alike
                ax.plot(f[mask], amp[mask], "o",
                        mfc=face, mec="k", mew=1.5, ms=7, ls="none", path_effects=halo,
                        label=f"{label} ({int(mask.sum())})", zorder=3)
        off = int(np.sum(~on_map))
        if off:  # a legend entry without a marker
            ax.plot([], [], " ", label=f"{off} trial(s) off the map's grid, not drawn")
    slips = int(np.sum(~cmap.locked & cmap.hold_in()))
    if slips:  # below the axes, where it hides nothing (tests/model/test_capture.py)
        ax.annotate(f"{slips} grid point(s) inside the hold-in edges do not lock: the simulated\n"
                    f"loop slips cycles (eq. 16 neglects the 2$\\omega$ ripple)",
                    xy=(0.5, 0), xycoords="axes fraction", xytext=(0, -36),
                    textcoords="offset points", ha="center", va="top", fontsize=7,
                    color="0.3", annotation_clip=False)
    lines = ax.get_lines()
    ax.legend([*lines[:1], *lines[2:], *handles],
              [ln.get_label() for ln in (*lines[:1], *lines[2:])] + [h.get_label()
                                                                      for h in handles],
              fontsize=7, loc="upper right", framealpha=0.9)
    return fig
