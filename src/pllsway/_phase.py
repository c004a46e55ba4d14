"""Phase arithmetic shared by every layer: wrapping, the trial phase shift, the phasor.

One home for three formulas the paper uses throughout:

* `wrap`: an angle in rad to (-pi, pi]; `wrap_deg` one in deg to (-180, 180] about a centre
  (one convention, docs/conventions.md);
* `phase_shift`: theta = psi_cop - phi_platform - pi/2, wrapped (the PLL's convention: a
  multiplier phase detector locks in quadrature, so with no delay the response to
  A sin(omega t) is cos(omega t) and theta = 0; docs/conventions.md);
* `phasor`: the least-squares sinusoid of a record at a known frequency,
  Y(f) = sum_k (y_k - mean y) exp(-i 2 pi f k / fs), whose angle is the phase and
  2 |Y| / N the amplitude;

and the circular mean and standard deviation of phases in deg.
"""

import functools

import numpy as np

__all__ = ["wrap", "wrap_deg", "phase_shift", "phasor", "phasor_kernel", "phasor_phase",
           "ls_phase_shift", "ls_sinusoid",
           "circular_mean", "circular_mean_deg", "circular_std_deg"]


def wrap(angle):
    """Wrap an angle in rad to (-pi, pi] (scalar in, float out; array in, array out).

    Examples
    --------
    >>> wrap(3 * np.pi / 2) == -np.pi / 2
    True
    """
    out = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2 * np.pi)
    return float(out) if np.ndim(out) == 0 else out


def wrap_deg(angle_deg, centre=0.0):
    """Wrap an angle in deg to (centre - 180, centre + 180] (array in, array out).

    The same convention as `wrap`: half a turn from the centre is +180, not -180.

    Examples
    --------
    >>> float(wrap_deg(270.0))
    -90.0
    >>> float(wrap_deg(-180.0))
    180.0
    """
    out = centre + (np.asarray(angle_deg, dtype=float) - centre + 180) % 360 - 180
    return np.where(out <= centre - 180, out + 360, out)[()]  # a scalar for a scalar


def phase_shift(psi_cop, phi_platform):
    """theta = psi - phi - pi/2, wrapped to (-pi, pi], rad (the PLL's phase convention).

    Examples
    --------
    >>> phase_shift(np.pi / 2, 0.0)
    0.0
    """
    return wrap(psi_cop - phi_platform - np.pi / 2)


def phasor(y, fs: float, f_hz: float, *, demean: bool = True):
    """Least-squares phasor of `y` at `f_hz`: sum_k (y_k - mean y) exp(-i 2 pi f k / fs).

    Parameters
    ----------
    y : array_like, shape (..., N)
        Samples, along the last axis.
    fs : float
        Sampling rate, Hz.
    f_hz : float or array_like, shape (...)
        Frequency, Hz (one per row of `y` when an array).
    demean : bool, optional
        Remove the mean of each row first (default). Over whole cycles the mean drops out
        anyway; off, a record that is not whole cycles keeps its offset's leak.

    Returns
    -------
    complex or ndarray of complex
        Its angle is the phase of the cosine (rad); 2 |Y| / N its amplitude.

    Examples
    --------
    >>> fs, n = 100.0, 1000
    >>> y = 2 * np.cos(2 * np.pi * 0.5 * np.arange(n) / fs + 0.3)
    >>> z = phasor(y, fs, 0.5)
    >>> round(float(np.angle(z)), 12), round(float(2 * abs(z) / n), 12)
    (0.3, 2.0)
    """
    y = np.asarray(y, dtype=float)
    if demean:
        y = y - y.mean(axis=-1, keepdims=True)
    return np.sum(y * phasor_kernel(y.shape[-1], fs, f_hz), axis=-1)


