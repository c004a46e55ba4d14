"""The statistics of comparisons (`pllsway.study.compare`, and the tables of
`pllsway.app.comparison_tables`) against arithmetic, combinatorics and scipy's own
permutation tests."""

import itertools

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from pllsway.app import comparison_tables as tables
from pllsway.errors import PllswayInputError
from pllsway.study import compare as cmp


def _responses(values: dict, f_hz=0.5):
    """participant_responses rows from {(participant, level): (gain, theta_deg)}."""
    return pd.DataFrame([{"participant": p, "level": lev, "f_hz": f_hz,
                          "ln_gain": np.log(g), "theta_rad": np.radians(th), "n_trials": 1}
                         for (p, lev), (g, th) in values.items()])


def test_frequencies_are_grouped_by_measurement_not_by_name():
    # a trial named for 0.2 Hz whose platform moved at 0.1 Hz joins the 0.1 Hz trials
    trials = pd.DataFrame({
        "participant": ["p1", "p1", "p1", "p2", "p2", "p2"],
        "condition": ["a"] * 6, "trial": ["f1", "f2", "f4", "f1", "f2", "f4"],
        "f_platform_hz": [0.1000, 0.2001, 0.4, 0.1003, 0.0999, 0.401],
        "gain": [1.0, 2.0, 3.0, 1.0, 1.0, 3.0], "theta_deg": [0.0] * 6, "locked": [True] * 6})
    resp = tables.participant_responses(trials, "condition")
    p2 = resp[resp["participant"] == "p2"]
    # the groups' medians: of 0.1, 0.1003, 0.0999 and 0.2001 is 0.1; of 0.4 and 0.401, 0.4005
    assert sorted(p2["f_hz"]) == pytest.approx([0.1, 0.4005])
    assert int(p2.loc[p2["f_hz"] < 0.15, "n_trials"].iloc[0]) == 2


def test_a_participants_repeats_are_averaged_geometrically_and_circularly():
    trials = pd.DataFrame({"participant": ["p"] * 2, "condition": ["a"] * 2,
                           "f_platform_hz": [0.5, 0.5], "gain": [1.0, 4.0],
                           "theta_deg": [170.0, -170.0], "locked": [True, False]})
    r = tables.participant_responses(trials, "condition").iloc[0]
    assert np.exp(r["ln_gain"]) == pytest.approx(2.0)  # sqrt(1 x 4)
    assert abs(np.degrees(r["theta_rad"])) == pytest.approx(180.0)  # not 0, the linear mean
    locked = tables.participant_responses(trials, "condition", locked_only=True).iloc[0]
    assert locked["n_trials"] == 1 and np.exp(locked["ln_gain"]) == pytest.approx(1.0)


def test_paired_estimates_are_the_geometric_mean_ratio_and_the_circular_mean_difference():
    # ratios 2, 0.5, 4, 1 -> (2 x 0.5 x 4 x 1)^(1/4) = sqrt(2); phase differences across
    # +-180: from 170 to -170 is +20 (b leads), every participant
    values = {}
    for i, (ga, gb) in enumerate([(1, 2), (2, 1), (1, 4), (3, 3)]):
        values[(f"p{i}", "a")] = (ga, 170.0)
        values[(f"p{i}", "b")] = (gb, -170.0)
    t = tables.compare_levels(_responses(values), by="condition", levels=("a", "b")).table
    gain, phase = (t[t["quantity"] == q].iloc[0] for q in ("gain", "phase"))
    assert gain["estimate"] == pytest.approx(np.sqrt(2.0))
    assert phase["estimate"] == pytest.approx(20.0)
    assert gain["n"] == 4 and "paired" in gain["test"]


def test_paired_p_is_the_exact_sign_flip_p():
    # five positive log ratios: of the 32 sign flips only the identity and its mirror
    # reach |mean| -> p = 2 / 32
    values = {}
    for i, r in enumerate([1.1, 1.3, 1.2, 1.5, 1.05]):
        values[(f"p{i}", "a")] = (1.0, 0.0)
        values[(f"p{i}", "b")] = (r, 0.0)
    t = tables.compare_levels(_responses(values), by="condition").table
    assert t.loc[t["quantity"] == "gain", "p"].iloc[0] == pytest.approx(2 / 32)
    assert "all 32 sign flips" in t["test"].iloc[0]


