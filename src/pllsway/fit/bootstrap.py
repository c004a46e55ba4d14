"""Confidence intervals by parametric bootstrap.

Each replicate simulates the subject again from the fitted model: every trial is driven by
its own measured platform signal (same lengths) and gets fresh AR noise from a model of
that trial's own noise (`trial_noises`: Burg's estimate, `pllsway.signal.noise`, of the
trial's CoP minus its sinusoid at the platform frequency; a trial can drift more than the
quiet record); the quiet trial is re-simulated with the subject's noise model (Burg's: for
method "paper", whose model keeps the paper's Yule-Walker estimate, the Burg model of the
same residual). The replicate is measured,
identified and evaluated exactly as the data were, and the percentile interval of each
quantity over the replicates is reported (default 95 %, R = 200, seeded: replicate r uses
the random stream (seed, r)). Replicates keep the data's lock decisions (the intervals are
conditional on which trials locked).

A subject whose amplitude model (g of eq. 23) is undetermined still gets intervals for what
its phases determine (tau_d, F_q, A_f, tau_f): with 4-5 locked trials eq. 23 is often
ill-conditioned, but the phase dynamics are not, and the replicates need the amplitude model
only to synthesise amplitudes. Each trial is then simulated with the fitted phase dynamics
at a constant amplitude, its measured B (a locked trial) or A_q (an unlocked one). A
quantity undetermined in the data (g here, E_a without a model amplitude) gets no interval.

``method="bc"`` gives bias-corrected percentile intervals instead (Efron 1981): with
z0 = Phi^-1(share of replicates below the estimate), the interval runs between the
quantiles Phi(2 z0 -+ z_(1+level)/2). When the replicates centre on the estimate (z0 = 0)
it is the percentile interval; when they sit to one side, as the loop gain A_f's do (its
estimator is biased upward and the bootstrap inherits the bias), it moves back. Measured
coverage of the 95 % intervals on 50 noisy subjects (docs/nls.md): percentile tau_d 94 %,
F_q 98 %, A_f 74 %; bias-corrected 96 %, 100 %, 98 %.

A replicate in which a quantity is undetermined counts as a failure for that quantity; the
number of failures is reported with the interval.

Two outcomes are defects of a parameter's interval, not results, and are flagged with their
reason (for the parameters the data measure: not the design's or the user's, nor the fit
measures E_theta and E_a, which replicates made by the model undercut by design)
(``flags`` in model.json's ``ci``, and a warning): an interval of zero width from noisy data
(every replicate gave the same value: a bound, a fixed grid point, or a quantity the noise
does not reach), and an interval that excludes its own estimate (the replicates sit to one
side: the estimator is biased there, and the bias-corrected method is the one to use).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from statistics import NormalDist

import numpy as np

from .._phase import circular_mean_deg, ls_sinusoid, wrap_deg
from .._threads import one_blas_thread
from ..defaults import CI_METHODS
from ..errors import PllswayInputError
from ..parameters import PARAMETERS, interval_keys, parameter
from ..signal.noise import fit_ar
from ..signal.sinusoids import extract_sinusoid
from .data import SubjectData, TrialData, toes_up
from .quiet import residual_noise
from .subject import SubjectEstimate, estimate_subject

__all__ = ["BootstrapResult", "bootstrap_subject", "bootstrap_fit", "bootstrap_interval",
           "interval_defect", "trial_noises", "trial_noise", "interval_remarks"]


@dataclass(frozen=True)
class BootstrapResult:
    """Percentile intervals of a parametric bootstrap.

    Attributes
    ----------
    level : float
        Coverage of the intervals (0.95).
    flags : dict
        ``{key: reason}`` of the intervals that are defects (zero width on noisy data, or
        excluding the estimate; module docstring).
    values : dict
        ``{key: ndarray}`` of the replicates' finite values (not written to model.json): any
        other interval can be drawn from them (`bootstrap_interval`).
    replicates : int
        Replicates run.
    intervals : dict
        ``{key: (lower, upper)}`` for the quantities of `pllsway.parameters` marked
        `interval` (None where too few replicates gave the value) and
        ``theta_model_deg[i]`` per trial.
    failures : dict
        ``{key: count}`` of replicates in which the quantity was undetermined.
    seconds : float
        Wall time, s (not written to model.json, which must not change between reruns; the
        cohort run records it in its provenance file, pllsway-run.json).
    """

    level: float
    replicates: int
    intervals: dict = field(default_factory=dict)
    failures: dict = field(default_factory=dict)
    seconds: float = 0.0
    method: str = "percentile"
    flags: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        """model.json's ``ci`` entry."""
        out = {"level": self.level, "replicates": self.replicates, "method": self.method}
        for k, v in self.intervals.items():
            out[k] = None if v is None else {"lower": v[0], "upper": v[1]}
        out["undetermined_replicates"] = dict(self.failures)
        out["flags"] = dict(self.flags)
        return out


