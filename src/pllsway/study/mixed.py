"""A linear mixed model of the same responses that `pllsway.study.compare` compares, for
studies that report it that way (docs/statistics.md): the level effect at one frequency
(`level_effect`; the table of every frequency is `pllsway.app.comparison_tables.mixed_model`).

For each quantity, the level x frequency model with a participant random effect, its
variances apart at each frequency (statsmodels MixedLM, REML, fitted frequency by
frequency):

    y ~ 1 + b   with a random intercept per participant, at each frequency,

where y is ln G (gain) or theta in deg (phase, unwrapped around its circular mean) and b is
1 in level b, 0 in level a (with one response per participant, between groups, the random
intercept is the residual and the model is least squares). The coefficient of b is the
level effect at that frequency: exp of it is the gain ratio b/a, itself the phase
difference b - a (deg), with Wald intervals and p-values on Student's t
(`degrees_of_freedom`; the normal's rejected 7.7 % of null rows with twelve participants).
One model over all frequencies (y ~ C(f) + C(f):b) would share one residual variance among
them, and the responses near the drift (0.3 Hz) vary several times more than those at 0.8
Hz: its tests then rejected 15 % of null cohorts (family-wise, against 5 % nominal). The
permutation tests of `compare_levels` are exact; docs/statistics.md has both error rates.
"""

from __future__ import annotations

import warnings

import numpy as np

from .compare import CONFIDENCE

__all__ = ["level_effect", "degrees_of_freedom"]


def degrees_of_freedom(b: np.ndarray, groups: np.ndarray) -> int:
    """Degrees of freedom of the level effect's Wald t: participants - 1 when every one has
    both levels (then the estimate and its error are the paired t test's), else
    participants - 2 (the two-sample t test's)."""
    names = np.unique(groups)
    both = all(np.unique(b[groups == g]).size == 2 for g in names)
    return max(names.size - 1 if both else names.size - 2, 1)


def level_effect(y, b, groups) -> dict:
    """The level effect on `y` at one frequency (module docstring).

    Parameters
    ----------
    y : array_like
        The response of each participant and level (ln G, or theta in deg).
    b : array_like
        1 in level b, 0 in level a.
    groups : array_like
        The participant of each response.

    Returns
    -------
    dict
        ``estimate, lo, hi, p`` (NaN where the model cannot be fitted), ``df``, ``test``
        (how it was made) and ``notes`` (what the fit said: convergence, a boundary).
    """
    import statsmodels.api as sm
    from scipy.stats import t as student

    y, b, groups = np.asarray(y, float), np.asarray(b, float), np.asarray(groups)
    df = degrees_of_freedom(b, groups)
    one_each = np.unique(groups).size == groups.size
    test = ("least squares at this frequency (one response per participant), t" if one_each
            else "MixedLM (REML) at this frequency, participant random intercept, Wald t")
    notes: list = []
    out: dict = {"estimate": np.nan, "lo": np.nan, "hi": np.nan, "p": np.nan, "df": df,
                 "test": f"{test} ({df} df)", "notes": notes}
    exog = np.column_stack([np.ones_like(b), b])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = (sm.OLS(y, exog).fit() if one_each else  # the random intercept: residual
                   sm.MixedLM(y, exog, groups=groups).fit(reml=True))
        except (ValueError, np.linalg.LinAlgError) as exc:
            notes.append(f"the mixed model could not be fitted ({exc})")
            return out
    notes += sorted({str(w.message).split("\n")[0] for w in caught})
    se = float(np.asarray(res.bse)[1])
    if not (np.isfinite(se) and se > 0):
        notes.append("the level effect has no standard error")
        return out
    c = float(np.asarray(res.params)[1])
    q = float(student.ppf((1 + CONFIDENCE) / 2, df))
    out.update(estimate=c, lo=c - q * se, hi=c + q * se,
               p=float(2 * student.sf(abs(c / se), df)))
    return out