def test_paired_and_unpaired_p_equal_scipys_permutation_tests(rng):
    a, b = rng.normal(0, 0.3, 8), rng.normal(0.2, 0.3, 8)
    values = {**{(f"p{i}", "a"): (np.exp(x), 0.0) for i, x in enumerate(a)},
              **{(f"p{i}", "b"): (np.exp(x), 0.0) for i, x in enumerate(b)}}
    paired = tables.compare_levels(_responses(values), by="condition").table
    ref = stats.permutation_test((a, b), lambda x, y, axis: np.mean(y - x, axis=axis),
                                 permutation_type="samples", n_resamples=np.inf)
    assert paired["p"].iloc[0] == pytest.approx(ref.pvalue)
    groups = {**{(f"a{i}", "a"): (np.exp(x), 0.0) for i, x in enumerate(a[:5])},
              **{(f"b{i}", "b"): (np.exp(x), 0.0) for i, x in enumerate(b[:5])}}
    unpaired = tables.compare_levels(_responses(groups), by="group").table
    ref = stats.permutation_test((a[:5], b[:5]),
                                 lambda x, y, axis: np.mean(y, axis=axis) - np.mean(x, axis=axis),
                                 permutation_type="independent", n_resamples=np.inf)
    assert "unpaired, all 252 label permutations" in unpaired["test"].iloc[0]
    assert unpaired["p"].iloc[0] == pytest.approx(ref.pvalue)


def test_hotellings_t2_is_the_textbook_statistic(rng):
    d = rng.normal(0.1, 1.0, (9, 2))
    expected = 9 * d.mean(0) @ np.linalg.inv(np.cov(d.T)) @ d.mean(0)
    assert cmp._hotelling_one(d) == pytest.approx(expected)
    x = rng.normal(size=(11, 2))
    labels = np.r_[np.zeros(5, bool), np.ones(6, bool)][None, :]
    xa, xb = x[:5], x[5:]
    pooled = (4 * np.cov(xa.T) + 5 * np.cov(xb.T)) / 9
    diff = xb.mean(0) - xa.mean(0)
    expected = 5 * 6 / 11 * diff @ np.linalg.inv(pooled) @ diff
    assert cmp._two_sample_t2(x, labels)[0] == pytest.approx(expected)


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04: x3, x2, x1 = 0.03, 0.06, 0.04 -> running max 0.03, 0.06, 0.06
    assert cmp.holm([0.01, 0.04, 0.03, np.nan]).tolist()[:3] == pytest.approx([0.03, 0.06, 0.06])
    assert np.isnan(cmp.holm([0.01, 0.04, 0.03, np.nan])[3])


def test_no_interval_from_too_few_participants_and_an_interval_across_180_deg(rng):
    few = {(f"p{i}", lev): (1.0 + i, 0.0) for i in range(3) for lev in "ab"}
    t = tables.compare_levels(_responses(few), by="condition").table
    assert t["ci_lower"].isna().all()
    # phases near +-180 in one level: the interval sits around 180, not across the circle
    near = pd.DataFrame([{"participant": f"p{i}", "level": "a", "f_hz": 0.5, "ln_gain": 0.0,
                          "theta_rad": np.radians(180 + d), "n_trials": 1}
                         for i, d in enumerate(rng.normal(0, 5, 12))])
    row = tables.level_responses(near).iloc[0]
    width = (row["phase_hi_deg"] - row["phase_lo_deg"]) % 360
    assert width < 20 and abs(abs(row["phase_deg"]) - 180) < 5


def test_levels_that_are_not_there_are_refused_by_name():
    values = {(f"p{i}", lev): (1.0, 0.0) for i in range(4) for lev in ("yo", "yf")}
    with pytest.raises(PllswayInputError, match="no level xx"):
        tables.compare_levels(_responses(values), by="condition", levels=("yo", "xx"))
    with pytest.raises(PllswayInputError, match="paired"):
        groups = {(f"p{i}", "yo" if i < 2 else "yf"): (1.0, 0.0) for i in range(4)}
        tables.compare_levels(_responses(groups), by="group", paired=True)


