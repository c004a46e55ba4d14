"""Sinusoid extraction by normalised cross-correlation (paper eq. 5-10).

A record y(k), 0 <= k < N, is compared with unit cosines x(k) = cos(w k) (eq. 5). For each
candidate frequency the normalised cross-correlation rho(j) is evaluated over the lags j of
one period of that frequency, and its peak rho_max(w) (eq. 6) is maximised over w (eq. 7):
first on the DFT grid df = fs/N inside a search band, then by step-wise refinement around
the best grid point until the grid spacing is below ``precision``. The phase comes from the
lag J of the peak, phi = -w J (eq. 8), the amplitude from least squares (eq. 9).

Conventions (docs/conventions.md)
---------------------------------
* The mean is removed first; the component is ``A cos(2 pi f k / fs + phi)`` with k = 0 at
  the first sample and ``A >= 0``.
* Lags: by default only ``0 <= j < ceil(fs / f)`` (one period). The correlation with a
  cosine repeats every period, so this finds the same phase as the paper's ``0 <= j < N``
  without letting a far lag with a few overlapping samples win by accident.
* Normalisation: by default over the overlapping samples only,
  ``sum_{k>=j} y(k) x(k-j) / sqrt(sum_{k>=j} y(k)^2 * sum_{k<N-j} x(k)^2)``, so that
  ``-1 <= rho <= 1``. The textbook full-length form (``normalization="full"``) snaps
  phases near zero to zero and biases the frequency of short records; it is kept only to
  reproduce the paper literally.
* A candidate frequency must give at least two cycles in the record (``f >= 2 fs / N``),
  and refinement never leaves the search band.

Speed
-----
The correlation at lag j equals ``Re[exp(i w j) (Y(w) - S_j(w))]`` with ``Y`` the DTFT of y
at w and ``S_j`` its partial sum over the first j samples. On the DFT grid all ``Y`` come
from one ``rfft``; the partial sums need only the first period of samples. Each candidate
frequency therefore costs O(period) plus one DTFT, instead of the literal O(N^2).
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass

import numpy as np

from .._checks import as_signal, check_band, check_fs, check_positive
from .._phase import wrap
from .._threads import one_blas_thread
from ..defaults import DEFAULT_COP_BAND_HZ
from ..errors import PllswayInputError

__all__ = ["Sinusoid", "extract_sinusoid", "MIN_CYCLES", "lowest_resolvable_hz"]

#: Fewest cycles of a frequency a record must hold for it to be searched or measured: the
#: lags span one period, and a lag with little overlap would correlate perfectly by accident.
MIN_CYCLES = 2


def lowest_resolvable_hz(n: int, fs: float) -> float:
    """Lowest frequency a record of `n` samples at `fs` (Hz) holds `MIN_CYCLES` cycles of, Hz.

    Examples
    --------
    >>> lowest_resolvable_hz(12000, 100.0)
    0.016666666666666666
    """
    return MIN_CYCLES * fs / n


_REFINE_POINTS = 11  # candidate frequencies per refinement step (spacing shrinks 5x a step)


@dataclass(frozen=True)
class Sinusoid:
    """A sinusoidal component ``amplitude * cos(2 pi freq k / fs + phase)``.

    Attributes
    ----------
    freq : float
        Frequency, Hz.
    amplitude : float
        Amplitude (>= 0), in the unit of the input signal (mm for CoP).
    phase : float
        Phase at the first sample, rad, wrapped to (-pi, pi].
    rho : float
        Peak normalised cross-correlation rho_max at `freq` (eq. 6), in [-1, 1].
    lag : int
        Lag J of the correlation peak, samples (eq. 8).
    snr_db : float
        10 log10 of the power of the extracted sinusoid over that of the residual, dB.
    fs : float
        Sampling rate of the record, Hz.
    n : int
        Number of samples of the record.
    """

    freq: float
    amplitude: float
    phase: float
    rho: float
    lag: int
    snr_db: float
    fs: float
    n: int

    def waveform(self, n: int | None = None) -> np.ndarray:
        """Samples of the sinusoid for k = 0..n-1 (default: the record length)."""
        k = np.arange(self.n if n is None else n)
        return self.amplitude * np.cos(2 * np.pi * self.freq * k / self.fs + self.phase)

    def to_dict(self) -> dict:
        """Plain-Python dictionary of the fields."""
        return {k: (int(v) if k in ("lag", "n") else float(v)) for k, v in asdict(self).items()}


def _cos2_sum(w: np.ndarray, m: np.ndarray) -> np.ndarray:
    """sum_{k=0}^{m-1} cos^2(w k) in closed form, broadcasting over w and m."""
    theta = 2.0 * w
    s = np.sin(theta / 2.0)
    safe = np.abs(s) > 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        geo = np.where(
            safe,
            np.sin(m * theta / 2.0) * np.cos((m - 1) * theta / 2.0) / np.where(safe, s, 1.0),
            m * np.cos((m - 1) * theta / 2.0),
        )
    return m / 2.0 + geo / 2.0


def _overlap_cos2(w: np.ndarray, rot: np.ndarray, n: int) -> np.ndarray:
    """sum_{k < n-j} cos^2(w k) for each row frequency w and lag j, from rot = exp(-i w j).

    = (n-j)/2 + Re[(1 - e^{2iw(n-j)}) / (1 - e^{2iw})] / 2 with e^{2iw(n-j)} = e^{2iwn} rot^2:
    one complex exponential a row instead of sin and cos of every (w, j).
    """
    M = (n - np.arange(rot.shape[1]))[None, :]
    e2n = np.exp(2j * w * n)[:, None]
    den2 = (1 - np.exp(2j * w))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        geo = np.where(np.abs(den2) > 1e-12, np.real((1 - e2n * rot * rot) / den2), M)
    return M / 2 + geo / 2


def _phasors(w, n: int, sign: float = -1.0) -> np.ndarray:
    """exp(sign i w k) for k = 0..n-1, shape (len(w), n), from two short tables.

    k = q M + r with M ~ sqrt(n): exp(i w k) = exp(i w q M) exp(i w r), so a row costs
    ~2 sqrt(n) complex exponentials and n products instead of n exponentials (numpy's
    complex exp is ~25 ns an element; the products are ~1 ns). The error is a few ulp.
    """
    w = np.atleast_1d(np.asarray(w, dtype=float))[:, None]
    M = max(1, int(np.ceil(np.sqrt(n))))
    Q = -(-n // M)
    lo = np.exp(sign * 1j * w * np.arange(M))
    hi = np.exp(sign * 1j * w * (M * np.arange(Q)))
    return (hi[:, :, None] * lo[:, None, :]).reshape(w.shape[0], Q * M)[:, :n]


def _dtft(y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Y(w) = sum_k y(k) exp(-i w k) at each angular frequency w (rad/sample)."""
    out = np.empty(w.size, dtype=complex)
    for i in range(0, w.size, 16):  # blocks bound the temporary (16 x N) matrix
        out[i : i + 16] = _phasors(w[i : i + 16], y.size) @ y
    return out


