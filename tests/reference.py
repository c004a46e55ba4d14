"""Reference implementations written plainly from the paper and docs/conventions.md."""

from __future__ import annotations

import numpy as np

FS = 100.0


def literal_rho(y, f, fs, lags="period", normalization="overlap"):
    """Literal eq. 6 for one candidate frequency: np.correlate over the lags.

    Returns (rho_max, J). Written plainly from docs/conventions.md, independent of the package.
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


def literal_extract(y, fs, band, precision=1e-4, points=11, normalization="overlap"):
    """The documented search (DFT grid, then refinement by 11 points) with literal eq. 6."""
    n = len(y)
    df = fs / n
    lo = max(band[0], 2 * fs / n)
    hi = band[1]
    grid = np.arange(int(np.ceil(lo / df)), int(np.floor(hi / df)) + 1) * df
    vals = [literal_rho(y, f, fs, normalization=normalization) for f in grid]
    i = int(np.argmax([v[0] for v in vals]))
    best_f, (best_rho, best_J) = grid[i], vals[i]
    half = df
    while True:
        step = 2 * half / (points - 1)
        cand = np.unique(np.clip(best_f + np.linspace(-half, half, points), lo, hi))
        vals = [literal_rho(y, f, fs, normalization=normalization) for f in cand]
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


def plain_pll(model, u, fs):
    """The PLL of Fig. 4 written out sample by sample in plain Python, every cosine and sine
    from libm (no rotation), the implicit trapezoid step solved by Newton to convergence.

    Returns (phase, x_p, cop) arrays. Independent of pllsway's kernel: only scipy's filter
    design is shared.
    """
    import math

    from scipy.signal import butter, sosfilt_zi

    sos = butter(4, 0.1, btype="low", fs=fs, output="sos")
    zi = sosfilt_zi(sos)
    T = 1.0 / fs
    w_q = 2 * math.pi * model.f_q_hz
    D = model.tau_d_s * fs
    n = len(u)
    zF = [[w_q * zi[s][0], w_q * zi[s][1]] for s in range(len(sos))]
    zA = [[0.0, 0.0] for _ in sos]

    def lowpass(z, x):
        for s, (b0, b1, b2, _a0, a1, a2) in enumerate(sos):
            y = b0 * x + z[s][0]
            z[s][0] = b1 * x - a1 * y + z[s][1]
            z[s][1] = b2 * x - a2 * y
            x = y
        return x

    c1 = model.tau_f_s / (model.tau_f_s + T)
    c2 = T * model.A_f / (model.tau_f_s + T)
    g1, g2, g3 = model.g
    ph = model.phi_q_rad - w_q * T
    xf, om = 0.0, w_q
    phase, xp_out, cop = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        pos = min(max(k - D, 0.0), n - 1.0)
        k0 = int(math.floor(pos))
        ud = (1 - (pos - k0)) * u[k0] + (pos - k0) * u[min(k0 + 1, n - 1)]
        base = ph + 0.5 * T * (om + w_q + c1 * xf)
        beta = 0.5 * T * c2 * ud
        p = base + beta * math.cos(ph)
        for _ in range(50):
            step = (p - base - beta * math.cos(p)) / (1 + beta * math.sin(p))
            p -= step
            if abs(step) < 1e-15 * max(1.0, abs(p)):
                break
        xp = math.cos(p)
        xf = c1 * xf + c2 * ud * xp
        om = w_q + xf
        ph = p
        xF = lowpass(zF, om)
        xA = lowpass(zA, 0.5 * math.pi * abs(ud))
        dw = xF - w_q
        phase[k], xp_out[k] = p, xp
        cop[k] = (model.A_q_mm + g1 * xA + g2 * dw + g3 * xA * dw) * xp
    return phase, xp_out, cop
