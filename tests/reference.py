"""Reference implementations written plainly from the paper and CONTRACT.md, for the tests."""

from __future__ import annotations

import numpy as np

FS = 100.0


def literal_rho(y, f, fs, lags="period", normalization="overlap"):
    """Literal eq. 6 for one candidate frequency: np.correlate over the lags.

    Returns (rho_max, J). Written plainly from CONTRACT.md, independent of the package.
    """
    y = np.asarray(y, float) - np.mean(y)
    n = y.size
    x = np.cos(2 * np.pi * f * np.arange(n) / fs)
    c = np.correlate(y, x, mode="full")[n - 1:]          # c[j] = sum_{k>=j} y[k] x[k-j]
    if normalization == "overlap":
        ey = np.cumsum((y * y)[::-1])[::-1]               # sum_{k>=j} y(k)^2
        ex = np.cumsum(x * x)[n - 1 - np.arange(n)]       # sum_{k<N-j} x(k)^2
        rho = c / np.sqrt(ey * ex)
    else:
        rho = c / np.sqrt(np.sum(y * y) * np.sum(x * x))
    L = min(int(np.ceil(fs / f)), n) if lags == "period" else n
    J = int(np.argmax(rho[:L]))
    return float(rho[J]), J


def literal_extract(y, fs, band, precision=1e-4, points=11):
    """The documented search (DFT grid, then refinement by 11 points) with literal eq. 6."""
    n = len(y)
    df = fs / n
    lo = max(band[0], 2 * fs / n)
    hi = band[1]
    grid = np.arange(int(np.ceil(lo / df)), int(np.floor(hi / df)) + 1) * df
    vals = [literal_rho(y, f, fs) for f in grid]
    i = int(np.argmax([v[0] for v in vals]))
    best_f, (best_rho, best_J) = grid[i], vals[i]
    half = df
    while True:
        step = 2 * half / (points - 1)
        cand = np.unique(np.clip(best_f + np.linspace(-half, half, points), lo, hi))
        vals = [literal_rho(y, f, fs) for f in cand]
        i = int(np.argmax([v[0] for v in vals]))
        if vals[i][0] >= best_rho:
            best_f, (best_rho, best_J) = cand[i], vals[i]
        if step <= precision:
            break
        half = step
    return best_f, best_rho, best_J


def ls_phase(y, f, fs):
    """Continuous least-squares phase of the component at f (rad), for precise checks."""
    k = np.arange(len(y))
    return float(np.angle(np.sum((np.asarray(y) - np.mean(y)) * np.exp(-2j * np.pi * f * k / fs))))


def wrap_deg(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0
