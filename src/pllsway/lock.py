"""Lock significance: a p-value for "the CoP has a component at the platform frequency beyond
what the subject's own noise produces".

The paper calls a trial locked when the CoP's frequency matches the platform's and
rho_max > 0.2, a threshold with no error rate. Here the statistic is the least-squares
amplitude of the CoP at the platform frequency, 2 |Y(f)| / N, and its null distribution
comes from surrogates: records of the same length drawn from the AR model of the subject's
quiet standing (eq. 4, fitted to the whole quiet record, oscillator included: the subject's
own sway is the null). The p-value is (1 + #{surrogate >= observed}) / (1 + K), exact for
K surrogates under the null.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from ._validation import PllswayInputError, as_signal, check_fs, check_positive
from .noise import ARNoise

__all__ = ["lock_pvalue", "amplitude_at", "DEFAULT_SURROGATES"]

#: Surrogates per trial: p-values resolve down to 1/1000.
DEFAULT_SURROGATES = 999


def amplitude_at(y: np.ndarray, fs: float, f_hz: float) -> np.ndarray:
    """Least-squares amplitude 2 |sum y e^{-i w k}| / N at f_hz of each row of y (mean removed)."""
    y = np.atleast_2d(np.asarray(y, float))
    y = y - y.mean(axis=-1, keepdims=True)
    n = y.shape[-1]
    e = np.exp(-2j * np.pi * f_hz * np.arange(n) / fs)
    return 2 * np.abs(y @ e) / n


def lock_pvalue(cop, fs, f_hz, noise: ARNoise, *, n_surrogates: int = DEFAULT_SURROGATES,
                rng=None, block: int = 200) -> float:
    """p-value of the CoP's component at the platform frequency against AR surrogates.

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
        Number of surrogate records (default 999).
    rng : numpy.random.Generator or int, optional
        Seed of the surrogates.
    block : int, optional
        Surrogates generated at once (bounds memory).

    Returns
    -------
    float
        p in (0, 1].
    """
    fs = check_fs(fs)
    cop = as_signal(cop, "cop", min_length=8)
    check_positive(f_hz, "f_hz")
    if n_surrogates < 1:
        raise PllswayInputError(f"{n_surrogates=} must be >= 1")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    observed = float(amplitude_at(cop, fs, f_hz)[0])
    n = cop.size
    burn = max(2000, 20 * noise.order)
    den = np.r_[1.0, noise.coeffs]
    exceed, done = 0, 0
    while done < n_surrogates:
        m = min(block, n_surrogates - done)
        v = rng.normal(0.0, np.sqrt(noise.sigma2), size=(m, n + burn))
        d = lfilter([1.0], den, v, axis=-1)[:, burn:]
        exceed += int(np.sum(amplitude_at(d, fs, f_hz) >= observed))
        done += m
    return (1 + exceed) / (1 + n_surrogates)
