"""Cohort statistics: straight-line fits with r^2, and circular statistics of phases."""

from __future__ import annotations

import numpy as np

__all__ = ["linear_fit", "circular_mean_deg", "circular_std_deg"]


def linear_fit(x, y):
    """Least-squares line y = slope x + intercept and its r^2 (NaN pairs left out).

    Returns
    -------
    slope, intercept, r2 : float
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan"), float("nan")
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    return float(slope), float(intercept), r2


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
