"""Phase lock: the paper's criterion, and a p-value against the subject's own noise.

The paper's criterion (Results A, `LockCriterion`): a trial is locked when the CoP's own
frequency matches the platform's, |f_platform - f_cop| < fs / (2 P), and rho_max > 0.2.

The p-value (`lock_pvalue`) asks instead whether "the CoP has a component at the platform
frequency beyond what the subject's own noise produces". `lock_decisions` applies either
test to a subject's measured trials.

The paper's rho_max > 0.2 is a threshold with no error rate. Here the statistic is the least-squares
amplitude of the CoP at the platform frequency, 2 |Y(f)| / N (mean removed), and the null is
the subject's own sway: the AR model of the whole quiet-standing record (eq. 4, oscillator
included), driven by Gaussian white noise.

Under that null the statistic's distribution is known exactly, so no surrogates are needed
(default): Y(f) = sum_k c_k d(k) with c_k = e^{-iwk} minus its mean is linear in the
Gaussian record d, so (Re Y, Im Y) is a 2-D Gaussian whose covariance is c^T R c with R the
Toeplitz autocovariance of the AR model (`ARNoise.autocovariance`, products by FFT), and
P(|Y| >= y) for a 2-D Gaussian with eigenvalues l1, l2 is
(1 / (2 pi sqrt(l1 l2))) int_0^{2 pi} exp(-y^2 q / 2) / q dtheta, q = cos^2/l1 + sin^2/l2.
This is the limit of infinitely many surrogates drawn from the same model (about 1 ms a
trial instead of ~1 s for 999). Surrogates stay available (`n_surrogates`): records of the
trial's length drawn from the model, p = (1 + #{surrogate >= observed}) / (1 + K).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.fft import next_fast_len, rfft

from .._checks import as_signal, check_fs, check_positive
from .._phase import phasor
from .._threads import one_blas_thread
from ..defaults import DEFAULT_RHO_THRESHOLD, LOCK_TESTS
from ..errors import PllswayInputError
from ..options import check_part
from ..signal.noise import ARNoise

__all__ = ["LockCriterion", "lock_pvalue", "lock_decisions", "amplitude_at",
           "phasor_noise_covariance", "DEFAULT_SURROGATES"]


@dataclass(frozen=True)
class LockCriterion:
    """Phase-lock criterion of the paper (Results A).

    Attributes
    ----------
    rho_threshold : float
        Lock needs the CoP's rho_max above this value (paper: 0.2).
    freq_tolerance_factor : float
        Lock needs |f_platform - f_cop| < factor * fs / P, Hz, P the trial's samples
        (paper: 0.5, i.e. fs / (2 P), half the DFT bin).
    """

    rho_threshold: float = DEFAULT_RHO_THRESHOLD
    freq_tolerance_factor: float = 0.5

    def __post_init__(self):
        check_part(self, "lock")  # finite floats from here on
        r = self.rho_threshold
        if not 0 <= r < 1:
            raise PllswayInputError(f"rho_threshold={r!r} must be a number in [0, 1)",
                                    parameter="rho_threshold")
        object.__setattr__(self, "freq_tolerance_factor",
                           check_positive(self.freq_tolerance_factor, "freq_tolerance_factor"))

    def tolerance_hz(self, fs: float, n: int) -> float:
        """Frequency tolerance for a trial of n samples at fs, Hz."""
        return self.freq_tolerance_factor * fs / n

    def is_locked(self, f_platform: float, f_cop: float, rho: float, fs: float, n: int) -> bool:
        """Whether the CoP is phase locked to the platform."""
        return bool(abs(f_platform - f_cop) < self.tolerance_hz(fs, n)
                    and rho > self.rho_threshold)


#: Surrogates per trial when surrogates are asked for: p-values resolve down to 1/1000.
DEFAULT_SURROGATES = 999

_ANGLES = 2048  # trapezoid nodes of the angular integral (periodic: converges geometrically)

#: Smallest exact p-value reported: below it the tail is far beyond what an AR model of
#: sway can claim, and the value would underflow to 0 (which is not a p-value).
P_FLOOR = 1e-16


def amplitude_at(y: np.ndarray, fs: float, f_hz: float) -> np.ndarray:
    """Least-squares amplitude 2 |Y(f)| / N at f_hz of each row of y (`pllsway._phase.phasor`)."""
    y = np.atleast_2d(np.asarray(y, float))
    return 2 * np.abs(phasor(y, fs, f_hz)) / y.shape[-1]


def phasor_noise_covariance(n: int, fs: float, f_hz: float, noise: ARNoise) -> np.ndarray:
    """2 x 2 covariance of (Re Y, Im Y), Y = sum_k (d_k - mean d) e^{-iwk}, d ~ the AR model.

    That is B' T B, B the (n, 2) basis (real and imaginary part of the mean-removed
    exponential) and T the Toeplitz matrix of the model's autocovariance r(0..n-1). T is the
    top left block of the symmetric circulant C of length L >= 2n - 1 whose first column is
    r, zeros, and r reversed; B padded with zeros to L gives B' C B = sum_f R_f B_f* B_f / L
    over the DFT (R the real spectrum of that column). L is a length the FFT factors well:
    2n - 1 is often a product of large primes (23999 = 103 x 233 for a 120 s trial at
    100 Hz, where a direct Toeplitz product took 22 ms and this takes about 1 ms).
    """
    w = 2 * np.pi * f_hz / fs
    c = np.exp(-1j * w * np.arange(n))
    c -= c.mean()
    basis = np.stack([c.real, c.imag])  # (2, n)
    r = noise.autocovariance(n)
    size = next_fast_len(2 * n - 1, real=True)
    column = np.zeros(size)
    column[:n] = r
    column[size - n + 1:] = r[:0:-1]
    spectrum = rfft(column).real  # C is symmetric: its eigenvalues are real
    b = rfft(basis, size, axis=1)
    weight = np.full(b.shape[1], 2.0)  # each bin but 0 (and L/2) stands for two
    weight[0] = 1.0
    if size % 2 == 0:
        weight[-1] = 1.0
    wb = b * (weight * spectrum)
    return (wb @ b.conj().T).real / size


def _gaussian_exceedance(radius: float, cov: np.ndarray) -> float:
    """P(|Z| >= radius) for a zero-mean 2-D Gaussian Z with covariance `cov`."""
    l1, l2 = np.linalg.eigvalsh(cov)
    if not l1 > 0:
        raise PllswayInputError("the noise model has no power at this frequency")
    th = np.linspace(0.0, 2 * np.pi, _ANGLES, endpoint=False)
    q = np.cos(th) ** 2 / l2 + np.sin(th) ** 2 / l1
    p = np.mean(np.exp(-0.5 * radius * radius * q) / q) / np.sqrt(l1 * l2)
    return float(min(1.0, max(p, P_FLOOR)))


@one_blas_thread
def lock_pvalue(cop, fs, f_hz, noise: ARNoise, *, n_surrogates: int | None = None,
                rng=None, block: int = 200) -> float:
    """p-value of the CoP's component at the platform frequency under the subject's noise.

    Parameters
    ----------
    cop : array_like
        The trial's CoP, mm.
    fs : float
        Sampling rate, Hz.
    f_hz : float
        Platform frequency, Hz.
    noise : ARNoise
        The subject's noise model (AR fit of quiet standing).
    n_surrogates : int, optional
        None (default): the exact null distribution. A number K: K surrogate records
        instead (p resolves down to 1 / (K + 1)).
    rng : numpy.random.Generator or int, optional
        Seed of the surrogates.
    block : int, optional
        Surrogates generated at once (bounds memory).

    Returns
    -------
    float
        p in (0, 1]; exact values below `P_FLOOR` (1e-16) are reported as `P_FLOOR`.
    """
    fs = check_fs(fs)
    cop = as_signal(cop, "cop", min_length=8)
    check_positive(f_hz, "f_hz")
    observed = float(amplitude_at(cop, fs, f_hz)[0])
    n = cop.size
    if n_surrogates is None:
        return _gaussian_exceedance(observed * n / 2, phasor_noise_covariance(n, fs, f_hz, noise))
    if n_surrogates < 1:
        raise PllswayInputError(f"{n_surrogates=} must be >= 1")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    exceed, done = 0, 0
    while done < n_surrogates:
        m = min(block, n_surrogates - done)
        d = noise.synthesize(n, rng, count=m)
        exceed += int(np.sum(amplitude_at(d, fs, f_hz) >= observed))
        done += m
    return (1 + exceed) / (1 + n_surrogates)


@one_blas_thread
def lock_decisions(measurements, cops, fs, noise: ARNoise | None, *, test: str = "paper",
                   criterion: LockCriterion | None = None, alpha: float = 0.05,
                   band=(0.0, np.inf), n_surrogates: int | None = None, seed: int = 0):
    """Each trial's lock p-value, and with ``test="pvalue"`` its lock decision from it.

    With the p-value test, locked means: the CoP's own frequency matches the platform's (the
    paper's frequency criterion: the oscillator follows the platform), lock_p < `alpha`
    (the component is beyond the subject's noise) and the platform frequency lies inside
    the CoP search `band`, in place of the paper's rho_max > 0.2.

    Parameters
    ----------
    measurements : list of TrialMeasurement
        The trials as measured, with the paper's lock decision.
    cops : list of ndarray
        Each trial's CoP, mm, in the same order.
    fs : float
        Sampling rate, Hz.
    noise : ARNoise or None
        The subject's noise model (the AR model of the whole quiet record); None (no quiet
        trial) leaves the measurements as they are.
    test : {"paper", "pvalue"}, optional
        Which decision `locked` holds.
    criterion : LockCriterion, optional
        The frequency tolerance (default: the paper's).
    alpha : float, optional
        p-value below which a trial counts as locked.
    band : (float, float), optional
        CoP search band, Hz.
    n_surrogates : int, optional
        None: exact p-values; K: from K surrogate records per trial.
    seed : int, optional
        Seed of the surrogates (trial i uses the stream (seed, 7919, i)).

    Returns
    -------
    list of TrialMeasurement
        With `lock_p` set, and `locked` from the p-value test when asked.
    """
    if test not in LOCK_TESTS:
        raise PllswayInputError(f"lock_test={test!r} must be one of {LOCK_TESTS}",
                                parameter="lock_test")
    if noise is None:
        return list(measurements)
    criterion = criterion or LockCriterion()
    lo, hi = band
    out = []
    for i, (m, cop) in enumerate(zip(measurements, cops, strict=True)):
        p = lock_pvalue(cop, fs, m.f_platform_hz, noise, n_surrogates=n_surrogates,
                        rng=np.random.default_rng([seed, 7919, i]))
        locked = m.locked
        if test == "pvalue":
            same_f = abs(m.f_platform_hz - m.f_cop_hz) < criterion.tolerance_hz(fs, m.n)
            locked = bool(p < alpha and same_f and lo <= m.f_platform_hz <= hi)
        out.append(replace(m, lock_p=p, locked=locked))
    return out
