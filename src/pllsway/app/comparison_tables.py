"""Tables of a cohort's responses compared between two conditions or groups
(`pllsway.CohortFit.compare`; docs/statistics.md): each participant's response per level and
frequency, the comparison table (comparisons.csv), each level's responses, correlations with
a covariate and the mixed model's table, from the statistics of `pllsway.study.compare` and
`pllsway.study.mixed`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .._phase import circular_mean, wrap
from ..errors import PllswayInputError
from ..study.compare import (
    COMPARISON_COLUMNS,
    EXTRA_COLUMNS,
    FREQUENCY_TOLERANCE,
    UNITS,
    covariate_correlation,
    frequency_groups,
    holm,
    level_summary,
    paired_comparison,
    unpaired_comparison,
)
from ..study.mixed import level_effect

__all__ = ["Comparison", "participant_responses", "choose_levels", "compare_levels",
           "level_responses", "covariate_correlations", "mixed_model"]


def participant_responses(trials: pd.DataFrame, by: str, *, locked_only: bool = False,
                          tolerance: float = FREQUENCY_TOLERANCE) -> pd.DataFrame:
    """Each participant's response per level of `by` and frequency group.

    Parameters
    ----------
    trials : DataFrame
        One row per trial: ``participant``, `by`, ``f_platform_hz``, ``gain``,
        ``theta_deg`` and ``locked``.
    by : str
        The column whose values are the levels ("condition" or "group").
    locked_only : bool
        Use only the trials that locked (default: all, since an unlocked trial's response
        is a response too).
    tolerance : float
        `frequency_groups`'s.

    Returns
    -------
    DataFrame
        ``participant, level, f_hz, ln_gain, theta_rad, n_trials``.
    """
    need = ["participant", by, "f_platform_hz", "gain", "theta_deg", "locked"]
    missing = [c for c in need if c not in trials.columns]
    if missing:
        raise PllswayInputError(f"trials need the column(s) {', '.join(missing)}",
                                parameter="trials")
    t = trials[need].copy()
    t = t[t[by].notna() & (t[by].astype(str) != "")]
    if locked_only:
        t = t[t["locked"].astype(bool)]
    t = t[np.isfinite(t["gain"]) & (t["gain"] > 0) & np.isfinite(t["theta_deg"])
          & np.isfinite(t["f_platform_hz"])]
    if t.empty:
        return pd.DataFrame(columns=["participant", "level", "f_hz", "ln_gain", "theta_rad",
                                     "n_trials"])
    labels, centres = frequency_groups(t["f_platform_hz"].to_numpy(float), tolerance)
    t = t.assign(f_hz=centres[labels], ln_gain=np.log(t["gain"].to_numpy(float)),
                 theta_rad=np.radians(t["theta_deg"].to_numpy(float)),
                 level=t[by].astype(str), participant=t["participant"].astype(str))
    rows = [{"participant": p, "level": lev, "f_hz": f, "ln_gain": g["ln_gain"].mean(),
             "theta_rad": float(circular_mean(g["theta_rad"].to_numpy())), "n_trials": len(g)}
            for (p, lev, f), g in t.groupby(["participant", "level", "f_hz"], sort=True)]
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class Comparison:
    """A comparison of two levels (`compare_levels`).

    Attributes
    ----------
    table : DataFrame
        One row per frequency and quantity: `COMPARISON_COLUMNS`, then `EXTRA_COLUMNS`.
    by : str
        "condition" or "group".
    levels : tuple of str
        (a, b): estimates are b against a.
    paired : bool
    trials : str
        "all" or "locked".
    notes : list of str
        What was left out, and why.
    """

    table: pd.DataFrame
    by: str
    levels: tuple
    paired: bool
    trials: str
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """Plain values (the table as a list of rows)."""
        rows = self.table.astype(object).where(self.table.notna(), None).to_dict("records")
        return {"by": self.by, "levels": list(self.levels), "paired": self.paired,
                "trials": self.trials, "notes": list(self.notes), "rows": rows}

    @classmethod
    def from_frame(cls, table: pd.DataFrame) -> "Comparison":
        """The comparison of a table that `pllsway.CohortFit.compare` returned (its
        ``attrs``)."""
        a = table.attrs
        return cls(table, a["by"], tuple(a["levels"]), bool(a["paired"]), a["trials"],
                   list(a.get("notes", [])))

    def summary(self) -> str:
        """The table as text, a line a row ("-" where too few participants give a value),
        then the notes."""
        a, b = self.levels
        how = ("mixed model" if self.table["test"].str.contains("at this frequency").any()
               else "paired" if self.paired else "unpaired")
        lines = [f"{self.by} {b} against {a} ({how}, {self.trials} trials); gain: ratio b/a; "
                 f"phase: b - a, deg (negative: {b} lags more); p_adjusted: Holm over the rows"]

        def num(v) -> str:
            return f"{v:.3g}" if v == v else "-"

        for r in self.table.to_dict("records"):
            who = f" r with {r['covariate']} in {r['level_a']}" if r["covariate"] else ""
            lines.append(f"  {r['f_hz']:6.3g} Hz  {r['quantity']:>8}{who}  "
                         f"{num(r['estimate']):>9}  [{num(r['ci_lower'])}, "
                         f"{num(r['ci_upper'])}]  p {num(r['p'])}  "
                         f"p_adj {num(r['p_adjusted'])}  n {r['n']}")
        return "\n".join(lines + [f"note: {n}" for n in self.notes])

    def __str__(self) -> str:
        return self.summary()

    def _repr_html_(self) -> str:
        return self.table.to_html(index=False, float_format=lambda v: f"{v:.3g}")


def choose_levels(resp: pd.DataFrame, by: str, levels=None) -> tuple:
    """The two levels (a, b) to compare: `levels` checked against those of `resp`
    (`participant_responses`), or, when None, the two there are (sorted)."""
    found = sorted(resp["level"].unique())
    if levels is None:
        if len(found) != 2:
            raise PllswayInputError(
                f"{by} has {len(found)} level(s) ({', '.join(found) or 'none'}); give the two "
                f"to compare", parameter="levels")
        return tuple(found)
    levels = tuple(str(v) for v in levels)
    if len(levels) != 2 or levels[0] == levels[1]:
        raise PllswayInputError(f"levels={levels} must be two different levels of {by}",
                                parameter="levels")
    absent = [v for v in levels if v not in found]
    if absent:
        raise PllswayInputError(f"{by} has no level {', '.join(absent)} (found "
                                f"{', '.join(found) or 'none'})", parameter="levels")
    return levels


def _row(f, q, levels, est, lo, hi, p, n, test, unit, na, nb, trials):
    return {"f_hz": float(f), "quantity": q, "level_a": levels[0], "level_b": levels[1],
            "estimate": est, "ci_lower": lo, "ci_upper": hi, "p": p, "n": int(n),
            "test": test, "unit": unit, "n_trials_a": int(na), "n_trials_b": int(nb),
            "trials": trials, "covariate": ""}


def _paired_frequency(g: pd.DataFrame, levels, rng, notes) -> tuple:
    """(rows dict, test, n, trials a, trials b) of one frequency, paired."""
    wide = g.pivot(index="participant", columns="level",
                   values=["ln_gain", "theta_rad", "n_trials"])
    both = wide.dropna()
    alone = len(wide) - len(both)
    f = g["f_hz"].iloc[0]
    if alone:
        notes.append(f"{f:.3g} Hz: {alone} participant(s) with one level only left out")
    d = np.column_stack([both[("ln_gain", levels[1])] - both[("ln_gain", levels[0])],
                         wrap(both[("theta_rad", levels[1])] - both[("theta_rad", levels[0])])])
    counts = (both[("n_trials", levels[0])].sum(), both[("n_trials", levels[1])].sum())
    if len(d) < 2:
        return None, "too few participants with both levels", len(d), *counts
    values, how = paired_comparison(d, rng)
    return values, f"paired, {how}", len(d), *counts


def _unpaired_frequency(g: pd.DataFrame, levels, rng, notes) -> tuple:
    """As `_paired_frequency`, unpaired."""
    parts = [g[g["level"] == v] for v in levels]
    a, b = (np.column_stack([x["ln_gain"], x["theta_rad"]]) for x in parts)
    counts = (parts[0]["n_trials"].sum(), parts[1]["n_trials"].sum())
    n = len(a) + len(b)
    if min(len(a), len(b)) < 2:
        return None, "too few participants in a level", n, *counts
    values, how = unpaired_comparison(a, b, rng)
    return values, f"unpaired, {how}", n, *counts


def compare_levels(responses: pd.DataFrame, *, by: str, levels=None, paired=None,
                   trials: str = "all", seed: int = 0) -> Comparison:
    """Compare two levels of `by` at every frequency (module docstring).

    Parameters
    ----------
    responses : DataFrame
        `participant_responses`.
    by : str
        "condition" or "group" (named in the result and in messages).
    levels : (str, str), optional
        (a, b): b is compared against a (default: the two levels there are, sorted).
    paired : bool, optional
        Default: paired when some participant has both levels (conditions), else unpaired
        (groups).
    trials : str
        Which trials the responses came from ("all" or "locked"), recorded.
    seed : int
        Seed of random permutations (and of a covariate's bootstrap) (results repeat exactly).

    Returns
    -------
    Comparison
    """
    if responses.empty:
        raise PllswayInputError(f"no trial has a {by} and a measured response",
                                parameter="by")
    levels = choose_levels(responses, by, levels)
    resp = responses[responses["level"].isin(levels)]
    shared = set(resp.loc[resp["level"] == levels[0], "participant"]) & set(
        resp.loc[resp["level"] == levels[1], "participant"])
    if paired is None:
        paired = len(shared) >= 2
    elif paired and len(shared) < 2:
        raise PllswayInputError(f"paired: fewer than two participants have both {levels[0]} "
                                f"and {levels[1]}", parameter="paired")
    rng = np.random.default_rng(seed)
    notes: list = []
    if not paired and shared:
        notes.append(f"{len(shared)} participant(s) are in both levels: an unpaired "
                     f"comparison treats their responses as independent")
    rows, pvals = [], []
    one = _paired_frequency if paired else _unpaired_frequency
    for f, g in resp.groupby("f_hz", sort=True):
        values, test, n, na, nb = one(g, levels, rng, notes)
        for q in ("gain", "phase", "response"):
            est, lo, hi, pq = values[q] if values else (np.nan,) * 4
            rows.append(_row(f, q, levels, est, lo, hi, pq, n,
                             test if q != "response" or np.isfinite(pq) else
                             test + "; too few participants for T^2", UNITS[q], na, nb,
                             trials))
            pvals.append(pq)
    table = pd.DataFrame(rows)
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted", holm(pvals))
    return Comparison(table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)], by, levels,
                      bool(paired), trials, notes)


def level_responses(responses: pd.DataFrame) -> pd.DataFrame:
    """Each level's response per frequency, with Student's 95 % intervals over participants
    (`pllsway.study.compare.level_summary`): what a paper plots (gain and phase per
    frequency and condition).

    Returns
    -------
    DataFrame
        ``level, f_hz, gain, gain_lo, gain_hi, phase_deg, phase_lo_deg, phase_hi_deg,
        n`` (gain: geometric mean over participants; phase: circular mean, deg).
    """
    rows = [{"level": lev, "f_hz": float(f), **level_summary(g["ln_gain"], g["theta_rad"])}
            for (lev, f), g in responses.groupby(["level", "f_hz"], sort=True)]
    return pd.DataFrame(rows)


def covariate_correlations(responses: pd.DataFrame, covariate: pd.Series, *, name: str,
                           trials: str = "all", seed: int = 0) -> pd.DataFrame:
    """Pearson's r of each level's ln gain and phase with a participant-level number, per
    frequency (phase centred on its circular mean and wrapped); p by permutation of the
    pairings and a 95 % bootstrap interval (scipy.stats.pearsonr), Holm over the rows.

    Parameters
    ----------
    responses : DataFrame
        `participant_responses`.
    covariate : Series
        The number of each participant (index: participant).
    name : str
        The covariate's name (the participants table's column).

    Returns
    -------
    DataFrame
        The columns of a `Comparison` table: ``level_a`` the level, ``level_b`` empty,
        ``estimate`` r.
    """
    rng = np.random.default_rng(seed)
    x_of = pd.to_numeric(covariate, errors="coerce")
    rows, pvals = [], []
    for (lev, f), g in responses.groupby(["level", "f_hz"], sort=True):
        x = x_of.reindex(g["participant"]).to_numpy(float)
        ok = np.isfinite(x)
        ys = {"gain": g["ln_gain"].to_numpy(float),
              "phase": wrap(g["theta_rad"].to_numpy(float)
                             - circular_mean(g["theta_rad"].to_numpy(float)))}
        for q, y in ys.items():
            est, lo, hi, p = covariate_correlation(x[ok], y[ok], rng)
            row = _row(f, q, (lev, ""), est, lo, hi, p, ok.sum(),
                       "Pearson r, permutation p, bootstrap interval", "r", g["n_trials"].sum(),
                       0, trials)
            row["covariate"] = name
            rows.append(row)
            pvals.append(p)
    table = pd.DataFrame(rows)
    if table.empty:
        return pd.DataFrame(columns=list(COMPARISON_COLUMNS + EXTRA_COLUMNS))
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted", holm(pvals))
    return table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)]


def _mixed_frame(responses: pd.DataFrame, levels) -> pd.DataFrame:
    """The mixed model's data: one row per participant, level and frequency, b = 1 in
    level b, the phase in deg unwrapped around each frequency's circular mean."""
    d = responses[responses["level"].isin(levels)].copy()
    d["b"] = (d["level"] == levels[1]).astype(float)
    d["phase_deg"] = 0.0
    for idx in d.groupby("f_hz").groups.values():
        th = d.loc[idx, "theta_rad"].to_numpy(float)
        centre = float(circular_mean(th))
        d.loc[idx, "phase_deg"] = np.degrees(centre + wrap(th - centre))
    return d


