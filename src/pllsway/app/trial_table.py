"""The trials table as the figures read it: trials.csv rows, whatever holds them.

A trials table is a pandas DataFrame with the columns of trials.csv (docs/data-dictionary.md),
or its rows as dicts, or a fit that has one (`SubjectFit`, `CohortFit`, `SubjectEstimate`).
The platform's amplitude is in ``A_platform_mm`` (a translating platform) or
``A_platform_deg`` (a tilting one), and the unit is read from which.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import PllswayInputError

__all__ = ["trials_frame", "locked_mask", "amplitude_column", "platform_unit",
           "platform_amplitude", "frequency_groups", "source_label", "model_parameters",
           "FREQUENCY_TOL_HZ"]

#: Trials whose platform frequencies differ by less than this are one frequency, Hz.
FREQUENCY_TOL_HZ = 0.01


def trials_frame(trials) -> pd.DataFrame:
    """A trials table from what a user has at hand: a DataFrame or rows of trials.csv, a fit
    (`SubjectFit`, `CohortFit`: their ``trials``) or a `SubjectEstimate`."""
    if isinstance(trials, pd.DataFrame):
        return trials
    if isinstance(getattr(trials, "trials", None), pd.DataFrame):
        return trials.trials
    if hasattr(trials, "trial_rows"):
        return pd.DataFrame(trials.trial_rows())
    rows = list(trials)
    if rows and not isinstance(rows[0], dict):
        raise TypeError(f"trials must be a fit (SubjectFit, CohortFit), a trials.csv DataFrame "
                        f"or its rows, not a list of {type(rows[0]).__name__}")
    return pd.DataFrame(rows)


def locked_mask(df) -> np.ndarray:
    """The trials that locked, as a bool array (trials.csv writes the flag as text)."""
    col = df["locked"]
    if col.dtype != bool:
        col = col.astype(str).str.lower() == "true"
    return col.to_numpy()


def amplitude_column(trials) -> str:
    """The platform-amplitude column of trials.csv: ``A_platform_mm`` or ``A_platform_deg``
    (with both, the first; `platform_unit` per row tells them apart)."""
    columns = [c for c in trials_frame(trials).columns if c.startswith("A_platform_")]
    if not columns:
        raise PllswayInputError("the trials table has no platform amplitude column "
                                "(A_platform_mm or A_platform_deg)", parameter="trials")
    return columns[0]


def platform_unit(trials) -> np.ndarray:
    """Each trial's platform unit, "mm" or "deg", from the column its amplitude is in."""
    df = trials_frame(trials)
    unit = np.full(len(df), "mm", dtype=object)
    if "A_platform_deg" in df.columns:
        has_deg = df["A_platform_deg"].notna().to_numpy()
        if "A_platform_mm" in df.columns:
            has_deg = has_deg & df["A_platform_mm"].isna().to_numpy()
        unit[has_deg] = "deg"
    return unit


def platform_amplitude(df) -> np.ndarray:
    """The platform amplitude of each trial, in its own unit."""
    a = np.full(len(df), np.nan)
    for col in ("A_platform_mm", "A_platform_deg"):
        if col in df.columns:
            v = df[col].to_numpy(float)
            a = np.where(np.isnan(a), v, a)
    return a


def frequency_groups(f_hz, tol_hz: float = FREQUENCY_TOL_HZ) -> np.ndarray:
    """Label each frequency with the group of frequencies within `tol_hz` of its
    neighbours (sorted single linkage), the label being the group's median, Hz."""
    f = np.asarray(f_hz, float)
    out = np.full(f.size, np.nan)
    order = np.argsort(f)
    groups: list[list[int]] = []
    cur: list[int] = []
    for i in order:
        if np.isfinite(f[i]) and cur and f[i] - f[cur[-1]] >= tol_hz:
            groups.append(cur)
            cur = []
        if np.isfinite(f[i]):
            cur.append(i)
    if cur:
        groups.append(cur)
    for g in groups:
        out[g] = round(float(np.median(f[g])), 3)
    return out


def _only_value(trials, name: str):
    """`trials`' attribute `name`, or, for a DataFrame, the one value of its column `name`
    (a DataFrame's attribute of that name would be the column itself); else None."""
    if not isinstance(trials, pd.DataFrame):
        return getattr(trials, name, None)
    values = list(trials[name].unique()) if name in trials.columns else []
    return values[0] if len(values) == 1 else None


def source_label(trials) -> str:
    """"subject S1, method paper" as far as `trials` tells."""
    parts = []
    sid, method = (_only_value(trials, c) for c in ("subject", "method"))
    if sid is not None:
        parts.append(f"subject {sid}")
    if method is not None:
        parts.append(f"method {method}")
    return ", ".join(parts)


def model_parameters(trials, model) -> dict:
    """The model's parameters (model.json contents or a PLLModel's fields), or {}."""
    if model is None:
        model = getattr(trials, "record", None)
    if model is None:
        return {}
    if isinstance(model, dict):
        return model
    return {k: getattr(model, k, None) for k in ("tau_d_s", "f_q_hz", "A_f", "A_q_mm", "g")}
