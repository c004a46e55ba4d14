"""Predicted precision of a protocol: what its trials will determine, before they are run.

The observation model is the default fit's (method "nls", `pllsway.fit.nls`):

* each locked trial gives its least-squares phase shift theta_i and CoP amplitude B_i at the
  platform frequency. Under the subject's AR noise d (eq. 4), the least-squares phasor
  Y = sum_k (y_k - mean y) e^{-i omega k} of the CoP is the model's phasor plus a 2-D
  Gaussian whose covariance C is exact (`pllsway.fit.lock.phasor_noise_covariance`: the
  Toeplitz form of the AR autocovariance, drift leakage included). Its part across the
  model's phasor turns it: var(theta_i) = C_across / (N B_i / 2)^2; its part along it
  changes B: var(B_i) = C_along (2 / N)^2. For a record of many cycles both parts are
  S(omega) N / 2, and var(theta_i) the 2 S(omega) / (N B^2) of the adequacy test;
* theta_i and B_i of the noise-free model are measured on a simulation of the full model
  (ripple, start-up ramp and transient included) driven by the trial's platform signal,
  as the fit's refinement measures them (`pllsway.fit.refine`), and the sensitivities
  d theta_i / d (tau_d, F_q, log A_f) by central differences of such simulations: eq. 15
  alone is biased by the ripple at low frequencies;
* the phase fit is unweighted least squares, so the covariance of (tau_d, F_q, log A_f) is
  the sandwich (J' P J)^-1 J' P V J (J' P J)^-1, with V the phase variances and P the
  chances that the trials lock: a trial unlikely to lock counts for what it is worth;
* A_q and g come from eq. 23 by least squares on the B_i (A_q as the intercept with four or
  more locked trials, else from the quiet record at F_q), their covariance the same
  sandwich plus what the error of F_q (through omega_i - omega_q) adds.

A parameter is *determined* when its predicted 95 % half-width is below `DETERMINED_LIMITS`,
the phase sensitivities have full rank (condition number at most `COND_LIMIT`, the fit's own
rule), and at least as many trials are expected to lock as there are phase parameters.

The chance that a trial locks is measured by `lock_draws` simulations of the trial with
fresh noise, each measured and judged by the fit's own lock rule (the p-value test); with
``lock_draws=0`` it is the chance that the amplitude test passes (exact, from the same 2-D
Gaussian) times whether the noise-free response locks.

The power of the adequacy comparison (PLL against a delay plus a constant phase) is
predicted by running the comparison itself (`pllsway.fit.model_comparison`) on
`ADEQUACY_SETS` simulated sets of the model's phases with the predicted noise: the linear
alternative fits its delay over the whole circle, so a closed form (a noncentral F with the
nearest linear phases) overstated the power severalfold.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._phase import ls_phase_shift, phasor, wrap
from ..defaults import DEFAULT_COP_BAND_HZ
from ..errors import PllswayInputError
from ..fit.amplitude import AMPLITUDE_COND_LIMIT
from ..fit.lock import lock_decisions, phasor_noise_covariance
from ..fit.measure import measure_trial
from ..fit.nls import PHASE_PARAMETERS
from ..model.analytic import normalized_frequency
from ..model.pll import PLLModel, simulate_batch
from ..signal.noise import ARNoise
from .synth import platform_signal

__all__ = ["Protocol", "PredictedPrecision", "predict", "DETERMINED_LIMITS", "COND_LIMIT",
           "PRECISION_KEYS", "DEFAULT_DURATION_S", "trial_responses", "lock_chances",
           "covariance_of", "quiet_variance", "Z95", "half_widths", "limit_of",
           "model_values", "fit_model"]

#: Duration of a trial when the protocol does not give one, s (the paper's trials: 60 s).
DEFAULT_DURATION_S = 60.0
#: The parameters whose precision is predicted, in this order (g by its three terms).
PRECISION_KEYS = ("tau_d_s", "f_q_hz", "A_f", "A_q_mm", "g1", "g2", "g3")
#: 95 % half-width above which a parameter is not determined, and whether the limit is
#: relative to the value. Subjects of the paper's Table I span tau_d 0.14-0.36 s, F_q
#: 0.55-0.89 Hz and A_f a factor of 12: a half-width of 50 ms, 0.05 Hz or 50 % still tells
#: such subjects apart, a wider one does not. A_q: 50 % (Table I: 0.1-3.4 mm). g: 0.5 of
#: its unit (mm/mm, mm per rad/s, per rad/s): a change of 0.5 mm in the CoP amplitude of a
#: 1 mm trial 1 rad/s from omega_q, as large as a typical A_q.
DETERMINED_LIMITS = {"tau_d_s": (0.05, False), "f_q_hz": (0.05, False), "A_f": (0.5, True),
                     "A_q_mm": (0.5, True), "g1": (0.5, False), "g2": (0.5, False),
                     "g3": (0.5, False)}
#: Condition number of the phase sensitivities above which parameters trade off (the
#: fit's own limit, `pllsway.fit.nls`).
COND_LIMIT = 1e6
#: Central-difference steps of the sensitivities: tau_d (s), F_q (Hz), log A_f. Small
#: against the parameters' own scales, large against the simulation's rounding.
_STEPS = (2e-3, 2e-3, 1e-2)
#: The normal quantile of 0.975: a 95 % half-width is Z95 standard deviations
Z95 = 1.959963984540054
_GAUSS_DRAWS = 4000  # draws of the 2-D Gaussian behind the amplitude test's chance


@dataclass(frozen=True)
class Protocol:
    """Trials of an experiment: platform frequency and amplitude, duration, repeats.

    Attributes
    ----------
    f_hz : tuple of float
        Platform frequencies, Hz.
    amplitude : tuple of float
        Platform amplitudes, mm (deg for a tilting platform).
    duration_s : tuple of float
        Trial durations, s.
    repeats : tuple of int
        How many times each trial is run.
    """

    f_hz: tuple
    amplitude: tuple
    duration_s: tuple
    repeats: tuple

    def __post_init__(self):
        n = len(self.f_hz)
        if n == 0:
            raise PllswayInputError("the protocol has no trial", parameter="protocol")
        for name in ("f_hz", "amplitude", "duration_s", "repeats"):
            values = np.asarray(getattr(self, name), float)
            if values.shape != (n,) or not np.all(np.isfinite(values)) or np.any(values <= 0):
                raise PllswayInputError(
                    f"protocol column {name} needs {n} finite positive values, got "
                    f"{list(getattr(self, name))}", parameter="protocol")
        if any(float(r) != int(r) for r in self.repeats):
            raise PllswayInputError(f"protocol column repeats must hold whole numbers, got "
                                    f"{list(self.repeats)}", parameter="protocol")

    @classmethod
    def from_trials(cls, f_hz, amplitude, duration_s=DEFAULT_DURATION_S, repeats=1):
        """A protocol from arrays (a scalar duration or repeat count holds for every trial)."""
        f = np.atleast_1d(np.asarray(f_hz, float))
        n = f.size
        cols = [np.broadcast_to(np.asarray(x, float), (n,)) for x in
                (amplitude, duration_s, repeats)]
        return cls(tuple(map(float, f)), *(tuple(map(float, c)) for c in cols))

    @property
    def n_trials(self) -> int:
        """Trials run, repeats counted."""
        return int(sum(self.repeats))

    @property
    def platform_time_s(self) -> float:
        """Total time the platform moves, s."""
        return float(np.dot(self.duration_s, self.repeats))

    def rows(self) -> list:
        """One dict per trial row: f_hz, amplitude, duration_s, repeats."""
        return [{"f_hz": f, "amplitude": a, "duration_s": d, "repeats": int(r)}
                for f, a, d, r in zip(self.f_hz, self.amplitude, self.duration_s,
                                      self.repeats)]


@dataclass(frozen=True)
class _Response:
    """One trial row of the noise-free model: frequency (Hz), phase (rad), amplitude B (mm),
    the phase sensitivities (rad per tau_d s, per F_q Hz, per log A_f), the noise variances
    of the phase (rad^2) and of B (mm^2), the phasor's noise covariance, lambda, and the
    platform and CoP signals, and the phase of the fit's model (rad)."""

    f: float
    amplitude: float
    theta: float
    B: float
    jac: np.ndarray
    phase_var: float
    amp_var: float
    noise_cov: np.ndarray
    lam: float
    platform: np.ndarray
    cop: np.ndarray
    theta_fit: float = float("nan")


