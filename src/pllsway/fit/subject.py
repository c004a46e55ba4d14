"""One subject's point estimate: measure every trial, decide lock, identify, evaluate.

`estimate_subject` is the per-subject chain of the paper (Results A, eq. 17-28), with method
"paper" (eq. 17-26 as published) or "nls" (a joint fit of eq. 15); its result, `SubjectEstimate`,
knows its model.json (`to_dict`) and its trials.csv rows (`trial_rows`); its Table I row is
`pllsway.study.table.table_row` of its model.json. `FitOptions` holds every option of a
fit. The bootstrap (`pllsway.fit.bootstrap`) refits replicates with `estimate_subject`, and
`pllsway.fit.pipeline.estimate_with_intervals` puts the two together. It works on arrays only; files
are `pllsway.io`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .._threads import one_blas_thread
from .._version import __version__
from ..defaults import (
    CI_METHODS,
    DEFAULT_COP_BAND_HZ,
    DEFAULT_MAX_AR_ORDER,
    DEFAULT_PLATFORM_BAND_HZ,
    LOCK_TESTS,
    METHODS,
)
from ..errors import PllswayInputError
from ..model.analytic import normalized_frequency
from ..options import FIT_OPTIONS, check_part
from ..parameters import PARAMETERS, parameter
from ..signal.noise import check_ar_method, check_ar_order
from ..signal.sinusoids import Sinusoid
from .adequacy import Adequacy, assess_adequacy
from .data import (
    IDENTITY_KEYS,
    SubjectData,
    check_distinct_recordings,
    identity_of,
    phase_reference,
    toes_up,
)
from .evaluate import DEFAULT_STEADY_STATE_FRACTION, Evaluation, evaluate_model
from .lock import LockCriterion, lock_decisions
from .measure import TrialMeasurement, measure_trial
from .nls import PHASE_PARAMETERS, NLSOptions, identify_nls
from .paper import Identification, PaperOptions, identify_paper
from .plausibility import FIT_MEASURES, flag_fit_measures, flag_values, flag_warnings
from .quiet import residual_noise
from .unit_check import gain_unit_warnings

if TYPE_CHECKING:  # bootstrap imports this module
    from .bootstrap import BootstrapResult

__all__ = ["FitOptions", "SubjectEstimate", "estimate_subject", "TRIAL_COLUMNS",
           "trial_columns"]

#: Columns of trials.csv (docs/conventions.md), for a translating platform.
TRIAL_COLUMNS = ("trial", "f_platform_hz", "A_platform_mm", "phi_platform_rad", "f_cop_hz",
                 "rho_max", "locked", "theta_deg", "B_mm", "theta_model_deg", "B_model_mm",
                 "lambda", "rho_platform", "f_model_hz", "rho_model", "model_locked",
                 "lock_p", "theta_ls_deg", "theta_model_lo_deg", "theta_model_hi_deg",
                 *IDENTITY_KEYS)


def trial_columns(platform_unit: str = "mm") -> tuple:
    """trials.csv columns; a tilting platform has ``A_platform_deg`` for ``A_platform_mm``."""
    return tuple(c.replace("A_platform_mm", f"A_platform_{platform_unit}")
                 for c in TRIAL_COLUMNS)


#: Most lock surrogates per trial (p-values resolve to 1e-4; the exact null, 0, is the
#: limit of infinitely many).
SURROGATES_LIMIT = 10_000
#: Most bootstrap replicates (the intervals' Monte Carlo error is below 1 % of their width
#: long before).
REPLICATES_LIMIT = 100_000


@dataclass(frozen=True)
class FitOptions:
    """Options of a fit, recorded in model.json.

    Attributes
    ----------
    method : str
        Identification method; "paper" (eq. 17-26).
    cop_band, platform_band : (float, float)
        Frequency search bands, Hz.
    lock : LockCriterion
        Phase-lock thresholds.
    paper : PaperOptions
        Options of the paper's chain.
    precision : float
        Frequency precision of the searches, Hz.
    steady_state_fraction : float
        Final fraction of each trial used for the model's peak amplitude.
    nls : NLSOptions
        Options of method "nls".
    ar_order : int or "aic"
        AR noise order of the quiet-standing noise model, or AIC selection (default) up to
        `max_ar_order` (both methods).
    max_ar_order : int
        Bound of the order search.
    ar_method : {"yule-walker", "burg"} or None
        Estimator of the subject's noise model (None: the paper's "yule-walker" for method
        "paper", "burg" for "nls"; `pllsway.signal.noise`). The lock p-values always use
        "burg", whose innovation variance is right on drifting sway.
    lock_test : {"paper", "pvalue"} or None
        Lock criterion (None: "paper" for method "paper", "pvalue" for "nls").
    lock_alpha : float
        p-value below which a trial counts as locked (lock_test "pvalue").
    lock_surrogates : int
        0 (default): lock_p from the exact null distribution (`pllsway.fit.lock`); K > 0:
        from K surrogate records per trial instead.
    seed : int
        Seed of the surrogates and the bootstrap.
    replicates, level
        Bootstrap replicates (0: no intervals) and the intervals' coverage.
    ci_method : {"percentile", "bc"}
        Percentile intervals (default) or bias-corrected ones (`pllsway.fit.bootstrap`).
    """

    method: str = "paper"
    cop_band: tuple = DEFAULT_COP_BAND_HZ
    platform_band: tuple = DEFAULT_PLATFORM_BAND_HZ
    lock: LockCriterion = field(default_factory=LockCriterion)
    paper: PaperOptions = field(default_factory=PaperOptions)
    precision: float = 1e-4
    steady_state_fraction: float = DEFAULT_STEADY_STATE_FRACTION
    nls: NLSOptions = field(default_factory=NLSOptions)
    ar_order: int | str = "aic"
    max_ar_order: int = DEFAULT_MAX_AR_ORDER
    ar_method: str | None = None
    lock_test: str | None = None
    lock_alpha: float = 0.05
    lock_surrogates: int = 0
    seed: int = 0
    replicates: int = 0
    level: float = 0.95
    ci_method: str = "percentile"

    def __post_init__(self):
        check_part(self, "")
        if self.method not in METHODS:
            raise PllswayInputError(f"method={self.method!r} must be one of {METHODS}",
                                    parameter="method")
        self._method_defaults()
        check_ar_method(self.ar_method)
        if self.lock_test not in LOCK_TESTS:
            raise PllswayInputError(f"lock_test={self.lock_test!r} must be one of {LOCK_TESTS}",
                                    parameter="lock_test")
        if self.ci_method not in CI_METHODS:
            raise PllswayInputError(f"ci_method={self.ci_method!r} must be one of "
                                    f"{', '.join(CI_METHODS)}", parameter="ci_method")
        self._check_counts()
        for name in ("cop_band", "platform_band"):  # finite pairs (check_part)
            lo, hi = getattr(self, name)
            if not 0 < lo < hi:
                raise PllswayInputError(f"{name}=({lo:g}, {hi:g}) needs 0 < lo < hi (Hz)",
                                        parameter=name)
        check_ar_order(self.ar_order)
        if not 0 < self.steady_state_fraction <= 1:
            raise PllswayInputError(
                f"steady_state_fraction={self.steady_state_fraction!r} must lie in (0, 1]",
                parameter="steady_state_fraction")

    def _check_counts(self):
        """The seed, the surrogates, the lock level, the replicates and the intervals'
        level within their ranges."""
        if self.seed < 0:
            raise PllswayInputError(f"seed={self.seed} must be >= 0", parameter="seed")
        if not 0 <= self.lock_surrogates <= SURROGATES_LIMIT:
            raise PllswayInputError(f"lock_surrogates={self.lock_surrogates} must lie in 0-"
                                    f"{SURROGATES_LIMIT} (each costs about 1 ms a trial)",
                                    parameter="lock_surrogates")
        if self.replicates > REPLICATES_LIMIT:
            raise PllswayInputError(f"replicates={self.replicates} must be at most "
                                    f"{REPLICATES_LIMIT}", parameter="replicates")
        if not 0 < self.lock_alpha < 1:
            raise PllswayInputError(f"lock_alpha={self.lock_alpha:g} must lie in (0, 1)",
                                    parameter="lock_alpha")
        if self.replicates and self.replicates < 2:
            raise PllswayInputError(f"replicates={self.replicates} must be >= 2",
                                    parameter="replicates")
        if self.replicates and not 0 < self.level < 1:
            raise PllswayInputError(f"level={self.level:g} must lie in (0, 1)", parameter="level")

    def _method_defaults(self):
        """The paper's lock criterion and noise estimator for the paper's method; the noise
        p-value and Burg's estimator for "nls"."""
        paper = self.method == "paper"
        if self.lock_test is None:
            object.__setattr__(self, "lock_test", "paper" if paper else "pvalue")
        if self.ar_method is None:
            object.__setattr__(self, "ar_method", "yule-walker" if paper else "burg")

    @property
    def frequency_range(self) -> dict:
        """The lowest and highest search frequencies, Hz, as `pllsway.io.cohort_folder.read_subject`
        takes them (``lowest_hz``, ``highest_hz``): a record must last long enough for the
        lowest and be sampled fast enough for the highest."""
        return {"lowest_hz": float(self.cop_band[0]),
                "highest_hz": float(max(self.cop_band[1], self.platform_band[1]))}

    def to_dict(self) -> dict:
        """Plain dictionary for model.json: every option of `pllsway.options.FIT_OPTIONS`
        under its key, in its order; the null distribution of lock_p (``lock_null``) before
        the surrogates, and the options of "nls" as `NLSOptions.to_dict` gives them."""
        out: dict = {}
        for o in FIT_OPTIONS:
            if o.part == "nls":
                out.setdefault("nls", self.nls.to_dict())
                continue
            if o.name == "lock_surrogates":
                out["lock_null"] = "exact" if not self.lock_surrogates else "surrogates"
            out[o.key] = _recorded(getattr(getattr(self, o.part) if o.part else self, o.name),
                                   o.kind)
        return out


