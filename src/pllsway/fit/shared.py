"""Parameters shared across conditions: one participant's trials of several conditions
fitted together, and the test of whether a parameter differs between the conditions.

A participant recorded in several conditions (eyes open and closed, before and after a
treatment) has one subject folder per condition, each with a few trials; three trials
rarely determine tau_d, F_q and A_f alone. If some of them are the same in every condition,
the conditions' trials determine them together. The model: condition c's locked trial i
has the phase of eq. 15, theta_ci = -asin(lambda_ci) - tau_d,c omega_ci with
lambda_ci = 4 pi (f_ci - F_q,c) / (A_ci A_f,c), where a *shared* parameter takes one value
in every condition and the others one value per condition.

The fit is weighted least squares on the wrapped phase residuals of the "nls" fit
(`pllsway.fit.nls.phase_residuals`, its hold-in penalty included). A trial's weight is the
inverse of its predicted phase variance, var(theta_i) = c_i / (N_i B_i / 2)^2, with c_i the
mean eigenvalue of the covariance of the least-squares phasor of the trial's own residual
noise (Burg's AR model of the CoP minus its sinusoid at the platform frequency,
`pllsway.fit.lock.phasor_noise_covariance`): a trial at a frequency where sway drifts more,
or with a smaller response, counts less. The weights are scaled to a mean of 1. The cost
surface has many minima (the phase wraps), so the fit starts from the best points of a grid
(`_grid`) profiled over the per-condition parameters and finishes with scipy's
least_squares.

Eq. 15 is the steady state of the loop; the full model's phase differs from it by the
ripple of the multiplier and the start-up transient, up to several degrees at the lowest
frequencies, which with three trials a condition moved F_q by 0.3 Hz. So the eq. 15
solution is refitted on the full model's phases (`_FullModel`: each trial simulated at the
current values, driven by its own platform record, tau_f of eq. 17 per condition, measured
as the data's phase is, `pllsway.fit.refine.SimulatedTrials`), as the "nls" fit refines its
own. The full model's offsets from eq. 15 at the estimates are reported (``offsets_deg``),
with a warning beyond `_STEADY_STATE_DEG`, and so is how far its sensitivities to the
parameters are from eq. 15's (``sensitivity_gaps``); where both are large (a loop gain so
high for its delay that the lock rings) there is no test and no interval (`_ringing`,
`_untestable`).

The test of a shared parameter k refits the model in which k takes one value per condition
(the others still shared) and takes the drop of the weighted cost, in units of the phase
variances, T = S_shared - S_k free: a likelihood-ratio statistic, chi^2 with C - 1 degrees
of freedom if the errors were Gaussian with the predicted variances and the model linear.
It is not linear (a parameter near a bound or the edge of the hold-in range has no chi^2
limit), so the p-value comes from a parametric bootstrap: `replicates` sets of phases drawn
from the shared fit, each trial's phase the model's at the estimates turned by its noise (a
complex Gaussian of the predicted variance added to the response's phasor), both models
fitted to each from the data's solutions (with eq. 15 and the full model's offsets at the
estimates held: a full-model fit of every replicate would cost a hundred times more);
p = (1 + #{T* >= T}) / (R + 1). The chi^2 p-value of the same statistic is reported beside
it (``p_chi2``). A test needs a degree of freedom
left by the shared model and every shared-model parameter determined (`_untestable`).
docs/statistics.md gives the error rates and power on simulated participants (the full
model, drifting noise).

The replicates' estimates under the shared model give percentile intervals of every
parameter (given that the shared ones are shared). A parameter is undetermined (None, with
the reason) when it ends on a bound or when the weighted Jacobian at the optimum trades it
off (rank below the number of parameters, or a condition number above `COND_LIMIT`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._phase import wrap
from .._threads import one_blas_thread
from ..errors import PllswayInputError
from ..model.analytic import edge_lock_phase
from .bootstrap import trial_noise
from .lock import phasor_noise_covariance
from .nls import (
    DEFAULT_BOUNDS,
    HOLD_IN_PENALTY,
    PHASE_PARAMETERS,
    SENSITIVITY_LIMITS,
    phase_residuals,
)
from .refine import DIFF_STEP, SimulatedTrials

__all__ = ["ConditionTrials", "SharedFit", "ParameterTest", "fit_shared", "phase_variance",
           "DEFAULT_SHARED_REPLICATES", "SHARED_COLUMNS", "COND_LIMIT", "SENSITIVITY_GAP_LIMIT"]

#: Replicates of the test's bootstrap: p-values in steps of 1/200, enough to tell
#: p < 0.05 from p > 0.05 (the standard error of a bootstrap p of 0.05 is 0.015)
DEFAULT_SHARED_REPLICATES = 199
#: Fewest replicates for a p-value (1 / 20: none could fall below 0.05 with fewer)
_MIN_REPLICATES = 19
#: Jacobian condition number above which parameters trade off (the "nls" fit's limit)
COND_LIMIT = 1e6
#: Grid of the starting points: the delay in steps of 20 ms over its bounds (a phase moves
#: by omega times the step, 9 deg at 1.2 Hz: inside the basin of a minimum of eq. 15),
#: F_q in steps of 0.01 Hz over the trials' frequencies +-0.3 Hz, and A_f in steps of 25 %
_GRID_DELAYS, _GRID_F_Q_STEP_HZ, _GRID_F_Q_MARGIN_HZ, _GRID_GAINS = 51, 0.01, 0.3, 48
#: Distinct grid minima finished by least squares, best first
_STARTS = 3
#: Largest gap, deg, between the full model's simulated phase and eq. 15's at the fitted
#: values before a warning (`_steady_state_warning`): the ripple alone moves it by up to a
#: few degrees at the lowest frequencies
_STEADY_STATE_DEG = 10.0
#: Largest `_sensitivity_gaps` of a condition whose full model is far from eq. 15 for a
#: test (`_ringing`). On simulated participants the gap was below 0.1 for half of them and
#: above 1 for most of the rest (docs/statistics.md)
SENSITIVITY_GAP_LIMIT = 0.25
#: Residual evaluations of a fit on full-model phases (each simulates every trial once)
_FULL_MODEL_NFEV = 60
#: shared.csv's columns (`SharedFit.rows`)
SHARED_COLUMNS = ("parameter", "condition", "shared", "estimate", "ci_lower", "ci_upper",
                  "p_differs", "statistic", "df", "p_chi2", "n_locked", "reason")


@dataclass(frozen=True)
class ConditionTrials:
    """One condition's locked trials: what the shared fit needs of them.

    Attributes
    ----------
    condition : str
    fs : float
        Sampling rate, Hz.
    f_hz, amplitude, theta_rad, B_mm : ndarray, shape (n,)
        Platform frequency (Hz), platform amplitude (mm, or deg for tilt), least-squares
        phase shift (rad) and CoP amplitude at the platform frequency (mm) of each trial.
    platforms, cops : tuple of ndarray
        The trials' platform and CoP records (simulation input and residual noise).
    """

    condition: str
    fs: float
    f_hz: np.ndarray
    amplitude: np.ndarray
    theta_rad: np.ndarray
    B_mm: np.ndarray
    platforms: tuple
    cops: tuple

    def __post_init__(self):
        for name in ("f_hz", "amplitude", "theta_rad", "B_mm"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), float).ravel())
        n = self.f_hz.size
        if not n:
            raise PllswayInputError(f"condition {self.condition!r} has no locked trial",
                                    parameter="conditions")
        sizes = {len(getattr(self, k)) for k in ("amplitude", "theta_rad", "B_mm",
                                                 "platforms", "cops")}
        if sizes != {n}:
            raise PllswayInputError(f"condition {self.condition!r}: trial fields of "
                                    f"different lengths", parameter="conditions")
        if not (np.all(np.isfinite(self.theta_rad)) and np.all(self.B_mm > 0)
                and np.all(self.amplitude > 0) and np.all(self.f_hz > 0)):
            raise PllswayInputError(f"condition {self.condition!r}: every locked trial needs "
                                    f"a finite phase and positive f, A and B",
                                    parameter="conditions")

    @property
    def n(self) -> int:
        return int(self.f_hz.size)


@dataclass(frozen=True)
class ParameterTest:
    """The test that a shared parameter differs between conditions (module docstring).

    Attributes
    ----------
    statistic : float or None
        T, the drop of the weighted cost (units of the phase variances); None untested.
    df : int
        Conditions minus one (the chi^2 reference's degrees of freedom).
    p : float or None
        Bootstrap p-value, None without replicates or untested.
    p_chi2 : float or None
        chi^2(df) p-value of T.
    replicates : int
        Replicates that gave a statistic.
    reason : str
        Why there is no test ("" when there is one; `_untestable`).
    """

    statistic: float | None
    df: int
    p: float | None
    p_chi2: float | None
    replicates: int
    reason: str = ""

    def to_dict(self) -> dict:
        return {"statistic": self.statistic, "df": self.df, "p": self.p,
                "p_chi2": self.p_chi2, "replicates": self.replicates, "reason": self.reason}


@dataclass(frozen=True)
class SharedFit:
    """One participant's fit with parameters shared across conditions (`fit_shared`).

    Attributes
    ----------
    conditions : tuple of str
    share : tuple of str
        The shared parameters (keys of `pllsway.fit.nls.PHASE_PARAMETERS`).
    estimates : dict
        ``{condition: {key: value or None}}``: tau_d_s (s), f_q_hz (Hz), A_f (rad/s per
        mm); a shared value is the same in every condition.
    intervals : dict
        ``{condition: {key: (lower, upper) or None}}``, percentile, at `level`.
    tests : dict
        ``{key: ParameterTest}`` for each shared parameter.
    n_locked : dict
        ``{condition: locked trials}``.
    reasons : dict
        ``{condition: {key: why undetermined}}`` (a shared parameter's in every
        condition).
    cost : float
        Weighted cost of the shared fit (units of the phase variances).
    dof : int
        Locked trials minus fitted parameters.
    replicates : int
        Replicates asked for (0: no intervals, no bootstrap p).
    level : float
    warnings : list of str
    offsets_deg : dict
        ``{condition: [deg per trial]}``: the full model's phase minus eq. 15's at the
        estimates (module docstring).
    flags : dict
        ``{condition: {key: flag}}``: values that stand but that the design determines
        weakly (`_weakly_determined`).
    sensitivity_gaps : dict
        ``{condition: gap}``: how far the full model's sensitivities to the parameters are
        from eq. 15's at the estimates, relative (`_sensitivity_gaps`); beyond
        `SENSITIVITY_GAP_LIMIT` there is no test.
    """

    conditions: tuple
    share: tuple
    estimates: dict
    intervals: dict
    tests: dict
    n_locked: dict
    reasons: dict
    cost: float
    dof: int
    replicates: int
    level: float = 0.95
    warnings: list = field(default_factory=list)
    offsets_deg: dict = field(default_factory=dict)
    flags: dict = field(default_factory=dict)
    sensitivity_gaps: dict = field(default_factory=dict)

    def rows(self) -> list:
        """shared.csv's rows (`SHARED_COLUMNS`): a shared parameter once, its condition
        the conditions joined by "+", with its test; the others once per condition."""
        rows = []
        for key in PHASE_PARAMETERS:
            shared = key in self.share
            for c in (["+".join(self.conditions)] if shared else self.conditions):
                first = self.conditions[0] if shared else c
                ci = self.intervals[first].get(key)
                test = self.tests.get(key)
                rows.append({
                    "parameter": key, "condition": c, "shared": shared,
                    "estimate": self.estimates[first].get(key),
                    "ci_lower": None if ci is None else ci[0],
                    "ci_upper": None if ci is None else ci[1],
                    "p_differs": test.p if test else None,
                    "statistic": test.statistic if test else None,
                    "df": test.df if test else None,
                    "p_chi2": test.p_chi2 if test else None,
                    "n_locked": (sum(self.n_locked.values()) if shared
                                 else self.n_locked[c]),
                    "reason": self._reason(first, key, test)})
        return rows

    def _reason(self, condition: str, key: str, test) -> str:
        """Why a row's value is missing or flagged, and why a test is missing."""
        said = [self.reasons[condition].get(key, ""),
                self.flags.get(condition, {}).get(key, ""), test.reason if test else ""]
        return "; ".join(s for s in said if s)

    def to_dict(self) -> dict:
        return {"conditions": list(self.conditions), "share": list(self.share),
                "estimates": self.estimates,
                "intervals": {c: {k: None if v is None else list(v) for k, v in d.items()}
                              for c, d in self.intervals.items()},
                "tests": {k: t.to_dict() for k, t in self.tests.items()},
                "n_locked": dict(self.n_locked), "reasons": self.reasons,
                "cost": self.cost, "dof": self.dof, "replicates": self.replicates,
                "level": self.level, "warnings": list(self.warnings),
                "offsets_deg": self.offsets_deg, "flags": self.flags,
                "sensitivity_gaps": self.sensitivity_gaps}


class _Layout:
    """The free parameters of a shared model: the shared ones (in PHASE_PARAMETERS order),
    then each condition's own; A_f as log A_f."""

    def __init__(self, share, n_conditions: int):
        self.share = tuple(k for k in PHASE_PARAMETERS if k in share)
        self.own = tuple(k for k in PHASE_PARAMETERS if k not in share)
        self.n_conditions = n_conditions
        self.index = []  # per condition: {key: position in x}
        for c in range(n_conditions):
            at = {k: i for i, k in enumerate(self.share)}
            base = len(self.share) + c * len(self.own)
            at.update({k: base + j for j, k in enumerate(self.own)})
            self.index.append(at)
        keys = list(self.share) + list(self.own) * n_conditions
        self.lo = np.array([_scaled(k, DEFAULT_BOUNDS[k][0]) for k in keys])
        self.hi = np.array([_scaled(k, DEFAULT_BOUNDS[k][1]) for k in keys])

    @property
    def size(self) -> int:
        return len(self.lo)

    def params(self, x) -> list:
        """Each condition's {tau_d_s, f_q_hz, A_f}."""
        return [{k: float(np.exp(x[i])) if k == "A_f" else float(x[i])
                 for k, i in at.items()} for at in self.index]

    def x_of(self, params: list) -> np.ndarray:
        """The free parameters of per-condition values (a shared one from the first
        condition), just inside the bounds."""
        x = np.zeros(self.size)
        for at, p in zip(reversed(self.index), reversed(params)):
            for k, i in at.items():
                x[i] = _scaled(k, p[k])
        return np.clip(x, self.lo + 1e-9, self.hi - 1e-9)


def _scaled(key: str, value: float) -> float:
    return float(np.log(max(value, 1e-12))) if key == "A_f" else float(value)


class _Problem:
    """The weighted residuals of every condition's trials under a `_Layout`."""

    def __init__(self, thetas: list, conditions: list, weights: list, layout: _Layout):
        self.thetas, self.conditions, self.layout = thetas, conditions, layout
        self.roots = [np.sqrt(w) for w in weights]
        self._last: tuple = (None, None)

    def residuals(self, x):
        return self._evaluate(x)[0]

    def jacobian(self, x):
        return self._evaluate(x)[1]

    def _evaluate(self, x):
        """Residuals and Jacobian at `x`, kept for the next call (least_squares asks for
        the Jacobian at the point whose residuals it has just taken)."""
        x_last, value = self._last
        if x_last is not None and np.array_equal(x, x_last):
            return value
        value = self._compute(x)
        self._last = (np.array(x, copy=True), value)
        return value

    def _compute(self, x):
        rows, jac = [], []
        for theta, c, root, at, p in zip(self.thetas, self.conditions, self.roots,
                                         self.layout.index, self.layout.params(x)):
            r, J = phase_residuals(theta, c.f_hz, c.amplitude, p)
            scale = np.r_[root, np.ones(c.n)]
            block = np.zeros((2 * c.n, self.layout.size))
            for j, k in enumerate(PHASE_PARAMETERS):
                block[:, at[k]] += J[:, j] * scale
            rows.append(r * scale)
            jac.append(block)
        return np.concatenate(rows), np.vstack(jac)

    def phase_rows(self) -> np.ndarray:
        """Which residuals are phases (not penalties)."""
        return np.concatenate([np.r_[np.ones(c.n, bool), np.zeros(c.n, bool)]
                               for c in self.conditions])

    def solve(self, starts, **options):
        """The least-squares solution of lowest cost from `starts` (the first of equals):
        (x, cost); `options` go to scipy's least_squares (default: the closed-form
        Jacobian, 200 evaluations)."""
        from scipy.optimize import least_squares  # slow to import: only when used

        options = {"jac": self.jacobian, "max_nfev": 200, **options}
        sols = [least_squares(self.residuals, np.clip(x0, self.layout.lo + 1e-9,
                                                      self.layout.hi - 1e-9),
                              bounds=(self.layout.lo, self.layout.hi), method="trf",
                              x_scale="jac", **options) for x0 in starts]
        best = min(sols, key=lambda sol: sol.cost)
        return best.x, 2.0 * float(best.cost)


def _grid(conditions: list) -> list:
    """The grid's values of tau_d (s), F_q (Hz) and A_f, in PHASE_PARAMETERS order."""
    f = np.concatenate([c.f_hz for c in conditions])
    lo, hi = DEFAULT_BOUNDS["f_q_hz"]
    f_q = np.arange(max(lo, f.min() - _GRID_F_Q_MARGIN_HZ),
                    min(hi, f.max() + _GRID_F_Q_MARGIN_HZ) + 1e-9, _GRID_F_Q_STEP_HZ)
    tau_lo, tau_hi = DEFAULT_BOUNDS["tau_d_s"]
    return [np.linspace(tau_lo, tau_hi, _GRID_DELAYS), f_q,
            np.geomspace(0.05, DEFAULT_BOUNDS["A_f"][1], _GRID_GAINS)]


def _grid_costs(theta, c: ConditionTrials, w, grid) -> np.ndarray:
    """The weighted cost of one condition at every grid point, shape (tau, F_q, A_f)."""
    tau, f_q, a_f = (g.reshape(shape) for g, shape in
                     zip(grid, ((-1, 1, 1, 1), (1, -1, 1, 1), (1, 1, -1, 1))))
    pred, lam = edge_lock_phase(c.f_hz, c.amplitude, f_q, a_f, tau)
    over = HOLD_IN_PENALTY * np.maximum(np.abs(lam) - 1.0, 0.0)
    return np.sum(w * wrap(theta - pred) ** 2, axis=-1) + np.sum(over ** 2, axis=-1)


def _profile(thetas, conditions, weights, grid, shared_axes, own_axes) -> tuple:
    """The grid's cost summed over conditions at each point of the shared axes, each
    condition minimised over its own axes: (total, [argmin over the own axes per
    condition])."""
    n_shared = int(np.prod([len(grid[a]) for a in shared_axes])) if shared_axes else 1
    total, best_own = np.zeros(n_shared), []
    for theta, c, w in zip(thetas, conditions, weights):
        cost = np.transpose(_grid_costs(theta, c, w, grid),
                            shared_axes + own_axes).reshape(n_shared, -1)
        best_own.append(np.argmin(cost, axis=1))
        total += np.min(cost, axis=1)
    return total, best_own


def _grid_point(grid, axes, flat: int) -> dict:
    """{key: value} of the grid point `flat` over `axes`."""
    if not axes:
        return {}
    idx = np.unravel_index(flat, [len(grid[a]) for a in axes])
    return {PHASE_PARAMETERS[a]: float(grid[a][j]) for a, j in zip(axes, idx)}


def _grid_starts(thetas, conditions, weights, layout: _Layout) -> list:
    """The `_STARTS` best points of the grid, profiled over each condition's own
    parameters (for given shared values the conditions separate); a point within two grid
    steps of a better one is in its basin and skipped."""
    grid = _grid(conditions)
    shared_axes = [i for i, k in enumerate(PHASE_PARAMETERS) if k in layout.share]
    own_axes = [i for i, k in enumerate(PHASE_PARAMETERS) if k not in layout.share]
    total, best_own = _profile(thetas, conditions, weights, grid, shared_axes, own_axes)
    shape = [len(grid[a]) for a in shared_axes]
    taken: list = []
    starts: list = []
    for i in np.argsort(total, kind="stable")[:10_000]:
        where = np.unravel_index(i, shape) if shared_axes else ()
        if any(np.max(np.abs(np.subtract(where, t))) <= 2 for t in taken):
            continue
        taken.append(where)
        shared = _grid_point(grid, shared_axes, i)
        starts.append(layout.x_of([{**shared, **_grid_point(grid, own_axes, own[i])}
                                   for own in best_own]))
        if len(starts) == _STARTS or not shared_axes:
            break
    return starts


def phase_variance(noise, n: int, fs: float, f_hz: float, B_mm: float) -> float:
    """Variance (rad^2) of the least-squares phase at `f_hz` (Hz) of a sinusoid of
    amplitude `B_mm` (mm) in `n` samples of the AR `noise`: c / (n B / 2)^2, c the mean
    eigenvalue of the noise phasor's covariance (`pllsway.fit.lock.phasor_noise_covariance`).
    For white noise of variance s^2 it is 2 s^2 / (n B^2), the Cramer-Rao bound of a
    sinusoid's phase."""
    cov = phasor_noise_covariance(int(n), fs, float(f_hz), noise)
    return float(0.5 * np.trace(cov) / (n * B_mm / 2) ** 2)


def _phase_variances(c: ConditionTrials, noises) -> np.ndarray:
    """`phase_variance` of each trial of a condition."""
    return np.array([phase_variance(noise, len(cop), c.fs, f, B)
                     for cop, f, B, noise in zip(c.cops, c.f_hz, c.B_mm, noises)])


class _Participant:
    """A participant's conditions with their weights, noise models and fits."""

    def __init__(self, conditions: list, share):
        self.conditions = conditions
        self.noises = [[trial_noise(cop, c.fs, f) for cop, f in zip(c.cops, c.f_hz)]
                       for c in conditions]
        var = [_phase_variances(c, n) for c, n in zip(conditions, self.noises)]
        # sd of each part of the noise phasor over the response's phasor N B / 2
        self.relative_noise = [np.sqrt(v) for v in var]
        self.unit = float(np.mean(1.0 / np.concatenate(var)))  # cost -> chi^2 units
        self.weights = [1.0 / (v * self.unit) for v in var]
        self.null = _Layout(share, len(conditions))
        self.simulated = [SimulatedTrials(c.platforms, c.f_hz, c.fs) for c in conditions]
        self.alternatives = {k: _Layout(tuple(s for s in self.null.share if s != k),
                                        len(conditions)) for k in self.null.share}

    def problem(self, thetas, layout):
        return _Problem(thetas, self.conditions, self.weights, layout)

    def fit(self, thetas, null_starts, alt_starts: dict):
        """Shared fit and each alternative: (x0, S0, {k: (x1, S1)}); an alternative also
        starts from the shared solution, so that S1 <= S0."""
        x0, s0 = self.problem(thetas, self.null).solve(null_starts)
        p0 = self.null.params(x0)
        alts = {}
        for k, layout in self.alternatives.items():
            starts = [layout.x_of(p0)] + list(alt_starts.get(k, ()))
            alts[k] = self.problem(thetas, layout).solve(starts)
        return x0, s0, alts


def _tau_f(c: ConditionTrials) -> float:
    """tau_f of eq. 17 at the condition's lowest platform frequency, s (the "nls" fit's)."""
    return float(np.max(1.0 / (4 * np.pi * c.f_hz)))


def _offsets(part: "_Participant", x) -> list:
    """The full model's phase minus eq. 15's at `x`, rad, of each condition's trials."""
    out = []
    for c, sim, p in zip(part.conditions, part.simulated, part.null.params(x)):
        eq = edge_lock_phase(c.f_hz, c.amplitude, p["f_q_hz"], p["A_f"], p["tau_d_s"])[0]
        out.append(wrap(sim.phases(p, _tau_f(c)) - eq))
    return out


def _sensitivity_gaps(part: "_Participant", x) -> dict:
    """{condition: how far the full model's sensitivities at `x` are from eq. 15's}: the
    norm of the difference of the two weighted Jacobians (a row a trial, a column for each
    of tau_d, F_q and log A_f; forward differences of 1e-4, the full model's in one batch of
    simulations, `SimulatedTrials.phases_many`) over the norm of eq. 15's. The bootstrap's
    replicates are drawn and fitted with eq. 15 (module docstring): its p-value stands for the
    full model's where the two have the same sensitivities, whatever their offset."""
    out = {}
    for c, sim, weight, p in zip(part.conditions, part.simulated, part.weights,
                                 part.null.params(x)):
        points = [dict(p)]
        for k in PHASE_PARAMETERS:
            step = p[k] * DIFF_STEP if k == "A_f" else DIFF_STEP * max(1.0, abs(p[k]))
            points.append({**p, k: p[k] + step})
        full = sim.phases_many(points, _tau_f(c))
        eq = np.array([edge_lock_phase(c.f_hz, c.amplitude, q["f_q_hz"], q["A_f"],
                                       q["tau_d_s"])[0] for q in points])
        w = np.sqrt(weight)[None, :]
        j_full, j_eq = w * wrap(full[1:] - full[0]), w * wrap(eq[1:] - eq[0])
        scale = max(float(np.linalg.norm(j_eq)), 1e-300)
        out[c.condition] = float(np.linalg.norm(j_full - j_eq)) / scale
    return out


def _steady_state_warning(c: ConditionTrials, offsets) -> list:
    """A warning when the full model, simulated at the fitted values, does not bring a
    trial within `_STEADY_STATE_DEG` of eq. 15's phase (a loop gain so high for its delay
    that the lock rings or slips, or a filter too slow for the trial)."""
    off = np.degrees(np.abs(offsets))
    if not np.max(off) > _STEADY_STATE_DEG:
        return []
    i = int(np.argmax(off))
    return [f"condition {c.condition}: at the fitted values the full model's phase at "
            f"{c.f_hz[i]:.3g} Hz is {off[i]:.0f} deg from eq. 15's (the ripple of a short "
            f"tau_f at a low frequency, or a lock that rings or slips at this loop gain and "
            f"delay; offsets_deg, sensitivity_gaps)"]


class _FullModel(_Problem):
    """`_Problem` with the model phases simulated by the full model (`SimulatedTrials`,
    tau_f of eq. 17 per condition) instead of eq. 15's; eq. 15's hold-in penalty kept.
    Derivatives by finite differences, as the "nls" refinement's."""

    def __init__(self, thetas, part: "_Participant", layout: _Layout):
        super().__init__(thetas, part.conditions, part.weights, layout)
        self.simulated = part.simulated

    def _compute(self, x):
        rows = []
        for theta, c, root, sim, p in zip(self.thetas, self.conditions, self.roots,
                                          self.simulated, self.layout.params(x)):
            _, lam = edge_lock_phase(c.f_hz, c.amplitude, p["f_q_hz"], p["A_f"],
                                     p["tau_d_s"])
            rows += [root * wrap(theta - sim.phases(p, _tau_f(c))),
                     HOLD_IN_PENALTY * np.maximum(np.abs(lam) - 1.0, 0.0)]
        return np.concatenate(rows), None

    def solve(self, starts, **options):
        """`_Problem.solve` by finite differences (steps of 1e-4, the "nls" refinement's),
        `_FULL_MODEL_NFEV` evaluations."""
        return super().solve(starts, **{"jac": "2-point", "diff_step": 1e-4,
                                        "max_nfev": _FULL_MODEL_NFEV, **options})


def _full_model_fit(part: "_Participant", thetas, null_starts, alts) -> tuple:
    """The shared model and each alternative refitted on full-model phases: the shared one
    from the eq. 15 solution of each grid start (eq. 15's best can sit where the full model
    rings, and another basin hold the full model's best), an alternative from the shared
    solution (so that its cost is no higher) and from its eq. 15 solution:
    (x0, S0, {k: (x1, S1)})."""
    eq15 = part.problem(thetas, part.null)
    starts = [eq15.solve([x])[0] for x in null_starts]
    x0, s0 = _FullModel(thetas, part, part.null).solve(starts)
    p0 = part.null.params(x0)
    out: dict = {}
    for k, layout in part.alternatives.items():
        out[k] = _FullModel(thetas, part, layout).solve([layout.x_of(p0), alts[k][0]])
    return x0, s0, out


def _identifiability(problem: _Problem, x, names) -> dict:
    """{condition: {key: why undetermined}} at the solution `x` (module docstring); a
    shared parameter's reason is given in every condition."""
    layout = problem.layout
    found: dict = {}
    keys = list(layout.share) + list(layout.own) * layout.n_conditions
    span = layout.hi - layout.lo
    for i in range(len(keys)):
        if x[i] - layout.lo[i] < 1e-6 * span[i] or layout.hi[i] - x[i] < 1e-6 * span[i]:
            found.setdefault(i, "undetermined: it ends on a bound")
    J = problem.jacobian(x)[problem.phase_rows()]
    s = np.linalg.svd(J, compute_uv=False)
    rank = int(np.sum(s > s.max() * 1e-8)) if s.size and s.max() > 0 else 0
    cond = float(s.max() / s.min()) if s.size and s.min() > 0 else float("inf")
    if rank < layout.size or cond > COND_LIMIT:
        weak = np.linalg.svd(J)[2][-1]
        for j in np.flatnonzero(np.abs(weak) > 0.3):
            found.setdefault(int(j), f"undetermined: it trades off with the other parameters "
                                f"(Jacobian rank {rank} of {layout.size}, condition "
                                f"{cond:.3g})")
    return {name: {k: found[i] for k, i in at.items() if i in found}
            for name, at in zip(names, layout.index)}


def _weakly_determined(problem: _Problem, x, names) -> dict:
    """{condition: {key: flag}} of the parameters that a 1 deg error in the phases moves by
    more than the "nls" fit's `SENSITIVITY_LIMITS` (10 ms, 0.01 Hz, 10 %): unweighted
    phase rows of the Jacobian, as the subject fit's rule. Their values stand, flagged."""
    layout = problem.layout
    J = problem.jacobian(x)[problem.phase_rows()]
    # back to unweighted rows: the subject fit's rule is per degree of any trial's phase
    J = J / np.concatenate(problem.roots)[:, None]
    try:
        sd = np.sqrt(np.abs(np.diag(np.linalg.inv(J.T @ J)))) * np.radians(1.0)
    except np.linalg.LinAlgError:
        return {n: {} for n in names}
    keys = list(layout.share) + list(layout.own) * layout.n_conditions
    unit = {"tau_d_s": lambda v: f"{v * 1e3:.0f} ms", "f_q_hz": lambda v: f"{v:.3f} Hz",
            "A_f": lambda v: f"{100 * v:.0f} %"}
    found = {i: f"weakly determined: a 1 deg error in the phases moves it by "
                f"{unit[k](sd[i])}" for i, k in enumerate(keys) if sd[i] > SENSITIVITY_LIMITS[k]}
    return {name: {k: found[i] for k, i in at.items() if i in found}
            for name, at in zip(names, layout.index)}


def _untestable(undetermined: dict, n_locked: int, n_params: int, ringing: list) -> str:
    """Why the shared model cannot be tested ("" when it can): a test needs a degree of
    freedom left by the shared model, every one of its parameters determined (the
    bootstrap draws its replicates from that model; from one on a bound or in a trade-off
    its p-value would describe a model the data do not give), and a full model that behaves
    as eq. 15 at the estimates (`ringing`: the conditions where it does not, `_ringing`;
    the replicates are drawn with eq. 15. On simulated participants whose fit ended there,
    the test rejected a true null 8-11 % of the time, docs/statistics.md)."""
    if ringing:
        return (f"not tested: at the fitted values the full model's lock rings in condition "
                f"{', '.join(ringing)} (its phase is more than {_STEADY_STATE_DEG:g} deg from "
                f"eq. 15's and its sensitivities to the parameters differ from eq. 15's by "
                f"more than {SENSITIVITY_GAP_LIMIT:.0%}), where the bootstrap's phases, drawn "
                f"with eq. 15, would not stand for it")
    if n_locked <= n_params:
        return (f"not tested: {n_locked} locked trials for the shared model's {n_params} "
                f"parameters leave no degree of freedom")
    lost = sorted({k for d in undetermined.values() for k in d})
    if lost:
        return f"not tested: the shared model does not determine {', '.join(lost)}"
    return ""


def _check(conditions, share, replicates, level) -> tuple:
    share = tuple(share)
    if not share or any(k not in PHASE_PARAMETERS for k in share) or len(set(share)) < len(
            share):
        raise PllswayInputError(f"share={share!r} must name some of "
                                f"{', '.join(PHASE_PARAMETERS)}, each once", parameter="share")
    if len(conditions) < 2 or len({c.condition for c in conditions}) < len(conditions):
        raise PllswayInputError(f"{len(conditions)} condition(s): sharing needs two or more, "
                                f"each named once", parameter="conditions")
    if replicates and replicates < _MIN_REPLICATES:
        raise PllswayInputError(f"{replicates=} must be 0 (no test) or >= {_MIN_REPLICATES}",
                                parameter="replicates")
    if not 0 < level < 1:
        raise PllswayInputError(f"{level=} must lie in (0, 1)", parameter="level")
    return share


def _replicates(part: _Participant, x0, alts, replicates: int, seed: int, progress):
    """The replicates' shared-model parameters and statistics: (list of per-condition
    params, {k: ndarray of T*}). Replicate r's phases are eq. 15's at the shared fit plus
    the turn of each trial's phasor by its noise (module docstring), drawn from the
    stream (seed, r)."""
    p0 = part.null.params(x0)
    model = [edge_lock_phase(c.f_hz, c.amplitude, p["f_q_hz"], p["A_f"], p["tau_d_s"])[0]
             for c, p in zip(part.conditions, p0)]
    data_alt = {k: [x] for k, (x, _) in alts.items()}
    estimates: list = []
    stats: dict = {k: [] for k in alts}
    for r in (progress(range(replicates)) if progress else range(replicates)):
        rng = np.random.default_rng([int(seed), int(r)])
        thetas = [theta + np.angle(1.0 + rel * (rng.standard_normal(theta.size)
                                                + 1j * rng.standard_normal(theta.size)))
                  for theta, rel in zip(model, part.relative_noise)]
        x0_r, s0_r, alts_r = part.fit(thetas, [x0], data_alt)
        estimates.append(part.null.params(x0_r))
        for k, (_, s1) in alts_r.items():
            stats[k].append(max(s0_r - s1, 0.0) * part.unit)
    return estimates, {k: np.array(v) for k, v in stats.items()}


def _intervals(estimates: list, conditions, level: float, undetermined: dict) -> dict:
    """{condition: {key: percentile interval or None}} of the replicates' estimates."""
    alpha = (1 - level) / 2
    out: dict = {}
    for i, c in enumerate(conditions):
        out[c.condition] = {}
        for k in PHASE_PARAMETERS:
            v = np.array([e[i][k] for e in estimates])
            out[c.condition][k] = (None if k in undetermined[c.condition] or not v.size else
                                   (float(np.quantile(v, alpha)),
                                    float(np.quantile(v, 1 - alpha))))
    return out


@one_blas_thread
def fit_shared(conditions, share, *, replicates: int = DEFAULT_SHARED_REPLICATES,
               seed: int = 0, level: float = 0.95, progress=None) -> SharedFit:
    """Fit one participant's conditions with some phase parameters shared, and test each
    shared parameter for a difference between the conditions (module docstring).

    Parameters
    ----------
    conditions : sequence of ConditionTrials
        Two or more conditions of one participant, each with its locked trials.
    share : sequence of str
        The shared parameters: some of tau_d_s, f_q_hz, A_f.
    replicates : int, optional
        Parametric-bootstrap replicates for the tests' p-values and the intervals (0: none;
        else at least 19).
    seed : int, optional
        Replicate r draws its noise from the stream (seed, r).
    level : float, optional
        Coverage of the intervals.
    progress : callable, optional
        Wraps the replicates' range (a tqdm).

    Returns
    -------
    SharedFit
    """
    conditions = list(conditions)
    share = _check(conditions, share, replicates, level)
    part = _Participant(conditions, share)
    thetas = [c.theta_rad for c in conditions]
    null_starts = _grid_starts(thetas, conditions, part.weights, part.null)
    alt_starts = {k: _grid_starts(thetas, conditions, part.weights, layout)
                  for k, layout in part.alternatives.items()}
    _, _, alts = part.fit(thetas, null_starts, alt_starts)
    x0, s0, alts = _full_model_fit(part, thetas, null_starts, alts)
    offsets = _offsets(part, x0)
    names = [c.condition for c in conditions]
    undetermined = _identifiability(part.problem(thetas, part.null), x0, names)
    weak = _weakly_determined(part.problem(thetas, part.null), x0, names)
    n_params, n_locked = part.null.size, sum(c.n for c in conditions)
    gaps = _sensitivity_gaps(part, x0)
    untestable = _untestable(undetermined, n_locked, n_params, _ringing(conditions, offsets,
                                                                        gaps))
    estimates, stats = (_replicates(part, x0, alts, replicates, seed, progress)
                        if replicates and not untestable else ([], {}))
    values = part.null.params(x0)
    return SharedFit(
        conditions=tuple(names), share=part.null.share,
        estimates={c.condition: {k: None if k in undetermined[c.condition] else v[k]
                                 for k in PHASE_PARAMETERS}
                   for c, v in zip(conditions, values)},
        intervals=_intervals(estimates, conditions, level, undetermined),
        tests=_tests(alts, s0 * part.unit, stats, len(conditions) - 1, untestable,
                     part.unit),
        n_locked={c.condition: c.n for c in conditions}, reasons=undetermined,
        cost=float(s0 * part.unit), dof=n_locked - n_params, replicates=int(replicates),
        level=level, warnings=_warnings(conditions, offsets, n_locked, n_params),
        flags={n: {k: v for k, v in weak[n].items() if k not in undetermined[n]}
               for n in names},
        offsets_deg={c.condition: [float(v) for v in np.degrees(o)]
                     for c, o in zip(conditions, offsets)},
        sensitivity_gaps=gaps)


def _ringing(conditions, offsets, gaps: dict) -> list:
    """The conditions where the full model rings at the estimates: its phase more than
    `_STEADY_STATE_DEG` from eq. 15's in some trial, and its sensitivities to the
    parameters more than `SENSITIVITY_GAP_LIMIT` from eq. 15's. An offset alone (the ripple
    of eq. 17's short tau_f moves the lowest frequency's phase by 10-15 deg) leaves the
    bootstrap's replicates standing for the full model, as do sensitivities that differ
    where the offset is small."""
    return [c.condition for c, o in zip(conditions, offsets)
            if np.degrees(np.max(np.abs(o))) > _STEADY_STATE_DEG
            and gaps[c.condition] > SENSITIVITY_GAP_LIMIT]


def _warnings(conditions, offsets, n_locked: int, n_params: int) -> list:
    """The fit's warnings: no degree of freedom left, and each trial whose full model is
    far from its steady state."""
    out = [w for c, o in zip(conditions, offsets) for w in _steady_state_warning(c, o)]
    if n_locked <= n_params:
        out.insert(0, f"{n_locked} locked trials for {n_params} parameters: no degree "
                      f"of freedom is left; share more parameters or add trials")
    return out


def _tests(alts: dict, t0: float, stats: dict, df: int, untestable: str, unit: float
           ) -> dict:
    """{key: ParameterTest} from the shared cost `t0` and each alternative's (chi^2 units),
    with the replicates' statistics `stats`."""
    from scipy.stats import chi2

    tests = {}
    for k, (_, s1) in alts.items():
        if untestable:
            tests[k] = ParameterTest(None, df, None, None, 0, untestable)
            continue
        t = max(t0 - s1 * unit, 0.0)
        star = stats.get(k, np.array([]))
        tests[k] = ParameterTest(
            statistic=float(t), df=df, p_chi2=float(chi2.sf(t, df)), replicates=int(star.size),
            p=float((1 + np.sum(star >= t * (1 - 1e-9))) / (1 + star.size)) if star.size
            else None)
    return tests
