"""Population estimates of a group's (or a condition's) PLL parameters: a two-stage random
effects estimator over its subjects' fits (docs/statistics.md).

Stage one is each subject's fit. A subject contributes a parameter where the fit determined
it from the data (basis "data") and a cohort analysis may use it (not flagged:
`pllsway.study.inclusion`), with its standard error: from the fit's
bootstrap interval when it has one (half its width over the normal quantile of its level),
else from the predicted precision of the protocol it ran (model.json's design_precision:
the 95 % half-width over 1.96, within a factor 1.33 of the realised sd, docs/design.md).
Stage two pools them (statsmodels' combine_effects): the Paule-Mandel estimate of the
between-subject variance, the random-effects mean, and the Hartung-Knapp-Sidik-Jonkman
interval (t with k - 1 degrees of freedom, its scale estimated), which holds its level with
few subjects and standard errors that are only approximately right. A_f is pooled as
ln A_f (its errors are relative): the estimate and interval are exp of them, and
``sd_between`` is the sd of ln A_f.

Where fewer than `MIN_SUBJECTS` subjects determine a parameter, the population value is
null (basis null) and ``reason`` says why: the subjects' trials do not determine it.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import PllswayInputError
from .inclusion import usable_value

__all__ = ["POPULATION_COLUMNS", "POPULATION_KEYS", "MIN_SUBJECTS", "population_estimates",
           "subject_standard_error"]

#: Columns of population.csv (docs/data-dictionary.md), then ``se_source, reason``.
POPULATION_COLUMNS = ("level", "parameter", "estimate", "ci_lower", "ci_upper", "sd_between",
                      "n_subjects", "basis")
#: The parameters pooled.
POPULATION_KEYS = ("tau_d_s", "f_q_hz", "A_f")
#: Fewest subjects that must determine a parameter for a population value.
MIN_SUBJECTS = 3
#: Level of the intervals.
CONFIDENCE = 0.95


def subject_standard_error(record: dict, key: str) -> tuple[float, str]:
    """(standard error, its source) of a subject's `key` (module docstring): NaN where the
    fit gives none. For A_f the error is of ln A_f."""
    from scipy.stats import norm

    value = record.get(key)
    ci = (record.get("ci") or {}).get(key)
    if ci and ci.get("lower") is not None and ci.get("upper") is not None:
        level = float(((record.get("options") or {}).get("level")) or 0.95)
        z = float(norm.ppf((1 + level) / 2))
        lo, hi = float(ci["lower"]), float(ci["upper"])
        if key == "A_f" and lo > 0 and hi > 0:
            return (np.log(hi) - np.log(lo)) / (2 * z), "bootstrap interval"
        return (hi - lo) / (2 * z), "bootstrap interval"
    design = ((record.get("design_precision") or {}).get("parameters") or {}).get(key) or {}
    hw = design.get("half_width_95")
    if hw is None or value is None:
        return float("nan"), ""
    se = float(hw) / float(norm.ppf(0.975))
    return (se / float(value) if key == "A_f" else se), "predicted precision"


def _usable(record: dict, key: str) -> bool:
    """The one rule of a cohort analysis (`pllsway.study.inclusion`), and from the data."""
    value = usable_value(record, key)
    return ((record.get("basis") or {}).get(key) == "data" and value is not None
            and np.isfinite(float(value)) and (key != "A_f" or float(value) > 0))


def _pool(values: np.ndarray, se: np.ndarray) -> dict:
    """Random-effects mean, HKSJ interval and between-subject sd of `values`."""
    from statsmodels.stats.meta_analysis import combine_effects

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the samples' own intervals: not used here
        res = combine_effects(values, se ** 2, method_re="pm", use_t=True,
                              alpha=1 - CONFIDENCE)
        lo, hi = res.conf_int(alpha=1 - CONFIDENCE, use_t=True)[3]
    return {"estimate": float(res.mean_effect_re), "ci_lower": float(lo),
            "ci_upper": float(hi), "sd_between": float(np.sqrt(max(res.tau2, 0.0)))}


def population_estimates(records: dict, levels: dict | None = None) -> list:
    """The population value of each parameter per level (module docstring).

    Parameters
    ----------
    records : dict
        model.json contents by subject.
    levels : dict, optional
        The level of each subject (its condition or group; subjects missing or None are left
        out); default: one level, ``"all"``.

    Returns
    -------
    list of dict
        One row per level and parameter: `POPULATION_COLUMNS`, then ``se_source`` and
        ``reason``.
    """
    levels = levels if levels is not None else {s: "all" for s in records}
    named = sorted({v for v in levels.values() if v})
    if not named:
        raise PllswayInputError("no subject has a level to pool by", parameter="pool")
    rows = []
    for level in named:
        subjects = [s for s in records if levels.get(s) == level]
        for key in POPULATION_KEYS:
            rows.append(_level_row(level, key, [records[s] for s in subjects]))
    return rows


def _left_out(recs: list, key: str) -> str:
    """Why the subjects that give no value of `key` give none, counted."""
    undetermined = sum((r.get("basis") or {}).get(key) != "data" for r in recs)
    kinds: dict = {}
    for r in recs:
        flag = (r.get("flagged") or {}).get(key)
        if flag and (r.get("basis") or {}).get(key) == "data":
            kinds[flag.get("kind", "flagged")] = kinds.get(flag.get("kind", "flagged"), 0) + 1
    parts = [f"{undetermined} undetermined by their trials"] if undetermined else []
    parts += [f"{n} flagged ({kind})" for kind, n in sorted(kinds.items())]
    return ", ".join(parts) or "no standard error"


def _level_row(level: str, key: str, recs: list) -> dict:
    """One level's row of `key`."""
    values, ses, sources = [], [], set()
    for r in recs:
        if not _usable(r, key):
            continue
        se, source = subject_standard_error(r, key)
        if np.isfinite(se) and se > 0:
            v = float(r[key])
            values.append(np.log(v) if key == "A_f" else v)
            ses.append(se)
            sources.add(source)
    row = {"level": level, "parameter": key, "estimate": None, "ci_lower": None,
           "ci_upper": None, "sd_between": None, "n_subjects": len(values), "basis": None,
           "se_source": ", ".join(sorted(sources))}
    if len(values) < MIN_SUBJECTS:
        row["reason"] = (f"{len(values)} of {len(recs)} subject(s) give {key} (at least "
                         f"{MIN_SUBJECTS} are needed): {_left_out(recs, key)}")
        return row
    pooled = _pool(np.array(values), np.array(ses))
    if key == "A_f":
        pooled.update({k: float(np.exp(pooled[k])) for k in ("estimate", "ci_lower",
                                                               "ci_upper")})
    row.update(pooled, basis="data",
               reason=f"random-effects mean of {len(values)} of {len(recs)} subjects")
    return row
