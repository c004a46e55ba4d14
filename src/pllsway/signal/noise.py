"""Auto-regressive noise model of quiet-standing sway (paper eq. 3-4).

The residual d(k) = y(k) - x_q(k) of quiet standing is modelled as white noise v(k) of
variance sigma^2 shaped by an all-pole filter, with the paper's sign convention

    d(k) = v(k) - sum_{i=1}^{n} a_i d(k - i)          (eq. 4)

so the filter is ``1 / (1 + a_1 z^-1 + ... + a_n z^-n)`` (scipy's ``lfilter([1], [1, *a])``).
The coefficients solve the Yule-Walker equations built from the biased autocorrelation
estimate (which keeps the Toeplitz matrix positive definite, hence the filter stable).

References
----------
S. Haykin, *Adaptive Filter Theory*, 4th ed., Prentice Hall, 2002 (the paper's [24]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_toeplitz

from .._checks import as_signal, check_positive
from ..errors import PllswayInputError

__all__ = ["ARNoise", "fit_ar", "yule_walker", "check_ar_order", "DEFAULT_MAX_AR_ORDER"]


def _lfilter(*args, **kwargs):
    """scipy.signal.lfilter, imported on first use (scipy.signal is slow to import)."""
    from scipy.signal import lfilter

    return lfilter(*args, **kwargs)


def _lfiltic(*args, **kwargs):
    """scipy.signal.lfiltic, imported on first use."""
    from scipy.signal import lfiltic

    return lfiltic(*args, **kwargs)


#: Largest order tried by AIC selection. Sway sampled at 100 Hz has its power below a few
#: Hz; low orders capture that spectrum, and a bound keeps a long record from buying
#: spurious high-order detail.
DEFAULT_MAX_AR_ORDER = 12

#: Samples discarded at the start of synthesis so the output is stationary, at least.
_BURN_IN = 2000


@dataclass(frozen=True)
class ARNoise:
    """An AR(n) noise model d(k) = v(k) - sum a_i d(k-i), v white with variance sigma2.

    Attributes
    ----------
    coeffs : tuple of float
        a_1..a_n in the paper's sign convention (eq. 4).
    sigma2 : float
        Variance of the driving white noise v, unit^2 (mm^2 for CoP).
    """

    coeffs: tuple
    sigma2: float

    @property
    def order(self) -> int:
        """Model order n."""
        return len(self.coeffs)

    def variance(self) -> float:
        """Stationary variance of d, unit^2, from the impulse response of the filter."""
        h = _lfilter([1.0], np.r_[1.0, self.coeffs], np.r_[1.0, np.zeros(20000)])
        return float(self.sigma2 * np.sum(h * h))

    def autocovariance(self, nlags: int) -> np.ndarray:
        """Exact autocovariance r(0..nlags-1) of the stationary process, unit^2.

        r(0..n) solve the Yule-Walker equations read backwards, r(tau) + sum_i a_i
        r(|tau - i|) = sigma2 [tau = 0] for tau = 0..n; beyond, r(tau) = -sum_i a_i
        r(tau - i), run as the all-pole filter's free response.
        """
        p, a = self.order, np.asarray(self.coeffs, float)
        nlags = int(nlags)
        if p == 0:
            return np.r_[self.sigma2, np.zeros(max(0, nlags - 1))][:nlags]
        M = np.eye(p + 1)
        for tau in range(p + 1):
            for i in range(1, p + 1):
                M[tau, abs(tau - i)] += a[i - 1]
        r0 = np.linalg.solve(M, np.r_[self.sigma2, np.zeros(p)])
        if nlags <= p + 1:
            return r0[:nlags]
        den = np.r_[1.0, a]
        zi = _lfiltic([1.0], den, r0[:0:-1])  # past outputs, most recent first: r(p)..r(1)
        tail, _ = _lfilter([1.0], den, np.zeros(nlags - p - 1), zi=zi)
        return np.r_[r0, tail]

    def synthesize(self, n: int, rng: np.random.Generator, *, count: int | None = None
                   ) -> np.ndarray:
        """Draw n samples of stationary AR noise from the seeded generator `rng`.

        Parameters
        ----------
        n : int
            Number of samples.
        rng : numpy.random.Generator
            Source of the white noise (seed it for reproducible output).
        count : int, optional
            Draw `count` independent records at once, shape (count, n) (default: one
            record, shape (n,)).
        """
        if not isinstance(rng, np.random.Generator):
            raise PllswayInputError(f"rng={rng!r} must be a numpy.random.Generator")
        burn = max(_BURN_IN, 20 * self.order)
        size = int(n) + burn if count is None else (int(count), int(n) + burn)
        v = rng.normal(0.0, np.sqrt(self.sigma2), size=size)
        return _lfilter([1.0], np.r_[1.0, self.coeffs], v, axis=-1)[..., burn:]

    def to_dict(self) -> dict:
        """model.json's noise keys, ``{"ar_coeffs": [...], "ar_sigma2_mm2": ...}``, plain floats."""
        return {"ar_coeffs": [float(a) for a in self.coeffs],
                "ar_sigma2_mm2": float(self.sigma2)}


