"""A population fit from all trials together: a nonlinear mixed-effects (hierarchical) model
of the subjects' phase shifts (docs/statistics.md, "From all trials together").

Each subject i of a level (a group, or a condition) has its own PLL, psi_i = (tau_d, F_q,
ln A_f), drawn from the population: psi_i ~ N(mu, diag(omega^2)). Its locked trial j has
the phase of eq. 15 at psi_i plus the full model's offset from eq. 15 there (ripple, filters,
start-up; `pllsway.fit.refine.SimulatedTrials`, tau_f of eq. 17 at the subject's lowest
frequency), measured with the trial's own phase variance v_ij (`pllsway.fit.shared.
phase_variance`: the AR model of the trial's CoP minus its sinusoid). The population mean
mu and the between-subject sds omega are found by maximising the Laplace approximation of
the marginal likelihood (the first-order conditional estimate of nonlinear mixed-effects
models):

    -2 log L = sum_i [ S_i(psi_i*) + (psi_i* - mu)' Omega^-1 (psi_i* - mu)
                       + log det(I + Omega^1/2 J_i' J_i Omega^1/2) ],

with psi_i* the subject's conditional mode (the weighted least-squares fit of its trials
penalised by the population) and J_i the Jacobian of its weighted phase residuals there.
A subject whose three trials do not determine its own PLL still tells the population
something: the trials of subjects who ran other amplitudes or frequencies trade the
parameters off along other lines, and together they can determine the mean.

Intervals of mu: mu +- t(k - 1) SE, the SE from the curvature of -2 log L in mu with the
omegas at their estimates (the Hessian by finite differences, each point's modes found
again), k the number of subjects. A population value is null, with the reason, where the
pooled trials do not determine it: the curvature is flat or traded off (condition number
above `COND_LIMIT`), the interval's half-width exceeds `HALF_WIDTH_LIMITS`, or the estimate
lies on a bound. docs/statistics.md gives the coverage on simulated cohorts (the full model,
drift-like noise, designs that differ between subjects).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._phase import wrap
from ..errors import PllswayInputError
from ..fit.bootstrap import trial_noise
from ..fit.nls import DEFAULT_BOUNDS, HOLD_IN_PENALTY, PHASE_PARAMETERS, SENSITIVITY_LIMITS
from ..fit.refine import SimulatedTrials
from ..fit.shared import ConditionTrials, phase_variance
from ..model.analytic import edge_lock_phase

__all__ = ["PopulationFit", "fit_population", "HALF_WIDTH_LIMITS", "COND_LIMIT",
           "MIN_SUBJECTS", "SYSTEMATIC_LIMITS", "systematic_sensitivity", "format_move"]

#: Offset of the full model from eq. 15 (deg) beyond which the fit warns that the lock rings:
#: the ripple of eq. 17's tau_f alone reaches 10-18 deg at 0.3 Hz; on simulated cohorts the
#: intervals that missed the population's delay had offsets of 20-50 deg
RINGING_DEG = 20.0
#: Fewest subjects with a locked trial for a population fit
MIN_SUBJECTS = 3
#: Largest 95 % half-width of a population mean that is reported (tau_d s, F_q Hz, ln A_f):
#: beyond it the pooled trials leave the value to the bounds (a third of the plausible
#: range of each)
HALF_WIDTH_LIMITS = {"tau_d_s": 0.15, "f_q_hz": 0.3, "A_f": 1.0}
#: Largest move of a population mean per degree of phase error common to every trial
#: (`systematic_sensitivity`): 50 ms, 0.05 Hz, 25 %. Chosen between the two designs of
#: `benchmarks.hierarchical` (cohorts 0-49): three trials at one amplitude for everyone
#: moved the means by 0.1-0.3 s, 0.2-1 Hz and 40-190 % per degree; at amplitudes of 1, 1.5
#: and 2.5 mm between subjects, by 9-11 ms, 0.03-0.08 Hz and 8-15 % (docs/statistics.md
#: has the check on fresh cohorts)
SYSTEMATIC_LIMITS = {"tau_d_s": 0.05, "f_q_hz": 0.05, "A_f": 0.25}
#: Designs beyond this many times `SYSTEMATIC_LIMITS` in every mean at the search's start
#: are not searched: nothing could come of it
_HOPELESS = 10.0
#: Largest condition number of the correlation matrix of mu's covariance
COND_LIMIT = 1e4
#: Between-subject sds searched, of tau_d (s), F_q (Hz), ln A_f: from a thousandth of a
#: plausible spread (no spread) to twice the plausible range
_OMEGA_BOUNDS = ((1e-4, 0.5), (1e-4, 1.0), (1e-3, 2.0))
#: Starting sds of the outer search
_OMEGA_START = (0.05, 0.1, 0.3)
#: Rounds of full-model offsets (eq. 15 alone, then held offsets at the modes, twice)
_OFFSET_ROUNDS = 2
_MODE_ITERATIONS = 60
#: Deviance evaluations of one profile point
_PROFILE_NFEV = 600
#: Points of the profile tried at each end of an interval, and the share of q^2 that its
#: rise must reach there
_PROFILE_STEPS = 4
_PROFILE_TOLERANCE = 0.9
#: Finite-difference steps of mu's Hessian (tau_d s, F_q Hz, ln A_f)
_HESSIAN_STEP = np.array([2e-3, 4e-3, 2e-2])
_BOUNDS = np.array([DEFAULT_BOUNDS["tau_d_s"], DEFAULT_BOUNDS["f_q_hz"],
                    np.log(DEFAULT_BOUNDS["A_f"])])


@dataclass
class PopulationFit:
    """The population values of one level from its subjects' trials (module docstring).

    Attributes
    ----------
    estimates : dict
        {parameter: population mean or None}: tau_d_s (s), f_q_hz (Hz), A_f (exp of the
        mean of ln A_f).
    intervals : dict
        {parameter: (lower, upper) or None} at `level`.
    sd_between : dict
        {parameter: between-subject sd}; of ln A_f for A_f.
    reasons : dict
        {parameter: why it is null}, for the null ones.
    subjects : tuple of str
        The subjects fitted (those with a locked trial).
    modes : dict
        {subject: {parameter: conditional mode}}: each subject's own values given the
        population (shrunk towards the mean where its trials say little).
    offsets_deg : dict
        {subject: the full model's phase minus eq. 15's at its mode, per trial}.
    n_trials : int
    level : float
    deviance : float
        -2 log L at the estimates (up to a constant).
    warnings : list of str
    sensitivity_per_deg : dict
        {parameter: how far a 1 deg phase error common to every trial moves its mean}: s,
        Hz, and relative for A_f (`systematic_sensitivity`).
    weakly_determined : tuple of str
        Parameters with a value that such an error moves by more than a subject's own
        limits (`pllsway.fit.nls.SENSITIVITY_LIMITS`).
    """

    estimates: dict
    intervals: dict
    sd_between: dict
    reasons: dict
    subjects: tuple
    modes: dict
    offsets_deg: dict
    n_trials: int
    level: float
    deviance: float
    warnings: list = field(default_factory=list)
    sensitivity_per_deg: dict = field(default_factory=dict)
    weakly_determined: tuple = ()

    def to_dict(self) -> dict:
        return {"estimates": self.estimates,
                "intervals": {k: list(v) if v else None for k, v in self.intervals.items()},
                "sd_between": self.sd_between, "reasons": self.reasons,
                "subjects": list(self.subjects), "modes": self.modes,
                "offsets_deg": self.offsets_deg, "n_trials": self.n_trials,
                "level": self.level, "deviance": self.deviance, "warnings": self.warnings,
                "sensitivity_per_deg": self.sensitivity_per_deg,
                "weakly_determined": list(self.weakly_determined)}


class _Trials:
    """Every subject's locked trials as (k, m) arrays, padded (`mask` marks real trials)."""

    def __init__(self, subjects: list):
        k, m = len(subjects), max(s.n for s in subjects)
        self.mask = np.zeros((k, m), bool)
        self.f, self.A = np.ones((k, m)), np.ones((k, m))
        self.theta, self.sd = np.zeros((k, m)), np.ones((k, m))
        for i, s in enumerate(subjects):
            n = s.n
            self.mask[i, :n] = True
            self.f[i, :n], self.A[i, :n], self.theta[i, :n] = s.f_hz, s.amplitude, s.theta_rad
            noises = [trial_noise(cop, s.fs, f) for cop, f in zip(s.cops, s.f_hz)]
            self.sd[i, :n] = np.sqrt([phase_variance(nz, len(cop), s.fs, f, B) for
                                      nz, cop, f, B in zip(noises, s.cops, s.f_hz, s.B_mm)])
        self.offset = np.zeros((k, m))

    def residuals(self, psi):
        """Weighted phase residuals and hold-in penalties of each subject at its `psi` (k,
        3): r (k, 2m), J (k, 2m, 3); padding rows are zero."""
        tau, f_q, a_f = psi[:, 0:1], psi[:, 1:2], np.exp(psi[:, 2:3])
        pred, lam = edge_lock_phase(self.f, self.A, f_q, a_f, tau)
        inside = np.abs(lam) < 1.0
        slope = np.where(inside, 1.0 / np.sqrt(np.where(inside, 1 - lam * lam, 1.0)), 0.0)
        d_lam = np.stack([np.zeros_like(lam), -4 * np.pi / (self.A * a_f), -lam], axis=-1)
        over = np.where(np.abs(lam) > 1.0, HOLD_IN_PENALTY * np.sign(lam), 0.0)
        w = self.mask / self.sd
        r = np.concatenate([wrap(self.theta - self.offset - pred) * w,
                            HOLD_IN_PENALTY * np.maximum(np.abs(lam) - 1, 0) * w], axis=1)
        d_phase = slope[..., None] * d_lam
        d_phase[..., 0] = 2 * np.pi * self.f
        J = np.concatenate([d_phase * w[..., None], over[..., None] * d_lam * w[..., None]],
                           axis=1)
        return r, J