def _recorded(value, kind: str):
    """An option's value as model.json writes it (`pllsway.options.Option.kind`)."""
    if kind == "band":
        return [float(x) for x in value]
    if kind in ("float", "int") or (kind == "str" and value is not None):
        return {"float": float, "int": int, "str": str}[kind](value)
    return value


def _none_or_float(x):
    return None if x is None or not np.isfinite(x) else float(x)


@dataclass(frozen=True)
class SubjectEstimate:
    """Result of fitting one subject.

    Attributes
    ----------
    subject : str
    fs : float
        Sampling rate, Hz.
    identification : Identification
    measurements : list of TrialMeasurement
    evaluation : Evaluation or None
        None when no simulatable model was identified.
    options : FitOptions
    platform_unit : str
        "mm" or "deg".
    notes : list of str
        Warnings about the data found before identification.
    ci : BootstrapResult or None
        Bootstrap intervals, when asked for (`pllsway.fit.pipeline.estimate_with_intervals`).
    adequacy : Adequacy or None
        Whether the model explains the subject (`pllsway.fit.adequacy`); None in a
        bootstrap replicate, which is not assessed.
    tilt_convention : str or None
        Sign of a tilting platform's angle (`pllsway.defaults.TILT_CONVENTIONS`); None for
        a translating platform.
    identity : dict
        ``participant``, ``condition``, ``group`` (`pllsway.fit.data.SubjectData.identity`).
    covariates : dict
        The participant's covariates (`pllsway.fit.data.SubjectData.covariates`).
    """

    subject: str
    fs: float
    identification: Identification
    measurements: list
    evaluation: Evaluation | None
    options: FitOptions
    platform_unit: str = "mm"
    notes: list = field(default_factory=list)
    ci: BootstrapResult | None = None
    adequacy: Adequacy | None = None
    tilt_convention: str | None = None
    identity: dict = field(default_factory=dict)
    covariates: dict = field(default_factory=dict)

    @property
    def warnings(self) -> list:
        """Data notes, the identification's warnings, then the adequacy's and the flags'."""
        out = list(self.notes) + list(self.identification.warnings)
        return out + flag_warnings(self.flags, self.adequacy)

    @property
    def basis(self) -> dict:
        """What determined each parameter (`pllsway.fit.provenance`), by key."""
        return dict(self.identification.basis)

    @property
    def flags(self) -> dict:
        """Flagged Table I values: the model parameters
        (`pllsway.fit.plausibility.flag_values`), then the fit measures E_theta and E_a
        (`pllsway.fit.plausibility.flag_fit_measures`)."""
        values = {k: self._value(k) for k in self.identification.basis}
        verdict = self.adequacy.verdict if self.adequacy else None
        out = flag_values(values, self.basis, verdict, self.platform_unit,
                          weak=self.identification.details.get("weakly_determined", ()))
        n = self.identification.n_locked
        k_amplitude = 3 + (self.basis.get("A_q_mm") == "data")  # g, and A_q when fitted
        intervals = self.ci.intervals if self.ci is not None else {}
        out.update(flag_fit_measures(
            {k: self._value(k) for k in FIT_MEASURES}, verdict,
            {"E_theta_deg": n - n_phase_parameters(self.options), "E_a_mm": n - k_amplitude},
            intervals, {k: self.basis.get(k) for k in PHASE_PARAMETERS}))
        return out

    @property
    def trial_columns(self) -> tuple:
        """Columns of this subject's trials.csv."""
        return trial_columns(self.platform_unit)

    @property
    def lock_pct(self) -> float:
        """Percentage of trials phase locked in the data."""
        m = self.measurements
        return 100.0 * sum(t.locked for t in m) / max(1, len(m))

    def _value(self, key: str):
        """model.json's value of a `pllsway.parameters` quantity (None: undetermined)."""
        if key == "g":
            g = self.identification.g
            return None if g is None else [float(x) for x in g]
        if key == "lock_pct":  # the data's, with or without a model
            return float(self.lock_pct)
        if parameter(key).kind == "model":
            return _none_or_float(getattr(self.identification, key))
        return _none_or_float(getattr(self.evaluation, key)) if self.evaluation else None

    def to_dict(self) -> dict:
        """Contents of model.json (docs/conventions.md: the documented keys first)."""
        idn = self.identification
        noise = idn.noise
        values: dict[str, dict[str, Any]] = {p.kind: {} for p in PARAMETERS}
        for p in PARAMETERS:
            values[p.kind][p.key] = self._value(p.key)
        noise_keys = (noise.to_dict() if noise is not None else
                      {"ar_coeffs": [], "ar_sigma2_mm2": None, "ar_method": None})
        ar_method = noise_keys.pop("ar_method")
        return {
            "subject": self.subject,
            "fs_hz": float(self.fs),
            "method": idn.method,
            **values["model"],
            **noise_keys,
            "n_trials": int(idn.n_trials),
            "n_locked": int(idn.n_locked),
            "warnings": self.warnings,
            **self.identity_record(),
            "covariates": dict(self.covariates),
            "platform_unit": self.platform_unit,
            "A_f_unit": f"rad/s per {self.platform_unit}",
            "phase_reference": phase_reference(self.platform_unit, self.tilt_convention),
            "tilt_convention": self.tilt_convention,
            "ar_method": ar_method,
            "basis": self.basis,
            "basis_reason": dict(idn.basis_reason),
            "adequacy": (self.adequacy or Adequacy("undetermined", reason="not assessed"))
            .to_dict(),
            "flagged": self.flags,
            **values["evaluation"],
            "details": {k: _none_or_float(v) if isinstance(v, float) else v
                        for k, v in sorted(idn.details.items())},
            "options": self.options.to_dict(),
            "ci": self.ci.to_dict() if self.ci is not None else None,
            "pllsway_version": __version__,
        }

    def trial_rows(self) -> list:
        """Rows of trials.csv, one dict per trial."""
        idn = self.identification
        model_rows = self.evaluation.trials if self.evaluation else [None] * len(self.measurements)
        nan = float("nan")
        identity = identity_of(self.subject, self.identity, text=True)
        rows = []
        for i, (m, r) in enumerate(zip(self.measurements, model_rows)):
            lam = nan
            if idn.f_q_hz is not None and idn.A_f is not None:
                lam = float(normalized_frequency(m.f_platform_hz, m.A_platform, idn.f_q_hz,
                                                 idn.A_f))
            rows.append({
                "trial": m.name, "f_platform_hz": m.f_platform_hz,
                f"A_platform_{self.platform_unit}": m.A_platform,
                "phi_platform_rad": m.phi_platform_rad,
                "f_cop_hz": m.f_cop_hz, "rho_max": m.rho_max, "locked": m.locked,
                "theta_deg": m.theta_deg,
                "B_mm": m.B_mm,
                "theta_model_deg": r.theta_model_deg if r else nan,
                "B_model_mm": r.B_model_mm if r else nan,
                "lambda": lam, "rho_platform": m.rho_platform,
                "f_model_hz": r.f_model_hz if r else nan,
                "rho_model": r.rho_model if r else nan,
                "model_locked": r.model_locked if r else False,
                "lock_p": m.lock_p, "theta_ls_deg": float(np.degrees(m.theta_ls_rad)),
                **self._trial_ci(i), **identity,
            })
        return rows

    def identity_record(self) -> dict:
        """model.json's participant, condition and group (None where nothing says)."""
        return identity_of(self.subject, self.identity)

    def _trial_ci(self, i: int) -> dict:
        iv = self.ci.intervals.get(f"theta_model_deg[{i}]") if self.ci is not None else None
        return {"theta_model_lo_deg": iv[0] if iv else float("nan"),
                "theta_model_hi_deg": iv[1] if iv else float("nan")}