def phasor_kernel(n: int, fs: float, f_hz) -> np.ndarray:
    """exp(-i 2 pi f k / fs) for k = 0..n-1 (shape (..., n) for an array of frequencies):
    what `phasor` multiplies the record by. A caller that measures many records of one
    length at one frequency (a fit by simulation) makes it once and sums ``(y - mean y) *
    kernel`` itself: the same numbers as `phasor`, without a complex exponential of every
    sample each time. For one frequency the kernel is kept (`_KERNELS` of them, read-only,
    records up to `_KEPT_SAMPLES`): a bootstrap measures the same trials' length and
    frequency in every replicate."""
    if np.ndim(f_hz) == 0 and n <= _KEPT_SAMPLES:
        return _scalar_kernel(int(n), float(fs), float(f_hz))
    return _exponential(n, fs, f_hz)


def _exponential(n: int, fs: float, f_hz) -> np.ndarray:
    f = np.asarray(f_hz, dtype=float)[..., None]
    return np.exp(-2j * np.pi * f * np.arange(n) / fs)


#: Kernels of one frequency kept by `phasor_kernel`, of records up to `_KEPT_SAMPLES` long:
#: at most 64 MB (64 of 1 MB; a 120 s trial at 100 Hz is 0.2 MB)
_KERNELS = 64
_KEPT_SAMPLES = 65536


@functools.lru_cache(maxsize=_KERNELS)
def _scalar_kernel(n: int, fs: float, f_hz: float) -> np.ndarray:
    out = _exponential(n, fs, f_hz)
    out.flags.writeable = False
    return out


def phasor_phase(y, fs: float, f_hz: float) -> float:
    """Phase (rad) of the least-squares sinusoid at `f_hz` in `y`, continuous in the data."""
    return float(np.angle(phasor(y, fs, f_hz)))


def ls_phase_shift(y, platform, fs: float, f_hz: float) -> float:
    """theta (rad) from the least-squares phasors of `y` and of the `platform` (one record
    length) at `f_hz`: `phase_shift` of their phases, with one kernel for both (the same
    numbers as two `phasor_phase` calls)."""
    z = phasor(np.stack([np.asarray(y, float), np.asarray(platform, float)]), fs, f_hz)
    return phase_shift(float(np.angle(z[0])), float(np.angle(z[1])))


def ls_sinusoid(y, fs: float, f_hz: float) -> np.ndarray:
    """The least-squares sinusoid a cos(omega k / fs) + b sin(omega k / fs) of `y` at
    `f_hz`, fitted exactly (a regression on both; `phasor` is its closed form over whole
    cycles), mm if `y` is: what a record minus its oscillation at a known frequency leaves
    is ``y - ls_sinusoid(y, fs, f_hz)``.

    Examples
    --------
    >>> fs, k = 100.0, np.arange(1234)  # not whole cycles
    >>> y = 2 * np.cos(2 * np.pi * 0.37 * k / fs + 0.3)
    >>> bool(np.allclose(ls_sinusoid(y, fs, 0.37), y))
    True
    """
    y = np.asarray(y, dtype=float)
    k = np.arange(y.size) * (2 * np.pi * f_hz / fs)
    basis = np.column_stack([np.cos(k), np.sin(k)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return basis @ coef


def circular_mean(angles, axis=-1):
    """Mean direction of angles in rad along `axis`, in (-pi, pi] (arrays of resamples or
    permutations at once; NaN not allowed).

    Examples
    --------
    >>> round(float(circular_mean(np.radians([170.0, -170.0]))), 6) == round(np.pi, 6)
    True
    """
    a = np.asarray(angles, float)
    return np.arctan2(np.sin(a).mean(axis=axis), np.cos(a).mean(axis=axis))


def circular_mean_deg(angles_deg) -> float:
    """Mean direction of angles, deg, in (-180, 180]."""
    a = np.radians(np.asarray(angles_deg, float))
    a = a[np.isfinite(a)]
    return float(np.degrees(np.angle(np.mean(np.exp(1j * a))))) if a.size else float("nan")


def circular_std_deg(angles_deg) -> float:
    """Circular standard deviation sqrt(-2 ln R), deg (R the mean resultant length)."""
    a = np.radians(np.asarray(angles_deg, float))
    a = a[np.isfinite(a)]
    if not a.size:
        return float("nan")
    R = min(1.0, float(np.abs(np.mean(np.exp(1j * a)))))
    return float(np.degrees(np.sqrt(max(0.0, -2 * np.log(R))))) if R > 0 else float("inf")
