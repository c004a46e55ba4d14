"""Quiet-standing analysis on its own: the QS oscillator by cross-correlation, its SNR, the
AR noise of the residual, and the spectral peaks the paper picks stimulus frequencies from.

The paper infers F_q from phase shifts (eq. 22) because the oscillator is "buried deep
within the noise"; its alternative is to cross-correlate the quiet trial itself (eq. 7),
which gave a mean F_q of 0.54 Hz against 0.69 Hz. This module gives that alternative, and
says how distinct the peak is: on real quiet standing the peak often hugs the lower edge of
the band, with no distinct oscillator.

It is also the one home of what every fit takes from the quiet trial: the QS oscillator at
a frequency (`qs_oscillator`, eq. 8-9) and the AR noise of what is left (`residual_noise`,
eq. 3-4).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._checks import as_signal, check_band, check_fs
from .._threads import one_blas_thread
from ..defaults import DEFAULT_MAX_AR_ORDER, DEFAULT_QUIET_BAND_HZ
from ..signal.noise import ARNoise, fit_ar
from ..signal.sinusoids import Sinusoid, extract_sinusoid, lowest_resolvable_hz
from ..signal.spectrum import STIMULUS_BAND_HZ, psd_peaks

__all__ = ["QuietAnalysis", "analyse_quiet", "qs_oscillator", "oscillator_near",
           "residual_noise"]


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


def qs_oscillator(quiet, fs, f_q_hz) -> tuple[Sinusoid | None, list, dict]:
    """The QS oscillator of the quiet trial at F_q: A_q and phi_q by eq. 8-9.

    Parameters
    ----------
    quiet : ndarray
        Quiet-standing CoP, mm.
    fs : float
        Sampling rate, Hz.
    f_q_hz : float
        Oscillator frequency, Hz.

    Returns
    -------
    oscillator : Sinusoid or None
        None when `f_q_hz` lies outside [2 fs / N, fs / 2].
    warnings : list of str
        Why there is none: the record cannot resolve `f_q_hz` (two cycles at least).
    details : dict
        ``quiet_rho`` and ``quiet_snr_db`` of the oscillator.
    """
    f_min = lowest_resolvable_hz(quiet.size, fs)
    if not f_min <= f_q_hz <= fs / 2:
        return None, [f"F_q = {f_q_hz:.4g} Hz is outside what the quiet trial can resolve "
                      f"([{f_min:.3g}, {fs / 2:g}] Hz): A_q, phi_q, g and the noise model are "
                      f"undetermined"], {}
    s = extract_sinusoid(quiet, fs, at=f_q_hz)
    return s, [], {"quiet_rho": s.rho, "quiet_snr_db": s.snr_db}


def oscillator_near(quiet, fs, f_q_hz) -> Sinusoid:
    """The quiet record's best sinusoid within two DFT bins of F_q (F_q itself if none fits).

    A residual that keeps the part of the oscillator an error in F_q misses is noisier than
    the noise; removing the record's own best oscillator near F_q avoids that.
    """
    bin_hz = fs / quiet.size
    lo = max(f_q_hz - 2 * bin_hz, lowest_resolvable_hz(quiet.size, fs))
    hi = min(f_q_hz + 2 * bin_hz, fs / 2)
    if hi > lo:
        return extract_sinusoid(quiet, fs, band=(lo, hi))
    return extract_sinusoid(quiet, fs, at=f_q_hz)


@one_blas_thread
def residual_noise(quiet, oscillator: Sinusoid | None, *, ar_order="aic",
                   max_ar_order: int = DEFAULT_MAX_AR_ORDER,
                   ar_method: str = "yule-walker") -> ARNoise:
    """AR noise model (eq. 3-4) of the quiet record minus its mean and `oscillator`.

    Parameters
    ----------
    quiet : ndarray
        Quiet-standing CoP, mm.
    oscillator : Sinusoid or None
        The QS oscillator to remove; None keeps it (the lock test's null: the subject's
        whole sway).
    ar_order : int or "aic", optional
        AR order, or AIC selection up to `max_ar_order`.
    max_ar_order : int, optional
        Bound of the order search.
    ar_method : {"yule-walker", "burg"}, optional
        The estimator (`pllsway.signal.noise.fit_ar`).
    """
    quiet = as_signal(quiet, "quiet")  # before the mean, which would spread a NaN everywhere
    residual = quiet - quiet.mean()
    if oscillator is not None:
        residual = residual - oscillator.waveform()
    return fit_ar(residual, ar_order, max_order=max_ar_order, method=ar_method)


def _distinctness(y, fs, band, rho_peak):
    n = y.size
    df = fs / n
    grid = np.arange(max(band[0], lowest_resolvable_hz(n, fs)), band[1],
                     max(df, (band[1] - band[0]) / 60))
    rhos = [extract_sinusoid(y, fs, at=f).rho for f in grid]
    med = float(np.median(rhos)) if rhos else np.nan
    return float(rho_peak / med) if med > 0 else float("inf")


@one_blas_thread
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
    edge = bool(s.freq - max(lo, lowest_resolvable_hz(y.size, fs)) <= df or hi - s.freq <= df)
    noise = residual_noise(y, s, ar_order=ar_order, max_ar_order=max_ar_order)
    try:
        peaks, _ = psd_peaks(y, fs, band=STIMULUS_BAND_HZ)
    except ValueError:
        peaks = np.array([])
    return QuietAnalysis(
        f_q_hz=s.freq, A_q_mm=s.amplitude, phi_q_rad=s.phase, rho=s.rho, snr_db=s.snr_db,
        at_band_edge=edge, distinctness=_distinctness(y - y.mean(), fs, (lo, hi), s.rho),
        ar_order=noise.order, ar_coeffs=[float(a) for a in noise.coeffs],
        ar_sigma2_mm2=float(noise.sigma2_mm2), psd_peaks_hz=[float(p) for p in peaks],
        band_hz=[lo, hi], fs_hz=fs, duration_s=y.size / fs)