def _sway_noise(data: SubjectData):
    """The AR model (Burg) of the whole quiet record: the lock test's null, the phase noise."""
    if data.quiet is None:
        return None
    return residual_noise(data.quiet, None, ar_order="aic", ar_method="burg")


def _lock_tested(measurements, data: SubjectData, options: FitOptions, noise) -> list:
    """lock_p of every trial against the AR model of the whole quiet record."""
    return lock_decisions(measurements, [t.cop for t in data.trials], data.fs, noise,
                          test=options.lock_test, criterion=options.lock,
                          alpha=options.lock_alpha, band=options.cop_band,
                          n_surrogates=options.lock_surrogates or None, seed=options.seed)


def _adequacy(idn, measurements, evaluation, options, noise) -> Adequacy:
    locked = [m for m in measurements if m.locked]
    theta_model = None
    if evaluation is not None:
        # the phases each method fits: lag phases ("paper"), least-squares ones ("nls")
        attr = "theta_model_rad" if options.method == "paper" else "theta_model_ls_rad"
        theta_model = [getattr(r, attr) for m, r in zip(measurements, evaluation.trials)
                       if m.locked]
    values = {k: getattr(idn, k) for k in PHASE_PARAMETERS}
    bounds = fixed = None
    if options.method == "nls":
        fixed = {k: v for k, v in options.nls.fixed.items() if k in values}
        bounds = {k: options.nls.bound(k) for k in values}
    return assess_adequacy(options.method, values, locked, theta_model,
                           n_phase_parameters=n_phase_parameters(options),
                           noise=noise, bounds=bounds, fixed=fixed, seed=options.seed)


