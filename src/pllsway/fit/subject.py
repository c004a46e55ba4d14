"""Subjects and cohorts: fit one subject end to end, build the paper's Table I.

This module holds the data containers the readers fill (`SubjectData`, `TrialData`), the
per-subject pipeline (measure every trial, identify, evaluate) and the cohort table with
its mean and standard-deviation rows. It works on arrays only; reading and writing files
is the job of `pllsway.io`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import PllswayInputError
from .._version import __version__
from .bootstrap import CI_KEYS, CI_METHODS, bootstrap_subject
from .evaluate import DEFAULT_STEADY_STATE_FRACTION, Evaluation, evaluate_model
from .paper import Identification, PaperOptions, identify_paper
from .lock import lock_pvalue
from .nls import NLSOptions, identify_nls
from ..signal.noise import fit_ar
from ..signal.sinusoids import DEFAULT_COP_BAND_HZ, DEFAULT_PLATFORM_BAND_HZ, Sinusoid
from .measure import LockCriterion, TrialMeasurement, measure_trial

__all__ = ["TrialData", "SubjectData", "FitOptions", "SubjectFit", "fit_subject",
           "cohort_table", "table_with_summary", "table_row_from_model", "TABLE_COLUMNS",
           "TRIAL_COLUMNS", "METHODS", "trial_columns", "table_columns", "PLATFORM_UNITS"]

METHODS = ("paper", "nls")
LOCK_TESTS = ("paper", "pvalue")

#: Columns of table.csv (CONTRACT.md), the paper's Table I.
TABLE_COLUMNS = ("subject", "tau_d_s", "f_q_hz", "A_q_mm", "tau_f_s", "A_f", "lock_pct",
                 "E_theta_deg", "E_a_mm")

#: Columns of trials.csv (CONTRACT.md first, then extras), for a translating platform.
TRIAL_COLUMNS = ("trial", "f_platform_hz", "A_platform_mm", "phi_platform_rad", "f_cop_hz",
                 "rho_max", "locked", "theta_deg", "B_mm", "theta_model_deg", "B_model_mm",
                 "lambda", "rho_platform", "f_model_hz", "rho_model", "model_locked",
                 "lock_p", "theta_ls_deg", "theta_model_lo_deg", "theta_model_hi_deg")

#: Table I columns that get a bootstrap interval (extra columns KEY_lo, KEY_hi with --ci).
CI_COLUMNS_OF = ("tau_d_s", "f_q_hz", "A_q_mm", "A_f", "E_theta_deg", "E_a_mm")


def table_columns(rows) -> tuple:
    """table.csv columns: CONTRACT.md's, then interval columns when any row has them."""
    extra = [f"{k}_{e}" for k in CI_COLUMNS_OF for e in ("lo", "hi")
             if any(f"{k}_{e}" in r for r in rows)]
    return TABLE_COLUMNS + tuple(extra)


#: Platform units: translation in mm, tilt in deg (CONTRACT.md).
PLATFORM_UNITS = ("mm", "deg")


def trial_columns(platform_unit: str = "mm") -> tuple:
    """trials.csv columns; a tilting platform has ``A_platform_deg`` for ``A_platform_mm``."""
    return tuple(c.replace("A_platform_mm", f"A_platform_{platform_unit}")
                 for c in TRIAL_COLUMNS)


@dataclass(frozen=True)
class TrialData:
    """One sinusoidal trial: platform and CoP samples on one clock.

    Attributes
    ----------
    name : str
        Trial name (``trial_<name>.csv``).
    platform : ndarray
        Platform displacement, mm.
    cop : ndarray
        AP CoP, mm.
    platform_unit : str
        "mm" (translation) or "deg" (tilt); a tilt model's A_f is in rad/s per deg.
    """

    name: str
    platform: np.ndarray
    cop: np.ndarray
    platform_unit: str = "mm"


