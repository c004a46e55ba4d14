"""Comparisons of a fitted cohort's conditions and groups (`CohortFit.compare`,
``pllsway compare``) and its population values (`CohortFit.population`): the trials and
records of every subject with who they are, handed to `pllsway.app.comparison_tables` and
`pllsway.study.population` (the statistics, docs/statistics.md).
"""

from __future__ import annotations

import pandas as pd

from ..errors import PllswayInputError
from ..fit.data import IDENTITY_KEYS, identity_of
from ..study.compare import COMPARISON_COLUMNS, EXTRA_COLUMNS, FREQUENCY_TOLERANCE, holm
from ..study.population import POPULATION_COLUMNS, population_estimates
from .comparison_tables import (
    Comparison,
    choose_levels,
    compare_levels,
    covariate_correlations,
    level_responses,
    mixed_model,
    participant_responses,
)

__all__ = ["response_trials", "compare_fit", "responses_of_fit", "population_table",
           "population_csv_text", "BY_CHOICES", "TRIALS_CHOICES"]

#: What a comparison can be by.
BY_CHOICES = ("condition", "group")
#: Which trials a comparison uses.
TRIALS_CHOICES = ("all", "locked")


def _check_choice(value, name: str, choices) -> str:
    if value not in choices:
        raise PllswayInputError(f"{name}={value!r} must be one of {', '.join(choices)}",
                                parameter=name)
    return value


def response_trials(fit) -> pd.DataFrame:
    """Every trial of a `CohortFit` with its subject, participant, condition and group, its
    gain (B over the platform's amplitude) and its least-squares phase (deg).

    Raises
    ------
    PllswayInputError
        When subjects mix platform units (a gain in mm per mm and one in mm per deg do
        not compare).
    """
    frames, units = [], {}
    for sid, f in fit.subjects.items():
        t, rec = f.trials, f.record
        amp = [c for c in t.columns if c.startswith("A_platform_")]
        if not amp or t.empty:
            continue
        units[sid] = amp[0].removeprefix("A_platform_")
        frames.append(pd.DataFrame({
            "subject": sid, **identity_of(sid, rec, text=True),
            "trial": t["trial"].astype(str), "f_platform_hz": t["f_platform_hz"],
            "gain": t["B_mm"] / t[amp[0]], "theta_deg": t["theta_ls_deg"],
            "locked": t["locked"].astype(bool)}))
    if len(set(units.values())) > 1:
        raise PllswayInputError(
            "subjects mix platform units (" + ", ".join(f"{s}: {u}" for s, u in units.items())
            + "): their gains do not compare", parameter="fit")
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=["subject", *IDENTITY_KEYS, "trial", "f_platform_hz", "gain", "theta_deg",
                 "locked"])


def _covariate(fit, name: str) -> pd.Series:
    """The participant-level number `name` from the subjects' covariates."""
    values: dict = {}
    for f in fit.subjects.values():
        rec = f.record
        cov = rec.get("covariates") or {}
        if name in cov:
            values[identity_of(f.subject, rec)["participant"]] = cov[name]
    if not values:
        known = sorted({k for f in fit.subjects.values()
                        for k in (f.record.get("covariates") or {})})
        raise PllswayInputError(f"no participant has the covariate {name!r} (the cohort's "
                                f"participants.csv has {', '.join(known) or 'no covariate'})",
                                parameter="covariate")
    return pd.Series(values, dtype=object)


def responses_of_fit(fit, *, by: str = "condition", trials: str = "all",
                     tolerance: float = FREQUENCY_TOLERANCE) -> pd.DataFrame:
    """Each participant's response per level of `by` and frequency
    (`pllsway.study.compare.participant_responses`)."""
    _check_choice(by, "by", BY_CHOICES)
    _check_choice(trials, "trials", TRIALS_CHOICES)
    return participant_responses(response_trials(fit), by, locked_only=trials == "locked",
                                 tolerance=tolerance)


def _responses_with_levels(fit, by: str, trials: str, tolerance: float) -> pd.DataFrame:
    resp = responses_of_fit(fit, by=by, trials=trials, tolerance=tolerance)
    if resp.empty:
        raise PllswayInputError(f"no subject has a {by} (subject.toml {by}, or the "
                                f"participants table's group)", parameter="by")
    return resp


def compare_fit(fit, *, by: str = "condition", levels=None, paired=None, trials: str = "all",
                covariate: str | None = None, seed: int = 0, mixed: bool = False,
                tolerance: float = FREQUENCY_TOLERANCE) -> Comparison:
    """Compare two levels of `by` over a fitted cohort (`CohortFit.compare`); `mixed`: by
    the mixed model (`pllsway.study.mixed`) instead of the permutation tests."""
    resp = _responses_with_levels(fit, by, trials, tolerance)
    if mixed:
        levels = choose_levels(resp, by, levels)
        table, notes = mixed_model(resp, by=by, levels=levels, trials=trials)
        result = Comparison(table, by, levels, False, trials, notes)
    else:
        result = compare_levels(resp, by=by, levels=levels, paired=paired, trials=trials,
                                seed=seed)
    if covariate is None:
        return result
    cor = covariate_correlations(resp[resp["level"].isin(result.levels)],
                                 _covariate(fit, covariate), name=covariate, trials=trials,
                                 seed=seed)
    table = pd.concat([result.table, cor], ignore_index=True)
    table["p_adjusted"] = holm(table["p"].to_numpy(float))  # one family: the whole call
    return Comparison(table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)], result.by,
                      result.levels, result.paired, result.trials, result.notes)


def level_table(fit, *, by: str = "condition", trials: str = "all",
                tolerance: float = FREQUENCY_TOLERANCE) -> pd.DataFrame:
    """Each level's gain and phase per frequency with intervals (`level_responses`)."""
    return level_responses(_responses_with_levels(fit, by, trials, tolerance))


def population_table(records: dict, pool: str | None = None) -> pd.DataFrame:
    """Population estimates of tau_d, F_q and A_f per level of `pool` ("condition",
    "group", or None: all subjects as one) from the subjects' model.json contents
    (`pllsway.study.population`)."""
    if pool is not None:
        _check_choice(pool, "pool", BY_CHOICES)
        levels = {s: (str(r[pool]) if r.get(pool) not in (None, "") else None)
                  for s, r in records.items()}
        if not any(levels.values()):
            raise PllswayInputError(f"no subject has a {pool} to pool by (subject.toml "
                                    f"{pool}, or the participants table's group)",
                                    parameter="pool")
    else:
        levels = None
    return pd.DataFrame(population_estimates(records, levels),
                        columns=list(POPULATION_COLUMNS) + ["se_source", "reason"])


def population_csv_text(table: pd.DataFrame) -> str:
    """population.csv's text (docs/data-dictionary.md)."""
    from ..io.outputs import csv_text

    return csv_text(table.to_dict("records"),
                    tuple(POPULATION_COLUMNS) + ("se_source", "reason"))
