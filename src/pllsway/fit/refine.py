"""Refinement of the "nls" phase parameters by simulating the full model (beyond eq. 15).

Method "nls" fits tau_d, F_q and A_f to the locked trials' phase shifts with the
steady-state formula of eq. 15, which assumes the loop filter removes the 2 omega ripple
of the multiplier. With a short tau_f (the paper's eq. 17 gives 0.15-0.3 s) the ripple is
not removed: it distorts x_p, and the least-squares phase of the simulated response differs
from eq. 15 by up to several degrees at the lowest frequencies (docs/nls.md), and the start-up
transient adds its own share. The formula's best parameters then leave E_theta of 1-3 deg
on data the model itself generated.

The refinement starts from the "nls" solution and minimises the same wrapped phase
residuals, with the model phase now measured on a simulation of the whole model driven by
each trial's own platform signal (ripple and transients included), exactly as the data's
phase is measured: the least-squares phase of the oscillator output x_p at the platform
frequency over the whole trial, minus the platform's. tau_f is held at the value the fit
chose (it shapes the ripple but is not determined by phases alone). The refined values are
kept only when they lower the RMS phase residual by at least `MIN_GAIN_DEG`, so the result
is never worse than the steady-state fit.
"""

from __future__ import annotations

import numpy as np

from .._phase import phase_shift, phasor_kernel, phasor_phase, wrap
from ..model.pll import PLLModel, simulate_batch

__all__ = ["refine_by_simulation", "MIN_GAIN_DEG", "SimulatedTrials", "DIFF_STEP"]

#: Smallest drop of the RMS phase residual, deg, for which the refinement is kept: below
#: it the simulated fit is not measurably better than the formula's.
MIN_GAIN_DEG = 0.05

_MAX_NFEV = 60  # residual evaluations: each simulates every locked trial once
#: Relative step of the finite-difference Jacobians of the full model (scipy's
#: ``diff_step``; also `pllsway.fit.shared`'s sensitivities): phases move by ~1e-4 of a
#: parameter's scale, far above the simulation's rounding
DIFF_STEP = 1e-4
#: Relative drop of the cost below which a good step ends the fit (scipy's ``ftol``). At a
#: least-squares minimum F = sigma^2 (m - n) / 2 for m phases and n parameters, and a point
#: whose cost is dF above it lies sqrt(2 dF) / sigma standard errors away: a last step that
#: lowered F by less than 1e-4 F leaves the fit within about sqrt(1e-4 (m - n)) standard
#: errors of the minimum (0.03 for ten trials). scipy's default of 1e-8 spent a third of a
#: fit's simulations on steps of less than that (measured on the demo's bootstrap
#: replicates: 111 simulations a replicate of S2 against 173, 58 of S4 against 87, the
#: replicates' values within 0.002 of their standard deviation in the median).
_FTOL = 1e-4
#: Relative step below which the fit ends (scipy's ``xtol``: |dx| < xtol (xtol + |x|)): a
#: step of 1e-4 of the parameters' size (0.03 ms of a 0.3 s tau_d) is a hundredth of their
#: standard errors. With scipy's 1e-8 the fits of bumpy costs ended in long runs of rejected
#: steps of that size (measured on the demo's bootstrap, R = 40: samples simulated a
#: replicate 6.0 M -> 3.3 M for S2, 2.9 -> 2.5 M for S4 and S6; the replicates' values moved
#: by 0.004 standard deviations in the median and the standard deviations by <= 6 %).
_XTOL = 1e-4