@dataclass(frozen=True)
class SubjectData:
    """Everything recorded for one subject.

    Attributes
    ----------
    subject : str
        Subject id (folder name).
    fs : float
        Sampling rate shared by all records, Hz.
    quiet : ndarray or None
        Quiet-standing CoP, mm (None when the subject has no quiet.csv).
    trials : tuple of TrialData
    metadata : dict
        Contents of subject.toml.
    notes : tuple of str
        What the reader noticed (dropped trials, interpolated gaps), carried into the
        fit's warnings.
    """

    subject: str
    fs: float
    quiet: np.ndarray | None
    trials: tuple
    metadata: dict = field(default_factory=dict)
    notes: tuple = ()

    @property
    def platform_unit(self) -> str:
        """The platform unit shared by all trials ("mm" or "deg")."""
        units = sorted({t.platform_unit for t in self.trials}) or ["mm"]
        if len(units) > 1 or units[0] not in PLATFORM_UNITS:
            raise PllswayInputError(f"subject {self.subject!r}: trials mix platform units "
                                    f"{units}; one subject needs one unit (mm or deg)")
        return units[0]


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
    lock_test : {"paper", "pvalue"} or None
        Lock criterion (None: "paper" for method "paper", "pvalue" for "nls").
    lock_alpha : float
        p-value below which a trial counts as locked (lock_test "pvalue").
    surrogates : int
        0 (default): lock_p from the exact null distribution (`pllsway.lock`); K > 0: from
        K surrogate records per trial instead.
    seed : int
        Seed of the surrogates and the bootstrap.
    replicates, level
        Bootstrap replicates (0: no intervals) and the intervals' coverage.
    ci_method : {"percentile", "bc"}
        Percentile intervals (default) or bias-corrected ones (`pllsway.bootstrap`).
    """

    method: str = "paper"
    cop_band: tuple = DEFAULT_COP_BAND_HZ
    platform_band: tuple = DEFAULT_PLATFORM_BAND_HZ
    lock: LockCriterion = field(default_factory=LockCriterion)
    paper: PaperOptions = field(default_factory=PaperOptions)
    precision: float = 1e-4
    steady_state_fraction: float = DEFAULT_STEADY_STATE_FRACTION
    nls: NLSOptions = field(default_factory=NLSOptions)
    lock_test: str | None = None
    lock_alpha: float = 0.05
    surrogates: int = 0
    seed: int = 0
    replicates: int = 0
    level: float = 0.95
    ci_method: str = "percentile"

    def __post_init__(self):
        if self.method not in METHODS:
            raise PllswayInputError(f"method={self.method!r} must be one of {METHODS}")
        if self.lock_test is None:  # the paper's criterion for the paper's method
            object.__setattr__(self, "lock_test", "paper" if self.method == "paper"
                               else "pvalue")
        if self.lock_test not in LOCK_TESTS:
            raise PllswayInputError(f"lock_test={self.lock_test!r} must be one of {LOCK_TESTS}")
        if self.ci_method not in CI_METHODS:
            raise PllswayInputError(f"--ci-method {self.ci_method!r} must be one of "
                                    f"{', '.join(CI_METHODS)}")
        if self.surrogates < 0:
            raise PllswayInputError(f"--lock-surrogates {self.surrogates} must be >= 0")
        if not 0 < self.lock_alpha < 1:
            raise PllswayInputError(f"--lock-alpha {self.lock_alpha:g} must lie in (0, 1)")
        if self.replicates and (self.replicates < 2 or not 0 < self.level < 1):
            raise PllswayInputError(f"--replicates {self.replicates} must be >= 2 and "
                                    f"--level {self.level:g} in (0, 1)")
        for name in ("cop_band", "platform_band"):
            lo, hi = (float(x) for x in getattr(self, name))
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
                flag = "--" + name.replace("_", "-")
                raise PllswayInputError(f"{flag} {lo:g} {hi:g}: need 0 < LO < HI (Hz)")
        if not 0 < self.steady_state_fraction <= 1:
            raise PllswayInputError(
                f"steady_state_fraction={self.steady_state_fraction!r} must lie in (0, 1]")

    def to_dict(self) -> dict:
        """Plain dictionary for model.json."""
        return {
            "method": self.method,
            "cop_band_hz": [float(x) for x in self.cop_band],
            "platform_band_hz": [float(x) for x in self.platform_band],
            "lock_rho_threshold": float(self.lock.rho_threshold),
            "lock_freq_tolerance_factor": float(self.lock.freq_tolerance_factor),
            "theta_m_rad": float(self.paper.theta_m_rad),
            "min_amplitude_mm": float(self.paper.min_amplitude_mm),
            "ar_order": self.paper.ar_order,
            "max_ar_order": int(self.paper.max_ar_order),
            "precision_hz": float(self.precision),
            "steady_state_fraction": float(self.steady_state_fraction),
            "lock_test": self.lock_test, "lock_alpha": float(self.lock_alpha),
            "lock_null": "exact" if not self.surrogates else "surrogates",
            "lock_surrogates": int(self.surrogates), "seed": int(self.seed),
            "nls": self.nls.to_dict(), "bootstrap_replicates": int(self.replicates),
            "ci_level": float(self.level), "ci_method": self.ci_method,
        }


def _none_or_float(x):
    return None if x is None or not np.isfinite(x) else float(x)


@dataclass(frozen=True)
class SubjectFit:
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
        Bootstrap intervals, when asked for.
    """

    subject: str
    fs: float
    identification: Identification
    measurements: list
    evaluation: Evaluation | None
    options: FitOptions
    platform_unit: str = "mm"
    notes: list = field(default_factory=list)
    ci: object = None

    @property
    def warnings(self) -> list:
        """Data notes, then the identification's warnings."""
        return list(self.notes) + list(self.identification.warnings)

    @property
    def trial_columns(self) -> tuple:
        """Columns of this subject's trials.csv."""
        return trial_columns(self.platform_unit)

    def model_dict(self) -> dict:
        """Contents of model.json (CONTRACT.md keys first, then extras)."""
        idn = self.identification
        ev = self.evaluation
        noise = idn.noise
        return {
            "subject": self.subject,
            "fs_hz": float(self.fs),
            "method": idn.method,
            "tau_d_s": _none_or_float(idn.tau_d_s),
            "f_q_hz": _none_or_float(idn.f_q_hz),
            "A_q_mm": _none_or_float(idn.A_q_mm),
            "phi_q_rad": _none_or_float(idn.phi_q_rad),
            "tau_f_s": _none_or_float(idn.tau_f_s),
            "A_f": _none_or_float(idn.A_f),
            "g": None if idn.g is None else [float(x) for x in idn.g],
            "ar_coeffs": [] if noise is None else [float(a) for a in noise.coeffs],
            "ar_sigma2_mm2": None if noise is None else float(noise.sigma2),
            "n_trials": int(idn.n_trials),
            "n_locked": int(idn.n_locked),
            "warnings": self.warnings,
            "platform_unit": self.platform_unit,
            "A_f_unit": f"rad/s per {self.platform_unit}",
            "lock_pct": float(ev.lock_pct) if ev else self.lock_pct,
            "E_theta_deg": _none_or_float(ev.E_theta_deg) if ev else None,
            "E_a_mm": _none_or_float(ev.E_a_mm) if ev else None,
            "details": {k: _none_or_float(v) if isinstance(v, float) else v
                        for k, v in sorted(idn.details.items())},
            "options": self.options.to_dict(),
            "ci": self.ci.to_dict() if self.ci is not None else None,
            "pllsway_version": __version__,
        }

    @property
    def lock_pct(self) -> float:
        """Percentage of trials phase locked in the data."""
        m = self.measurements
        return 100.0 * sum(t.locked for t in m) / max(1, len(m))

    def trial_rows(self) -> list:
        """Rows of trials.csv, one dict per trial."""
        idn = self.identification
        model_rows = self.evaluation.trials if self.evaluation else [None] * len(self.measurements)
        rows = []
        for i, (m, r) in enumerate(zip(self.measurements, model_rows)):
            lam = float("nan")
            if idn.f_q_hz is not None and idn.A_f is not None:
                lam = 2 * (m.omega - 2 * np.pi * idn.f_q_hz) / (m.A_platform_mm * idn.A_f)
            rows.append({
                "trial": m.name, "f_platform_hz": m.f_platform_hz,
                f"A_platform_{self.platform_unit}": m.A_platform_mm,
                "phi_platform_rad": m.phi_platform_rad,
                "f_cop_hz": m.f_cop_hz, "rho_max": m.rho_max, "locked": m.locked,
                "theta_deg": m.theta_deg,
                "B_mm": m.B_mm,
                "theta_model_deg": r.theta_model_deg if r else float("nan"),
                "B_model_mm": r.B_model_mm if r else float("nan"),
                "lambda": lam, "rho_platform": m.rho_platform,
                "f_model_hz": r.f_model_hz if r else float("nan"),
                "rho_model": r.rho_model if r else float("nan"),
                "model_locked": r.model_locked if r else False,
                "lock_p": m.lock_p, "theta_ls_deg": float(np.degrees(m.theta_ls_rad)),
                **self._trial_ci(i),
            })
        return rows

    def _trial_ci(self, i: int) -> dict:
        iv = self.ci.intervals.get(f"theta_model_deg[{i}]") if self.ci is not None else None
        return {"theta_model_lo_deg": iv[0] if iv else float("nan"),
                "theta_model_hi_deg": iv[1] if iv else float("nan")}

    def table_row(self) -> dict:
        """This subject's row of table.csv."""
        idn = self.identification
        ev = self.evaluation
        nan = float("nan")

        def val(x):
            return nan if x is None else float(x)

        row = {
            "subject": self.subject, "tau_d_s": val(idn.tau_d_s), "f_q_hz": val(idn.f_q_hz),
            "A_q_mm": val(idn.A_q_mm), "tau_f_s": val(idn.tau_f_s), "A_f": val(idn.A_f),
            "lock_pct": self.lock_pct,
            "E_theta_deg": ev.E_theta_deg if ev else nan,
            "E_a_mm": ev.E_a_mm if ev else nan,
        }
        if self.ci is not None:
            for key in CI_COLUMNS_OF:
                iv = self.ci.intervals.get(key)
                row[f"{key}_lo"], row[f"{key}_hi"] = (iv if iv else (nan, nan))
        return row