def _modes(trials: _Trials, mu, omega, psi0):
    """Each subject's conditional mode given the population (mu, omega): damped
    Gauss-Newton steps of all subjects at once, a step kept only where it lowers that
    subject's penalised cost. Returns (psi (k, 3), data cost (k,), J at psi)."""
    psi = np.clip(psi0, _BOUNDS[:, 0], _BOUNDS[:, 1])

    def cost(p):
        r, J = trials.residuals(p)
        return np.sum(r * r, axis=1) + np.sum(((p - mu) / omega) ** 2, axis=1), r, J

    c, r, J = cost(psi)
    damp = np.full(len(psi), 1e-3)
    prior = np.diag(1.0 / omega ** 2)
    for _ in range(_MODE_ITERATIONS):
        H = np.einsum("kmi,kmj->kij", J, J) + prior
        g = np.einsum("kmi,km->ki", J, r) + (psi - mu) / omega ** 2
        Hd = H + damp[:, None, None] * (np.eye(3)[None]
                                        * np.diagonal(H, axis1=1, axis2=2)[:, None, :])
        step = -np.linalg.solve(Hd, g[..., None])[..., 0]
        new = np.clip(psi + step, _BOUNDS[:, 0], _BOUNDS[:, 1])
        c_new, r_new, J_new = cost(new)
        better = c_new < c - 1e-12
        psi = np.where(better[:, None], new, psi)
        c, r = np.where(better, c_new, c), np.where(better[:, None], r_new, r)
        J = np.where(better[:, None, None], J_new, J)
        damp = np.where(better, np.maximum(damp / 3, 1e-9), np.minimum(damp * 4, 1e9))
        if np.all(np.abs(step) < 1e-7 * (1 + np.abs(psi))) or np.all(damp >= 1e9):
            break
    return psi, np.sum(r * r, axis=1), J


