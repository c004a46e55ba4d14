"""Auto-regressive noise model of quiet-standing sway (paper eq. 3-4).

The residual d(k) = y(k) - x_q(k) of quiet standing is modelled as white noise v(k) of
variance sigma^2 shaped by an all-pole filter, with the paper's sign convention

    d(k) = v(k) - sum_{i=1}^{n} a_i d(k - i)          (eq. 4)

so the filter is ``1 / (1 + a_1 z^-1 + ... + a_n z^-n)`` (scipy's ``lfilter([1], [1, *a])``).

Two estimators (`AR_METHODS`):

* "yule-walker", the paper's: the Yule-Walker equations built from the biased
  autocorrelation estimate (which keeps the Toeplitz matrix positive definite, hence the
  filter stable), the order by AIC. Method "paper" keeps it, as published.
* "burg": Burg's method (forward and backward prediction errors, reflection coefficients of
  magnitude below 1, so the filter is stable too), the order the smallest whose innovations
  pass the Ljung-Box portmanteau test of whiteness. Quiet-standing CoP drifts: its noise
  resembles an AR(2) resonating below 0.1 Hz with poles at radius 0.985-0.997. On 60 s of
  such noise the biased autocorrelation's taper makes Yule-Walker overestimate the
  innovation variance many times over, and AIC then runs to the largest order allowed;
  Burg's estimate is within a few per cent (docs/noise.md). Everything except method
  "paper"'s own identification uses it: method "nls", the lock p-values, the bootstrap.

References
----------
S. Haykin, *Adaptive Filter Theory*, 4th ed., Prentice Hall, 2002 (the paper's [24]).
J. P. Burg, *Maximum entropy spectral analysis*, PhD thesis, Stanford University, 1975.
G. M. Ljung and G. E. P. Box, On a measure of lack of fit in time series models,
*Biometrika* 65 (1978) 297-303.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_toeplitz

from .._checks import as_signal, check_positive
from .._threads import one_blas_thread
from ..defaults import AR_METHODS, DEFAULT_MAX_AR_ORDER
from ..errors import PllswayInputError

__all__ = ["ARNoise", "fit_ar", "yule_walker", "burg", "ljung_box", "check_ar_order",
           "check_ar_method", "WHITENESS_ALPHA"]

#: Ljung-Box p-value at or above which the innovations count as white (order selection of
#: "burg"): the conventional 5 % level.
WHITENESS_ALPHA = 0.05


def _lfilter(*args, **kwargs):
    """scipy.signal.lfilter, imported on first use (scipy.signal is slow to import)."""
    from scipy.signal import lfilter

    return lfilter(*args, **kwargs)


def _lfiltic(*args, **kwargs):
    """scipy.signal.lfiltic, imported on first use."""
    from scipy.signal import lfiltic

    return lfiltic(*args, **kwargs)


#: Samples discarded at the start of synthesis so the output is stationary, at least.
_BURN_IN = 2000


@dataclass(frozen=True)
class ARNoise:
    """An AR(n) noise model d(k) = v(k) - sum a_i d(k-i), v white with variance sigma2_mm2.

    Attributes
    ----------
    coeffs : tuple of float
        a_1..a_n in the paper's sign convention (eq. 4).
    sigma2_mm2 : float
        Variance of the driving white noise v, mm^2 (the sway it models is CoP in mm; a
        signal in another unit gives that unit squared).
    method : str
        The estimator that gave it (`AR_METHODS`), recorded in model.json.
    """

    coeffs: tuple
    sigma2_mm2: float
    method: str = "yule-walker"

    @property
    def order(self) -> int:
        """Model order n."""
        return len(self.coeffs)

    def variance(self) -> float:
        """Stationary variance of d, unit^2, from the impulse response of the filter."""
        h = _lfilter([1.0], np.r_[1.0, self.coeffs], np.r_[1.0, np.zeros(20000)])
        return float(self.sigma2_mm2 * np.sum(h * h))

    def autocovariance(self, nlags: int) -> np.ndarray:
        """Exact autocovariance r(0..nlags-1) of the stationary process, unit^2.

        r(0..n) solve the Yule-Walker equations read backwards, r(tau) + sum_i a_i
        r(|tau - i|) = sigma2_mm2 [tau = 0] for tau = 0..n; beyond, r(tau) = -sum_i a_i
        r(tau - i), run as the all-pole filter's free response.
        """
        p, a = self.order, np.asarray(self.coeffs, float)
        nlags = int(nlags)
        if p == 0:
            return np.r_[self.sigma2_mm2, np.zeros(max(0, nlags - 1))][:nlags]
        M = np.eye(p + 1)
        for tau in range(p + 1):
            for i in range(1, p + 1):
                M[tau, abs(tau - i)] += a[i - 1]
        r0 = np.linalg.solve(M, np.r_[self.sigma2_mm2, np.zeros(p)])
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
        v = rng.normal(0.0, np.sqrt(self.sigma2_mm2), size=size)
        return _lfilter([1.0], np.r_[1.0, self.coeffs], v, axis=-1)[..., burn:]

    def to_dict(self) -> dict:
        """model.json's noise keys ``ar_coeffs``, ``ar_sigma2_mm2`` (floats), ``ar_method``."""
        return {"ar_coeffs": [float(a) for a in self.coeffs],
                "ar_sigma2_mm2": float(self.sigma2_mm2), "ar_method": self.method}

    def innovations(self, d) -> np.ndarray:
        """The white noise v(k) that gives the record `d` (mean removed), after n samples."""
        d = np.asarray(d, float)
        d = d - d.mean()
        return _lfilter(np.r_[1.0, self.coeffs], [1.0], d)[self.order:]