def _perturbed(data: PLLModel, around: PLLModel, central: bool = True) -> list:
    """The data's model, the fit's model `around` (its tau_f the fit's), then `around` with
    tau_d, F_q and log A_f moved by +-`_STEPS` (pairs; `central` False: by + only)."""
    d = around.to_dict()
    out = [data, around]
    for key, h in zip(PHASE_PARAMETERS, _STEPS):
        for sign in ((1.0, -1.0) if central else (1.0,)):
            e = dict(d)
            e[key] = d[key] * np.exp(sign * h) if key == "A_f" else d[key] + sign * h
            out.append(PLLModel.from_dict(e))
    return out


def _response(model: PLLModel, f: float, A: float, duration: float, fs: float,
              ramp_s: float, around: PLLModel, central: bool = True) -> _Response:
    """`_Response` of one trial row (one batch of simulations): the phase and amplitude
    of `model` (the data's), the phase and sensitivities of the fit's model `around`, by
    central differences (or forward ones, half the simulations, where `central` is False)."""
    n = int(round(duration * fs))
    u = platform_signal(f, A, n, fs, ramp_s)
    models = _perturbed(model, around, central)
    cops = simulate_batch(models, np.broadcast_to(u, (len(models), n)), fs,
                          signals=("cop",)).kept("cop")
    thetas = np.array([ls_phase_shift(c, u, fs, f) for c in cops])
    steps = np.array(_STEPS)
    jac = (wrap(thetas[2::2] - thetas[3::2]) / (2 * steps) if central
           else wrap(thetas[2:] - thetas[1]) / steps)
    y = complex(phasor(cops[0], fs, f))
    B = 2 * abs(y) / n
    cov = phasor_noise_covariance(n, fs, f, _noise_of(model))
    along = np.array([y.real, y.imag]) / max(abs(y), 1e-300)
    across = np.array([-along[1], along[0]])  # the noise that turns the phasor
    lam = float(normalized_frequency(f, A, model.f_q_hz, model.A_f))
    return _Response(f, A, float(thetas[0]), B, jac,
                     float(across @ cov @ across) / max(abs(y), 1e-300) ** 2,
                     float(along @ cov @ along) * (2 / n) ** 2, cov, lam, u, cops[0],
                     float(thetas[1]))