def _autocorrelation(d: np.ndarray, maxlag: int) -> np.ndarray:
    """Biased autocorrelation r(0..maxlag) = (1/N) sum d(k) d(k+l) via the FFT."""
    n = d.size
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    spec = np.fft.rfft(d, nfft)
    return np.fft.irfft(spec * np.conj(spec), nfft)[: maxlag + 1] / n


def yule_walker(d, order: int) -> ARNoise:
    """Fit an AR model of a given order by the Yule-Walker equations.

    Parameters
    ----------
    d : array_like, shape (N,)
        Noise record (mean removed here), any unit.
    order : int
        Model order n >= 1.

    Returns
    -------
    ARNoise
        Coefficients in the paper's sign (eq. 4) and the driving-noise variance.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.signal import lfilter
    >>> v = np.random.default_rng(0).normal(size=200_000)
    >>> d = lfilter([1], [1, -0.9, 0.2], v)       # a = (-0.9, 0.2) in eq. 4's sign
    >>> np.round(yule_walker(d, 2).coeffs, 2)
    array([-0.9,  0.2])
    """
    d = as_signal(d, "d", min_length=3)
    if int(order) != order or order < 1:
        raise PllswayInputError(f"order={order!r} must be a positive integer")
    order = int(order)
    if order >= d.size:
        raise PllswayInputError(f"order={order} must be smaller than the record ({d.size})")
    d = d - d.mean()
    r = _autocorrelation(d, order)
    if r[0] <= 0:
        raise PllswayInputError("d is constant: no noise to model")
    phi = solve_toeplitz(r[:-1], r[1:])  # d(k) = sum phi_i d(k-i) + v(k)
    sigma2 = float(r[0] - phi @ r[1:])
    return ARNoise(coeffs=tuple(float(-p) for p in phi), sigma2=max(sigma2, 0.0))


def check_ar_order(order, name: str = "ar_order"):
    """Return `order` if it is "aic" or a positive integer, else raise naming `name`.

    Examples
    --------
    >>> check_ar_order("aic"), check_ar_order(4)
    ('aic', 4)
    """
    if order == "aic":
        return order
    ok = isinstance(order, (int, np.integer)) and not isinstance(order, bool) and order >= 1
    if not ok:
        raise PllswayInputError(f"{name}={order!r} must be 'aic' or a positive integer",
                                parameter=name)
    return int(order)


def fit_ar(d, order="aic", *, max_order: int = DEFAULT_MAX_AR_ORDER) -> ARNoise:
    """Fit the AR noise model of eq. 4, choosing the order by AIC by default.

    Parameters
    ----------
    d : array_like, shape (N,)
        Noise record, e.g. the quiet-standing residual y - x_q, mm.
    order : int or "aic", optional
        Fixed order, or ``"aic"`` (default) to pick the order 1..`max_order` that
        minimises Akaike's criterion N ln(sigma^2) + 2 n.
    max_order : int, optional
        Upper bound of the AIC search (default `DEFAULT_MAX_AR_ORDER` = 12).

    Returns
    -------
    ARNoise
    """
    if order != "aic":
        return yule_walker(d, order)
    d = as_signal(d, "d", min_length=3)
    max_order = int(check_positive(max_order, "max_order"))
    max_order = min(max_order, d.size // 4)
    if max_order < 1:
        raise PllswayInputError(f"d has {d.size} samples: too short for an AR fit")
    best, best_aic = None, np.inf
    for n in range(1, max_order + 1):
        model = yule_walker(d, n)
        if model.sigma2 <= 0:
            break
        aic = d.size * np.log(model.sigma2) + 2 * n
        if aic < best_aic:
            best, best_aic = model, aic
    if best is None:
        raise PllswayInputError("d is perfectly predictable: no noise to model")
    return best