def _autocorrelation(d: np.ndarray, maxlag: int) -> np.ndarray:
    """Biased autocorrelation r(0..maxlag) = (1/N) sum d(k) d(k+l) via the FFT."""
    n = d.size
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    spec = np.fft.rfft(d, nfft)
    return np.fft.irfft(spec * np.conj(spec), nfft)[: maxlag + 1] / n


@one_blas_thread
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
    *_, model = _yule_walker_orders(d, order)
    return model


def _yule_walker_orders(d, max_order: int):
    """`yule_walker(d, n)` for n = 1..max_order, in turn, from one autocorrelation (the
    same numbers as separate calls: the FFT's length depends on the record alone)."""
    d, max_order = _check_record(d, max_order)
    r = _autocorrelation(d, max_order)
    if not r[0] > 0:
        raise PllswayInputError("d is constant: no noise to model")
    for n in range(1, max_order + 1):
        phi = solve_toeplitz(r[:n], r[1:n + 1])  # d(k) = sum phi_i d(k-i) + v(k)
        sigma2 = float(r[0] - phi @ r[1:n + 1])
        yield ARNoise(coeffs=tuple(float(-p) for p in phi), sigma2_mm2=max(sigma2, 0.0))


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


def _check_record(d, order):
    d = as_signal(d, "d", min_length=3)
    if int(order) != order or order < 1:
        raise PllswayInputError(f"order={order!r} must be a positive integer")
    if int(order) >= d.size:
        raise PllswayInputError(f"order={order} must be smaller than the record ({d.size})")
    d = d - d.mean()
    if not float(d @ d) > 0:  # also a record so small its power underflows
        raise PllswayInputError("d is constant: no noise to model")
    return d, int(order)


@one_blas_thread
def burg(d, order: int) -> ARNoise:
    """Fit an AR model of a given order by Burg's method.

    Each stage chooses the reflection coefficient k_m that minimises the sum of the forward
    and backward prediction-error powers, k_m = -2 f.b / (f.f + b.b), so |k_m| < 1 and the
    filter is stable; the coefficients follow by the Levinson recursion and the innovation
    variance by E_m = (1 - k_m^2) E_(m-1) from E_0 = d.d / N.

    Parameters
    ----------
    d : array_like, shape (N,)
        Noise record (mean removed here), any unit.
    order : int
        Model order n >= 1.

    Returns
    -------
    ARNoise
        Coefficients in the paper's sign (eq. 4), the innovation variance, method "burg".

    Examples
    --------
    A drift-like AR(2), poles at radius 0.995 and 0.05 Hz (fs = 100 Hz), 60 s:

    >>> import numpy as np
    >>> from scipy.signal import lfilter
    >>> r, w = 0.995, 2 * np.pi * 0.05 / 100
    >>> a = (-2 * r * np.cos(w), r * r)
    >>> d = lfilter([1], [1, *a], np.random.default_rng(1).normal(size=6000))
    >>> round(burg(d, 2).sigma2_mm2, 1), round(yule_walker(d, 2).sigma2_mm2, 1)
    (1.0, 606.6)
    """
    *_, model = _burg_orders(d, order)
    return model


def _burg_orders(d, max_order: int):
    """`burg(d, n)` for n = 1..max_order, in turn: Burg's recursion passes through every
    lower order on its way, so an order search costs one fit of the largest order tried
    (the same numbers as separate calls)."""
    d, max_order = _check_record(d, max_order)
    f, b = d[1:].copy(), d[:-1].copy()
    a = np.array([1.0])
    energy = float(d @ d) / d.size
    for _ in range(max_order):
        power = float(f @ f + b @ b)
        if not power > 0:
            raise PllswayInputError("d is perfectly predictable: no noise to model")
        k = -2.0 * float(b @ f) / power
        ext = np.r_[a, 0.0]
        a = ext + k * ext[::-1]
        energy *= 1.0 - k * k
        f, b = (f + k * b)[1:], (b + k * f)[:-1]
        yield ARNoise(coeffs=tuple(float(x) for x in a[1:]), sigma2_mm2=float(energy),
                      method="burg")