class _Marginal:
    """-2 log L of (mu, log omega) (module docstring), the modes kept as the next starts."""

    def __init__(self, trials: _Trials, psi0):
        self.trials, self.psi = trials, psi0.copy()

    def deviance(self, mu, omega) -> float:
        psi, data, J = _modes(self.trials, mu, omega, self.psi)
        total = data + np.sum(((psi - mu) / omega) ** 2, axis=1)
        psi2, data2, J2 = _modes(self.trials, mu, omega, np.broadcast_to(mu, psi.shape))
        total2 = data2 + np.sum(((psi2 - mu) / omega) ** 2, axis=1)
        second = total2 < total
        psi = np.where(second[:, None], psi2, psi)
        J = np.where(second[:, None, None], J2, J)
        total = np.minimum(total, total2)
        self.psi = psi
        scaled = J * omega[None, None, :]
        M = np.eye(3)[None] + np.einsum("kmi,kmj->kij", scaled, scaled)
        return float(np.sum(total) + np.sum(np.linalg.slogdet(M)[1]))

    def of_vector(self, x) -> float:
        return self.deviance(x[:3], np.exp(x[3:]))


def _start(trials: _Trials) -> np.ndarray:
    """Complete pooling's best point of a grid (every subject the same PLL): the outer
    search's starting mean."""
    tau = np.linspace(0.0, 0.6, 31)
    f_q = np.arange(max(0.05, trials.f[trials.mask].min() - 0.3),
                    trials.f[trials.mask].max() + 0.3, 0.02)
    ln_af = np.log(np.geomspace(0.3, 200, 30))
    T, F, L = np.meshgrid(tau, f_q, ln_af, indexing="ij")
    pts = np.stack([T.ravel(), F.ravel(), L.ravel()], axis=1)
    costs = np.zeros(len(pts))
    for i in range(len(trials.mask)):
        sub = _Trials.__new__(_Trials)
        for name in ("mask", "f", "A", "theta", "sd", "offset"):
            setattr(sub, name, np.broadcast_to(getattr(trials, name)[i], (len(pts),
                                                                          trials.f.shape[1])))
        r, _ = sub.residuals(pts)
        costs += np.sum(r * r, axis=1)
    return pts[int(np.argmin(costs))]