class SimulatedTrials:
    """What the refinement measures again and again, made once: each locked trial's
    platform without its mean (the simulation's input), its phase (rad) and the phasor
    kernel at its frequency (`pllsway._phase.phasor_kernel`)."""

    def __init__(self, platforms, freqs_hz, fs):
        self.inputs = [u - np.mean(u) for u in platforms]
        self.platform_phase = [phasor_phase(u, fs, f) for u, f in zip(platforms, freqs_hz)]
        self.kernels = [phasor_kernel(len(u), fs, f) for u, f in zip(platforms, freqs_hz)]
        self.fs = fs

    def phases(self, p: dict, tau_f: float, phi_q: float = 0.0, amplitude=None) -> np.ndarray:
        """The full model's phase shift of each trial at the phase parameters `p`
        (tau_d_s, f_q_hz, A_f), rad: `refine_by_simulation`'s model phases."""
        return self.phases_many([p], tau_f, phi_q, amplitude)[0]

    def phases_many(self, points: list, tau_f: float, phi_q: float = 0.0,
                    amplitude=None) -> np.ndarray:
        """`phases` at each of `points` (dicts of the phase parameters), (len(points),
        n_trials) rad. Every point's trials of one length are simulated in one call of the
        compiled kernel, which runs its rows side by side (a batch row equals the single
        run bit for bit): a finite-difference Jacobian costs about one call, not one a
        parameter."""
        a_q, g = amplitude if amplitude is not None else (0.0, (0.0, 0.0, 0.0))
        models = [PLLModel(tau_d_s=p["tau_d_s"], f_q_hz=p["f_q_hz"], A_q_mm=a_q,
                           phi_q_rad=phi_q, tau_f_s=tau_f, A_f=p["A_f"], g=g)
                  for p in points]
        signal = "cop" if amplitude is not None else "x_p"
        out = np.empty((len(points), len(self.inputs)))
        for idx in _by_length(self.inputs):
            U = np.stack([self.inputs[i] for i in idx] * len(points))
            rows = getattr(simulate_batch([m for m in models for _ in idx], U, self.fs,
                                          signals=(signal,)), signal)
            for r, y in enumerate(rows):
                i = idx[r % len(idx)]
                psi = float(np.angle(np.sum((y - y.mean()) * self.kernels[i])))
                out[r // len(idx), i] = phase_shift(psi, self.platform_phase[i])
        return out


def _by_length(inputs) -> list:
    """The trials' indices grouped by record length (each group one kernel call)."""
    groups: dict = {}
    for i, u in enumerate(inputs):
        groups.setdefault(u.size, []).append(i)
    return list(groups.values())


def _steps(x, lo, hi) -> np.ndarray:
    """Forward-difference steps of `x`, scipy's relative rule (`DIFF_STEP` times
    max(1, |x|), signed as x), turned back where a step would leave the bounds."""
    h = DIFF_STEP * np.where(x >= 0, 1.0, -1.0) * np.maximum(1.0, np.abs(x))
    return np.where((x + h > hi) | (x + h < lo), -h, h)


def refine_by_simulation(problem, x0, *, tau_f, phi_q, platforms, freqs_hz, fs, amplitude=None):
    """Refit the free phase parameters of an "nls" problem on full simulations.

    Parameters
    ----------
    problem : nls._Problem
        The steady-state problem: measured phases (rad), free parameters and bounds.
    x0 : ndarray
        Its solution (the starting point), in the problem's parametrisation.
    tau_f : float
        Loop-filter time constant held during the refinement, s.
    phi_q : float
        QS oscillator phase at the start of each simulated trial, rad (the subject's phase
        at the start of a trial is not known; it only shapes the start-up transient).
    platforms : list of ndarray
        The locked trials' platform signals, in the order of the problem's phases.
    freqs_hz : array_like
        Their platform frequencies, Hz.
    fs : float
        Sampling rate, Hz.
    amplitude : (float, tuple of 3 float), optional
        (A_q, g) of eq. 23 at the starting point: the CoP is simulated and its phase
        compared, as the data's is measured (default: the phase of x_p).

    Returns
    -------
    (ndarray, dict)
        The parameters to use (the refined ones, or `x0` when the refinement did not lower
        the RMS residual by `MIN_GAIN_DEG`) and a record for model.json: RMS residuals of the
        formula and of the simulation at both points (deg), whether it was kept, and the
        number of simulations of each trial.
    """
    trials = SimulatedTrials(platforms, freqs_hz, fs)
    last: dict = {}

    def residuals(x):
        key = np.asarray(x, float).tobytes()
        if key not in last:
            last.clear()
            pred = trials.phases(problem.params(x), tau_f, phi_q, amplitude)
            last[key] = wrap(problem.theta - pred)
        return last[key]

    def jacobian(x):
        """Forward differences as scipy takes them (``diff_step``), every step in one batch
        (`SimulatedTrials.phases_many`)."""
        x = np.asarray(x, float)
        dx = (x + _steps(x, problem.lo, problem.hi)) - x
        pred = trials.phases_many([problem.params(x + np.eye(x.size)[j] * dx[j])
                                   for j in range(x.size)], tau_f, phi_q, amplitude)
        return ((wrap(problem.theta - pred) - residuals(x)) / dx[:, None]).T

    def rms_deg(r):
        return float(np.degrees(np.sqrt(np.mean(r * r))))

    r0 = residuals(x0)
    from scipy.optimize import least_squares  # slow to import: only when used

    sol = least_squares(residuals, x0, jac=jacobian, bounds=(problem.lo, problem.hi),
                        method="trf", x_scale="jac", ftol=_FTOL, xtol=_XTOL, max_nfev=_MAX_NFEV)
    before, after = rms_deg(r0), rms_deg(sol.fun)
    kept = after <= before - MIN_GAIN_DEG
    record = {
        "rms_formula_deg": rms_deg(problem.residuals(x0)[: problem.theta.size]),
        "rms_simulated_before_deg": before,
        "rms_simulated_after_deg": after,
        "kept": bool(kept),
        "simulations_per_trial": int(sol.nfev + (sol.njev or 0) * sol.x.size),
    }
    return (sol.x if kept else np.asarray(x0, float)), record
