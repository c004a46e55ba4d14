"""The one rule for what a cohort analysis may use: a mean, a line fit, a cohort figure.

A subject's value enters when it is determined (not null) and not flagged (model.json's
``flagged``: on a bound, trading off on the design, out of its plausible range, of a model
that is inadequate or undetermined, or an error E_theta / E_a that cannot be read as one,
`pllsway.fit.plausibility`). A quantity that the model computes for a trial (its phase,
amplitude and the normalised frequency lambda of eq. 29, which needs the model's F_q and
A_f) enters only when the subject's model is kept by its adequacy verdict ("adequate" or
"indistinguishable", `pllsway.fit.adequacy.KEPT_VERDICTS`). The trials' measured values
(theta, B, the platform) always enter where the analysis does not need the model.

Table I's mean, std and n rows (`pllsway.study.table.table_with_summary`) follow the same
rule through the ``flagged`` column. Every output that leaves something out says how many
and why (`left_out_text`).
"""

from __future__ import annotations

from ..fit.adequacy import KEPT_VERDICTS

__all__ = ["model_kept", "usable_value", "usable_records", "MODEL_TRIAL_COLUMNS",
           "model_trials", "left_out_text"]

#: trials.csv columns computed from the subject's model (dropped with the model).
MODEL_TRIAL_COLUMNS = ("theta_model_deg", "B_model_mm", "lambda")


def model_kept(record: dict) -> bool:
    """Whether the subject's model may describe it in cohort analyses: its adequacy verdict
    is one of `KEPT_VERDICTS` (a record without a verdict has no model to keep)."""
    return (record.get("adequacy") or {}).get("verdict") in KEPT_VERDICTS


def usable_value(record: dict, key: str):
    """`record[key]` when a cohort analysis may use it (module docstring), else None.

    Examples
    --------
    >>> usable_value({"tau_d_s": 0.3, "flagged": {"tau_d_s": {"kind": "bound"}}}, "tau_d_s")
    >>> usable_value({"tau_d_s": 0.3}, "tau_d_s")
    0.3
    """
    v = record.get(key)
    if v is None or key in (record.get("flagged") or {}):
        return None
    return v


def usable_records(records: dict, keys) -> dict:
    """``{subject: {key: usable_value}}`` of `keys`, for the analyses that take model.json
    dicts (`pllsway.study.stats.observation_tests`)."""
    return {sid: {k: usable_value(rec, k) for k in keys} for sid, rec in records.items()}


def model_trials(trials, records: dict):
    """A cohort's trials (a DataFrame with a ``subject`` column) with the model's columns
    (`MODEL_TRIAL_COLUMNS`) blanked (NaN) for the subjects whose model is not kept, and the
    subjects blanked, ``(frame, {subject: verdict})``."""
    import numpy as np

    dropped = {sid: (rec.get("adequacy") or {}).get("verdict")
               for sid, rec in records.items() if not model_kept(rec)}
    df = trials.copy()
    if len(df) and dropped:
        rows = df["subject"].astype(str).isin(list(dropped))
        for col in MODEL_TRIAL_COLUMNS:
            if col in df:
                df.loc[rows, col] = np.nan
    return df, dropped


def left_out_text(dropped: dict, what: str = "model values") -> str:
    """One line naming the subjects left out and why ("" when none): ``dropped`` is
    ``{subject: verdict}`` (`model_trials`)."""
    if not dropped:
        return ""
    by: dict = {}
    for sid, verdict in dropped.items():
        by.setdefault(verdict or "not assessed", []).append(str(sid))
    parts = "; ".join(f"{v}: {', '.join(s)}" for v, s in sorted(by.items()))
    return (f"{what} of {len(dropped)} subject(s) left out, their models not kept by the "
            f"adequacy verdict ({parts})")