def ljung_box(v, lags: int, fitted: int = 0) -> float:
    """p-value of the Ljung-Box portmanteau test that `v` is white.

    Q = N (N + 2) sum_(l=1)^(lags) r_l^2 / (N - l), r_l the sample autocorrelation, is
    compared with chi^2 on ``lags - fitted`` degrees of freedom (`fitted`: the AR order
    whose residual `v` is).

    Parameters
    ----------
    v : array_like, shape (N,)
        Innovations (residual of a fitted model).
    lags : int
        Autocorrelation lags summed, > `fitted`.
    fitted : int, optional
        Parameters fitted to get `v`.

    Returns
    -------
    float
        The p-value; small means "not white".
    """
    from scipy.stats import chi2

    v = np.asarray(v, float) - np.mean(v)
    n = v.size
    r = _autocorrelation(v, lags)
    rho = r[1:] / r[0]
    q = n * (n + 2) * float(np.sum(rho * rho / (n - np.arange(1, lags + 1))))
    return float(chi2.sf(q, lags - fitted))


def check_ar_method(method, name: str = "ar_method"):
    """Return `method` if it is one of `AR_METHODS`, else raise naming `name`."""
    if method not in AR_METHODS:
        raise PllswayInputError(f"{name}={method!r} must be one of {', '.join(AR_METHODS)}",
                                parameter=name)
    return method


def _whiteness_lags(n: int, order_bound: int) -> int:
    """Lags of the portmanteau test: 20 (a few seconds of sway at 100 Hz is not needed:
    an AR residual's colour shows at the first lags), more than the largest order tried."""
    return int(min(max(20, order_bound + 5), max(order_bound + 1, n // 5)))


def _aic_best(n_samples: int, models) -> ARNoise:
    """Of `models` (orders 1, 2, ... in turn) the one that minimises N ln(sigma^2) + 2 n."""
    best, best_aic = None, np.inf
    for model in models:
        if model.sigma2_mm2 <= 0:
            break
        aic = n_samples * np.log(model.sigma2_mm2) + 2 * model.order
        if aic < best_aic:
            best, best_aic = model, aic
    if best is None:
        raise PllswayInputError("d is perfectly predictable: no noise to model")
    return best


def _select_white(d, max_order: int) -> ARNoise:
    """The smallest Burg order whose innovations pass Ljung-Box; else the AIC-best one."""
    lags = _whiteness_lags(d.size, max_order)
    tried = []
    for model in _burg_orders(d, max_order):
        tried.append(model)
        if model.sigma2_mm2 > 0 and ljung_box(model.innovations(d), lags,
                                          model.order) >= WHITENESS_ALPHA:
            return model
    return _aic_best(d.size, tried)


@one_blas_thread
def fit_ar(d, order="aic", *, max_order: int = DEFAULT_MAX_AR_ORDER,
           method: str = "yule-walker") -> ARNoise:
    """Fit the AR noise model of eq. 4, choosing the order by default.

    Parameters
    ----------
    d : array_like, shape (N,)
        Noise record, e.g. the quiet-standing residual y - x_q, mm.
    order : int or "aic", optional
        Fixed order, or ``"aic"`` (default) to choose it: with "yule-walker" the order
        1..`max_order` that minimises Akaike's criterion N ln(sigma^2) + 2 n (the paper's
        choice); with "burg" the smallest order whose innovations pass the Ljung-Box test
        (`WHITENESS_ALPHA`), or the AIC-best one when none does.
    max_order : int, optional
        Upper bound of the search (default `DEFAULT_MAX_AR_ORDER` = 12).
    method : {"yule-walker", "burg"}, optional
        The estimator (`AR_METHODS`; module docstring).

    Returns
    -------
    ARNoise
    """
    check_ar_method(method, "method")
    one = burg if method == "burg" else yule_walker
    if order != "aic":
        return one(d, order)
    d = as_signal(d, "d", min_length=3)
    max_order = int(check_positive(max_order, "max_order"))
    max_order = min(max_order, d.size // 4)
    if max_order < 1:
        raise PllswayInputError(f"d has {d.size} samples: too short for an AR fit")
    if method == "burg":
        return _select_white(d - d.mean(), max_order)
    return _aic_best(d.size, _yule_walker_orders(d, max_order))