def trial_noises(data: SubjectData, measurements) -> list:
    """The AR model (Burg, white innovations) of each trial's residual: its CoP minus the
    mean and the least-squares sinusoid at the platform frequency.

    A trial's phase uncertainty is set by the noise of that trial, which need not be the
    quiet record's (sway drifts more in one trial than in another); replicate trials draw
    their noise from these.
    """
    return [trial_noise(t.cop, data.fs, m.f_platform_hz)
            for t, m in zip(data.trials, measurements, strict=True)]


def trial_noise(cop, fs: float, f_hz: float):
    """Burg's AR model (white innovations, order by AIC) of one trial's CoP minus its mean
    and its least-squares sinusoid at `f_hz` (Hz): `trial_noises` of one trial."""
    y = np.asarray(cop, float) - np.mean(cop)
    return fit_ar(y - ls_sinusoid(y, fs, f_hz), "aic", method="burg")


def _trial_models(model, measurements) -> list:
    """The model that simulates each trial: the fitted one, or, when its amplitude model
    (g of eq. 23) is undetermined, the fitted phase dynamics with a constant amplitude, the
    trial's measured B for a locked trial (g = 0 makes the output A_q x_p) and A_q for an
    unlocked one. The replicates' phases are the model's either way; only their amplitudes
    are then the data's rather than eq. 23's."""
    if model.g is not None:
        return [model] * len(measurements)
    return [replace(model, g=(0.0, 0.0, 0.0),
                    A_q_mm=float(m.B_mm) if m.locked and np.isfinite(m.B_mm) and m.B_mm > 0
                    else model.A_q_mm) for m in measurements]


def _noise_free(data, model, measurements) -> tuple:
    """The model's noise-free CoP of each trial and of the quiet record (None without one),
    mm: the same in every replicate, so simulated once a bootstrap (`_trial_models`)."""
    trials = [m.simulate(t.platform - np.mean(t.platform), data.fs).cop
              for m, t in zip(_trial_models(model, measurements), data.trials, strict=True)]
    quiet = None
    if data.quiet is not None:  # no platform: x_A = 0 and no frequency change, G = A_q
        still = model if model.g is not None else replace(model, g=(0.0, 0.0, 0.0))
        quiet = still.simulate(np.zeros(data.quiet.size), data.fs).cop
    return trials, quiet


def _replicate(data, fit, options, seed, r, noises, model, noise_free):
    """Replicate r: the noise-free records plus noise drawn from the replicate's stream
    (each trial's from its residual's AR model, in order, then the quiet record's from the
    model's), fitted as the data were."""
    rng = np.random.default_rng([int(seed), int(r)])
    trial_cops, quiet_cop = noise_free
    trials = []
    for t, noise, cop in zip(data.trials, noises, trial_cops):
        trials.append(TrialData(name=t.name, platform=t.platform,
                                cop=cop + noise.synthesize(cop.size, rng),
                                platform_unit=t.platform_unit))
    quiet = None
    if quiet_cop is not None:
        quiet = quiet_cop + model.noise.synthesize(quiet_cop.size, rng)
    replica = SubjectData(subject=data.subject, fs=data.fs, quiet=quiet, trials=tuple(trials),
                          metadata=dict(data.metadata), notes=())
    return estimate_subject(replica, options, platforms=[m for m in fit.measurements])


