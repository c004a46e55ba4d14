"""What the protocol a subject ran could determine: model.json's ``design_precision``.

After a fit, the protocol that was run (each trial's platform frequency, amplitude and
length) is judged by `pllsway.study.precision.predict` at the fitted model, the trials'
locks counted as observed. Where the fit did not determine the model, it is judged over a
prior (`pllsway.study.prior`: the quiet record's oscillator and noise, population ranges for
the rest), and the record says so. Where tau_d, F_q or A_f are not determined, ``advice``
says what the spread rule at two amplitudes would give instead.
"""

from __future__ import annotations

import numpy as np

from ..errors import PllswayInputError
from ..fit.nls import PHASE_PARAMETERS
from ..model.pll import PLLModel
from .precision import (
    DETERMINED_LIMITS,
    PRECISION_KEYS,
    Protocol,
    covariance_of,
    half_widths,
    limit_of,
    model_values,
    quiet_variance,
    trial_responses,
)

__all__ = ["design_precision_record", "design_extra"]

_NAMES = {"tau_d_s": "tau_d", "f_q_hz": "F_q", "A_f": "A_f"}
#: Models of the prior a record is judged over where the fit is undetermined: enough for a
#: median and a majority, and each costs eight simulations of every trial in every fit
RECORD_PRIOR_DRAWS = 4


def _fitted(idn) -> PLLModel | None:
    m = idn.model
    if m is None or idn.g is None or idn.A_q_mm is None or m.noise is None:
        return None
    return m


def _judge(protocol: Protocol, models, weights, fs: float, quiet_s: float) -> dict:
    """Median half-width and majority 'determined' over `models`, per key."""
    hw: dict = {k: [] for k in PRECISION_KEYS}
    for m in models:
        cov, _ = covariance_of(trial_responses(protocol, m, fs=fs, central=False), weights, m,
                               quiet_variance(m, fs, quiet_s))
        values, widths = model_values(m), half_widths(cov)
        for k in PRECISION_KEYS:
            hw[k].append((widths[k], widths[k] <= limit_of(DETERMINED_LIMITS[k], values[k])))
    return {k: {"half_width_95": _finite(np.median([h for h, _ in v])),
                "determined": bool(np.mean([d for _, d in v]) > 0.5)} for k, v in hw.items()}


def _finite(x):
    return float(x) if np.isfinite(x) else None


#: Measured platform amplitudes within this fraction of each other are one level
AMPLITUDE_LEVEL_TOLERANCE = 0.05


def _levels(amplitudes) -> list:
    """The distinct amplitude levels (measured ones differ in their last digits)."""
    out: list = []
    for a in sorted(amplitudes):
        if not out or a > out[-1] * (1 + AMPLITUDE_LEVEL_TOLERANCE):
            out.append(a)
    return out


def _advice(protocol: Protocol, judged: dict, models, fs: float, quiet_s: float) -> str | None:
    """What the spread rule at two amplitudes would give, where the phases of the protocol
    run do not determine tau_d, F_q or A_f."""
    from .design import suggest_stimuli

    lost = [k for k in PHASE_PARAMETERS if not judged[k]["determined"]]
    if not lost:
        return None
    amps = _levels(protocol.amplitude)
    top = max(amps)
    m = models[0]
    rows = suggest_stimuli(m.f_q_hz, m.A_f, amplitudes=(top / 2, top))
    n_amp = f"{len(amps)} amplitude{'s' if len(amps) > 1 else ''}"
    head = (f"{protocol.n_trials} trials at {n_amp}: {', '.join(_NAMES[k] for k in lost)} "
            f"cannot be determined from their phases")
    if len(rows) < len(PHASE_PARAMETERS):
        return head
    spread = Protocol.from_trials([r["f_hz"] for r in rows], [r["amplitude"] for r in rows],
                                  float(np.median(protocol.duration_s)))
    better = _judge(spread, models, np.ones(len(rows)), fs, quiet_s)
    if not all(better[k]["determined"] for k in PHASE_PARAMETERS):
        return f"{head}; pllsway design proposes trials that would determine them"
    a_f = float(np.median([x.A_f for x in models]))
    gives = (f"tau_d +-{better['tau_d_s']['half_width_95'] * 1e3:.3g} ms, "
             f"F_q +-{better['f_q_hz']['half_width_95']:.3g} Hz, "
             f"A_f +-{100 * better['A_f']['half_width_95'] / a_f:.0f} %")
    return (f"{head}; {len(rows)} trials at {top / 2:.3g} and {top:.3g} with lambda spread "
            f"over -0.75..0.75 would give {gives}")


def design_precision_record(estimate, data) -> dict | None:
    """model.json's ``design_precision`` of a fitted subject, or None where it cannot be
    made (no quiet record to build a prior from, and no fitted model with its noise).

    Parameters
    ----------
    estimate : SubjectEstimate
    data : SubjectData
        The subject's records (the quiet record builds the prior where needed).
    """
    ms = estimate.measurements
    if not ms:
        return None
    protocol = Protocol.from_trials([m.f_platform_hz for m in ms], [m.A_platform for m in ms],
                                    [m.n / m.fs for m in ms])
    weights = np.array([1.0 if m.locked else 0.0 for m in ms])
    quiet_s = data.quiet.size / data.fs if data.quiet is not None else 60.0
    model = _fitted(estimate.identification)
    if model is not None:
        models, basis = [model], "fitted model"
    elif data.quiet is not None:
        from .prior import prior_from_quiet

        try:
            models = list(prior_from_quiet(data.quiet, data.fs,
                                           draws=RECORD_PRIOR_DRAWS).models)
        except PllswayInputError:
            return None
        basis = "prior (quiet record and population ranges): the fit is undetermined"
    else:
        return None
    judged = _judge(protocol, models, weights, data.fs, quiet_s)
    return {"basis": basis, "parameters": judged,
            "advice": _advice(protocol, judged, models, data.fs, quiet_s)}


def design_extra(estimate, data) -> dict:
    """``{"design_precision": ...}`` for model.json: the record, or None with the reason it
    could not be made (it never fails a fit)."""
    try:
        record = design_precision_record(estimate, data)
    except (PllswayInputError, np.linalg.LinAlgError, ValueError) as exc:
        record = {"basis": None, "parameters": None,
                  "advice": f"not predicted: {exc}"}
    return {"design_precision": record}
