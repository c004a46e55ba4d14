"""Shared-parameter fits of a fitted cohort's participants (`CohortFit.share`,
``pllsway compare --share``): each participant's subjects of several conditions, their
locked trials read from trials.csv and their records from the cohort folder, handed to
`pllsway.fit.shared` (docs/statistics.md).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import PllswayInputError
from ..fit.data import identity_of
from ..fit.shared import SHARED_COLUMNS, ConditionTrials, fit_shared
from ..study.compare import holm
from .trial_table import amplitude_column, locked_mask

__all__ = ["shared_table", "locked_trials", "SHARED_TABLE_COLUMNS"]

#: shared.csv's columns: the participant, then `pllsway.fit.shared.SHARED_COLUMNS`, then
#: the Holm adjustment of p_differs over the table's tests
SHARED_TABLE_COLUMNS = ("participant", *SHARED_COLUMNS, "p_adjusted")


def locked_trials(subject_fit, condition: str) -> ConditionTrials | None:
    """The subject's locked trials with their records, named `condition` (None: no locked
    trial): what `pllsway.fit.shared` and `pllsway.study.hierarchical` fit."""
    t = subject_fit.trials
    if t.empty:
        return None
    t = t[locked_mask(t)]
    if t.empty:
        return None
    data = subject_fit.read_data()
    records = {str(r.name): r for r in data.trials}
    missing = [n for n in t["trial"].astype(str) if n not in records]
    if missing:
        raise PllswayInputError(f"subject {subject_fit.subject}: trial(s) "
                                f"{', '.join(missing)} of trials.csv are not in the cohort "
                                f"folder; refit", parameter="fit")
    rows = [records[n] for n in t["trial"].astype(str)]
    return ConditionTrials(
        condition=condition, fs=float(data.fs), f_hz=t["f_platform_hz"].to_numpy(float),
        amplitude=t[amplitude_column(t)].to_numpy(float),
        theta_rad=np.radians(t["theta_ls_deg"].to_numpy(float)),
        B_mm=t["B_mm"].to_numpy(float), platforms=tuple(r.platform for r in rows),
        cops=tuple(r.cop for r in rows))


def _participants(fit, levels) -> dict:
    """{participant: {condition: SubjectFit}}, subjects without a condition (or not of
    `levels`, when given) left out."""
    out: dict = {}
    for sid, f in fit.subjects.items():
        who = identity_of(sid, f.record, text=True)
        if not who["condition"] or (levels and who["condition"] not in levels):
            continue
        if who["condition"] in out.setdefault(who["participant"], {}):
            raise PllswayInputError(f"participant {who['participant']} has two subjects in "
                                    f"condition {who['condition']}", parameter="fit")
        out[who["participant"]][who["condition"]] = f
    return out


def _one(participant: str, subjects: dict, share, replicates, seed, progress) -> tuple:
    """Rows of one participant and the notes of what was left out."""
    notes, conds = [], []
    for condition in sorted(subjects):
        c = locked_trials(subjects[condition], condition)
        if c is None:
            notes.append(f"participant {participant}: condition {condition} has no locked "
                         f"trial; left out")
        else:
            conds.append(c)
    if len(conds) < 2:
        notes.append(f"participant {participant}: fewer than two conditions with a locked "
                     f"trial; no shared fit")
        return [], notes
    result = fit_shared(conds, share, replicates=replicates, seed=seed, progress=progress)
    notes += [f"participant {participant}: {w}" for w in result.warnings]
    return [{"participant": participant, **row} for row in result.rows()], notes


def shared_table(fit, share, *, replicates: int, seed: int = 0, levels=None,
                 progress=None):
    """shared.csv of a `CohortFit`: every participant with subjects in two or more
    conditions fitted with the parameters `share` shared (`pllsway.fit.shared.fit_shared`).

    Parameters
    ----------
    fit : CohortFit
        With the cohort folder known (the trials' records are read again).
    share : sequence of str
        Some of tau_d_s, f_q_hz, A_f.
    replicates : int
        Bootstrap replicates of each participant's tests and intervals (0: none).
    seed : int
        Participant j's replicates use seed + j (participants in sorted order).
    levels : sequence of str, optional
        The conditions to fit together (default: every condition of a participant).
    progress : callable, optional
        ``progress(participant)`` returns a wrapper of the replicates' range (a tqdm).

    Returns
    -------
    pandas.DataFrame
        `SHARED_TABLE_COLUMNS`; ``.attrs["notes"]`` says who was left out and why.
    """
    people = {p: s for p, s in _participants(fit, levels).items() if len(s) >= 2}
    if not people:
        raise PllswayInputError("no participant has subjects in two conditions "
                                "(subject.toml's participant and condition)",
                                parameter="fit")
    rows, notes = [], []
    for j, participant in enumerate(sorted(people)):
        more, said = _one(participant, people[participant], share, replicates, seed + j,
                          progress(participant) if progress else None)
        rows += more
        notes += said
    table = pd.DataFrame(rows, columns=list(SHARED_TABLE_COLUMNS[:-1]))
    table["p_adjusted"] = holm(table["p_differs"].to_numpy(float))
    table.attrs["notes"] = notes
    return table