def _amplitude_test_chance(resp: _Response, fs: float, alpha: float, rng) -> float:
    """P(the lock p-value is below `alpha`): the CoP phasor is the model's plus the 2-D
    Gaussian of the noise, whose exceedance threshold is found from the same Gaussian."""
    z = rng.multivariate_normal(np.zeros(2), resp.noise_cov, size=_GAUSS_DRAWS)
    radius = np.quantile(np.hypot(z[:, 0], z[:, 1]), 1 - alpha)
    y = complex(phasor(resp.cop, fs, resp.f))
    return float(np.mean(np.hypot(z[:, 0] + y.real, z[:, 1] + y.imag) > radius))


def _lock_chance(resp: _Response, model: PLLModel, fs: float, *, cop_band, alpha: float,
                 draws: int, rng) -> float:
    """The chance that the trial locks under the fit's rule (p-value test): from `draws`
    noisy simulations, or (draws 0) the amplitude test's chance where the noise-free
    response locks in frequency."""
    lo, hi = cop_band
    if not lo <= resp.f <= hi:
        return 0.0
    if draws == 0:
        clean = measure_trial(resp.platform, resp.cop, fs, cop_band=cop_band)
        same_f = abs(clean.f_cop_hz - clean.f_platform_hz) < 0.5 * fs / resp.cop.size
        return _amplitude_test_chance(resp, fs, alpha, rng) if same_f else 0.0
    cops = resp.cop + _noise_of(model).synthesize(resp.cop.size, rng, count=draws)
    measured = [measure_trial(resp.platform, c, fs, cop_band=cop_band) for c in cops]
    decided = lock_decisions(measured, list(cops), fs, model.noise, test="pvalue",
                             alpha=alpha, band=cop_band)
    return float(np.mean([m.locked for m in decided]))