def _lock_pvalues(measurements, data, options):
    """lock_p of every trial against the AR model of the whole quiet record (`pllsway.lock`).

    With the p-value test, locked means: the CoP's own frequency matches the platform's (the
    paper's frequency criterion: the oscillator follows the platform) and lock_p < alpha
    (the component is beyond the subject's noise), in place of the paper's rho_max > 0.2.
    """
    if data.quiet is None:
        return measurements
    noise = fit_ar(data.quiet - data.quiet.mean(), "aic")
    lo, hi = options.cop_band
    out = []
    for i, (m, t) in enumerate(zip(measurements, data.trials)):
        p = lock_pvalue(t.cop, data.fs, m.f_platform_hz, noise,
                        n_surrogates=options.surrogates or None, rng=np.random.default_rng(
                            [options.seed, 7919, i]))
        locked = m.locked
        if options.lock_test == "pvalue":
            same_f = abs(m.f_platform_hz - m.f_cop_hz) < options.lock.tolerance_hz(data.fs, m.n)
            locked = bool(p < options.lock_alpha and same_f and lo <= m.f_platform_hz <= hi)
        out.append(replace(m, lock_p=p, locked=locked))
    return out


def _identify(measurements, data, options) -> Identification:
    if options.method == "nls":
        nls = options.nls
        if nls.ar_order != options.paper.ar_order:
            nls = replace(nls, ar_order=options.paper.ar_order)
        return identify_nls(measurements, data.quiet, data.fs, options=nls,
                            platforms=[t.platform for t in data.trials])
    return identify_paper(measurements, data.quiet, data.fs, options=options.paper)