def test_covariate_correlation_is_pearsons_r(rng):
    x = rng.normal(size=10)
    g = np.exp(0.5 * x + rng.normal(0, 0.3, 10))
    resp = pd.DataFrame([{"participant": f"p{i}", "level": "a", "f_hz": 0.5,
                          "ln_gain": np.log(gi), "theta_rad": 0.1 * i, "n_trials": 1}
                         for i, gi in enumerate(g)])
    t = tables.covariate_correlations(resp, pd.Series(x, index=[f"p{i}" for i in range(10)]),
                                   name="mssq")
    row = t[t["quantity"] == "gain"].iloc[0]
    assert row["estimate"] == pytest.approx(stats.pearsonr(x, np.log(g)).statistic)
    assert row["covariate"] == "mssq" and row["ci_lower"] < row["estimate"] < row["ci_upper"]


def test_the_sign_flips_enumerate_every_arrangement_once():
    s, how = cmp._sign_flips(4, np.random.default_rng(0))
    assert len({tuple(r) for r in s}) == 16 == len(s) and (s[0] == 1).all()
    perms, how = cmp._label_permutations(3, 2, np.random.default_rng(0))
    assert len(perms) == len(list(itertools.combinations(range(5), 2)))
    assert perms[0].tolist() == [False, False, False, True, True]


@pytest.mark.parametrize("paired", [True, False])
def test_an_interval_excludes_no_difference_exactly_when_p_is_below_005(rng, paired):
    # the intervals invert the permutation test: the duality of a test and its interval,
    # checked on draws around the threshold (effects of 0 to 1.2 sd), both sides of it met
    seen = set()
    for shift in np.linspace(0.0, 1.2, 8):
        a, b = rng.normal(0, 0.3, 7), rng.normal(shift * 0.3, 0.3, 7)
        ph_a, ph_b = rng.normal(0, 0.2, 7), rng.normal(shift * 0.2, 0.2, 7)
        if paired:
            values = {**{(f"p{i}", "a"): (np.exp(x), np.degrees(y)) for i, (x, y)
                         in enumerate(zip(a, ph_a))},
                      **{(f"p{i}", "b"): (np.exp(x), np.degrees(y)) for i, (x, y)
                         in enumerate(zip(b, ph_b))}}
        else:
            values = {**{(f"a{i}", "a"): (np.exp(x), np.degrees(y)) for i, (x, y)
                         in enumerate(zip(a, ph_a))},
                      **{(f"b{i}", "b"): (np.exp(x), np.degrees(y)) for i, (x, y)
                         in enumerate(zip(b, ph_b))}}
        t = tables.compare_levels(_responses(values), by="x", paired=paired).table
        for q, null in (("gain", 1.0), ("phase", 0.0)):
            r = t[t["quantity"] == q].iloc[0]
            excluded = not r["ci_lower"] <= null <= r["ci_upper"]
            assert excluded == (r["p"] <= 0.05), (shift, q, r.to_dict())
            seen.add(excluded)
    assert seen == {True, False}


def test_the_mixed_models_effect_of_a_balanced_paired_design_is_the_mean_difference(rng):
    # in a balanced design with a random intercept per participant, the GLS estimate of the
    # level effect is the mean within-participant difference (the intercepts cancel)
    a = rng.normal(0, 1.0, 10)  # participants differ much more than their two levels
    b = a + 0.2 + rng.normal(0, 0.1, 10)
    values = {**{(f"p{i}", "a"): (np.exp(x), 0.0) for i, x in enumerate(a)},
              **{(f"p{i}", "b"): (np.exp(x), 0.0) for i, x in enumerate(b)}}
    table, _ = tables.mixed_model(_responses(values), by="condition", levels=("a", "b"))
    gain = table[table["quantity"] == "gain"].iloc[0]
    assert np.log(gain["estimate"]) == pytest.approx(np.mean(b - a), rel=1e-4)
    assert gain["ci_lower"] < gain["estimate"] < gain["ci_upper"] and gain["p"] < 0.01