@dataclass(frozen=True)
class PredictedPrecision:
    """What a protocol will determine of a model (`predict`).

    Attributes
    ----------
    keys : tuple of str
        `PRECISION_KEYS`.
    values : dict
        The model's value of each key (the point the prediction is made at).
    sd : dict
        Predicted standard deviation of each estimate, in the key's unit (inf: not
        determined at all).
    determined : dict
        Whether each key is determined (module docstring); `reasons` says why not.
    reasons : dict
        One sentence per key that is not determined.
    correlation : ndarray, shape (7, 7)
        Predicted correlation of the estimates (NaN where a variance is not finite).
    trials : list of dict
        Per trial row: f_hz, amplitude, duration_s, repeats, lambda, inside_hold_in, p_lock,
        B_mm (model CoP amplitude), theta_deg (model phase), phase_sd_deg.
    expected_locked : float
        Trials expected to lock (sum of repeats x p_lock).
    adequacy_power : float or None
        Predicted chance that the comparison with a linear system (delay plus a constant
        phase) rejects it when the PLL is right, at the 5 % level; None when the protocol
        cannot judge it (`adequacy_reason`).
    adequacy_reason : str
    platform_time_s : float
        Total time the platform moves, s.
    bias : dict
        Predicted bias of tau_d, F_q and A_f: where the fit converges on noise-free data
        (`pseudo_true`) minus the truth (NaN where not predicted).
    settings : dict
        The prediction's own settings.
    """

    keys: tuple
    values: dict
    sd: dict
    determined: dict
    reasons: dict
    correlation: np.ndarray
    trials: list
    expected_locked: float
    adequacy_power: float | None
    adequacy_reason: str
    platform_time_s: float
    bias: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    @property
    def half_width_95(self) -> dict:
        """Half-width of the predicted 95 % interval of each key, its unit."""
        return {k: Z95 * v for k, v in self.sd.items()}

    def to_dict(self) -> dict:
        """Plain dictionary (model.json's ``design_precision``)."""
        def num(x):
            return None if x is None or not np.isfinite(x) else float(x)

        return {"parameters": {k: {"value": num(self.values[k]), "sd": num(self.sd[k]),
                                   "bias": num(self.bias.get(k)),
                                   "half_width_95": num(self.half_width_95[k]),
                                   "determined": bool(self.determined[k]),
                                   "reason": self.reasons.get(k)} for k in self.keys},
                "trials": [{k: (num(v) if isinstance(v, float) else v) for k, v in t.items()}
                           for t in self.trials],
                "expected_locked": num(self.expected_locked),
                "adequacy_power": num(self.adequacy_power),
                "adequacy_reason": self.adequacy_reason,
                "platform_time_s": num(self.platform_time_s), "settings": dict(self.settings)}