@functools.lru_cache(maxsize=16)
def _step_phasors(dw: float, n: int) -> np.ndarray:
    """exp(-i dw k), k < n, kept read-only: the refinement's candidate spacing dw depends
    only on the record's length and rate and on the round, so every extraction of a cohort's
    trials uses the same few (16 at most, 190 kB each for 120 s at 100 Hz)."""
    r = _phasors(dw, n)[0]
    r.setflags(write=False)
    return r


def _dtft_spaced(y: np.ndarray, w0: float, dw: float, count: int) -> np.ndarray:
    """DTFT at the equally spaced w0 + j dw, j < count, by a recurrence across frequencies.

    Y_j = sum_k z_k r_k^j with z_k = y_k exp(-i w0 k) and r_k = exp(-i dw k): two complex
    exponentials of length N instead of one per frequency.
    """
    v = y * _phasors(w0, y.size)[0]
    r = _step_phasors(float(dw), y.size)
    out = np.empty(count, dtype=complex)
    for j in range(count):
        out[j] = v.sum()
        if j + 1 < count:
            v *= r
    return out


def _cos2_sums(w, rot, n: int, normalization: str) -> np.ndarray:
    """The x-energy of each (frequency, lag): sum_{k<N-j} cos^2(w k) ("overlap") or
    sum_{k<N} cos^2(w k) ("full"), shape of `rot`."""
    if normalization == "overlap":
        return _overlap_cos2(w, rot, n)
    return _cos2_sum(w, np.full(w.shape, n))[:, None] * np.ones((1, rot.shape[1]))


