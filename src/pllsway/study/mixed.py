"""A linear mixed model of the same responses that `pllsway.study.compare` compares, for
studies that report it that way (docs/statistics.md).

For each quantity, the level x frequency model with a participant random effect, its
variances apart at each frequency (statsmodels MixedLM, REML, fitted frequency by
frequency):

    y ~ 1 + b   with a random intercept per participant, at each frequency,

where y is ln G (gain) or theta in deg (phase, unwrapped around its circular mean) and b is
1 in level b, 0 in level a (with one response per participant, between groups, the random
intercept is the residual and the model is least squares). The coefficient of b is the
level effect at that frequency: exp of it is the gain ratio b/a, itself the phase
difference b - a (deg), with Wald intervals and p-values on Student's t
(`_degrees_of_freedom`; the normal's rejected 7.7 % of null rows with twelve participants).
One model over all frequencies (y ~ C(f) + C(f):b) would share one residual variance among
them, and the responses near the drift (0.3 Hz) vary several times more than those at 0.8
Hz: its tests then rejected 15 % of null cohorts (family-wise, against 5 % nominal). The
permutation tests of `compare_levels` are exact; docs/statistics.md has both error rates.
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


def _degrees_of_freedom(g: pd.DataFrame) -> int:
    """Degrees of freedom of the level effect's Wald t: participants - 1 when every one has
    both levels (then the estimate and its error are the paired t test's), else
    participants - 2 (the two-sample t test's)."""
    n = g["participant"].nunique()
    both = (g.groupby("participant")["b"].nunique() == 2).all()
    return max(n - 1 if both else n - 2, 1)


def _test_name(g: pd.DataFrame) -> str:
    if (g.groupby("participant").size() == 1).all():
        return (f"least squares at this frequency (one response per participant), t "
                f"({_degrees_of_freedom(g)} df)")
    return (f"MixedLM (REML) at this frequency, participant random intercept, Wald t "
            f"({_degrees_of_freedom(g)} df)")


def _fit(d: pd.DataFrame, y: str, notes: list, f: str):
    """The fitted MixedLM of `y` at one frequency `f`, or None (and a note) when it
    cannot be fitted."""
    import statsmodels.formula.api as smf

    one_each = bool((d.groupby("participant").size() == 1).all())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if one_each:  # a random intercept per response is the residual: least squares
                res = smf.ols(f"{y} ~ b", d).fit()
            else:
                res = smf.mixedlm(f"{y} ~ b", d, groups=d["participant"]).fit(reml=True)
        except (ValueError, np.linalg.LinAlgError) as exc:
            notes.append(f"{y} at {f} Hz: the mixed model could not be fitted ({exc})")
            return None
    said = sorted({str(w.message).split("\n")[0] for w in caught})
    if said:
        notes.append(f"{y} at {f} Hz: " + "; ".join(said))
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
    from scipy.stats import t as student

    notes: list = []
    rows = []
    for q, y in (("gain", "ln_gain"), ("phase", "phase_deg")):
        for f, g in d.groupby("f", sort=False):
            res = _fit(g, y, notes, f)
            est = lo = hi = p = np.nan
            se = float(res.bse["b"]) if res is not None and "b" in res.params.index else 0.0
            if np.isfinite(se) and se > 0:
                c = float(res.params["b"])
                df = _degrees_of_freedom(g)
                q_t = float(student.ppf((1 + CONFIDENCE) / 2, df))
                est, lo, hi = c, c - q_t * se, c + q_t * se
                p = float(2 * student.sf(abs(c / se), df))
                if q == "gain":
                    est, lo, hi = np.exp(est), np.exp(lo), np.exp(hi)
            rows.append({"f_hz": float(g["f_hz"].iloc[0]), "quantity": q,
                         "level_a": levels[0], "level_b": levels[1], "estimate": est,
                         "ci_lower": lo, "ci_upper": hi, "p": p,
                         "n": int(g["participant"].nunique()),
                         "test": _test_name(g),
                         "unit": "ratio b/a" if q == "gain" else "deg (b - a)",
                         "n_trials_a": int(g.loc[g["b"] == 0, "n_trials"].sum()),
                         "n_trials_b": int(g.loc[g["b"] == 1, "n_trials"].sum()),
                         "trials": trials, "covariate": ""})
    table = pd.DataFrame(rows).sort_values(["f_hz", "quantity"], kind="stable")
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted",
                 holm(table["p"].to_numpy(float)))
    return table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)].reset_index(drop=True), notes