def _phase_map(resps, w, a_f: float):
    """The linear map from the trials' phase noise (scaled by sqrt(w)) to (tau_d, F_q, A_f),
    shape (3, n), and the condition number of the weighted sensitivities; (None, inf) when
    they are singular."""
    J = np.array([r.jac for r in resps])
    Jw = J * np.sqrt(w)[:, None]
    if np.count_nonzero(w) < J.shape[1] or not np.all(np.isfinite(Jw)):
        return None, float("inf")  # fewer distinct trials than parameters: repeats cannot help
    s = np.linalg.svd(Jw, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    if not cond <= COND_LIMIT:
        return None, cond
    K = np.linalg.solve(Jw.T @ Jw, Jw.T)
    K[2] *= a_f  # log A_f -> A_f
    return K, cond


def _design(f, A, f_q: float, intercept: bool) -> np.ndarray:
    """Columns of eq. 23 ([1,] A, dw, A dw) at the trials, dw = omega - omega_q (rad/s)."""
    dw = 2 * np.pi * (f - f_q)
    cols = [A, dw, A * dw]
    return np.column_stack(([np.ones_like(A)] if intercept else []) + cols)


def _amplitude_map(resps, w, f_q: float, a_q: float, phase_fq_row):
    """The linear maps from the noise sources to (A_q, g1, g2, g3): (phase columns, amplitude
    columns, quiet column), each (4, n) or (4, 1), and the reason g is not determined (None
    when it is). As the fit: A_q as eq. 23's intercept with four or more locked trials
    where that separates the terms, else A_q from the quiet record and g from the rest."""
    n = len(resps)
    for intercept in ((True, False) if float(np.sum(w)) >= 4 else (False,)):
        maps = _eq23_map(resps, w, f_q, a_q, phase_fq_row, intercept)
        if maps is not None:
            return (*maps, None)
    G_quiet = np.zeros((4, 1))
    G_quiet[0, 0] = 1.0  # A_q from the quiet record alone
    return (np.zeros((4, n)), np.zeros((4, n)), G_quiet,
            "g undetermined: the trials expected to lock do not separate the terms of eq. 23 "
            "(one platform amplitude, or too few trials)")


def _eq23_map(resps, w, f_q: float, a_q: float, phase_fq_row, intercept: bool):
    """`_amplitude_map`'s maps for one way of fitting eq. 23, or None where the trials
    expected to lock cannot separate its terms (the fit's condition-number rule)."""
    n = len(resps)
    f = np.array([r.f for r in resps])
    A = np.array([r.amplitude for r in resps])
    B = np.array([r.B for r in resps])
    sw = np.sqrt(w)
    Dw = _design(f, A, f_q, intercept) * sw[:, None]
    norms = np.linalg.norm(Dw, axis=0)
    k = Dw.shape[1]
    if (np.sum(w) < k or np.count_nonzero(w) < k  # repeats add no new column of eq. 23
            or not np.all(np.isfinite(Dw)) or np.any(norms == 0)
            or not np.linalg.cond(Dw / norms) <= AMPLITUDE_COND_LIMIT):
        return None
    target = (B if intercept else B - a_q) * sw

    def beta(fq):
        return np.linalg.lstsq(_design(f, A, fq, intercept) * sw[:, None], target,
                               rcond=None)[0]

    h = 1e-4
    dbeta = (beta(f_q + h) - beta(f_q - h)) / (2 * h)
    L = np.linalg.solve(Dw.T @ Dw, Dw.T)
    G_amp, G_phase, G_quiet = L, np.outer(dbeta, phase_fq_row), np.zeros((k, 1))
    if not intercept:  # A_q from the quiet record: a row of its own, and g moves with it
        g_of_aq = -np.linalg.solve(Dw.T @ Dw, Dw.T @ sw)
        G_amp = np.vstack([np.zeros((1, n)), G_amp])
        G_phase = np.vstack([np.zeros((1, n)), G_phase])
        G_quiet = np.vstack([[1.0], g_of_aq[:, None]])
    return G_phase, G_amp, G_quiet


def covariance_of(resps, w, model: PLLModel, quiet_var: float):
    """The predicted covariance of `PRECISION_KEYS` (7 x 7) from trial responses
    (`trial_responses`) weighted by `w` (repeats x chance of locking), and the reasons for
    what cannot be determined structurally: {key: reason}. `quiet_var` is the variance of
    A_q from the quiet record (`quiet_variance`), mm^2."""
    n = len(resps)
    reasons: dict = {}
    K, cond = _phase_map(resps, w, model.A_f)
    if K is None or cond > COND_LIMIT:
        why = (f"tau_d, F_q and A_f trade off on this protocol (condition number of the phase "
               f"sensitivities {cond:.3g} > {COND_LIMIT:g})")
        reasons.update(dict.fromkeys(PHASE_PARAMETERS, why))
        reasons.update(dict.fromkeys(("A_q_mm", "g1", "g2", "g3"),
                                     "undetermined with F_q, which eq. 23 is written about"))
        return np.full((7, 7), np.inf), reasons
    G_phase, G_amp, G_quiet, why_g = _amplitude_map(resps, w, model.f_q_hz, model.A_q_mm, K[1])
    G = np.zeros((7, 2 * n + 1))
    G[:3, :n] = K
    G[3:, :n], G[3:, n:2 * n], G[3:, 2 * n:] = G_phase, G_amp, G_quiet
    var = np.r_[[r.phase_var for r in resps], [r.amp_var for r in resps], quiet_var]
    cov = (G * var) @ G.T
    if why_g is not None:
        reasons.update(dict.fromkeys(("g1", "g2", "g3"), why_g))
        cov[4:, :] = np.inf
        cov[:, 4:] = np.inf
    return cov, reasons


#: Phase sets simulated for the power of the adequacy comparison, and the comparison's own
#: simulated sets for each (99: p-values resolve to 0.01, enough at the 5 % level)
ADEQUACY_SETS = 100
ADEQUACY_DRAWS = 99


def _assumed_phase_variances(resps, model: PLLModel, fs: float, quiet_s: float,
                             seed: int) -> np.ndarray:
    """The phase variances the fit's comparison will assume, rad^2: 2 S(omega) / (N B^2)
    with S the spectrum of the AR model (Burg) of a whole quiet record, as the fit estimates
    its noise (`pllsway.fit.subject`). That record holds the QS oscillator too, whose line
    the AR model spreads over neighbouring frequencies: near F_q it assumes far more noise
    than there is (a factor of 4 in sd at 0.85 Hz on the validation subject)."""
    from ..fit.quiet import residual_noise

    n_q = int(round(quiet_s * fs))
    quiet = model.simulate(np.zeros(n_q), fs, noise=True,
                           seed=np.random.default_rng([int(seed), 3033])).cop
    noise = residual_noise(quiet, None, ar_order="aic", ar_method="burg")
    out = []
    for r in resps:
        z = np.exp(-1j * 2 * np.pi * r.f / fs * np.arange(noise.order + 1))
        spectrum = noise.sigma2_mm2 / abs(np.r_[1.0, noise.coeffs] @ z) ** 2
        out.append(2.0 * spectrum / (r.cop.size * max(r.B, 1e-12) ** 2))
    return np.array(out)


def _adequacy_power(resps, w, assumed, alpha: float = 0.05, seed: int = 0,
                    sets: int = ADEQUACY_SETS) -> tuple[float | None, str]:
    """Predicted power of the comparison with a linear system (module docstring): the
    phases drawn with their true noise, the comparison weighted by the variances the fit
    will assume (`assumed`); and a sentence saying what it rests on."""
    from ..fit.model_comparison import compare_phase_models
    from ..fit.nls import DEFAULT_BOUNDS

    counts = np.floor(np.asarray(w, float) + 0.5).astype(int)  # trials expected to lock
    rows = [r for r, c in zip(resps, counts) for _ in range(c)]
    v_fit = np.array([a for a, c in zip(assumed, counts) for _ in range(c)])
    n = len(rows)
    if n <= len(PHASE_PARAMETERS):
        return None, (f"{n} trial(s) expected to lock: no more than the PLL's "
                      f"{len(PHASE_PARAMETERS)} phase parameters, so no comparison can be made")
    theta = np.array([r.theta for r in rows])
    f = np.array([r.f for r in rows])
    A = np.array([r.amplitude for r in rows])
    v = np.array([r.phase_var for r in rows])
    rng = np.random.default_rng([int(seed), 3032])
    if sets == 0:
        return None, "not predicted (power_sets=0)"
    rejected = 0
    B = np.array([r.B for r in rows])
    sd_B = np.sqrt([r.amp_var for r in rows])
    for k in range(sets):
        sample = theta + rng.normal(size=n) * np.sqrt(v)
        # the fit weighs each phase by 1 / B^2 of its own measured, noisy amplitude
        B_hat = np.hypot(B + rng.normal(size=n) * sd_B, rng.normal(size=n) * sd_B)
        cmp = compare_phase_models(sample, f, A, v_fit * (B / np.maximum(B_hat, 1e-12)) ** 2,
                                   bounds=DEFAULT_BOUNDS, seed=k, draws=ADEQUACY_DRAWS)
        rejected += cmp.p_linear < alpha
    return rejected / sets, (
        f"the comparison run on {sets} simulated sets of the {n} trials' phases, weighted "
        f"as the fit weighs them")


def limit_of(spec: tuple, value: float) -> float:
    """A half-width limit (`DETERMINED_LIMITS`, or a target) in the key's unit: (limit,
    relative) is `limit` times |value| when relative, else `limit`."""
    limit, relative = spec
    return limit * (abs(value) if relative else 1.0)


def half_widths(cov) -> dict:
    """{key: predicted 95 % half-width} from a covariance of `PRECISION_KEYS`."""
    return {k: float(Z95 * np.sqrt(cov[i, i])) for i, k in enumerate(PRECISION_KEYS)}


def _determined(values: dict, sd: dict, reasons: dict, expected_locked: float) -> dict:
    """{key: determined}, with the reasons of those that are not added to `reasons`."""
    out = {}
    for k in PRECISION_KEYS:
        limit, relative = DETERMINED_LIMITS[k]
        hw = Z95 * sd[k]
        if k in PHASE_PARAMETERS and expected_locked < len(PHASE_PARAMETERS):
            reasons.setdefault(k, f"{expected_locked:.1f} trials expected to lock for "
                                  f"{len(PHASE_PARAMETERS)} phase parameters")
        elif k not in reasons and not hw <= limit_of(DETERMINED_LIMITS[k], values[k]):
            reasons[k] = (f"predicted 95 % half-width {hw:.3g} exceeds "
                          f"{limit:g}{' x the value' if relative else ''}")
        out[k] = k not in reasons
    return out


def lock_chances(resps, model: PLLModel, fs: float, *, cop_band=DEFAULT_COP_BAND_HZ,
                 alpha: float = 0.05, draws: int = 20, seed: int = 0) -> np.ndarray:
    """Each trial response's chance of locking (module docstring; `draws` 0: the exact
    amplitude test where the noise-free response locks)."""
    rng = np.random.default_rng([int(seed), 3030])
    return np.array([_lock_chance(r, model, fs, cop_band=cop_band, alpha=alpha, draws=draws,
                                  rng=rng) for r in resps])


def quiet_variance(model: PLLModel, fs: float, quiet_s: float) -> float:
    """Variance of A_q measured on a quiet record of `quiet_s` seconds at F_q, mm^2."""
    nq = int(round(quiet_s * fs))
    cov = phasor_noise_covariance(nq, fs, model.f_q_hz, _noise_of(model))
    return float(np.trace(cov)) / 2 * (2 / nq) ** 2


def model_values(model: PLLModel) -> dict:
    """The model's value of each of `PRECISION_KEYS` (g by its terms; NaN without g)."""
    g = model.g or (np.nan,) * 3
    return {"tau_d_s": model.tau_d_s, "f_q_hz": model.f_q_hz, "A_f": model.A_f,
            "A_q_mm": model.A_q_mm, "g1": g[0], "g2": g[1], "g3": g[2]}


def _noise_of(model: PLLModel) -> ARNoise:
    noise = model.noise
    if noise is None:
        raise PllswayInputError("the model has no AR noise model (ar_coeffs, ar_sigma2_mm2): "
                                "the precision follows from the noise", parameter="model")
    return noise


def _check_model(model: PLLModel) -> None:
    _noise_of(model)
    if model.g is None:
        raise PllswayInputError("the model has no amplitude gains g: the CoP amplitude, and "
                                "so the phase's precision, follows from them", parameter="model")


def fit_filter_time_constant(protocol: Protocol) -> float:
    """tau_f the fit will use, s: eq. 17 at the protocol's lowest platform frequency
    (`pllsway.fit.nls`; the steady-state phases do not determine it)."""
    return float(1 / (2 * 2 * np.pi * min(protocol.f_hz)))


def trial_responses(protocol: Protocol, model: PLLModel, *, fs: float = 100.0,
                    ramp_s: float = 2.0, tau_f_s: float | None = None,
                    around: PLLModel | None = None, central: bool = True) -> list:
    """The noise-free response of each trial row (`_Response`), for `predict` and the
    optimiser, which re-weights the same rows. The sensitivities are those of the fit's
    model: `around` (default: `model` with tau_f at `tau_f_s`, by default
    `fit_filter_time_constant`): the data follow the subject's own tau_f, the fit's
    simulations its eq.-17 value. `central` False takes forward differences (half the
    simulations: what a fit's record of its protocol uses)."""
    _check_model(model)
    if around is None:
        around = fit_model(protocol, model, tau_f_s)
    return [_response(model, f, a, d, fs, ramp_s, around, central) for f, a, d in
            zip(protocol.f_hz, protocol.amplitude, protocol.duration_s)]


def _gauss_newton_step(resps, w, around: PLLModel) -> PLLModel | None:
    """One Gauss-Newton step of the fit's phase problem on the noise-free phases: the point
    the fit moves to from `around`, or None where the sensitivities are singular."""
    K, cond = _phase_map(resps, w, 1.0)
    if K is None:
        return None
    r = wrap(np.array([x.theta - x.theta_fit for x in resps])) * np.sqrt(w)
    dx = K @ r  # tau_d, F_q, log A_f
    d = around.to_dict()
    d.update(tau_d_s=d["tau_d_s"] + dx[0], f_q_hz=d["f_q_hz"] + dx[1],
             A_f=d["A_f"] * float(np.exp(dx[2])))
    try:
        return PLLModel.from_dict(d)
    except PllswayInputError:
        return None


def pseudo_true(protocol: Protocol, model: PLLModel, w, *, fs: float, ramp_s: float,
                resps) -> tuple[PLLModel | None, list]:
    """Where the fit converges on noise-free data of `model`, and the responses there.

    The fit simulates with its own tau_f (eq. 17), not the subject's, so it converges to
    parameters a little off the true ones: two Gauss-Newton steps of its phase problem on
    the true model's phases find that point. Returns (its model, or None where the phases
    cannot be fitted; the responses with sensitivities there)."""
    around = None
    for _ in range(2):
        step = _gauss_newton_step(resps, w, around or fit_model(protocol, model))
        if step is None:
            return None, resps
        around = step
        resps = trial_responses(protocol, model, fs=fs, ramp_s=ramp_s, around=around)
    return around, resps


def fit_model(protocol: Protocol, model: PLLModel, tau_f_s: float | None = None) -> PLLModel:
    """The fit's model at `model`'s parameters: tau_f at `tau_f_s`, by default the fit's
    (`fit_filter_time_constant`)."""
    tau_f = fit_filter_time_constant(protocol) if tau_f_s is None else tau_f_s
    return PLLModel.from_dict(dict(model.to_dict(), tau_f_s=float(tau_f)))


def predict(protocol: Protocol, model: PLLModel, *, fs: float = 100.0, quiet_s: float = 60.0,
            cop_band=DEFAULT_COP_BAND_HZ, lock_draws: int = 20, lock_alpha: float = 0.05,
            seed: int = 0, ramp_s: float = 2.0, responses=None,
            power_sets: int = ADEQUACY_SETS) -> PredictedPrecision:
    """Predicted precision of the default fit (method "nls") of `model` on `protocol`.

    Parameters
    ----------
    protocol : Protocol
    model : PLLModel
        The subject's model, with its noise model and amplitude gains.
    fs : float, optional
        Sampling rate of the recordings, Hz.
    quiet_s : float, optional
        Length of the quiet-standing record, s (A_q comes from it when fewer than four
        trials lock).
    cop_band : (float, float), optional
        The fit's CoP search band, Hz: a trial outside it cannot lock.
    lock_draws : int, optional
        Noisy simulations per trial row for its chance of locking (0: the exact amplitude
        test where the noise-free response locks; module docstring).
    lock_alpha : float, optional
        The lock test's level.
    seed : int, optional
        Seed of those simulations.
    ramp_s : float, optional
        The platform's start-up ramp, s.
    responses : list, optional
        `trial_responses` computed before (the optimiser's).
    power_sets : int, optional
        Simulated phase sets for the power of the adequacy comparison (0: not predicted).

    Returns
    -------
    PredictedPrecision
    """
    _check_model(model)
    resps = responses or trial_responses(protocol, model, fs=fs, ramp_s=ramp_s)
    p_lock = lock_chances(resps, model, fs, cop_band=cop_band, alpha=lock_alpha,
                          draws=lock_draws, seed=seed)
    w = p_lock * np.asarray(protocol.repeats, float)
    converged = None
    if responses is None and float(np.sum(w)) >= len(PHASE_PARAMETERS):
        converged, resps = pseudo_true(protocol, model, w, fs=fs, ramp_s=ramp_s,
                                       resps=resps)
    bias = {k: float("nan") for k in PRECISION_KEYS}
    if converged is not None:
        bias.update({k: getattr(converged, k) - getattr(model, k) for k in PHASE_PARAMETERS})
    quiet_var = quiet_variance(model, fs, quiet_s)
    cov, reasons = covariance_of(resps, w, converged or model, quiet_var)
    values = model_values(model)
    sd = {k: float(np.sqrt(cov[i, i])) for i, k in enumerate(PRECISION_KEYS)}
    expected = float(np.sum(w))
    determined = _determined(values, sd, reasons, expected)
    assumed = (_assumed_phase_variances(resps, model, fs, quiet_s, seed) if power_sets
               else np.zeros(len(resps)))
    power, power_reason = _adequacy_power(resps, w, assumed, seed=seed, sets=power_sets)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(np.diag(cov))
        corr = cov / np.outer(d, d)
    corr[~np.isfinite(corr)] = np.nan
    trials = [dict(row, **{"lambda": r.lam, "inside_hold_in": bool(abs(r.lam) < 1),
                           "p_lock": float(p), "B_mm": r.B, "theta_deg": float(np.degrees(
                               r.theta)), "phase_sd_deg": float(np.degrees(np.sqrt(
                                   r.phase_var)))})
              for row, r, p in zip(protocol.rows(), resps, p_lock)]
    return PredictedPrecision(
        PRECISION_KEYS, values, sd, determined, reasons, corr, trials, expected, power,
        power_reason, protocol.platform_time_s, bias=bias,
        settings={"fs_hz": fs, "quiet_s": quiet_s, "cop_band_hz": list(cop_band),
                  "lock_draws": lock_draws, "lock_alpha": lock_alpha, "seed": seed,
                  "ramp_s": ramp_s})