def _peak(y, Y, rot, ex, n_lags, ey_tail, normalization):
    """Peak of rho(j) over the lags of each row: (rho_max, J).

    ``rot = exp(-i w j)`` (rows x lags), ``Y`` the DTFT of y at each row's w, ``ex`` from
    `_cos2_sums`, ``n_lags`` the lags of each row, ``ey_tail[j]`` = sum_{k>=j} y(k)^2
    (only ey_tail[0], the whole record, for "full"). rho(j) = Re[conj(rot) (Y - S_j)] /
    sqrt(ey ex) with S_j the partial sum of y(k) rot(k) over k < j, clipped to [-1, 1];
    the loop is compiled (`pllsway.signal._correlation`).
    """
    from ._correlation import peak_rows  # numba: imported on first extraction only

    return peak_rows(y, np.ascontiguousarray(Y), rot, ex, np.asarray(n_lags, np.int64),
                     ey_tail, normalization == "overlap")


@functools.lru_cache(maxsize=4)
def _grid_tables(n: int, fs: float, kmin: int, kmax: int, lags: str,
                 normalization: str) -> tuple:
    """Signal-independent parts of the correlation on DFT bins kmin..kmax, per block.

    Each block of neighbouring bins m (w = 2 pi m / N) holds the lag rotations
    ``rot = exp(-i w j)``, the cos^2 sums of the normalisation and the number of lags of
    each bin's period. They depend only on N, fs and the bins, so the trials of a cohort,
    which share a length, share them (read-only, cached; the first extraction of a length
    pays for them, ~1 ms for 120 s at 100 Hz).
    """
    bins = np.arange(kmin, kmax + 1)
    n_lags = _lag_count(bins * (fs / n), fs, n, lags)
    # blocks of 16 neighbouring bins: a block's lag matrix is only as wide as its own
    # longest period, and stays in cache (larger blocks measured slower)
    block = int(np.clip(2_000_000 // max(1, int(n_lags.max())), 1, 16))
    out = []
    for i in range(0, bins.size, block):
        m, L_m = bins[i:i + block], n_lags[i:i + block]
        w = 2 * np.pi * m / n
        rot = _phasors(w, int(L_m.max()))
        ex = _cos2_sums(w, rot, n, normalization)
        L_m = L_m.astype(np.int64)
        for arr in (rot, ex, L_m):
            arr.setflags(write=False)
        out.append((i, rot, ex, L_m))
    return tuple(out)


def _grid_correlation(y, ey_tail, Y, table, normalization):
    """Peak correlation (rho_max, J) of every DFT bin of the band, from `_grid_tables`."""
    parts = [_peak(y, Y[i:i + rot.shape[0]], rot, ex, L_m, ey_tail, normalization)
             for i, rot, ex, L_m in table]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _peak_correlation(y, w, Y, n_lags, ey_tail, normalization):
    """Peak of rho(j) over lags 0..n_lags-1 for each frequency in w.

    Returns (rho_max, J) arrays. ``Y`` is the DTFT of y at w; ``ey_tail[j]`` is
    sum_{k>=j} y(k)^2.
    """
    rot = _phasors(w, int(n_lags.max()))  # exp(-i w j)
    return _peak(y, Y, rot, _cos2_sums(w, rot, y.size, normalization), n_lags, ey_tail,
                 normalization)


def _lag_count(freqs_hz, fs, n, lags):
    if lags == "period":
        return np.minimum(np.ceil(fs / freqs_hz).astype(int), n)
    return np.full(freqs_hz.shape, n)


def _evaluate(y, fs, freqs, Y, ey_tail, lags, normalization):
    w = 2 * np.pi * freqs / fs
    n_lags = _lag_count(freqs, fs, y.size, lags)
    # Blocks of neighbouring frequencies: each block's lag matrix is as wide as its own
    # longest period (not the band's), and its size stays bounded.
    block = int(np.clip(2_000_000 // max(1, int(n_lags.max())), 1, 32))
    parts = [
        _peak_correlation(y, w[i : i + block], Y[i : i + block], n_lags[i : i + block],
                          ey_tail, normalization)
        for i in range(0, w.size, block)
    ]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _refinement_candidates(y, fs, f_best, half, lo, hi):
    """The 11 candidates f_best + linspace(-half, half) clipped to the band, and their DTFT.

    Equally spaced candidates share one recurrence; a candidate clipped to a band edge is
    replaced by the edge itself (evaluated directly).
    """
    grid = f_best + np.linspace(-half, half, _REFINE_POINTS)
    inside = (grid >= lo) & (grid <= hi)
    w = 2 * np.pi / fs
    Y_all = _dtft_spaced(y, w * grid[0], w * (grid[1] - grid[0]), grid.size)
    freqs, Y = list(grid[inside]), list(Y_all[inside])
    for edge, outside in ((lo, grid < lo), (hi, grid > hi)):
        if outside.any() and edge not in freqs:
            freqs.append(edge)
            Y.append(_dtft(y, np.array([w * edge]))[0])
    order = np.argsort(freqs)
    return np.asarray(freqs)[order], np.asarray(Y)[order]


def _search_frequency(y, fs, lo, hi, precision, lags, normalization, ey_tail):
    """Grid search on the DFT grid inside [lo, hi], then step-wise refinement (eq. 7)."""
    n = y.size
    df = fs / n
    kmin, kmax = int(np.ceil(lo / df)), int(np.floor(hi / df))
    if kmax >= kmin:
        bins = np.arange(kmin, kmax + 1)
        freqs = bins * df
        Y = np.fft.rfft(y)[kmin : kmax + 1]
        rho, J = _grid_correlation(y, ey_tail, Y,
                                   _grid_tables(n, fs, kmin, kmax, lags, normalization),
                                   normalization)
    else:  # band narrower than one DFT bin: start from its centre
        freqs = np.array([(lo + hi) / 2])
        Y = _dtft(y, 2 * np.pi * freqs / fs)
        rho, J = _evaluate(y, fs, freqs, Y, ey_tail, lags, normalization)
    best = int(np.argmax(rho))
    f_best, rho_best, lag_best = freqs[best], rho[best], J[best]
    half = df
    while True:
        step = 2 * half / (_REFINE_POINTS - 1)
        cand, Y = _refinement_candidates(y, fs, f_best, half, lo, hi)
        rho, J = _evaluate(y, fs, cand, Y, ey_tail, lags, normalization)
        i = int(np.argmax(rho))
        if rho[i] >= rho_best:
            f_best, rho_best, lag_best = cand[i], rho[i], J[i]
        if step <= precision:
            break
        half = step
    return float(f_best), float(rho_best), int(lag_best)


def _amplitude_and_snr(y, fs, f_hz, phase):
    """Least-squares amplitude (eq. 9) for the given frequency and phase, and the SNR."""
    # cos(w k + phase) as the real part of exp(i phase) exp(i w k), the latter from two
    # short tables (`_phasors`): a third of numpy's cos of every sample, and more accurate
    # at large k, where w k is a phase of thousands of radians
    z = np.real(_phasors(2 * np.pi * f_hz / fs, y.size, sign=1.0)[0] * np.exp(1j * phase))
    zz = float(z @ z)
    amp = float(y @ z) / zz if zz > 0 else 0.0
    if amp < 0:  # keep A >= 0: a negative amplitude is a half-period phase shift
        amp, phase = -amp, wrap(phase + np.pi)
        z = -z
    xhat = amp * z
    ps, pn = float(xhat @ xhat), float((y - xhat) @ (y - xhat))
    if ps == 0:
        snr = -np.inf
    elif pn == 0:
        snr = np.inf
    else:
        snr = 10 * np.log10(ps / pn)
    return amp, float(phase), float(snr)


@one_blas_thread
def extract_sinusoid(
    y,
    fs,
    *,
    band=DEFAULT_COP_BAND_HZ,
    at=None,
    precision=1e-4,
    lags="period",
    normalization="overlap",
) -> Sinusoid:
    """Extract the dominant sinusoidal component of a record (paper eq. 5-10).

    Parameters
    ----------
    y : array_like, shape (N,)
        The record (CoP or platform), any unit; the mean is removed first.
    fs : float
        Sampling rate, Hz.
    band : (float, float), optional
        Frequency search band (lo, hi), Hz. Default `DEFAULT_COP_BAND_HZ` = (0.25, 1.2) Hz,
        suited to CoP sway (below 0.3 Hz the drift dominates). For a platform channel use a
        wider band such as `DEFAULT_PLATFORM_BAND_HZ`. Ignored when `at` is given.
    at : float, optional
        Frequency, Hz, at which to measure phase and amplitude without a search
        (eq. 8-9 with the frequency given).
    precision : float, optional
        Frequency precision of the search, Hz: refinement stops once the candidate grid
        spacing is at most this value. Default 1e-4 Hz.
    lags : {"period", "all"}, optional
        Lags searched: one period of the candidate frequency (default), or every lag
        ``0 <= j < N`` as printed in eq. 6.
    normalization : {"overlap", "full"}, optional
        Normalise each lag over its overlapping samples (default), or over the full
        record length (the textbook form; biased, for reproducing the paper only).

    Returns
    -------
    Sinusoid
        Frequency (Hz), amplitude (unit of `y`), phase (rad), rho_max, lag, SNR (dB).

    Raises
    ------
    PllswayInputError
        If `y` is not a finite 1-D signal, is constant, is too short for two cycles of
        the lowest frequency searched, or an option is out of range.

    Examples
    --------
    >>> import numpy as np
    >>> fs = 100.0
    >>> k = np.arange(6000)
    >>> y = 2.0 * np.cos(2 * np.pi * 0.6 * k / fs + 0.5)
    >>> s = extract_sinusoid(y, fs)
    >>> round(s.freq, 3), round(s.amplitude, 2), round(s.rho, 3)
    (0.6, 2.0, 1.0)
    """
    fs = check_fs(fs)
    y = as_signal(y, "y", min_length=4)
    if lags not in ("period", "all"):
        raise PllswayInputError(f"lags={lags!r} must be 'period' or 'all'")
    if normalization not in ("overlap", "full"):
        raise PllswayInputError(f"normalization={normalization!r} must be 'overlap' or 'full'")
    precision = check_positive(precision, "precision")
    scale = float(np.max(np.abs(y)))
    if float(np.ptp(y)) <= 1e-12 * scale or scale == 0:
        raise PllswayInputError("y is constant: there is no sinusoid to extract")
    y = y - y.mean()
    n = y.size
    f_min = lowest_resolvable_hz(n, fs)
    ey_tail = np.concatenate([np.cumsum((y * y)[::-1])[::-1], [0.0]])
    if at is not None:
        f = check_positive(at, "at")
        if f < f_min or f > fs / 2:
            raise PllswayInputError(
                f"at={at!r} Hz must lie in [2 fs/N, fs/2] = [{f_min:.4g}, {fs / 2:g}] Hz "
                f"for a record of {n} samples (two cycles at least)"
            )
        freqs = np.array([f])
        rho, J = _evaluate(y, fs, freqs, _dtft(y, 2 * np.pi * freqs / fs), ey_tail, lags,
                           normalization)
        freq, rho_max, lag = f, float(rho[0]), int(J[0])
    else:
        lo, hi = check_band(band, fs)
        if hi < f_min:
            raise PllswayInputError(
                f"record of {n} samples ({n / fs:g} s) is too short for band={band!r} Hz: "
                f"two cycles need f >= {f_min:.4g} Hz"
            )
        freq, rho_max, lag = _search_frequency(
            y, fs, max(lo, f_min), hi, precision, lags, normalization, ey_tail
        )
    phase = wrap(-2 * np.pi * freq * lag / fs)  # eq. 8
    amp, phase, snr = _amplitude_and_snr(y, fs, freq, phase)
    return Sinusoid(freq=float(freq), amplitude=amp, phase=phase, rho=rho_max, lag=lag,
                    snr_db=snr, fs=fs, n=n)
