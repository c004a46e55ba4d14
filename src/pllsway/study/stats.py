"""Cohort statistics: straight-line fits with r^2 (circular statistics of phases are in
`pllsway._phase`)."""

from __future__ import annotations

import numpy as np

__all__ = ["linear_fit"]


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
