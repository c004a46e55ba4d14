"""Population values from all trials together (`CohortFit.population(by,
estimator="hierarchical")`, ``pllsway compare FIT --population``): each level's subjects'
locked trials, read again from the cohort folder, fitted by the hierarchical model of
`pllsway.study.hierarchical`, as population.csv's rows (docs/statistics.md).
"""

from __future__ import annotations

import pandas as pd

from ..errors import PllswayInputError
from ..fit.nls import PHASE_PARAMETERS
from ..study.hierarchical import MIN_SUBJECTS, fit_population, format_move
from ..study.population import POPULATION_COLUMNS
from .shared_table import locked_trials

__all__ = ["hierarchical_population_table", "SE_SOURCE"]

#: population.csv's se_source of these rows
SE_SOURCE = "curvature of the marginal likelihood"


def _levels(fit, by: str | None) -> dict:
    """{level: [subject ids]}, subjects without a level of `by` left out."""
    out: dict = {}
    for sid, f in fit.subjects.items():
        level = "all" if by is None else f.record.get(by)
        if level not in (None, ""):
            out.setdefault(str(level), []).append(sid)
    if not out:
        raise PllswayInputError(f"no subject has a {by} to pool by (subject.toml {by}, or "
                                f"the participants table's group)", parameter="by")
    return out


def _null_rows(level: str, n: int, reason: str) -> list:
    return [{"level": level, "parameter": k, "estimate": None, "ci_lower": None,
             "ci_upper": None, "sd_between": None, "n_subjects": n, "basis": None,
             "se_source": "", "reason": reason} for k in PHASE_PARAMETERS]


def _level_rows(fit, level: str, ids: list) -> tuple:
    """(rows, notes) of one level."""
    subjects, notes = [], []
    for sid in sorted(ids):
        trials = locked_trials(fit.subjects[sid], sid)
        if trials is None:
            notes.append(f"{level}: subject {sid} has no locked trial; left out")
        else:
            subjects.append(trials)
    if len(subjects) < MIN_SUBJECTS:
        return _null_rows(level, len(subjects), f"{len(subjects)} of {len(ids)} subject(s) "
                          f"have a locked trial (at least {MIN_SUBJECTS} are needed)"), notes
    result = fit_population(subjects)
    notes += [f"{level}: {w}" for w in result.warnings]
    rows = []
    for k in PHASE_PARAMETERS:
        ci = result.intervals[k]
        rows.append({"level": level, "parameter": k, "estimate": result.estimates[k],
                     "ci_lower": ci[0] if ci else None, "ci_upper": ci[1] if ci else None,
                     "sd_between": result.sd_between[k], "n_subjects": len(subjects),
                     "basis": "data" if ci else None, "se_source": SE_SOURCE if ci else "",
                     "reason": result.reasons.get(k) or _fitted(result, k)})
    return rows, notes


def _fitted(result, key: str) -> str:
    """The reason cell of a value: what it comes from, and whether it is weak."""
    said = (f"hierarchical fit of {result.n_trials} locked trials of "
            f"{len(result.subjects)} subjects")
    if key in result.weakly_determined:
        move = format_move(key, result.sensitivity_per_deg[key])
        said += (f"; weakly determined: a 1 deg error common to the trials moves it by "
                 f"{move}")
    return said


def hierarchical_population_table(fit, by: str | None = None) -> pd.DataFrame:
    """population.csv's rows from every level's trials together.

    Parameters
    ----------
    fit : CohortFit
        With the cohort folder known (the trials' records are read again).
    by : {"condition", "group"}, optional
        The levels; None: the whole cohort as one level, ``all``.

    Returns
    -------
    pandas.DataFrame
        population.csv's columns (`POPULATION_COLUMNS`, ``se_source``, ``reason``);
        ``.attrs["notes"]`` says which subjects were left out.
    """
    if by not in (None, "condition", "group"):
        raise PllswayInputError(f"by={by!r} must be None, 'condition' or 'group'",
                                parameter="by")
    rows, notes = [], []
    for level, ids in sorted(_levels(fit, by).items()):
        more, said = _level_rows(fit, level, ids)
        rows += more
        notes += said
    table = pd.DataFrame(rows, columns=list(POPULATION_COLUMNS) + ["se_source", "reason"])
    table.attrs["notes"] = notes
    return table