def _search(marginal: _Marginal, x0) -> np.ndarray:
    """(mu, log omega) of the least -2 log L from `x0`: Nelder-Mead (the modes' restarts
    make the deviance slightly rough for gradient methods), bounded."""
    from scipy.optimize import minimize

    lo = np.r_[_BOUNDS[:, 0], np.log([b[0] for b in _OMEGA_BOUNDS])]
    hi = np.r_[_BOUNDS[:, 1], np.log([b[1] for b in _OMEGA_BOUNDS])]
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    options = {"xatol": 1e-4, "fatol": 1e-3, "maxfev": 1500, "adaptive": True}
    best = minimize(marginal.of_vector, x0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                    options=options)
    # a restart from the end point rebuilds a simplex that collapsed on the way
    again = minimize(marginal.of_vector, best.x, method="Nelder-Mead",
                     bounds=list(zip(lo, hi)), options=options)
    return again.x if again.fun < best.fun else best.x


def _hessian(marginal: _Marginal, mu, omega) -> np.ndarray:
    """d^2 (-2 log L) / d mu^2 at omega, central differences of `_HESSIAN_STEP`."""
    h = _HESSIAN_STEP
    f0 = marginal.deviance(mu, omega)
    H = np.zeros((3, 3))
    for a in range(3):
        for b in range(a, 3):
            if a == b:
                e = np.eye(3)[a] * h[a]
                H[a, a] = (marginal.deviance(mu + e, omega) - 2 * f0
                           + marginal.deviance(mu - e, omega)) / h[a] ** 2
            else:
                ea, eb = np.eye(3)[a] * h[a], np.eye(3)[b] * h[b]
                H[a, b] = H[b, a] = (marginal.deviance(mu + ea + eb, omega)
                                     - marginal.deviance(mu + ea - eb, omega)
                                     - marginal.deviance(mu - ea + eb, omega)
                                     + marginal.deviance(mu - ea - eb, omega)) / (4 * h[a] * h[b])
    return H


def _covariance(H) -> tuple:
    """(covariance of mu, why it is not determined or "") from the Hessian of -2 log L
    (twice the information)."""
    info = 0.5 * (H + H.T) / 2
    w = np.linalg.eigvalsh(info)
    if not np.all(np.isfinite(w)) or w.min() <= 0:
        return None, "the pooled trials leave it flat (no curvature of the likelihood)"
    cov = np.linalg.inv(info)
    d = np.sqrt(np.diag(cov))
    corr = cov / np.outer(d, d)
    if np.linalg.cond(corr) > COND_LIMIT:
        return cov, "the pooled trials trade it off against another parameter"
    return cov, ""


def _ringing_warning(subjects, trials: _Trials) -> list:
    """A warning where the full model's phase is more than `RINGING_DEG` from eq. 15's at
    some subject's mode: there the lock rings, the held offsets no longer stand for the
    full model, and the intervals are too narrow (docs/statistics.md)."""
    worst = np.degrees(np.abs(trials.offset)) * trials.mask
    if not worst.size or worst.max() <= RINGING_DEG:
        return []
    i = int(np.argmax(worst.max(axis=1)))
    n = int(np.sum(worst.max(axis=1) > RINGING_DEG))
    return [f"the full model's phase is up to {worst.max():.0f} deg from eq. 15's at the "
            f"modes of {n} subject(s) ({subjects[i].condition} the most): the lock rings "
            f"there, and the population's intervals are too narrow"]


