"""Does the fitted PLL explain the subject at all, and better than a linear system?

Two questions about the locked trials' phase shifts theta_i (the quantity the PLL is fitted
to, eq. 15 plus the delay):

* Chance. Phases unrelated to the model are uniform on the circle. The statistic is the
  circular residual of the method's own fit of eq. 15, arccos of the mean of
  cos(theta_i - model_i) (0 deg for a perfect fit, 90 deg for residuals spread over the
  circle): for method "paper" its chain (tau_d by eq. 21; F_q and A_f follow from the
  design), for "nls" the best point of a grid over the free parameters within their bounds
  (the mean of cosines over the grid is one matrix product, so the test costs milliseconds).
  It is computed for the data and for `CHANCE_DRAWS` sets of uniform phases at the same
  trials, each refitted the same way; ``p_chance`` is the share of sets that fit at least
  as well (counting the data's own, so it is never 0). A model that explains the phases has a small
  p_chance; with as many phase parameters as locked trials every set of phases fits, and
  the question has no answer.
* Linear alternative. A linear time-invariant system has theta_i = c - omega_i tau (a delay
  and a constant phase; its phase does not depend on the amplitude, the PLL's does). The two
  are compared by a test calibrated by simulation (`pllsway.fit.model_comparison`): the
  ratio of their weighted residual sums of squares, each trial weighted by its phase
  variance 2 S(omega_i) / (N_i B_i^2), S the noise spectrum of the quiet record at the
  trial's frequency (the variance of a least-squares phase at a known frequency), is
  simulated under each fitted model. ``p_pll`` small: the PLL is rejected; ``p_linear``
  small: the linear system is rejected. The PLL's side is its best fit of the phases, its
  free parameters within the bounds, whatever the method: for method "paper" too, whose
  chain takes F_q and A_f from the stimulus design (judged with those, the demo's PLLs were
  rejected as linear systems: the question is whether the phases are a PLL's, and the
  paper's values answer to E_theta and their flags). AICc of both fits is reported too, but does not
  decide: on 4-8 trials its small-sample penalty outweighs the misfit (30 for the PLL's
  three parameters against 10 for the linear model's two at n = 5), and it called most
  subjects simulated by the PLL inadequate.

The verdict, at level `ADEQUACY_ALPHA`:

* "inadequate": p_chance >= ADEQUACY_ALPHA, or the PLL is rejected (p_pll < ADEQUACY_ALPHA);
* "adequate": p_chance < ADEQUACY_ALPHA and the linear system is rejected, the PLL not;
* "indistinguishable": better than chance, but neither model is rejected: on this design a
  delay plus a constant phase explains the phases as well as the PLL. The values stay in the
  cohort's means (nothing says they are wrong), and the verdict says the design did not show
  that the subject is a PLL (trials at two or more amplitudes across the hold-in range do);
  also when better than chance with too few locked trials for the comparison (as many as
  the PLL's free phase parameters);
* "undetermined": no model, fewer than 3 locked trials, or no degree of freedom.

What the verdict checks is the phases' shape, not the values: "adequate" does not mean that
the parameters are right (a design can fit a PLL with a wrong F_q and A_f that trade off,
which the flags say), and it says nothing of the amplitudes. Its error rates, measured on
simulated subjects (docs/trust.md): on subjects of the full PLL model "inadequate" in about
the test's level; on phase-scrambled ones "adequate" rarely.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._phase import wrap
from ..model.analytic import edge_lock_phase
from .model_comparison import PHASE_KEYS, compare_phase_models
from .nls import DEFAULT_BOUNDS

__all__ = ["Adequacy", "assess_adequacy", "phase_variances", "CHANCE_DRAWS",
           "ADEQUACY_ALPHA", "VERDICTS", "KEPT_VERDICTS"]

#: Sets of uniform phases in the chance test: p_chance resolves 1 / 200.
CHANCE_DRAWS = 199

#: p_chance below which the phases are explained better than chance (the usual 5 %).
ADEQUACY_ALPHA = 0.05

VERDICTS = ("adequate", "indistinguishable", "inadequate", "undetermined")

#: Verdicts whose model's values stay in the cohort's means (`pllsway.fit.plausibility`).
KEPT_VERDICTS = ("adequate", "indistinguishable")

_GRID = 31  # points per free parameter of the nls chance grid (about 1/30 of each range)
_MIN_LOCKED = 3


@dataclass(frozen=True)
class Adequacy:
    """Whether the fitted model explains the subject (model.json's ``adequacy``).

    Attributes
    ----------
    verdict : {"adequate", "indistinguishable", "inadequate", "undetermined"}
    p_chance : float or None
        p-value of the phase fit under phases unrelated to the model.
    aicc_pll, aicc_linear : float or None
        AICc of the PLL's and the linear model's phase fits (None: too few trials); reported,
        not used by the verdict (module docstring).
    preferred : {"pll", "linear"} or None
        The model the calibrated comparison keeps when it rejects the other, else None.
    reason : str
        One sentence.
    statistic_deg : float or None
        Circular residual of the method's fit of eq. 15 to the data, arccos(mean cos), deg.
    p_fit : float or None
        Goodness of fit of the PLL: chi^2 probability of its weighted phase residual on
        n - k degrees of freedom (None without known phase variances).
    linear_tau_s, linear_phase_deg : float or None
        The linear model's delay (s) and constant phase (deg).
    p_pll, p_linear : float or None
        p-values of the calibrated comparison (`pllsway.fit.model_comparison`): small
        p_pll rejects the PLL, small p_linear the linear system.
    """

    verdict: str
    p_chance: float | None = None
    aicc_pll: float | None = None
    aicc_linear: float | None = None
    preferred: str | None = None
    reason: str = ""
    statistic_deg: float | None = None
    p_fit: float | None = None
    linear_tau_s: float | None = None
    linear_phase_deg: float | None = None
    p_pll: float | None = None
    p_linear: float | None = None

    def to_dict(self) -> dict:
        """model.json's ``adequacy`` entry (plain floats)."""
        f = lambda v: None if v is None else float(v)  # noqa: E731
        return {"verdict": self.verdict, "p_chance": f(self.p_chance),
                "aicc_pll": f(self.aicc_pll), "aicc_linear": f(self.aicc_linear),
                "preferred": self.preferred, "reason": self.reason,
                "statistic_deg": f(self.statistic_deg), "chance_draws": CHANCE_DRAWS,
                "p_fit": f(self.p_fit),
                "linear_tau_s": f(self.linear_tau_s),
                "linear_phase_deg": f(self.linear_phase_deg),
                "p_pll": f(self.p_pll), "p_linear": f(self.p_linear)}


def phase_variances(noise, measurements) -> np.ndarray | None:
    """Variance of each trial's least-squares phase, rad^2: 2 S(omega) / (N B^2).

    Parameters
    ----------
    noise : ARNoise or None
        Noise model of the CoP (mm); S is its spectrum sigma^2 / |A(e^(i omega / fs))|^2.
    measurements : list of TrialMeasurement

    Returns
    -------
    ndarray or None
        None without a noise model.
    """
    if noise is None:
        return None
    out = []
    for m in measurements:
        z = np.exp(-1j * 2 * np.pi * m.f_platform_hz / m.fs * np.arange(noise.order + 1))
        spectrum = noise.sigma2_mm2 / abs(np.r_[1.0, noise.coeffs] @ z) ** 2
        out.append(2.0 * spectrum / (m.n * max(m.B_mm, 1e-12) ** 2))
    return np.array(out)


def _aicc(chi2, k, n, known_variance):
    """AICc of a least-squares fit: weighted chi^2 + 2k + 2k(k+1)/(n-k-1) (None: n too small).

    With an estimated variance the likelihood term is n ln(RSS / n) and the variance counts
    as a parameter.
    """
    if not np.isfinite(chi2):
        return None
    if not known_variance:
        k += 1
        chi2 = n * np.log(max(chi2, 1e-300) / n)
    if n - k - 1 <= 0:
        return None
    return float(chi2 + 2 * k + 2 * k * (k + 1) / (n - k - 1))


def _chi2_sf(x: float, dof: int) -> float:
    """P(chi-square with `dof` degrees of freedom > `x`). scipy.stats is imported here, not
    with the module: it takes ~0.3 s, which a process that only reads a fit (the parent of
    a pooled report) would pay."""
    from scipy.stats import chi2

    return float(chi2.sf(x, dof))


def _paper_statistic(phases, f, A, f_q, a_f):
    """The paper chain's mean cos(residual) for rows of phases (-1 where it gives no model:
    p1 >= 0 in eq. 22, or a negative delay); f (Hz) and A of the trials, F_q and A_f of the
    chain (the design's, the same for every row)."""
    w = 2 * np.pi * f
    tau = -(phases @ w) / (w @ w)
    d = phases + w[None, :] * tau[:, None]
    wc = w - w.mean()
    p1 = (d @ wc) / (wc @ wc)
    pred, _ = edge_lock_phase(f[None, :], A[None, :], f_q, a_f, tau[:, None])
    fit = np.mean(np.cos(phases - pred), axis=1)
    return np.where((p1 < 0) & (tau >= 0), fit, -1.0)  # the chain gives no model otherwise


def _nls_grid(f, A, bounds: dict, fixed: dict):
    """Model phases (rows) of eq. 15 over a grid of the free parameters, where all lock."""
    axes = {}
    for key in ("tau_d_s", "f_q_hz", "A_f"):
        if key in fixed:
            axes[key] = np.array([float(fixed[key])])
            continue
        lo, hi = bounds[key]
        if key == "A_f":
            axes[key] = np.geomspace(max(lo, 1e-3), hi, _GRID)
        elif key == "f_q_hz":
            axes[key] = np.linspace(max(lo, f.min() - 0.5), min(hi, f.max() + 0.5), _GRID)
        else:
            axes[key] = np.linspace(lo, hi, _GRID)
    tau, fq, af = (g.ravel() for g in np.meshgrid(axes["tau_d_s"], axes["f_q_hz"],
                                                  axes["A_f"], indexing="ij"))
    theta, lam = edge_lock_phase(f[None, :], A[None, :], fq[:, None], af[:, None],
                                 tau[:, None])
    return theta[np.all(np.abs(lam) <= 1, axis=1)]


def _grid_statistic(phases, grid):
    """Largest mean cos(residual) over the grid's rows, for each row of `phases`:
    cos(a - b) = cos a cos b + sin a sin b makes it one matrix product."""
    if grid.shape[0] == 0:
        return np.full(phases.shape[0], -1.0)
    x = np.hstack([np.cos(phases), np.sin(phases)])
    y = np.hstack([np.cos(grid), np.sin(grid)])
    return (x @ y.T).max(axis=1) / phases.shape[1]


def _chance(theta, statistic, rng):
    """(circular residual of the data, rad; p_chance)."""
    draws = rng.uniform(-np.pi, np.pi, size=(CHANCE_DRAWS, theta.size))
    observed = float(statistic(theta[None, :])[0])
    null = statistic(draws)
    p = float((1 + np.sum(null >= observed - 1e-12)) / (CHANCE_DRAWS + 1))
    return float(np.arccos(np.clip(observed, -1.0, 1.0))), p


def _not_judgeable(idn_values, theta_model_rad, n: int, k: int) -> str | None:
    """Why a model cannot be judged (the verdict "undetermined"), or None."""
    if any(idn_values.get(x) is None for x in ("tau_d_s", "f_q_hz", "A_f")):
        return "no model: a phase parameter is undetermined"
    if theta_model_rad is None:
        return "no model to simulate: the delay, F_q or A_f is not positive"
    if n < _MIN_LOCKED:
        return f"{n} locked trial(s): at least {_MIN_LOCKED} are needed to judge the model"
    if n - k < 1:
        return (f"{n} locked trial(s) for {k} phase parameter(s): no degree of freedom to "
                f"judge the model by (at least {k + 1} locked trials are needed)")
    return None


def _chance_test(method, idn_values, locked, bounds, fixed, seed):
    """The phases fitted and the chance test of the method's fit of eq. 15 (module
    docstring): (theta, rad; circular residual, rad; p_chance), or None when no point
    within the bounds locks every trial (method "nls": nothing to fit)."""
    f = np.array([m.f_platform_hz for m in locked])
    A = np.array([m.A_platform for m in locked])
    rng = np.random.default_rng([int(seed), 11])
    if method == "paper":
        theta = np.array([m.theta_rad for m in locked])
        f_q, a_f = idn_values["f_q_hz"], idn_values["A_f"]
        return theta, *_chance(theta, lambda ph: _paper_statistic(ph, f, A, f_q, a_f), rng)
    theta = np.array([m.theta_ls_rad if np.isfinite(m.theta_ls_rad) else m.theta_rad
                      for m in locked])
    grid = _nls_grid(f, A, {**DEFAULT_BOUNDS, **(bounds or {})}, fixed or {})
    if grid.shape[0] == 0:
        return None
    return theta, *_chance(theta, lambda ph: _grid_statistic(ph, grid), rng)


def _linear_comparison(theta, locked, theta_model_rad, k: int, noise, bounds: dict,
                       fixed: dict, seed) -> dict:
    """The PLL's phase fit against the linear model's (module docstring): the `Adequacy`
    fields p_pll, p_linear, preferred, aicc_pll, aicc_linear, p_fit, linear_tau_s and
    linear_phase_deg."""
    n = len(locked)
    f = np.array([m.f_platform_hz for m in locked])
    A = np.array([m.A_platform for m in locked])
    var = phase_variances(noise, locked)
    test = compare_phase_models(theta, f, A, var, bounds=bounds, fixed=fixed, seed=seed)
    weights = np.ones(n) if var is None else 1.0 / var
    chi2_pll = float(wrap(theta - np.asarray(theta_model_rad, float)) ** 2 @ weights)
    preferred = ("linear" if test.p_pll < ADEQUACY_ALPHA else
                 "pll" if test.p_linear < ADEQUACY_ALPHA else None)
    return dict(p_pll=test.p_pll, p_linear=test.p_linear, preferred=preferred,
                aicc_pll=_aicc(chi2_pll, k, n, var is not None),
                aicc_linear=_aicc(test.rss_linear, 2, n, var is not None),
                p_fit=(_chi2_sf(chi2_pll, n - k)
                       if var is not None and np.isfinite(chi2_pll) else None),
                linear_tau_s=test.linear_tau_s, linear_phase_deg=test.linear_phase_deg)


def _verdict(p: float, stat: float, comparison: dict | None, n_free: int = 0,
             n: int = 0) -> Adequacy:
    """The verdict from p_chance, the circular residual (rad) and `_linear_comparison`
    (None: too few trials, `n`, for the PLL's `n_free` phase parameters to be compared)."""
    common = dict(p_chance=p, statistic_deg=float(np.degrees(stat)), **(comparison or {}))
    if p >= ADEQUACY_ALPHA:
        return Adequacy("inadequate", reason=(
            f"the phases fit the model no better than random phases do (p_chance = {p:.3g}, "
            f"circular residual {np.degrees(stat):.3g} deg)"), **common)
    if comparison is None:
        return Adequacy("indistinguishable", reason=(
            f"the phases fit the model better than chance (p_chance = {p:.3g}), but {n} "
            f"locked trials cannot compare the PLL's {n_free} phase parameters with a linear "
            f"system (at least {n_free + 1} are needed): the values stand, but the design "
            f"does not show that the subject is a PLL"), **common)
    linear = (f"a linear system (delay {comparison['linear_tau_s']:.3g} s, constant phase "
              f"{comparison['linear_phase_deg']:.3g} deg)")
    p_pll, p_lin = comparison["p_pll"], comparison["p_linear"]
    if comparison["preferred"] == "linear":
        return Adequacy("inadequate", reason=(
            f"{linear} explains the phases better than the PLL's phases would let it "
            f"(p_pll = {p_pll:.3g})"), **common)
    if comparison["preferred"] == "pll":
        return Adequacy("adequate", reason=(
            f"the phases fit the model better than chance (p_chance = {p:.3g}) and better "
            f"than {linear} could (p_linear = {p_lin:.3g})"), **common)
    return Adequacy("indistinguishable", reason=(
        f"the phases fit the model better than chance (p_chance = {p:.3g}), but on this "
        f"design {linear} explains them as well (p_pll = {p_pll:.3g}, p_linear = "
        f"{p_lin:.3g}): the values stand, but the design does not show that the subject is "
        f"a PLL (trials at two or more amplitudes across the hold-in range would)"), **common)


def assess_adequacy(method, idn_values, locked, theta_model_rad, *, n_phase_parameters,
                    noise=None, bounds=None, fixed=None, seed=0) -> Adequacy:
    """Test a subject's fitted model against chance and against a linear model.

    Parameters
    ----------
    method : {"paper", "nls"}
    idn_values : dict
        ``tau_d_s``, ``f_q_hz``, ``A_f`` of the identification (None: undetermined).
    locked : list of TrialMeasurement
        The locked trials.
    theta_model_rad : array_like or None
        The model's phase shift of each locked trial (the evaluation's simulation), rad.
    n_phase_parameters : int
        Parameters the phases determined (method "paper": tau_d only; "nls": the free ones).
    noise : ARNoise, optional
        Noise model of the CoP, for the phase variances (`phase_variances`).
    bounds, fixed : dict, optional
        Method "nls": the bounds (default `pllsway.fit.nls.DEFAULT_BOUNDS`) and the fixed
        values of tau_d_s, f_q_hz, A_f.
    seed : int, optional
        Seed of the uniform phases.

    Returns
    -------
    Adequacy
    """
    k = int(n_phase_parameters)
    why = _not_judgeable(idn_values, theta_model_rad, len(locked), k)
    if why is not None:
        return Adequacy("undetermined", reason=why)
    chance = _chance_test(method, idn_values, locked, bounds, fixed, seed)
    if chance is None:
        return Adequacy("undetermined", reason=(
            "no point within the bounds locks every trial: the chance test has nothing "
            "to fit"))
    theta, stat, p = chance
    bounds = {**DEFAULT_BOUNDS, **(bounds or {})}
    if method == "paper":
        # whether the phases are a PLL's is asked of the PLL's best fit of them (tau_d, F_q
        # and A_f free within the bounds), not of the chain, whose F_q and A_f follow from
        # the design: judged with them, true PLLs were rejected as a linear system
        fixed = {}
    free = [key for key in PHASE_KEYS if key not in (fixed or {})]
    if len(locked) <= len(free):
        return _verdict(p, stat, None, n_free=len(free), n=len(locked))
    return _verdict(p, stat, _linear_comparison(theta, locked, theta_model_rad, k, noise,
                                                bounds, fixed or {}, seed))