def mixed_model(responses: pd.DataFrame, *, by: str, levels, trials: str = "all"
                ) -> tuple[pd.DataFrame, list]:
    """The level effect at each frequency from the mixed model (`pllsway.study.mixed`).

    Parameters
    ----------
    responses : DataFrame
        `participant_responses`.
    by : str
        What the levels are (named in messages).
    levels : (str, str)
        (a, b): effects are b against a.
    trials : str
        Which trials the responses came from, recorded.

    Returns
    -------
    table : DataFrame
        The columns of a comparison (`COMPARISON_COLUMNS`, `EXTRA_COLUMNS`), one row per
        frequency and quantity (gain, phase).
    notes : list of str
        What the fits said (convergence, a boundary variance), by frequency.
    """
    d = _mixed_frame(responses, levels)
    if d["participant"].nunique() < 3:
        raise PllswayInputError(f"a mixed model of {by} needs three participants or more",
                                parameter="levels")
    notes: list = []
    rows = []
    for f, g in d.groupby("f_hz", sort=True):
        for q, y in (("gain", "ln_gain"), ("phase", "phase_deg")):
            e = level_effect(g[y], g["b"], g["participant"].to_numpy())
            notes += [f"{q} at {f:.3g} Hz: {n}" for n in e["notes"]]
            est, lo, hi = e["estimate"], e["lo"], e["hi"]
            if q == "gain":
                est, lo, hi = np.exp(est), np.exp(lo), np.exp(hi)
            rows.append(_row(f, q, levels, est, lo, hi, e["p"], g["participant"].nunique(),
                             e["test"], UNITS[q], g.loc[g["b"] == 0, "n_trials"].sum(),
                             g.loc[g["b"] == 1, "n_trials"].sum(), trials))
    table = pd.DataFrame(rows)
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted",
                 holm(table["p"].to_numpy(float)))
    return table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)], notes
