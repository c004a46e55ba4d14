"""Compiled peak search of the normalised cross-correlation over lags (numba).

`pllsway.signal.sinusoids` evaluates rho(j) of many candidate frequencies, each over the
lags of one period. As numpy array operations that took a dozen passes over a
(frequencies x lags) block with its temporaries; this loop takes one pass, and each
frequency only over its own lags. It computes what `sinusoids._peak` wrote as array
operations, in the same order (no fastmath): the partial sums accumulate sample by sample
as a cumulative sum does, and the products are the complex products written out. numpy's
complex product may use fused multiply-adds where this loop does not, so rho can differ in
its last two bits (the lags chosen were the same on 1500 random extractions).
Imported on first use: `import pllsway` does not import numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .._jit import CACHE

__all__ = ["peak_rows"]


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def peak_rows(y, Y, rot, ex, n_lags, ey_tail, overlap):
    """Peak of rho(j) over lags 0..n_lags[r]-1 of each row r: (rho_max, J).

    Parameters
    ----------
    y : ndarray, shape (N,)
        The record (mean removed).
    Y : ndarray of complex, shape (rows,)
        Its DTFT at each row's frequency w.
    rot : ndarray of complex, shape (rows, L)
        exp(-i w j) of each row's w and lag j < L.
    ex : ndarray, shape (rows, L)
        The cosine's energy at each (row, lag) (`sinusoids._cos2_sums`).
    n_lags : ndarray of int, shape (rows,)
        Lags of each row (at most L).
    ey_tail : ndarray, shape (N,)
        sum_{k >= j} y(k)^2.
    overlap : bool
        Normalise over the overlapping samples (ey_tail[j]) or the whole record
        (ey_tail[0]).

    Returns
    -------
    rho : ndarray, shape (rows,)
        The peak, in [-1, 1] (-inf for a row of no lags).
    J : ndarray of int, shape (rows,)
        Its first lag.
    """
    rows = rot.shape[0]
    if rows and np.max(n_lags) > rot.shape[1]:
        raise ValueError("n_lags exceeds the lags of rot")
    rho_max = np.empty(rows)
    lag = np.zeros(rows, dtype=np.int64)
    for r in range(rows):
        best = -np.inf
        s_re = 0.0  # partial sum S_j = sum_{k<j} y(k) exp(-i w k)
        s_im = 0.0
        y_re, y_im = Y[r].real, Y[r].imag
        for j in range(n_lags[r]):
            if j > 0:
                rr, ri = rot[r, j - 1].real, rot[r, j - 1].imag
                # (y + 0i)(rr + i ri), as numpy multiplies a real by a complex array
                s_re += y[j - 1] * rr - 0.0 * ri
                s_im += y[j - 1] * ri + 0.0 * rr
            rr, ri = rot[r, j].real, rot[r, j].imag
            z_re, z_im = y_re - s_re, y_im - s_im
            c = rr * z_re - (-ri) * z_im  # Re[conj(rot) (Y - S_j)]
            den = math.sqrt((ey_tail[j] if overlap else ey_tail[0]) * ex[r, j])
            rho = c / den if den > 0 else 0.0
            rho = -1.0 if rho < -1.0 else (1.0 if rho > 1.0 else rho)
            if rho > best:
                best = rho
                lag[r] = j
        rho_max[r] = best
    return rho_max, lag