def _simulated(data, fit, options):
    """The model replicates are drawn from. Method "paper" reports the paper's Yule-Walker
    noise model and simulates the replicates' quiet records with Burg's model of the same
    residual, which is right for drifting sway (`pllsway.signal.noise`); it is made here,
    once a bootstrap, not in every fit that does not need it."""
    idn = fit.identification
    model = idn.model
    if idn.method != "paper" or idn.noise.method == "burg" or data.quiet is None:
        return model
    quiet = np.asarray(data.quiet, float)
    oscillator = extract_sinusoid(quiet, data.fs, at=model.f_q_hz)  # eq. 8-9, as the fit's
    burg = residual_noise(quiet, oscillator, ar_order=options.ar_order,
                          max_ar_order=options.max_ar_order, ar_method="burg")
    return replace(model, ar_coeffs=tuple(burg.coeffs), ar_sigma2_mm2=burg.sigma2_mm2)


def _summary(rep) -> dict:
    idn, ev = rep.identification, rep.evaluation
    out = {}
    for p in PARAMETERS:
        if p.interval:
            source = idn if p.kind == "model" else ev
            out[p.key] = getattr(source, p.key) if source else None
    if ev:
        for i, t in enumerate(ev.trials):
            out[f"theta_model_deg[{i}]"] = t.theta_model_deg
    return out


def bootstrap_interval(values, estimate, level: float = 0.95, method: str = "percentile"):
    """The interval of replicate `values` around `estimate` (module docstring's methods).

    Parameters
    ----------
    values : array_like
        The replicates' values of one quantity (finite).
    estimate : float or None
        The data's value (needed by "bc").
    level : float, optional
        Coverage.
    method : {"percentile", "bc"}, optional

    Returns
    -------
    (float, float)
    """
    ok = np.asarray(values, float)
    lo, hi = _levels(ok, estimate, (1 - level) / 2, method)
    return float(np.quantile(ok, lo)), float(np.quantile(ok, hi))


def _levels(ok, est, alpha, method):
    """Quantile levels of the interval: (alpha, 1 - alpha), or bias-corrected ones."""
    if method == "percentile" or est is None or not np.isfinite(est):
        return alpha, 1 - alpha
    n = ok.size
    share = (np.sum(ok < est) + 0.5 * np.sum(ok == est)) / n
    nd = NormalDist()
    z0 = nd.inv_cdf(float(np.clip(share, 0.5 / n, 1 - 0.5 / n)))
    z = nd.inv_cdf(1 - alpha)
    return nd.cdf(2 * z0 - z), nd.cdf(2 * z0 + z)


def _simulatable(fit) -> bool:
    """Whether replicates can be simulated from the fit: a model (its phase dynamics
    determined) with a noise model; g may be undetermined (`_trial_models`)."""
    model = fit.identification.model
    return model is not None and model.noise is not None


def _check_bootstrap(fit, method: str, level: float, replicates: int) -> None:
    """PllswayInputError naming the parameter when the bootstrap cannot run as asked."""
    if not _simulatable(fit):
        raise PllswayInputError("the bootstrap needs a fitted model (tau_d_s, f_q_hz, A_f "
                                "and tau_f_s determined) with a noise model (ar_coeffs)")
    if method not in CI_METHODS:
        raise PllswayInputError(f"method={method!r} must be one of {CI_METHODS}",
                                parameter="ci_method")
    if not 0 < level < 1:
        raise PllswayInputError(f"{level=} must lie in (0, 1)", parameter="level")
    if replicates < 2:
        raise PllswayInputError(f"{replicates=} must be >= 2", parameter="replicates")