def _robust(cov, modes, mu, omega) -> np.ndarray:
    """`cov` with each variance raised to the sandwich estimate's where that is larger:
    cov B cov, B the sum over subjects of the outer products of their scores in mu,
    (psi_i* - mu) / omega^2, times k / (k - 1). The model's own variance assumes that the
    between-subject sds are right; where the fit sets one near zero (it cannot tell a
    subject's spread in F_q from noise), the spread shows up in the subjects' scores
    instead."""
    pull = (modes - mu) / omega ** 2
    k = len(pull)
    sandwich = cov @ (pull.T @ pull * k / max(k - 1, 1)) @ cov
    out = np.array(cov, float)
    np.fill_diagonal(out, np.maximum(np.diag(cov), np.diag(sandwich)))
    return out


def _offsets(subjects: list, trials: _Trials, psi) -> np.ndarray:
    """The full model's phase minus eq. 15's at each subject's `psi`, rad, (k, m)."""
    out = np.zeros_like(trials.theta)
    for i, s in enumerate(subjects):
        p = {"tau_d_s": float(psi[i, 0]), "f_q_hz": float(psi[i, 1]),
             "A_f": float(np.exp(psi[i, 2]))}
        eq = edge_lock_phase(s.f_hz, s.amplitude, p["f_q_hz"], p["A_f"], p["tau_d_s"])[0]
        full = SimulatedTrials(s.platforms, s.f_hz, s.fs).phases(
            p, float(np.max(1.0 / (4 * np.pi * s.f_hz))))
        out[i, :s.n] = wrap(full - eq)
    return out


def _check(subjects, level) -> list:
    subjects = list(subjects)
    if not all(isinstance(s, ConditionTrials) for s in subjects):
        raise PllswayInputError("subjects must be ConditionTrials (a subject's locked "
                                "trials)", parameter="subjects")
    names = [s.condition for s in subjects]
    if len(set(names)) < len(names):
        raise PllswayInputError("two subjects share a name", parameter="subjects")
    if len(subjects) < MIN_SUBJECTS:
        raise PllswayInputError(f"{len(subjects)} subject(s) with a locked trial: a "
                                f"population fit needs at least {MIN_SUBJECTS}",
                                parameter="subjects")
    if not 0 < level < 1:
        raise PllswayInputError(f"{level=} must lie in (0, 1)", parameter="level")
    return subjects


def fit_population(subjects, *, level: float = 0.95, full_model: bool = True
                   ) -> PopulationFit:
    """The population mean and between-subject sd of tau_d, F_q and A_f of one level from
    all its subjects' locked trials (module docstring).

    Parameters
    ----------
    subjects : sequence of ConditionTrials
        Each subject's locked trials (``condition`` holds the subject's name).
    level : float, optional
        Coverage of the intervals.
    full_model : bool, optional
        Hold the full model's offsets from eq. 15 at each subject's mode (two rounds);
        False: eq. 15 alone (faster, biased where the ripple is large).

    Returns
    -------
    PopulationFit
    """
    from scipy.stats import t as student

    subjects = _check(subjects, level)
    trials = _Trials(subjects)
    x = np.r_[_start(trials), np.log(_OMEGA_START)]
    at_start = systematic_sensitivity(trials, np.tile(x[:3], (len(subjects), 1)))
    if all(v > _HOPELESS * SYSTEMATIC_LIMITS[k] for k, v in zip(PHASE_PARAMETERS, at_start)):
        return _undetermined(subjects, trials, at_start, level)
    marginal = _Marginal(trials, np.tile(x[:3], (len(subjects), 1)))
    for r in range(1 + (_OFFSET_ROUNDS if full_model else 0)):
        if r:
            trials.offset = _offsets(subjects, trials, marginal.psi)
        x = _search(marginal, x)
    mu, omega = x[:3], np.exp(x[3:])
    deviance = marginal.deviance(mu, omega)
    modes = marginal.psi.copy()
    cov, why = _covariance(_hessian(marginal, mu, omega))
    if cov is not None:
        cov = _robust(cov, modes, mu, omega)
    q = float(student.ppf((1 + level) / 2, len(subjects) - 1))
    points = (modes, np.tile(mu, (len(subjects), 1)))
    per_deg = np.max([systematic_sensitivity(trials, p) for p in points], axis=0)
    ends = {key: _systematic(key, per_deg[k]) or _interval(marginal, x, deviance, k, cov,
                                                            why, q)
            for k, key in enumerate(PHASE_PARAMETERS)}
    per_deg = np.max([_worst_sensitivity(trials, p, mu, ends, per_deg) for p in points],
                     axis=0)
    ends = {key: _systematic(key, per_deg[k]) or ends[key]
            for k, key in enumerate(PHASE_PARAMETERS)}
    fit = _result(subjects, trials, mu, omega, ends, modes, deviance, level)
    fit.warnings += _ringing_warning(subjects, trials)
    fit.sensitivity_per_deg = {key: float(per_deg[k]) for k, key in enumerate(PHASE_PARAMETERS)}
    fit.weakly_determined = tuple(key for k, key in enumerate(PHASE_PARAMETERS)
                                  if fit.estimates[key] is not None
                                  and per_deg[k] > SENSITIVITY_LIMITS[key])
    return fit