def fit_subject(data: SubjectData, options: FitOptions | None = None, *, platforms=None,
                progress=None) -> SubjectFit:
    """Measure, identify and evaluate one subject (and bootstrap it when asked).

    Parameters
    ----------
    data : SubjectData
    options : FitOptions, optional
    platforms : list of TrialMeasurement, optional
        Earlier measurements of the same platform signals, whose platform sinusoids and lock
        decisions are re-used (a bootstrap replicate is conditional on the data's locks).
    progress : callable, optional
        Wraps the bootstrap's replicate range (a progress bar).

    Returns
    -------
    SubjectFit
    """
    options = options or FitOptions()
    if not data.trials:
        raise PllswayInputError(f"subject {data.subject!r} has no trial to fit")
    unit = data.platform_unit
    known = [None] * len(data.trials) if platforms is None else [
        Sinusoid(freq=m.f_platform_hz, amplitude=m.A_platform_mm, phase=m.phi_platform_rad,
                 rho=m.rho_platform, lag=0, snr_db=float("nan"), fs=m.fs, n=m.n)
        for m in platforms]
    measurements: list[TrialMeasurement] = [
        measure_trial(t.platform, t.cop, data.fs, name=t.name, cop_band=options.cop_band,
                      platform_band=options.platform_band, lock=options.lock,
                      precision=options.precision, platform_sinusoid=k)
        for t, k in zip(data.trials, known)
    ]
    if platforms is None:
        measurements = _lock_pvalues(measurements, data, options)
    else:  # a bootstrap replicate keeps the data's lock decisions (conditional bootstrap)
        measurements = [replace(m, locked=k.locked, lock_p=k.lock_p)
                        for m, k in zip(measurements, platforms)]
    lo, hi = options.cop_band
    notes = list(data.notes) + [
        f"trial {m.name}: the platform frequency {m.f_platform_hz:.4g} Hz lies outside the "
        f"CoP search band {lo:g}-{hi:g} Hz, so it cannot lock; widen --cop-band"
        for m in measurements if not lo <= m.f_platform_hz <= hi]
    idn = _identify(measurements, data, options)
    model = idn.model
    evaluation = None
    if model is not None:
        evaluation = evaluate_model(
            model, [t.platform for t in data.trials], measurements, cop_band=options.cop_band,
            lock=options.lock, steady_state_fraction=options.steady_state_fraction)
    fit = SubjectFit(subject=data.subject, fs=data.fs, identification=idn,
                     measurements=measurements, evaluation=evaluation, options=options,
                     platform_unit=unit, notes=notes)
    if options.replicates and platforms is None:
        fit = _with_bootstrap(data, fit, options, progress)
    return fit