def _replicate_rows(data, fit, options, seed: int, indices: range, progress) -> list:
    """`_summary` of replicates `indices` ({} for one that failed: the model could not be
    simulated, or the replicate could not be fitted)."""
    rows = []
    noises = trial_noises(data, fit.measurements)
    simulated = _simulated(data, fit, options)
    noise_free = None
    for r in (progress(indices) if progress else indices):
        try:
            if noise_free is None:  # in the try: a model that cannot be simulated fails
                noise_free = _noise_free(data, simulated, fit.measurements)
            rows.append(_summary(_replicate(data, fit, options, seed, r, noises, simulated,
                                            noise_free)))
        except PllswayInputError:
            rows.append({})
    return rows


def _replicate_values(rows, key: str, estimate) -> tuple[np.ndarray, float | None]:
    """The replicates' finite values of `key` and the estimate to compare them with; a
    trial's model phase (deg) is circular: both are centred on the replicates' circular
    mean before percentiles are taken."""
    vals = np.array([row.get(key) if row.get(key) is not None else np.nan for row in rows],
                    float)
    ok = vals[np.isfinite(vals)]
    if not key.startswith("theta_model") or not ok.size:
        return ok, estimate
    c = circular_mean_deg(ok)
    return wrap_deg(ok, c), None if estimate is None else float(wrap_deg(estimate, c))


def _measured_keys(fit) -> set:
    """The parameters the data measure, whose interval defects are flagged: not E_theta,
    E_a (a replicate made by the model fits it better than the data, so their intervals sit
    below the estimate by design), nor what the design or the user fixed (no width to
    expect)."""
    basis = fit.identification.basis
    return {k for k in interval_keys() if parameter(k).kind == "model"
            and basis.get(k) not in ("design", "fixed")}


