"""A linear mixed model of the same responses that `pllsway.study.compare` compares, for
studies that report it that way (docs/statistics.md).

For each quantity, one model over all frequencies (statsmodels MixedLM, REML):

    y ~ C(f) + C(f):b   with a random intercept per participant,

where y is ln G (gain) or theta in deg (phase, unwrapped at each frequency around its
circular mean), C(f) a mean per frequency group and b is 1 in level b, 0 in level a. The
coefficient of C(f):b is the level effect at that frequency: exp of it is the gain ratio
b/a, itself the phase difference b - a (deg). Intervals and p-values are Wald's (normal),
which with a dozen participants are somewhat liberal; the permutation tests of
`compare_levels` are exact (docs/statistics.md has both error rates).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from .._phase import circular_mean, wrap
from ..errors import PllswayInputError
from .compare import COMPARISON_COLUMNS, CONFIDENCE, EXTRA_COLUMNS, holm

__all__ = ["mixed_model"]

def _frame(responses: pd.DataFrame, levels) -> pd.DataFrame:
    """The model's data: one row per participant, level and frequency."""
    d = responses[responses["level"].isin(levels)].copy()
    d["b"] = (d["level"] == levels[1]).astype(float)
    d["f"] = [f"{f:.4g}" for f in d["f_hz"]]
    d["phase_deg"] = 0.0
    for idx in d.groupby("f").groups.values():
        th = d.loc[idx, "theta_rad"].to_numpy(float)
        centre = float(circular_mean(th))
        d.loc[idx, "phase_deg"] = np.degrees(centre + wrap(th - centre))
    return d


def _fit(d: pd.DataFrame, y: str, notes: list):
    """The fitted MixedLM of `y`, or None (and a note) when it cannot be fitted."""
    import statsmodels.formula.api as smf

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = smf.mixedlm(f"{y} ~ C(f) + C(f):b", d, groups=d["participant"]).fit(
                reml=True)
        except (ValueError, np.linalg.LinAlgError) as exc:
            notes.append(f"{y}: the mixed model could not be fitted ({exc})")
            return None
    said = sorted({str(w.message).split("\n")[0] for w in caught})
    if said:
        notes.append(f"{y}: " + "; ".join(said))
    return res


def mixed_model(responses: pd.DataFrame, *, by: str, levels, trials: str = "all"
                ) -> tuple[pd.DataFrame, list]:
    """The level effect at each frequency from a mixed model (module docstring).

    Parameters
    ----------
    responses : DataFrame
        `pllsway.study.compare.participant_responses`.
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
        What the fit said (convergence, a boundary variance).
    """
    d = _frame(responses, levels)
    if d["participant"].nunique() < 3:
        raise PllswayInputError(f"a mixed model of {by} needs three participants or more",
                                parameter="levels")
    from scipy.stats import norm

    z = float(norm.ppf((1 + CONFIDENCE) / 2))  # Wald intervals at CONFIDENCE
    notes: list = []
    rows = []
    for q, y in (("gain", "ln_gain"), ("phase", "phase_deg")):
        res = _fit(d, y, notes)
        for f, g in d.groupby("f", sort=False):
            term = f"C(f)[{f}]:b"
            est = lo = hi = p = np.nan
            if res is not None and term in res.params.index:
                c, se = float(res.params[term]), float(res.bse[term])
                est, lo, hi, p = c, c - z * se, c + z * se, float(res.pvalues[term])
                if q == "gain":
                    est, lo, hi = np.exp(est), np.exp(lo), np.exp(hi)
            rows.append({"f_hz": float(g["f_hz"].iloc[0]), "quantity": q,
                         "level_a": levels[0], "level_b": levels[1], "estimate": est,
                         "ci_lower": lo, "ci_upper": hi, "p": p,
                         "n": int(g["participant"].nunique()),
                         "test": "MixedLM (REML), participant random intercept, Wald z",
                         "unit": "ratio b/a" if q == "gain" else "deg (b - a)",
                         "n_trials_a": int(g.loc[g["b"] == 0, "n_trials"].sum()),
                         "n_trials_b": int(g.loc[g["b"] == 1, "n_trials"].sum()),
                         "trials": trials, "covariate": ""})
    table = pd.DataFrame(rows).sort_values(["f_hz", "quantity"], kind="stable")
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted",
                 holm(table["p"].to_numpy(float)))
    return table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)].reset_index(drop=True), notes
