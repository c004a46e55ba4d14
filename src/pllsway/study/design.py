"""Stimulus design from quiet standing: the spectral peaks the paper uses.

The paper picks two of each subject's four stimulus frequencies "using the two largest
peaks in the power density spectrum of the quiet standing sway" (Methods A), within its
stimulus band 0.3-1.1 Hz.
"""

from __future__ import annotations

import numpy as np

from .._checks import as_signal, check_band, check_fs
from ..errors import PllswayInputError

__all__ = ["psd_peaks", "suggest_stimuli", "STIMULUS_BAND_HZ"]

#: The paper's stimulus band, Hz (Discussion C: "[0.3, 1.1] Hz").
STIMULUS_BAND_HZ = (0.3, 1.1)


def psd_peaks(y, fs, *, band=STIMULUS_BAND_HZ, n_peaks: int = 2, segment_s: float = 20.0):
    """Frequencies of the largest local maxima of the Welch PSD inside `band`.

    Parameters
    ----------
    y : array_like
        Quiet-standing CoP, mm.
    fs : float
        Sampling rate, Hz.
    band : (float, float), optional
        Band searched, Hz (default: the paper's stimulus band 0.3-1.1 Hz).
    n_peaks : int, optional
        Number of peaks returned (default 2, the paper's protocol).
    segment_s : float, optional
        Welch segment length, s (Hamming window, 50 % overlap, zero-padded 8x so the peak
        position is read on a fine grid). 20 s resolves about 0.05 Hz with about five
        averaged segments in a 60 s record, enough to tell a peak from estimation noise.

    Returns
    -------
    freqs : ndarray
        Peak frequencies, Hz, largest peak first (fewer if the band holds fewer peaks).
    power : ndarray
        PSD at those peaks, mm^2/Hz.
    """
    fs = check_fs(fs)
    y = as_signal(y, "y", min_length=16)
    lo, hi = check_band(band, fs)
    nper = int(min(y.size, round(segment_s * fs)))
    from scipy.signal import find_peaks, welch  # slow to import: only when used

    f, p = welch(y - y.mean(), fs=fs, window="hamming", nperseg=nper,
                 nfft=8 * int(2 ** np.ceil(np.log2(nper))))
    inside = (f >= lo) & (f <= hi)
    idx, _ = find_peaks(p)
    idx = idx[inside[idx]]
    if idx.size == 0:
        raise PllswayInputError(f"no spectral peak inside band={band!r} Hz")
    order = idx[np.argsort(p[idx])[::-1]][:n_peaks]
    return f[order], p[order]


def suggest_stimuli(f_q_hz: float, A_f: float, *, amplitudes=(0.5, 1.5),
                    lambdas=(-0.75, -0.25, 0.25, 0.75), band=STIMULUS_BAND_HZ):
    """Stimuli inside the predicted hold-in range that spread lambda, at two amplitudes.

    A trial at normalised frequency lambda (eq. 29) and amplitude A sits at
    f = F_q + lambda A A_f / (4 pi). Spreading lambda over most of -1..1 at two or more
    amplitudes makes tau_d, F_q and A_f identifiable (FINDINGS.md); |lambda| <= 0.75 keeps a
    margin from the hold-in edge, where lock is fragile. Frequencies outside `band` are
    left out.

    Returns
    -------
    list of dict
        ``{"f_hz", "amplitude", "lambda"}`` rows, by amplitude then frequency.
    """
    lo, hi = band
    out = []
    for a in amplitudes:
        for lam in lambdas:
            f = f_q_hz + lam * a * A_f / (4 * np.pi)
            if lo <= f <= hi:
                out.append({"f_hz": float(f), "amplitude": float(a), "lambda": float(lam)})
    return out
