"""The paper's Table I: one row per subject, then the cohort's mean and standard deviation.

A subject's row is read off its model.json contents (`table_row`), so a row rebuilt from
the file of an earlier run (``fit --resume``) is the row of the fit that wrote it. The
columns derive from `pllsway.parameters`.
"""

from __future__ import annotations

import numpy as np

from ..parameters import table_interval_keys, table_keys

__all__ = ["TABLE_COLUMNS", "table_row", "table_with_summary", "table_columns", "cohort_table"]

#: Columns of table.csv (docs/conventions.md), the paper's Table I.
TABLE_COLUMNS = ("subject",) + table_keys()


def table_row(d: dict) -> dict:
    """A subject's Table I row from its model.json contents (None becomes NaN).

    Interval columns ``KEY_lo``, ``KEY_hi`` are added when the fit has intervals.

    Examples
    --------
    >>> row = table_row({"subject": "S1", "tau_d_s": 0.25, "f_q_hz": None})
    >>> row["tau_d_s"], row["f_q_hz"]
    (0.25, nan)
    """
    nan = float("nan")

    def val(key):
        v = d.get(key)
        return nan if v is None else float(v)

    row = {"subject": d["subject"], **{k: val(k) for k in table_keys()}}
    ci = d.get("ci")
    if ci:
        for key in table_interval_keys():
            iv = ci.get(key)
            row[f"{key}_lo"] = nan if not iv else float(iv["lower"])
            row[f"{key}_hi"] = nan if not iv else float(iv["upper"])
    return row


def table_columns(rows) -> tuple:
    """table.csv columns: Table I's, then interval columns when any row has them."""
    extra = [f"{k}_{e}" for k in table_interval_keys() for e in ("lo", "hi")
             if any(f"{k}_{e}" in r for r in rows)]
    return TABLE_COLUMNS + tuple(extra)


def table_with_summary(rows: list[dict]) -> list[dict]:
    """Table I: one row per subject, then a mean row and a standard-deviation row.

    The mean and the (sample, ddof = 1, as the paper's sigma row) standard deviation of
    each column are taken over the subjects for which the value is determined (NaN
    entries are left out). Intervals are per subject: they get no mean or std.
    """
    rows = list(rows)
    mean = {"subject": "mean"}
    std = {"subject": "std"}
    for col in table_keys():
        vals = np.array([r[col] for r in rows], dtype=float)
        vals = vals[np.isfinite(vals)]
        mean[col] = float(vals.mean()) if vals.size else float("nan")
        std[col] = float(vals.std(ddof=1)) if vals.size > 1 else float("nan")
    return rows + [mean, std]


def cohort_table(fits) -> list[dict]:
    """Table I from fitted subjects (`pllsway.fit.subject.SubjectFit`), with the summary rows."""
    return table_with_summary([table_row(f.to_dict()) for f in fits])