def _undetermined(subjects, trials, per_deg, level) -> PopulationFit:
    """The fit of subjects whose designs determine none of the means (not searched)."""
    keys = PHASE_PARAMETERS
    return PopulationFit(
        estimates=dict.fromkeys(keys), intervals=dict.fromkeys(keys),
        sd_between=dict.fromkeys(keys),
        reasons={k: _systematic(k, v) for k, v in zip(keys, per_deg)},
        subjects=tuple(s.condition for s in subjects), modes={}, offsets_deg={},
        n_trials=int(trials.mask.sum()), level=level, deviance=float("nan"),
        sensitivity_per_deg={k: float(v) for k, v in zip(keys, per_deg)})


def systematic_sensitivity(trials: _Trials, modes) -> np.ndarray:
    """How far a 1 deg error in every trial's phase moves the population mean of tau_d
    (s), F_q (Hz) and ln A_f, when the error is common to the subjects (eq. 15's own
    approximation error is: it depends on the design, not on the subject): the sds of the
    inverse of the average subject's J'J (eq. 15's phases at the subject's mode, rad per
    parameter), times 1 deg. Averaging over subjects removes their noise but not such an
    error, so this is the single subject's sensitivity of `pllsway.fit.nls` for the
    design the subjects ran on average."""
    J = trials.residuals(modes)[1][:, :trials.mask.shape[1], :] * trials.sd[..., None]
    M = np.einsum("kmi,kmj->ij", J, J) / len(J)
    try:
        cov = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        return np.full(3, np.inf)
    d = np.diag(cov)
    return np.where(d > 0, np.sqrt(np.abs(d)), np.inf) * np.radians(1.0)


def _worst_sensitivity(trials: _Trials, modes, mu, ends: dict, per_deg) -> np.ndarray:
    """`systematic_sensitivity` at its worst over `per_deg` and the points `modes` (each
    subject's: its conditional mode, or the population mean) moved to each end of each
    interval. A design can look determined where eq. 15 bends and not a little way off,
    where it is straight; and at the modes alone when the subjects' modes spread along the
    lines their trials leave them on (each subject's design then seems to be another)."""
    worst = np.array(per_deg, float)
    for k, key in enumerate(PHASE_PARAMETERS):
        if isinstance(ends[key], str):
            continue
        for end in ends[key]:
            moved = np.array(modes, float)
            moved[:, k] += end - mu[k]
            worst = np.maximum(worst, systematic_sensitivity(trials, moved))
    return worst


def format_move(key: str, per_deg: float) -> str:
    """A move per degree of `key` in words: ms of tau_d, Hz of F_q, % of A_f."""
    return {"tau_d_s": f"{per_deg * 1e3:.0f} ms", "f_q_hz": f"{per_deg:.3f} Hz",
            "A_f": f"{100 * per_deg:.0f} %"}[key]


def _systematic(key: str, per_deg: float) -> str:
    """Why the population's `key` is not determined by the design, or ""."""
    if per_deg <= SYSTEMATIC_LIMITS[key]:
        return ""
    return (f"the subjects' designs do not determine it: a 1 deg error common to their "
            f"trials moves it by {format_move(key, per_deg)}; trials at two or more "
            f"amplitudes, or subjects at different ones, separate tau_d, F_q and A_f")


