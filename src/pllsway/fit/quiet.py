"""Quiet-standing analysis on its own: the QS oscillator by cross-correlation, its SNR, the
AR noise of the residual, and the spectral peaks the paper picks stimulus frequencies from.

The paper infers F_q from phase shifts (eq. 22) because the oscillator is "buried deep
within the noise"; its alternative is to cross-correlate the quiet trial itself (eq. 7),
which gave a mean F_q of 0.54 Hz against 0.69 Hz. This module gives that alternative, and
says how distinct the peak is: on real quiet standing the peak often hugs the lower edge of
the band, with no distinct oscillator (FINDINGS.md).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._checks import as_signal, check_band, check_fs
from ..study.design import STIMULUS_BAND_HZ, psd_peaks
from ..signal.noise import DEFAULT_MAX_AR_ORDER, fit_ar
from ..signal.sinusoids import extract_sinusoid

__all__ = ["QuietAnalysis", "analyse_quiet", "DEFAULT_QUIET_BAND_HZ"]

#: Search band of the QS oscillator, Hz: wider than the CoP default, as in FINDINGS.md's
#: look at real quiet standing (0.2-2 Hz).
DEFAULT_QUIET_BAND_HZ = (0.2, 2.0)


@dataclass(frozen=True)
class QuietAnalysis:
    """Result of `analyse_quiet`.

    Attributes
    ----------
    f_q_hz, A_q_mm, phi_q_rad, rho, snr_db : float
        The QS oscillator found by cross-correlation: frequency (Hz), amplitude (mm),
        phase (rad), peak correlation and SNR (dB).
    at_band_edge : bool
        The frequency lies within one DFT bin of an edge of the band: no distinct peak.
    distinctness : float
        rho_max at f_q over the median rho_max over the band's DFT grid (1: no peak).
    ar_order : int
        AR order chosen for the residual (AIC).
    ar_coeffs : list of float
        AR coefficients, paper sign (eq. 4).
    ar_sigma2_mm2 : float
        Driving-noise variance, mm^2.
    psd_peaks_hz : list of float
        The largest PSD peaks in the stimulus band (0.3-1.1 Hz), largest first.
    band_hz : list of float
        Search band used, Hz.
    fs_hz : float
        Sampling rate, Hz.
    duration_s : float
        Record length, s.
    """

    f_q_hz: float
    A_q_mm: float
    phi_q_rad: float
    rho: float
    snr_db: float
    at_band_edge: bool
    distinctness: float
    ar_order: int
    ar_coeffs: list
    ar_sigma2_mm2: float
    psd_peaks_hz: list
    band_hz: list
    fs_hz: float
    duration_s: float

    def to_dict(self) -> dict:
        """Plain dictionary (JSON-ready)."""
        return asdict(self)


def _distinctness(y, fs, band, rho_peak):
    n = y.size
    df = fs / n
    grid = np.arange(max(band[0], 2 * fs / n), band[1], max(df, (band[1] - band[0]) / 60))
    rhos = [extract_sinusoid(y, fs, at=f).rho for f in grid]
    med = float(np.median(rhos)) if rhos else np.nan
    return float(rho_peak / med) if med > 0 else float("inf")


def analyse_quiet(y, fs, *, band=DEFAULT_QUIET_BAND_HZ, ar_order="aic",
                  max_ar_order: int = DEFAULT_MAX_AR_ORDER) -> QuietAnalysis:
    """Analyse a quiet-standing record.

    Parameters
    ----------
    y : array_like
        AP CoP during quiet standing, mm.
    fs : float
        Sampling rate, Hz.
    band : (float, float), optional
        Search band of the oscillator, Hz (default 0.2-2 Hz).
    ar_order : int or "aic", optional
        AR order of the residual's noise model.
    max_ar_order : int, optional
        Bound of the AIC search.

    Returns
    -------
    QuietAnalysis
    """
    fs = check_fs(fs)
    y = as_signal(y, "y", min_length=16)
    lo, hi = check_band(band, fs)
    s = extract_sinusoid(y, fs, band=(lo, hi))
    df = fs / y.size
    edge = bool(s.freq - max(lo, 2 * fs / y.size) <= df or hi - s.freq <= df)
    residual = y - y.mean() - s.waveform()
    noise = fit_ar(residual, ar_order, max_order=max_ar_order)
    try:
        peaks, _ = psd_peaks(y, fs, band=STIMULUS_BAND_HZ)
    except ValueError:
        peaks = np.array([])
    return QuietAnalysis(
        f_q_hz=s.freq, A_q_mm=s.amplitude, phi_q_rad=s.phase, rho=s.rho, snr_db=s.snr_db,
        at_band_edge=edge, distinctness=_distinctness(y - y.mean(), fs, (lo, hi), s.rho),
        ar_order=noise.order, ar_coeffs=[float(a) for a in noise.coeffs],
        ar_sigma2_mm2=float(noise.sigma2), psd_peaks_hz=[float(p) for p in peaks],
        band_hz=[lo, hi], fs_hz=fs, duration_s=y.size / fs)