def _with_bootstrap(data, fit, options, progress):
    model = fit.identification.model
    if model is None or model.g is None or model.noise is None:
        return replace(fit, notes=fit.notes + [
            "no confidence intervals: the bootstrap needs a model with g, A_q and a noise "
            "model, which this fit did not determine"])
    ci = bootstrap_subject(data, fit, options, replicates=options.replicates,
                           level=options.level, seed=options.seed, fit_fn=fit_subject,
                           progress=progress, method=options.ci_method)
    notes = list(fit.notes)
    bad = max((v for k, v in ci.failures.items() if k in CI_KEYS), default=0)
    if bad > 0.1 * options.replicates:
        notes.append(f"{bad} of {options.replicates} bootstrap replicates left a parameter "
                     f"undetermined: its interval is wide or missing")
    return replace(fit, ci=ci, notes=notes)


def cohort_table(fits: list[SubjectFit]) -> list[dict]:
    """Table I from fitted subjects (see `table_with_summary`)."""
    return table_with_summary([f.table_row() for f in fits])


def table_row_from_model(d: dict) -> dict:
    """A subject's table.csv row rebuilt from its model.json (None becomes NaN)."""
    def val(key):
        v = d.get(key)
        return float("nan") if v is None else float(v)

    row = {"subject": d["subject"], **{c: val(c) for c in TABLE_COLUMNS[1:]}}
    ci = d.get("ci")
    if ci:
        for key in CI_COLUMNS_OF:
            iv = ci.get(key)
            row[f"{key}_lo"] = float("nan") if not iv else float(iv["lower"])
            row[f"{key}_hi"] = float("nan") if not iv else float(iv["upper"])
    return row


def table_with_summary(rows: list[dict]) -> list[dict]:
    """Table I: one row per subject, then a mean row and a standard-deviation row.

    The mean and the (sample, ddof = 1, as the paper's sigma row) standard deviation of
    each column are taken over the subjects for which the value is determined (NaN
    entries are left out).
    """
    rows = list(rows)
    mean = {"subject": "mean"}
    std = {"subject": "std"}
    for col in TABLE_COLUMNS[1:]:  # intervals are per subject: no mean or std of them
        vals = np.array([r[col] for r in rows], dtype=float)
        vals = vals[np.isfinite(vals)]
        mean[col] = float(vals.mean()) if vals.size else float("nan")
        std[col] = float(vals.std(ddof=1)) if vals.size > 1 else float("nan")
    return rows + [mean, std]