def _profile_rise(marginal: _Marginal, x, k: int, value: float, deviance: float) -> float:
    """How far -2 log L rises from `deviance` when mu_k is held at `value` and the other
    means and sds are fitted again (Nelder-Mead from `x`)."""
    from scipy.optimize import minimize

    lo = np.r_[_BOUNDS[:, 0], np.log([b[0] for b in _OMEGA_BOUNDS])]
    hi = np.r_[_BOUNDS[:, 1], np.log([b[1] for b in _OMEGA_BOUNDS])]
    others = [i for i in range(6) if i != k]

    def held(y):
        z = np.array(x, float)
        z[others], z[k] = y, value
        return marginal.of_vector(z)

    start = np.clip(np.asarray(x)[others], lo[others] + 1e-9, hi[others] - 1e-9)
    sol = minimize(held, start, method="Nelder-Mead", bounds=list(zip(lo[others], hi[others])),
                   options={"xatol": 1e-4, "fatol": 1e-3, "maxfev": _PROFILE_NFEV,
                            "adaptive": True})
    return float(min(sol.fun, held(start)) - deviance)


def _interval(marginal: _Marginal, x, deviance: float, k: int, cov, why: str, q: float):
    """(lower, upper) of mu_k, or the reason there is none.

    The curvature's interval mu_k +- q SE is where a quadratic -2 log L would rise by q^2.
    Each end is then moved out along the profile of -2 log L (the other means and the sds
    fitted again at each point): where the profile has risen by r < q^2, the next point is
    where a quadratic through the optimum and that point rises by q^2 (half-width
    h q / sqrt(r)), up to `_PROFILE_STEPS` points. Where the likelihood is flatter than its
    curvature at the optimum says (along a ridge on which the trials trade the parameters
    off) the interval widens, and beyond `HALF_WIDTH_LIMITS` there is none. It is never
    narrowed below the curvature's."""
    key = PHASE_PARAMETERS[k]
    if why:
        return why
    half = q * float(np.sqrt(cov[k, k]))
    limit = HALF_WIDTH_LIMITS[key]
    unit = " (of ln A_f)" if key == "A_f" else ""
    if half > limit:
        return f"the pooled trials determine it only to +-{half:.3g}{unit}"
    ends = []
    for sign in (-1.0, 1.0):
        h = half
        for _ in range(_PROFILE_STEPS):
            value = x[k] + sign * h
            if not _BOUNDS[k, 0] <= value <= _BOUNDS[k, 1]:
                return "its interval reaches a bound"
            rise = _profile_rise(marginal, x, k, value, deviance)
            if rise >= _PROFILE_TOLERANCE * q * q:
                break
            h = h * q / np.sqrt(rise) if rise > 0 else np.inf
            if h > limit:
                return (f"the pooled trials determine it only to {'-+'[sign > 0]}{h:.3g}"
                        f"{unit} (the likelihood's profile)")
        ends.append(x[k] + sign * h)
    return tuple(ends)


def _value(k: int, v: float) -> float:
    return float(np.exp(v)) if PHASE_PARAMETERS[k] == "A_f" else float(v)


def _result(subjects, trials, mu, omega, ends: dict, modes, deviance, level):
    estimates: dict = {}
    intervals: dict = {}
    reasons: dict = {}
    for k, key in enumerate(PHASE_PARAMETERS):
        on_bound = (mu[k] - _BOUNDS[k, 0] < 1e-3 * (1 + abs(_BOUNDS[k, 0]))
                    or _BOUNDS[k, 1] - mu[k] < 1e-3 * (1 + abs(_BOUNDS[k, 1])))
        reason = "the estimate lies on a bound" if on_bound else ends[key]
        if isinstance(reason, str):
            estimates[key], intervals[key], reasons[key] = None, None, reason
            continue
        estimates[key] = _value(k, mu[k])
        intervals[key] = (_value(k, reason[0]), _value(k, reason[1]))
    offsets = {s.condition: [float(v) for v in np.degrees(trials.offset[i, :s.n])]
               for i, s in enumerate(subjects)}
    return PopulationFit(
        estimates=estimates, intervals=intervals,
        sd_between={key: float(omega[k]) for k, key in enumerate(PHASE_PARAMETERS)},
        reasons=reasons, subjects=tuple(s.condition for s in subjects),
        modes={s.condition: {key: _value(k, modes[i, k])
                             for k, key in enumerate(PHASE_PARAMETERS)}
               for i, s in enumerate(subjects)},
        offsets_deg=offsets, n_trials=int(trials.mask.sum()), level=level,
        deviance=float(deviance))
