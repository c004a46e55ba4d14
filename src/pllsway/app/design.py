"""Designing an experiment, the Python API: predicted precision and optimised protocols.

``pllsway.predict_precision(protocol, model)`` says what the trials of a protocol will
determine of a subject's model before they are run; ``pllsway.optimize_protocol`` gives
the trials that determine it best within a platform's limits; ``pllsway.prior_from_quiet``
builds the models to design for from a quiet-standing record when no fit exists yet.
docs/design.md has the observation model, the criterion and the validation by simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..defaults import DEFAULT_COP_BAND_HZ
from ..errors import PllswayInputError
from ..io.fit_files import read_model_json
from ..io.protocol import protocol_from_frame, read_protocol
from ..model.pll import PLLModel
from ..signal.spectrum import STIMULUS_BAND_HZ
from ..study.optimal import DEFAULT_TARGETS, optimize
from ..study.precision import PRECISION_KEYS, PredictedPrecision, Protocol, predict
from ..study.prior import Prior, prior_from_quiet

__all__ = ["Precision", "predict_precision", "optimize_protocol", "next_trial", "as_protocol",
           "as_model", "prior_from_quiet", "Prior", "design_report"]

_UNITS = {"tau_d_s": "s", "f_q_hz": "Hz", "A_f": "rad/s per mm", "A_q_mm": "mm",
          "g1": "mm/mm", "g2": "mm per rad/s", "g3": "per rad/s"}


def as_protocol(protocol) -> Protocol:
    """A `Protocol` from a Protocol, a DataFrame (or dict of columns) or a CSV path."""
    if isinstance(protocol, Protocol):
        return protocol
    if isinstance(protocol, (str, Path)):
        return read_protocol(protocol)
    if isinstance(protocol, (pd.DataFrame, dict, list)):
        return protocol_from_frame(protocol)
    raise PllswayInputError(f"protocol={type(protocol).__name__} must be a DataFrame or a "
                            f"CSV path with columns f_hz, amplitude[, duration_s, repeats]",
                            parameter="protocol")


def as_model(model) -> tuple[PLLModel, float | None]:
    """(PLLModel, its fs_hz or None) from a PLLModel, a model.json path or its dict."""
    if isinstance(model, PLLModel):
        return model, None
    if isinstance(model, (str, Path)):
        d, m = read_model_json(model)
        return m, d.get("fs_hz")
    if isinstance(model, dict):
        return PLLModel.from_dict(model), model.get("fs_hz")
    raise PllswayInputError(f"model={type(model).__name__} must be a PLLModel, a model.json "
                            f"path or a dict of its keys", parameter="model")


@dataclass(frozen=True)
class Precision:
    """Predicted precision of a protocol (`predict_precision`).

    Attributes
    ----------
    result : PredictedPrecision
        The numbers (`pllsway.study.precision`).
    """

    result: PredictedPrecision

    @property
    def table(self) -> pd.DataFrame:
        """Per parameter key: value, bias (where the fit converges minus the value: tau_d,
        F_q, A_f), sd, half_width_95, determined, unit, reason."""
        r = self.result
        hw = r.half_width_95
        rows = [{"key": k, "value": r.values[k], "bias": r.bias.get(k, float("nan")),
                 "sd": r.sd[k], "half_width_95": hw[k],
                 "determined": bool(r.determined[k]), "unit": _UNITS[k],
                 "reason": r.reasons.get(k, "")} for k in r.keys]
        return pd.DataFrame(rows).set_index("key")

    @property
    def correlation(self) -> pd.DataFrame:
        """Predicted correlation of the estimates."""
        return pd.DataFrame(self.result.correlation, index=list(PRECISION_KEYS),
                            columns=list(PRECISION_KEYS))

    @property
    def trials(self) -> pd.DataFrame:
        """Per trial row: f_hz, amplitude, duration_s, repeats, lambda, inside_hold_in,
        p_lock, B_mm, theta_deg, phase_sd_deg."""
        return pd.DataFrame(self.result.trials)

    @property
    def adequacy_power(self) -> float | None:
        """Predicted power of the comparison with a linear system (None: cannot be made)."""
        return self.result.adequacy_power

    def to_dict(self) -> dict:
        """Plain dictionary (model.json's ``design_precision``)."""
        return self.result.to_dict()

    def summary(self) -> str:
        """What the protocol will determine, as text."""
        r = self.result
        lines = [f"Predicted precision: {sum(t['repeats'] for t in r.trials)} trials, "
                 f"{r.platform_time_s:g} s of platform motion, {r.expected_locked:.1f} "
                 f"expected to lock", ""]
        lines.append(f"{'parameter':<10} {'value':>10} {'+-95%':>10} {'unit':<14} determined")
        hw = r.half_width_95
        for k in r.keys:
            lines.append(f"{k:<10} {r.values[k]:>10.4g} {hw[k]:>10.3g} {_UNITS[k]:<14} "
                         f"{'yes' if r.determined[k] else 'no: ' + r.reasons.get(k, '')}")
        power = ("cannot be made: " + r.adequacy_reason if r.adequacy_power is None
                 else f"{100 * r.adequacy_power:.0f} % ({r.adequacy_reason})")
        lines += ["", f"Power to tell the PLL from a linear system: {power}"]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.summary()

    def _repr_html_(self) -> str:
        return f"<pre>{self.summary()}</pre>" + self.table.to_html()


def predict_precision(protocol, model, *, fs: float | None = None, quiet_s: float = 60.0,
                      cop_band=DEFAULT_COP_BAND_HZ, lock_draws: int = 20, seed: int = 0,
                      power_sets: int = 100) -> Precision:
    """Predicted precision of the default fit (method "nls") of `model` on `protocol`.

    Parameters
    ----------
    protocol : DataFrame, dict, str or Path
        Columns f_hz (Hz), amplitude (mm, deg for a tilt), optional duration_s (default
        60 s) and repeats (default 1); or a CSV file of them.
    model : PLLModel, dict or str or Path
        The subject's model (with its AR noise model and g): a model.json path, its
        dictionary, or a PLLModel.
    fs : float, optional
        Sampling rate of the recordings, Hz (default: the model.json's fs_hz, else 100).
    quiet_s : float, optional
        Length of the quiet-standing record, s.
    cop_band : (float, float), optional
        The fit's CoP search band, Hz.
    lock_draws : int, optional
        Noisy simulations per trial for its chance of locking (0: the exact amplitude test).
    seed : int, optional
        Seed of those simulations.
    power_sets : int, optional
        Simulated phase sets for the power of the adequacy comparison (each runs the
        comparison: about 30 ms; 0 leaves the power out).

    Returns
    -------
    Precision

    Examples
    --------
    >>> import pllsway
    >>> noise = {"ar_coeffs": [-1.895, 0.8955], "ar_sigma2_mm2": 0.000418}  # 2 mm, drifting
    >>> m = dict(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.6, phi_q_rad=0.0, tau_f_s=0.8,
    ...          A_f=8.0, g=[1.5, 0.0, 0.25], **noise)
    >>> p = pllsway.predict_precision({"f_hz": [0.1, 0.2, 0.4], "amplitude": [1, 1, 1]},
    ...                               m, lock_draws=0, power_sets=0)
    >>> bool(p.table.loc[["tau_d_s", "f_q_hz", "A_f"], "determined"].any())
    False
    """
    proto = as_protocol(protocol)
    m, model_fs = as_model(model)
    fs = float(fs or model_fs or 100.0)
    return Precision(predict(proto, m, fs=fs, quiet_s=quiet_s, cop_band=tuple(cop_band),
                             lock_draws=int(lock_draws), seed=int(seed),
                             power_sets=int(power_sets)))


def _targets(targets) -> dict | None:
    """{key: (half-width, relative)} from {key: number} (A_f and A_q_mm relative: 0.1 is
    10 %)."""
    if targets is None:
        return None
    out = {}
    for k, v in dict(targets).items():
        if k not in DEFAULT_TARGETS:
            raise PllswayInputError(f"targets key {k!r} unknown; use {', '.join(DEFAULT_TARGETS)}",
                                    parameter="targets")
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
            raise PllswayInputError(f"targets[{k!r}]={v!r} must be a positive number",
                                    parameter="targets")
        out[k] = (float(v), DEFAULT_TARGETS[k][1])
    return out


def optimize_protocol(model_or_prior, *, trials: int = 6, duration_s: float = 60.0,
                      max_amplitude: float, min_amplitude: float | None = None,
                      band=STIMULUS_BAND_HZ, targets=None, fs: float | None = None,
                      quiet_s: float = 60.0) -> pd.DataFrame:
    """The protocol whose trials minimise the predicted 95 % half-widths (A-optimal in
    target units, `pllsway.study.optimal`).

    Parameters
    ----------
    model_or_prior : PLLModel, dict, str, Path or Prior
        A fitted model (model.json path, dict, PLLModel), or a `Prior`
        (`prior_from_quiet`) when no fit exists yet.
    trials : int
        Trials (with `targets`: the most allowed).
    duration_s : float
        Length of each trial, s.
    max_amplitude, min_amplitude : float
        The platform's amplitude limits, mm (deg for a tilt); min defaults to max / 4.
    band : (float, float)
        Platform frequencies allowed, Hz.
    targets : dict, optional
        {key: 95 % half-width}, e.g. ``{"tau_d_s": 0.01, "f_q_hz": 0.01, "A_f": 0.1}`` (A_f
        and A_q_mm relative): the fewest trials that reach them.

    Returns
    -------
    DataFrame
        Columns f_hz, amplitude, duration_s, repeats; ``attrs`` holds the criterion and
        whether the targets are met (``met``).
    """
    if isinstance(model_or_prior, Prior):
        models, model_fs = list(model_or_prior.models), None
    else:
        m, model_fs = as_model(model_or_prior)
        models = [m]
    if type(trials) is not int or trials < 3:
        raise PllswayInputError(f"trials={trials!r} must be a whole number >= 3 (three phase "
                                f"parameters)", parameter="trials")
    opt = optimize(models, trials=trials, duration_s=float(duration_s),
                   max_amplitude=float(max_amplitude), min_amplitude=min_amplitude,
                   band=tuple(band), targets=_targets(targets),
                   fs=float(fs or model_fs or 100.0), quiet_s=quiet_s)
    df = pd.DataFrame(opt.protocol.rows())
    df.attrs.update(criterion=float(opt.criterion), met=bool(opt.met))
    return df


def protocol_frame(protocol: Protocol) -> pd.DataFrame:
    """A protocol as the DataFrame `optimize_protocol` returns."""
    return pd.DataFrame(protocol.rows())

def _paper_kind(quiet, fs, f_q: float) -> Protocol:
    """Four trials near F_q at amplitudes near 1 mm, the two largest quiet-standing PSD peaks
    among them: the kind of design the paper ran (its Methods A)."""
    from ..signal.spectrum import psd_peaks

    try:
        peaks = list(psd_peaks(np.asarray(quiet, float), fs, n_peaks=2)[0])
    except ValueError:
        peaks = []
    f = (peaks + [f_q - 0.05, f_q + 0.05, f_q - 0.1, f_q + 0.1])[:4]
    return Protocol.from_trials(f, [1.0, 1.2, 0.8, 1.0])


def _spread(models, amplitudes) -> Protocol:
    from ..study.design import suggest_stimuli

    f_q = float(np.median([m.f_q_hz for m in models]))
    a_f = float(np.exp(np.median([np.log(m.A_f) for m in models])))
    rows = suggest_stimuli(f_q, a_f, amplitudes=amplitudes)
    return Protocol.from_trials([r["f_hz"] for r in rows], [r["amplitude"] for r in rows])


def _judged(name: str, proto: Protocol, models, fs: float) -> str:
    """One line: the protocol's median predicted half-widths over the models."""
    # the power from the first model only (it simulates the comparison: seconds a model)
    preds = [predict(proto, m, fs=fs, lock_draws=0, power_sets=20 if i == 0 else 0)
             for i, m in enumerate(models)]
    hw = {k: float(np.median([p.half_width_95[k] for p in preds])) for k in PRECISION_KEYS}
    det = {k: np.mean([p.determined[k] for p in preds]) >= 0.5 for k in PRECISION_KEYS}
    power = [p.adequacy_power for p in preds if p.adequacy_power is not None]

    def cell(k, scale, unit):
        return f"{hw[k] * scale:9.3g}{unit}{'' if det[k] else '*'}"

    a_f = float(np.median([m.A_f for m in models]))
    return (f"{name:<10} {proto.n_trials:>6} {proto.platform_time_s:>7.0f} "
            f"{cell('tau_d_s', 1e3, ' ms')} {cell('f_q_hz', 1.0, ' Hz')} "
            f"{hw['A_f'] / a_f * 100:8.0f} %{'' if det['A_f'] else '*'} "
            f"{'g' if det['g1'] and det['g3'] else '-':>3} "
            f"{(f'{100 * np.median(power):.0f} %' if power else 'none'):>6}")


def design_report(quiet, fs: float, *, model=None, trials: int = 6, duration_s: float = 60.0,
                  max_amplitude: float = 2.0, min_amplitude: float | None = None,
                  protocol=None) -> tuple[str, str]:
    """What `pllsway design` prints, and the optimised protocol's CSV text.

    The paper's kind of design, the spread rule and the optimised protocol (and `protocol`
    when given), each with its predicted 95 % half-widths of tau_d, F_q and A_f (the median
    over the prior's models when no `model` is given), whether g is determined and the
    power of the adequacy comparison.
    """
    from ..fit.quiet import analyse_quiet
    from ..io.protocol import protocol_text

    yours = None if protocol is None else as_protocol(protocol)  # refused before any work
    if model is not None:
        m, model_fs = as_model(model)
        source = f"the model {model}"
        if m.noise is None:  # a model without a noise model: the quiet record's
            q = analyse_quiet(np.asarray(quiet, float), fs)
            m = PLLModel.from_dict({**m.to_dict(), "ar_coeffs": list(q.ar_coeffs),
                                    "ar_sigma2_mm2": q.ar_sigma2_mm2})
            source += " with the quiet record's noise model"
        models, fs_design = [m], float(model_fs or fs)
    else:
        prior = prior_from_quiet(quiet, fs)
        models, fs_design, source = list(prior.models), float(fs), prior.source
    lo = max_amplitude / 4 if min_amplitude is None else min_amplitude
    opt = optimize(models, trials=trials, duration_s=duration_s, max_amplitude=max_amplitude,
                   min_amplitude=lo, fs=fs_design)
    designs = {"paper": _paper_kind(quiet, fs, float(np.median([m.f_q_hz for m in models]))),
               "spread": _spread(models, (lo, max_amplitude)), "optimised": opt.protocol}
    if yours is not None:
        designs["yours"] = yours
    lines = [f"Designed for {source}.", "Predicted 95 % half-widths (* : not determined); "
             "power: the chance that the fit tells the PLL from a linear system", "",
             f"{'design':<10} {'trials':>6} {'time s':>7} {'tau_d':>12} {'F_q':>12} "
             f"{'A_f':>10} {'g':>3} {'power':>6}"]
    lines += [_judged(name, p, models, fs_design) for name, p in designs.items()]
    lines += ["", "optimised protocol (A-optimal in target units, docs/design.md):",
              protocol_text(opt.protocol).rstrip()]
    return "\n".join(lines), protocol_text(opt.protocol)


#: The phase parameters, which `next_trial` judges by default
PHASE_KEYS = ("tau_d_s", "f_q_hz", "A_f")
#: Keys `next_trial` says the stop in, with their units: ms, Hz, %.
_STOP_UNITS = {"tau_d_s": ("tau_d", 1e3, " ms"), "f_q_hz": ("F_q", 1.0, " Hz"),
               "A_f": ("A_f", None, " %")}


def _fitted_model(fit, data) -> PLLModel | None:
    """The fitted model when the fit determined every parameter the prediction needs."""
    r = fit.record
    keys = ("tau_d_s", "f_q_hz", "A_q_mm", "A_f", "g")
    if any(r.get(k) is None for k in keys) or not r.get("ar_coeffs"):
        return None
    d = {k: r[k] for k in ("tau_d_s", "f_q_hz", "A_q_mm", "phi_q_rad", "tau_f_s", "A_f", "g",
                           "ar_coeffs", "ar_sigma2_mm2")}
    d["phi_q_rad"] = d["phi_q_rad"] or 0.0
    return PLLModel.from_dict(d)


def _stop_text(hw: dict, model: PLLModel) -> str:
    parts = []
    for k, (name, scale, unit) in _STOP_UNITS.items():
        v = hw[k] * scale if scale else 100 * hw[k] / model.A_f
        parts.append(f"{name} +-{v:.3g}{unit}")
    return ", ".join(parts)


def next_trial(subject, prior=None, *, targets=None, max_amplitude: float = 2.0,
               min_amplitude: float | None = None, band=STIMULUS_BAND_HZ,
               duration_s: float = 60.0) -> dict:
    """The next trial to run on a subject, or a stop when the targets are met.

    One trial at a time, this rule needs more trials than a protocol optimised as a whole
    (docs/design.md: twelve against six on the validation subject): design the session
    with `optimize_protocol`, and use this to check the targets and to replace a trial
    that did not lock.

    The trials recorded so far are fitted (method "nls"); their predicted precision at the
    fitted model (`predict_precision`, the observed locks counted as they are) is judged by
    `targets`. Where they are not met, the candidate trial that lowers the criterion of
    `optimize_protocol` most is proposed. Where the fit does not determine the model yet,
    the proposal is made for `prior` (default: `prior_from_quiet` of the subject's quiet
    record), for the trials added to those done.

    Parameters
    ----------
    subject : SubjectData or path-like
        The subject's records so far (a cohort subject folder).
    prior : Prior, optional
    targets : dict, optional
        {key: 95 % half-width}, as `optimize_protocol` (default: 10 ms, 0.01 Hz, 10 % for
        tau_d, F_q and A_f).
    max_amplitude, min_amplitude, band, duration_s
        The platform's limits and the next trial's length, as `optimize_protocol`.

    Returns
    -------
    dict
        ``{"stop": True, "reason": "stop: tau_d +-8 ms, ..."}`` or ``{"stop": False,
        "f_hz", "amplitude", "duration_s", "reason", "half_widths_after"}``; both with
        ``"half_widths"`` of the trials so far (None where no model is fitted yet).
    """
    from ..fit.data import SubjectData
    from ..io.cohort_folder import read_subject
    from ..study.optimal import best_addition, targets_met
    from ..study.precision import covariance_of, half_widths, quiet_variance, trial_responses
    from .fitting import fit_subject

    data = subject if isinstance(subject, SubjectData) else read_subject(Path(subject))
    fit = fit_subject(data, "nls")
    judged = _targets(targets) or {k: DEFAULT_TARGETS[k] for k in PHASE_KEYS}
    trials = fit.trials
    amp_col = [c for c in trials.columns if c.startswith("A_platform_")][0]
    durations = [t.cop.size / data.fs for t in data.trials]
    done = Protocol.from_trials(trials["f_platform_hz"].to_numpy(float),
                                trials[amp_col].to_numpy(float), durations)
    locked = trials["locked"].astype(bool).to_numpy(float)
    model = _fitted_model(fit, data)
    current = None
    if model is not None:
        cov, _ = covariance_of(trial_responses(done, model, fs=data.fs), locked, model,
                               quiet_variance(model, data.fs, data.quiet.size / data.fs
                                              if data.quiet is not None else 60.0))
        current = half_widths(cov)
        if targets_met(cov, model, judged):
            return {"stop": True, "reason": "stop: " + _stop_text(current, model),
                    "half_widths": current}
    models = [model] if model is not None else list(
        (prior or prior_from_quiet(data.quiet, data.fs)).models)
    adds = [best_addition(m, done, locked, duration_s=duration_s, max_amplitude=max_amplitude,
                          min_amplitude=min_amplitude, band=tuple(band), targets=judged,
                          fs=data.fs) for m in models]
    # over a prior: the proposal most models agree on (the median frequency and amplitude)
    f = float(np.median([a.f_hz for a in adds]))
    amp = float(np.median([a.amplitude for a in adds]))
    basis = "the fit of the trials so far" if model is not None else "the prior"
    return {"stop": False, "f_hz": f, "amplitude": amp, "duration_s": float(duration_s),
            "reason": f"next: {f:.3g} Hz at {amp:.3g} (for {basis}); targets not met yet",
            "half_widths": current, "half_widths_after": adds[0].half_widths_after}
