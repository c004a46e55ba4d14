"""Capture-range map: where the fitted model locks, over platform frequency x amplitude.

Eq. 16 gives the hold-in range |omega - omega_q| <= A A_f / 2, where lock is possible; the
capture range, where it actually happens from quiet standing, is a subset (paper, section
III-B). The map simulates the model (noise-free, batched) at every grid point with
u = A sin(2 pi f t) and calls a point locked when the oscillator's mean frequency over the
second half of the record (the least-squares trend of its phase, averaged over each
platform period first: `phase_drift_hz`) equals f within `tolerance_hz`; where it locks,
the steady-state
phase shift is measured (least squares, continuous). The paper's qualitative claims A-D are
then checked on the map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import check_fs, check_stimulus_axis
from .._phase import phase_shift, phasor_kernel
from .._threads import one_blas_thread
from ..errors import PllswayInputError
from .analytic import delay_corrected_phase_deg, hold_in_halfwidth_hz, residual_phase
from .pll import PLLModel, simulate_batch

__all__ = ["CaptureMap", "capture_map", "check_claims", "capture_grid", "default_freq_range",
           "phase_drift_hz",
           "paper_claims", "CLAIMS_AMPLITUDES", "CLAIMS_N_FREQS", "CLAIMS_DURATION_S",
           "CLAIM_NAMES"]

#: Half-width of the default frequency axis around F_q, Hz (the paper's trials lie within).
DEFAULT_SPAN_HZ = 0.6
#: Lowest frequency of the default axis, Hz.
LOWEST_HZ = 0.05


def default_freq_range(f_q_hz: float, trial_freqs=()) -> tuple[float, float]:
    """Frequency axis limits of a capture map, Hz: F_q +- 0.6 Hz (not below 0.05 Hz),
    widened to hold every trial frequency with 0.05 Hz to spare."""
    lo, hi = max(LOWEST_HZ, f_q_hz - DEFAULT_SPAN_HZ), f_q_hz + DEFAULT_SPAN_HZ
    f = np.asarray(trial_freqs, float)
    if f.size:
        lo = max(LOWEST_HZ, min(lo, float(f.min()) - 0.05))
        hi = max(hi, float(f.max()) + 0.05)
    return lo, hi


def capture_grid(f_q_hz: float, *, trial_freqs=(), trial_amplitudes=(), n_freqs: int = 41,
                 n_amplitudes: int = 10, max_amplitude: float = 2.0):
    """Axes of a capture map: `default_freq_range` and 0.1 to `max_amplitude` (mm or deg),
    widened to 1.1 times the largest trial amplitude.

    Returns
    -------
    freqs_hz, amplitudes : ndarray
    """
    a = np.asarray(trial_amplitudes, float)
    a_hi = max(max_amplitude, 1.1 * float(a.max())) if a.size else max_amplitude
    lo, hi = default_freq_range(f_q_hz, trial_freqs)
    return (np.linspace(lo, hi, n_freqs),
            np.linspace(0.1, a_hi, n_amplitudes))


@dataclass(frozen=True)
class CaptureMap:
    """Lock and phase over a frequency x amplitude grid.

    Attributes
    ----------
    freqs_hz : ndarray, shape (F,)
    amplitudes : ndarray, shape (A,)
        Platform amplitudes, mm (deg for tilt).
    locked : ndarray of bool, shape (A, F)
    theta_deg : ndarray, shape (A, F)
        Steady-state phase shift where locked (NaN elsewhere), deg.
    mean_freq_hz : ndarray, shape (A, F)
        Oscillator mean frequency over the second half, Hz.
    f_q_hz, A_f, tau_d_s : float
        The model's centre frequency, loop gain and delay.
    """

    freqs_hz: np.ndarray
    amplitudes: np.ndarray
    locked: np.ndarray
    theta_deg: np.ndarray
    mean_freq_hz: np.ndarray
    f_q_hz: float
    A_f: float
    tau_d_s: float

    def hold_in(self) -> np.ndarray:
        """Analytic hold-in mask of eq. 16 on the grid, shape (A, F)."""
        half = hold_in_halfwidth_hz(self.amplitudes[:, None], self.A_f)
        return np.abs(self.freqs_hz[None, :] - self.f_q_hz) <= half

    def rows(self) -> list:
        """The grid as rows for a CSV file."""
        inside = self.hold_in()
        out = []
        for i, a in enumerate(self.amplitudes):
            for j, f in enumerate(self.freqs_hz):
                out.append({"f_platform_hz": float(f), "A_platform": float(a),
                            "locked": bool(self.locked[i, j]),
                            "theta_deg": float(self.theta_deg[i, j]),
                            "mean_freq_hz": float(self.mean_freq_hz[i, j]),
                            "hold_in": bool(inside[i, j])})
        return out


def phase_drift_hz(phase_error, fs: float, f_hz) -> np.ndarray:
    """Mean frequency offset of each row of a phase error (rad) from its platform, Hz.

    The least-squares slope of the phase error after a moving average over exactly one
    platform period (round(fs / f) samples). The average removes the 2 omega ripple and
    every other harmonic of f first: a trend fitted to the raw phase error is biased by the
    ripple (about c / T^2 for a window of T s), and with a ripple of 2 rad peak to peak
    that bias reached 2.5 mHz at 40 s, more than the lock tolerance, so points that had
    locked within 10 s were drawn as unlocked islands (tests/model/test_capture.py).

    Parameters
    ----------
    phase_error : ndarray, shape (K, N)
        Oscillator phase minus 2 pi f t, rad.
    fs : float
        Sampling rate, Hz.
    f_hz : array_like, shape (K,)
        Each row's platform frequency, Hz.
    """
    err = np.atleast_2d(np.asarray(phase_error, float))
    n = err.shape[1]
    csum = np.concatenate([np.zeros((err.shape[0], 1)), np.cumsum(err, axis=1)], axis=1)
    out = np.empty(err.shape[0])
    for k, f in enumerate(np.broadcast_to(np.asarray(f_hz, float), err.shape[:1])):
        w = int(min(max(round(fs / f), 1), max(n // 2, 1)))
        smooth = (csum[k, w:] - csum[k, :-w]) / w
        tc = np.arange(smooth.size) - (smooth.size - 1) / 2
        out[k] = (smooth @ tc) / (tc @ tc) * fs / (2 * np.pi)
    return out


#: Most points of a capture map (41 x 12 by default; 1e5 take about a minute).
MAX_GRID_POINTS = 100_000


@one_blas_thread
def capture_map(model: PLLModel, freqs_hz, amplitudes, *, fs: float = 100.0,
                duration_s: float = 60.0, tolerance_hz: float = 2e-3, block: int = 400,
                progress=None) -> CaptureMap:
    """Simulate `model` over the grid and map where it locks.

    Parameters
    ----------
    model : PLLModel
    freqs_hz, amplitudes : array_like
        Grid axes: platform frequencies (Hz) and amplitudes (mm).
    fs : float, optional
        Sampling rate of the simulations, Hz.
    duration_s : float, optional
        Length of each simulation, s (the second half is the steady state).
    tolerance_hz : float, optional
        Largest ``|mean oscillator frequency - f|`` that counts as locked, Hz.
    block : int, optional
        Grid points simulated together (bounds memory).
    progress : callable, optional
        Wraps the iterable of blocks (a progress bar).
    """
    fs = check_fs(fs)
    F = check_stimulus_axis(freqs_hz, "freqs_hz", kind="frequency")
    A = check_stimulus_axis(amplitudes, "amplitudes", kind="amplitude")
    if F.size < 2:
        raise PllswayInputError("the grid needs 2+ positive frequencies and 1+ positive "
                                "amplitudes")
    if F.size * A.size > MAX_GRID_POINTS:
        raise PllswayInputError(f"the grid has {F.size} x {A.size} points, more than "
                                f"{MAX_GRID_POINTS} (each is a {duration_s:g} s simulation)",
                                parameter="amplitudes")
    n = int(round(duration_s * fs))
    t = np.arange(n) / fs
    pts = [(i, j) for i in range(A.size) for j in range(F.size)]
    locked = np.zeros((A.size, F.size), bool)
    theta = np.full((A.size, F.size), np.nan)
    mean_f = np.full((A.size, F.size), np.nan)
    half = slice(n // 2, None)
    chunks = [pts[k:k + block] for k in range(0, len(pts), block)]
    for chunk in (progress(chunks) if progress else chunks):
        # a chunk's sines and phasor kernels, once per frequency, not once per grid point
        # (the same numbers: each row is made as it was, only not again per amplitude)
        cols = sorted({j for _, j in chunk})
        row = {j: c for c, j in enumerate(cols)}
        sines = np.sin(2 * np.pi * F[cols][:, None] * t)
        U = np.array([A[i] * sines[row[j]] for i, j in chunk])
        r = simulate_batch(model, U, fs, signals=("phase", "x_p"))
        f_rows = np.array([F[j] for _, j in chunk])
        err = r.kept("phase")[:, half] - 2 * np.pi * f_rows[:, None] * t[half]
        mf = f_rows + phase_drift_hz(err, fs, f_rows)
        kernels = phasor_kernel(n - n // 2, fs, F[cols])[[row[j] for _, j in chunk]]
        ph_x = np.angle(np.sum(r.kept("x_p")[:, half] * kernels, axis=-1))
        ph_u = np.angle(np.sum(U[:, half] * kernels, axis=-1))
        for k, (i, j) in enumerate(chunk):
            mean_f[i, j] = mf[k]
            if abs(mf[k] - F[j]) < tolerance_hz:
                locked[i, j] = True
                theta[i, j] = np.degrees(phase_shift(ph_x[k], ph_u[k]))
    return CaptureMap(freqs_hz=F, amplitudes=A, locked=locked, theta_deg=theta,
                      mean_freq_hz=mean_f, f_q_hz=model.f_q_hz, A_f=model.A_f,
                      tau_d_s=model.tau_d_s)


#: The paper's observations A-D, each in a few words (`check_claims` decides them).
CLAIM_NAMES = {"A": "the model locks over a finite range of platform frequencies",
               "B": "that range widens with the platform amplitude",
               "C": "the residual phase theta + omega tau_d falls with frequency, positive "
                    "below F_q and negative above",
               "D": "its magnitude falls as the amplitude rises"}


def check_claims(cmap: CaptureMap) -> list:
    """The paper's observations A-D, checked on a capture map: [{claim, passed, detail}].

    A: lock only over a finite range of frequencies; B: that range shrinks with amplitude;
    C: the residual phase (theta + omega tau_d) falls with frequency, positive below F_q and
    negative above; D: its magnitude falls with amplitude.
    """
    F, A, L = cmap.freqs_hz, cmap.amplitudes, cmap.locked
    cell = F[1] - F[0]
    width = L.sum(axis=1) * cell
    outside = L & ~cmap.hold_in()
    row0 = L[0]
    finite = bool(row0.any() and (~row0 & (F < cmap.f_q_hz)).any()
                  and (~row0 & (F > cmap.f_q_hz)).any())
    bounded = bool(outside.sum(axis=1).max() <= 2)  # a cell either side of eq. 16's edges
    resid = delay_corrected_phase_deg(cmap.theta_deg, F[None, :], cmap.tau_d_s)
    out = [{"claim": "A", "passed": finite and bounded,
            "detail": f"at A = {A[0]:.3g} the model locks over {width[0]:.3g} Hz and "
                      f"{'not' if finite else 'also'} on either side of it; locked points "
                      f"outside eq. 16's hold-in range: {int(outside.sum())} ("
                      f"{'within' if bounded else 'more than'} the 2 per amplitude allowed)"}]
    out.append({"claim": "B", "passed": bool(np.all(np.diff(width) >= -2 * cell)
                                             and width[-1] > width[0]),
                "detail": f"width {width[0]:.3g} Hz at {A[0]:.3g} -> {width[-1]:.3g} Hz at "
                          f"{A[-1]:.3g}"})
    i = A.size - 1
    row = resid[i]
    ok = np.isfinite(row)
    below, above = ok & (F < cmap.f_q_hz), ok & (F > cmap.f_q_hz)
    mono = bool(np.all(np.diff(row[ok]) <= 1.0))  # 1 deg: the ripple's wiggle
    signs = bool(below.any() and above.any() and np.all(row[below] > -1) and
                 np.all(row[above] < 1))
    out.append({"claim": "C", "passed": mono and signs,
                "detail": f"at A = {A[i]:.3g}: residual phase from {np.nanmax(row):.3g} to "
                          f"{np.nanmin(row):.3g} deg, {'falling' if mono else 'not falling'} "
                          f"with frequency, {'changing' if signs else 'not changing'} sign "
                          f"at F_q"})
    # D: at the frequencies locked at every amplitude, |residual| falls with amplitude
    cols = [j for j in range(F.size) if L[:, j].all() and abs(F[j] - cmap.f_q_hz) > 0.02]
    falls = [bool(np.all(np.diff(np.abs(resid[:, j])) <= 1.0)) for j in cols]
    theory = residual_phase(F[cols], A[:, None], cmap.f_q_hz, cmap.A_f) if cols else []
    out.append({"claim": "D", "passed": bool(cols) and all(falls),
                "detail": f"{sum(falls)} of {len(cols)} frequencies locked at every amplitude "
                          f"show |residual phase| falling with amplitude"
                          + ("" if len(theory) else "; no such frequency on the grid")})
    return out


#: The grid and record length on which `paper_claims` decides A-D: amplitudes (mm, or deg
#: for tilt), frequencies (`default_freq_range`) and seconds simulated.
CLAIMS_AMPLITUDES = tuple(np.linspace(0.1, 2.0, 12))
CLAIMS_N_FREQS = 41
CLAIMS_DURATION_S = 60.0


def paper_claims(model: PLLModel, *, progress=None) -> tuple:
    """The paper's observations A-D on `model`, decided on one fixed grid.

    The verdicts depend on the grid and on the simulated length (`check_claims` reads them
    off a map), so every part of pllsway that states them (the report, ``pllsway
    capture-map``) calls this function and states the same verdicts for the same model.

    Returns
    -------
    cmap : CaptureMap
        The map on `default_freq_range` (`CLAIMS_N_FREQS` points) x `CLAIMS_AMPLITUDES`,
        `CLAIMS_DURATION_S` per point.
    claims : list of dict
        `check_claims` of that map.
    """
    lo, hi = default_freq_range(model.f_q_hz)
    F = np.linspace(lo, hi, CLAIMS_N_FREQS)
    cmap = capture_map(model, F, np.asarray(CLAIMS_AMPLITUDES), duration_s=CLAIMS_DURATION_S,
                       progress=progress)
    return cmap, check_claims(cmap)

