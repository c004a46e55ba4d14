"""Dual-frequency response (paper Fig. 10): the PLL does not superpose.

A linear system driven by u1 + u2 responds with the sum of its responses to u1 and u2. The
PLL locks to one input at a time: driven by two sinusoids it follows one of them (or
neither), so the spectrum of its response to the sum is not the sum of the spectra.
`dual_frequency_response` simulates the three cases for a model; the plot is
`pllsway.app.plotting.plot_dual_frequency`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pll import PLLModel

__all__ = ["DualFrequencyResponse", "dual_frequency_response"]


@dataclass(frozen=True)
class DualFrequencyResponse:
    """Welch PSDs of a model's response to A cos(2 pi f1 t), A cos(2 pi f2 t) and their sum.

    Attributes
    ----------
    freqs_hz : ndarray
        Frequency axis of the PSDs, Hz.
    psd : dict
        ``{label: PSD}``, mm^2/Hz, labels ``"f1 Hz"``, ``"f2 Hz"`` and ``"dual"``.
    f1_hz, f2_hz : float
        The two platform frequencies, Hz.
    amplitude : float
        Amplitude of each platform sinusoid, mm (deg for tilt).
    """

    freqs_hz: np.ndarray
    psd: dict
    f1_hz: float
    f2_hz: float
    amplitude: float


def dual_frequency_response(model: PLLModel, *, fs: float = 100.0, f1: float = 0.5,
                            f2: float = 0.9, amplitude: float = 2.0,
                            duration_s: float = 327.68) -> DualFrequencyResponse:
    """Simulate `model` (noise-free) with single and dual sinusoidal inputs.

    Parameters
    ----------
    model : PLLModel
    fs : float, optional
        Sampling rate, Hz.
    f1, f2 : float, optional
        Platform frequencies, Hz (the paper's 0.5 and 0.9 Hz).
    amplitude : float, optional
        Amplitude of each sinusoid, mm.
    duration_s : float, optional
        Record length, s (32768 samples at 100 Hz: eight 4096-point Welch segments).

    Returns
    -------
    DualFrequencyResponse
        Welch PSDs (Hamming window, 4096-point segments) of the model CoP.
    """
    from scipy.signal import welch  # slow to import: only when used

    t = np.arange(int(round(duration_s * fs))) / fs
    u1 = amplitude * np.cos(2 * np.pi * f1 * t)
    u2 = amplitude * np.cos(2 * np.pi * f2 * t)
    psd, freqs = {}, np.array([])
    for u, label in ((u1, f"{f1:g} Hz"), (u2, f"{f2:g} Hz"), (u1 + u2, "dual")):
        freqs, psd[label] = welch(model.simulate(u, fs).cop, fs, window="hamming",
                                  nperseg=4096)
    return DualFrequencyResponse(freqs_hz=freqs, psd=psd, f1_hz=float(f1), f2_hz=float(f2),
                                 amplitude=float(amplitude))