def n_phase_parameters(options: FitOptions) -> int:
    """How many parameters the locked trials' phases determine: method "paper" fits tau_d
    only (F_q and A_f follow from the design), "nls" the free ones of tau_d, F_q and A_f."""
    if options.method == "paper":
        return 1
    return len(PHASE_PARAMETERS) - sum(k in options.nls.fixed for k in PHASE_PARAMETERS)


def _identify(measurements, data, options, replicate=False) -> Identification:
    noise = {"ar_order": options.ar_order, "max_ar_order": options.max_ar_order,
             "ar_method": options.ar_method}
    if options.method == "nls":  # a replicate's noise model would go unused
        return identify_nls(measurements, data.quiet, data.fs, options=options.nls,
                            platforms=[t.platform for t in data.trials],
                            noise_model=not replicate, **noise)
    return identify_paper(measurements, data.quiet, data.fs, options=options.paper, **noise)


def _known_platform(m: TrialMeasurement) -> Sinusoid:
    return Sinusoid(freq=m.f_platform_hz, amplitude=m.A_platform, phase=m.phi_platform_rad,
                    rho=m.rho_platform, lag=0, snr_db=float("nan"), fs=m.fs, n=m.n)


@one_blas_thread
def estimate_subject(data: SubjectData, options: FitOptions | None = None, *,
                     platforms=None) -> SubjectEstimate:
    """Measure, identify and evaluate one subject: the point estimate, without intervals.

    Parameters
    ----------
    data : SubjectData
    options : FitOptions, optional
        ``options.replicates`` is not used here: `pllsway.fit.pipeline.estimate_with_intervals` adds
        the intervals it asks for.
    platforms : list of TrialMeasurement, optional
        Earlier measurements of the same platform signals, whose platform sinusoids and lock
        decisions are re-used (a bootstrap replicate is conditional on the data's locks).
        Such a replicate's CoP is not searched for its own frequency (its trials' f_cop_hz
        and rho_max are NaN), its evaluation leaves out the model's own lock test (f_model_hz,
        rho_model and model_locked are NaN, NaN and False, `evaluate_model`), and with
        method "nls" its identification has no noise model: no interval is computed from
        them.

    Returns
    -------
    SubjectEstimate
    """
    options = options or FitOptions()
    if not data.trials:
        raise PllswayInputError(f"subject {data.subject!r} has no trial to fit")
    if platforms is None:  # the data's (a replicate's trials are simulated, never copies)
        check_distinct_recordings(data)
    data = toes_up(data)  # one tilt convention for every subject
    unit = data.platform_unit
    known = [None] * len(data.trials) if platforms is None else [
        _known_platform(m) for m in platforms]
    measurements: list[TrialMeasurement] = [
        measure_trial(t.platform, t.cop, data.fs, name=t.name, cop_band=options.cop_band,
                      platform_band=options.platform_band, lock=options.lock,
                      precision=options.precision, platform_sinusoid=k,
                      cop_search=platforms is None)
        for t, k in zip(data.trials, known)
    ]
    noise = None
    if platforms is None:
        noise = _sway_noise(data)
        measurements = _lock_tested(measurements, data, options, noise)
    else:  # a bootstrap replicate keeps the data's lock decisions (conditional bootstrap)
        measurements = [replace(m, locked=k.locked, lock_p=k.lock_p)
                        for m, k in zip(measurements, platforms)]
    lo, hi = options.cop_band
    notes = list(data.notes) + [
        f"trial {m.name}: the platform frequency {m.f_platform_hz:.4g} Hz lies outside the "
        f"CoP search band {lo:g}-{hi:g} Hz, so it cannot lock; widen `cop_band`"
        for m in measurements if not lo <= m.f_platform_hz <= hi]
    if platforms is None:  # the data's, not a replicate's
        notes += gain_unit_warnings(measurements, unit)
    if data.tilt_convention == "unknown":
        notes.append("tilting platform with an unknown sign convention (subject.toml "
                     "tilt_convention): theta, and so tau_d, are defined only up to 180 deg; "
                     "the PLL model was made for a translating platform")
    idn = _identify(measurements, data, options, replicate=platforms is not None)
    model = idn.model
    evaluation = None
    if model is not None:
        evaluation = evaluate_model(
            model, [t.platform for t in data.trials], measurements, cop_band=options.cop_band,
            lock=options.lock, steady_state_fraction=options.steady_state_fraction,
            model_lock=platforms is None)  # a replicate's intervals need E_theta, E_a only
    adequacy = (_adequacy(idn, measurements, evaluation, options, noise)
                if platforms is None else None)
    return SubjectEstimate(subject=data.subject, fs=data.fs, identification=idn,
                      measurements=measurements, evaluation=evaluation, options=options,
                      platform_unit=unit, notes=notes, adequacy=adequacy,
                      tilt_convention=data.tilt_convention, identity=dict(data.identity),
                      covariates=dict(data.covariates))
