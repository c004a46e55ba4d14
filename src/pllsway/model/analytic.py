"""Closed-form steady state of the PLL (paper eq. 14-16, 29).

With the 2 omega ripple removed by the loop filter (eq. 14), a platform
u = A sin(omega t) locks the oscillator at the phase shift

    theta(omega, A) = -asin(2 (omega - omega_q) / (A A_f)) - tau_d omega    (eq. 15 + delay)

inside the hold-in range |omega - omega_q| <= A A_f / 2 (eq. 16). The normalised frequency
lambda = 2 (omega - omega_q) / (A A_f) (eq. 29) runs from -1 to 1 across that range.
Frequencies are in Hz at this API, converted to rad/s inside the formulas.
"""

from __future__ import annotations

import numpy as np

from .._phase import wrap_deg

__all__ = ["normalized_frequency", "hold_in_halfwidth_hz", "lock_phase", "residual_phase",
           "edge_lock_phase", "delay_corrected_phase_deg"]


def normalized_frequency(f_hz, A, f_q_hz, A_f):
    """Normalised frequency lambda of eq. 29 (dimensionless).

    Parameters
    ----------
    f_hz : float or array_like
        Platform frequency, Hz.
    A : float or array_like
        Platform amplitude, mm.
    f_q_hz : float
        PLL centre frequency F_q, Hz.
    A_f : float
        Loop-filter gain, rad/s per mm.

    Examples
    --------
    >>> round(float(normalized_frequency(0.7, 1.0, 0.6, 2 * 3.141592653589793 * 0.2)), 6)
    1.0
    """
    dw = 2 * np.pi * np.asarray(f_hz, dtype=float) - 2 * np.pi * f_q_hz  # omega - omega_q
    return 2 * dw / (np.asarray(A, dtype=float) * A_f)


def hold_in_halfwidth_hz(A, A_f):
    """Half-width of the hold-in range (eq. 16), Hz: A A_f / 2 in rad/s, over 2 pi."""
    return np.asarray(A, dtype=float) * A_f / (4 * np.pi)


def residual_phase(f_hz, A, f_q_hz, A_f):
    """PLL phase shift -asin(lambda) of eq. 15 / 30, rad; NaN outside the hold-in range."""
    lam = normalized_frequency(f_hz, A, f_q_hz, A_f)
    with np.errstate(invalid="ignore"):
        return np.where(np.abs(lam) <= 1, -np.arcsin(np.clip(lam, -1, 1)), np.nan)


def lock_phase(f_hz, A, f_q_hz, A_f, tau_d_s=0.0):
    """Steady-state lock phase theta of eq. 15 plus the delay, rad (NaN when out of range).

    Examples
    --------
    >>> float(lock_phase(0.6, 1.0, 0.6, 8.0, tau_d_s=0.0))
    -0.0
    """
    return residual_phase(f_hz, A, f_q_hz, A_f) - tau_d_s * 2 * np.pi * np.asarray(f_hz)


def edge_lock_phase(f_hz, A, f_q_hz, A_f, tau_d_s=0.0):
    """Eq. 15 plus the delay with lambda held at the edge of the hold-in range, and lambda.

    Inside the hold-in range this is `lock_phase`; outside it, where eq. 15 has no solution,
    the edge value -asin(+-1) is continued, so that a fit sees finite residuals (and a plot
    a line, drawn as no lock). The arguments broadcast against each other.

    Returns
    -------
    theta : ndarray
        -asin(clip(lambda, -1, 1)) - tau_d omega, rad.
    lam : ndarray
        Lambda of eq. 29, not clipped (|lambda| > 1: no lock).

    Examples
    --------
    >>> theta, lam = edge_lock_phase(1.0, 1.0, 0.6, 2.0)  # lambda = 2.5: out of range
    >>> float(lam) > 1 and bool(np.isclose(theta, -np.pi / 2))
    True
    """
    lam = normalized_frequency(f_hz, A, f_q_hz, A_f)
    f = np.asarray(f_hz, dtype=float)
    return -np.arcsin(np.clip(lam, -1.0, 1.0)) - tau_d_s * (2 * np.pi * f), lam


def delay_corrected_phase_deg(theta_deg, f_hz, tau_d_s):
    """A measured phase shift with the delay taken out, theta + omega tau_d, deg.

    This is what eq. 15 calls the PLL's own phase, -asin(lambda): positive below F_q,
    negative above (observations C and D). Wrapped to (-180, 180].

    Examples
    --------
    >>> float(delay_corrected_phase_deg(-90.0, 0.5, 0.5))
    0.0
    """
    f = np.asarray(f_hz, dtype=float)
    return wrap_deg(np.asarray(theta_deg, dtype=float) + 360 * f * tau_d_s)
