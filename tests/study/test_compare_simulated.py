"""Error rate, power and coverage of the comparisons on cohorts of the benchmark's own
generator (`benchmarks.compare`: the full model, drift-like AR(2) noise, session-to-session
variation, each trial measured as the fit measures it): the smaller version of
``python -m benchmarks.compare``."""

import numpy as np
import pandas as pd
import pytest
from benchmarks import compare as bench

pytestmark = pytest.mark.slow

#: Family-wise rejections allowed in 60 null cohorts at a nominal 5 %: 3 expected; 9 or
#: more has probability 0.003 under Binomial(60, 0.05)
NULL_COHORTS, NULL_MAX = 60, 8
#: Cohorts with an effect, and the fewest that must find it: 80 % power (the issue's) less
#: two binomial standard errors of 20 cohorts (2 x sqrt(0.8 x 0.2 / 20) = 18 %): 13 of 20
EFFECT_COHORTS, EFFECT_MIN = 20, 13


def _tables(effect: str, n: int, paired: bool = True) -> pd.DataFrame:
    return pd.concat([bench.one((seed, 12, effect, paired)) for seed in range(n)],
                     ignore_index=True)


def test_no_effect_is_found_at_the_nominal_rate_and_the_intervals_cover():
    t = _tables("none", NULL_COHORTS)
    assert int(t.groupby("cohort")["p_adjusted"].min().lt(0.05).sum()) <= NULL_MAX
    rows = t[t["quantity"].isin(["gain", "phase"])]
    truth = bench.truth(rows, "none")
    covered = np.mean((rows["ci_lower"] <= truth) & (truth <= rows["ci_upper"]))
    # 360 intervals, correlated within a cohort: 95 % nominal, two standard errors of
    # the 60 cohorts' means (about 4 %) below it
    assert covered >= 0.91


def test_a_phase_lag_of_20_deg_is_found_and_estimated():
    t = _tables("phase", EFFECT_COHORTS)
    hit = t[(t["quantity"] == "phase") & (abs(t["f_hz"] - bench.EFFECT_HZ) < 0.02)]
    assert int((hit["p_adjusted"] < 0.05).sum()) >= EFFECT_MIN
    # the generator's lag is exact: the median estimate within 2 deg of -20
    assert abs(hit["estimate"].median() + bench.PHASE_LAG_DEG) < 2.0


def test_a_gain_of_14_is_found():
    t = _tables("gain", EFFECT_COHORTS)
    gain = t[t["quantity"] == "gain"]
    found = gain.groupby("cohort")["p_adjusted"].min().lt(0.05)
    assert int(found.sum()) >= EFFECT_MIN