def bootstrap_subject(data, fit, options, *, replicates: int = 200, level: float = 0.95,
                      seed: int = 0, progress=None,
                      method: str = "percentile") -> BootstrapResult:
    """Parametric-bootstrap intervals for one fitted subject.

    Parameters
    ----------
    data : SubjectData
        The subject's records (platform signals and lengths are re-used).
    fit : SubjectEstimate
        The fit of `data`; its model must be simulatable with a noise model.
    options : FitOptions
        The options of the fit (the replicates are fitted the same way).
    replicates : int, optional
        R (default 200).
    level : float, optional
        Coverage (default 0.95).
    seed : int, optional
        Seed of the replicate streams.
    progress : callable, optional
        Wraps the replicate range (a progress bar).
    method : {"percentile", "bc"}, optional
        Percentile intervals (default) or bias-corrected percentile intervals.
    """
    data = toes_up(data)  # the tilt convention the fit worked in
    _check_bootstrap(fit, method, level, replicates)
    noisy = fit.identification.model.noise.sigma2_mm2 > 0
    t0 = time.perf_counter()
    rows = _replicate_rows(data, fit, options, seed, range(replicates), progress)
    keys = (list(interval_keys()) + [k for k in rows[0] if k.startswith("theta_model")]
            if rows else [])
    estimate = _summary(fit)
    measured = _measured_keys(fit)
    intervals: dict = {}
    failures: dict = {}
    flags: dict = {}
    values: dict = {}
    for k in keys:
        ok, est = _replicate_values(rows, k, estimate.get(k))
        failures[k] = int(replicates - ok.size)
        if ok.size < max(10, replicates // 2) or estimate.get(k) is None:
            # an interval around an undetermined value would say the data determine it
            intervals[k] = None
            continue
        values[k] = ok
        intervals[k] = bootstrap_interval(ok, est, level, method)
        why = interval_defect(intervals[k], est, noisy, method)
        if why and k in measured:
            flags[k] = why
    return BootstrapResult(level=level, replicates=replicates, intervals=intervals,
                           failures=failures, seconds=time.perf_counter() - t0, method=method,
                           flags=flags, values=values)


def interval_defect(interval, est, noisy: bool, method: str = "percentile") -> str | None:
    """Why an interval is a defect (module docstring), or None."""
    lo, hi = interval
    scale = max(abs(lo), abs(hi), 1e-12)
    if noisy and hi - lo <= 1e-9 * scale:
        return (f"zero width ({lo:.4g}) on noisy data: every replicate gave the same value "
                f"(a bound, or a value the noise does not move); not an uncertainty")
    if est is not None and np.isfinite(est) and not lo <= est <= hi:
        return (f"[{lo:.4g}, {hi:.4g}] excludes the estimate {est:.4g}: the replicates sit to "
                f"one side (a biased estimator"
                + ("; ci_method 'bc' corrects for it)" if method == "percentile" else ")"))
    return None


@one_blas_thread
def bootstrap_fit(data: SubjectData, fit: SubjectEstimate, *, progress=None) -> SubjectEstimate:
    """`fit` with the intervals its options ask for (``fit.options.replicates``, ``level``,
    ``seed``, ``ci_method``), or with a note saying why there are none.

    Parameters
    ----------
    data : SubjectData
        The records `fit` was fitted to.
    fit : SubjectEstimate
        The point estimate (`pllsway.fit.subject.estimate_subject`).
    progress : callable, optional
        Wraps the replicate range (a progress bar).

    Returns
    -------
    SubjectEstimate
        With ``ci`` set, and a note when more than 10 % of the replicates left an interval
        quantity undetermined.
    """
    options = fit.options
    if not options.replicates:
        return fit
    if not _simulatable(fit):
        return replace(fit, notes=fit.notes + [
            "no confidence intervals: the bootstrap simulates the fitted model with its noise "
            "model, and this fit determined no model (tau_d_s, f_q_hz or A_f undetermined) "
            "or no noise model"])
    ci = bootstrap_subject(data, fit, options, replicates=options.replicates,
                           level=options.level, seed=options.seed, progress=progress,
                           method=options.ci_method)
    notes = list(fit.notes) + [f"interval of {k} flagged: {why}" for k, why in ci.flags.items()]
    bad = max((v for k, v in ci.failures.items() if k in interval_keys()), default=0)
    if bad > 0.1 * options.replicates:
        notes.append(f"{bad} of {options.replicates} bootstrap replicates left a parameter "
                     f"undetermined: its interval is wide or missing")
    return replace(fit, ci=ci, notes=notes)


def interval_remarks(record: dict) -> dict:
    """What a reader must know about the intervals of a fit, ``{key: reason}``.

    The flags the bootstrap set (`interval_defect`: zero width, or excluding the estimate),
    and, for the fit measures E_theta and E_a (which the bootstrap does not flag), an
    interval that excludes its estimate: their replicates are simulated from the fitted
    model, so the interval is the error the model's own noise gives, and an estimate above
    it says the model misses something the data hold (a lack of fit), not that the interval
    is wrong.

    Parameters
    ----------
    record : dict
        A subject's model.json contents.
    """
    ci = record.get("ci") or {}
    out = {k: str(v) for k, v in (ci.get("flags") or {}).items()}
    for p in PARAMETERS:
        iv, est = ci.get(p.key), record.get(p.key)
        if p.kind != "evaluation" or not isinstance(iv, dict) or not isinstance(est, (int, float)):
            continue
        lo, hi = iv.get("lower"), iv.get("upper")
        if lo is None or hi is None or lo <= est <= hi:
            continue
        if est > hi:
            why = ("larger than the model's own noise gives: the model misses something the "
                   "data hold (a lack of fit), not a defect of the interval")
        else:
            why = ("smaller than the model's noise gives: the noise model overstates the "
                   "subject's noise")
        out[p.key] = (f"[{lo:.4g}, {hi:.4g}] excludes the estimate {est:.4g}: the replicates "
                      f"are simulated from the fitted model, and the data's error is " + why)
    return out

