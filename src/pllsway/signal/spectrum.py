"""Spectral peaks of a record: where the paper picks stimulus frequencies from.

The paper picks two of each subject's four stimulus frequencies "using the two largest
peaks in the power density spectrum of the quiet standing sway" (Methods A), within its
stimulus band 0.3-1.1 Hz.
"""

from __future__ import annotations

import numpy as np

from .._checks import as_signal, check_band, check_fs
from ..errors import PllswayInputError

__all__ = ["psd_peaks", "STIMULUS_BAND_HZ"]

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
