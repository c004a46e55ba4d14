"""Population estimates (`pllsway.study.population`) against Student's t and the inclusion
rule."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from pllsway.study.population import POPULATION_COLUMNS
from pllsway.study.population import population_estimates as _rows


def population_estimates(records, levels=None):
    return pd.DataFrame(_rows(records, levels), columns=[*POPULATION_COLUMNS, "se_source",
                                                        "reason"])


def _record(tau, hw=0.002, *, flagged=None, basis="data", f_q=0.6, A_f=8.0, group="g"):
    return {"tau_d_s": tau, "f_q_hz": f_q, "A_f": A_f, "group": group,
            "basis": {"tau_d_s": basis, "f_q_hz": basis, "A_f": basis},
            "flagged": flagged or {},
            "design_precision": {"parameters": {k: {"half_width_95": hw * s}
                                                for k, s in (("tau_d_s", 1), ("f_q_hz", 1),
                                                             ("A_f", 10))}}}


def test_with_equal_errors_below_the_spread_the_interval_is_students():
    # Paule-Mandel sets tau^2 so that Q = k - 1; with equal errors the weights are equal and
    # the HKSJ interval is mean +- t(k-1) s / sqrt(k), Student's interval of the values
    taus = np.array([0.21, 0.26, 0.24, 0.30, 0.22])
    t = population_estimates({f"S{i}": _record(v) for i, v in enumerate(taus)})
    row = t[t["parameter"] == "tau_d_s"].iloc[0]
    half = stats.t.ppf(0.975, 4) * taus.std(ddof=1) / np.sqrt(5)
    assert row["estimate"] == pytest.approx(taus.mean())
    assert (row["ci_lower"], row["ci_upper"]) == pytest.approx((taus.mean() - half,
                                                                taus.mean() + half))
    # the between-subject sd: the values' variance less the subjects' own error variance
    se = 0.002 / stats.norm.ppf(0.975)
    assert row["sd_between"] == pytest.approx(np.sqrt(taus.var(ddof=1) - se ** 2), rel=1e-3)
    assert row["n_subjects"] == 5 and row["basis"] == "data"


def test_only_usable_values_from_the_data_enter_and_too_few_give_null():
    recs = {"a": _record(0.2), "b": _record(0.3),
            "c": _record(0.9, flagged={"tau_d_s": {"kind": "bound"}}),
            "d": _record(0.25, basis="design")}
    row = population_estimates(recs).set_index("parameter").loc["tau_d_s"]
    assert row["n_subjects"] == 2 and pd.isna(row["estimate"]) and pd.isna(row["basis"])
    assert row["reason"] == ("2 of 4 subject(s) give tau_d_s (at least 3 are needed): "
                             "1 undetermined by their trials, 1 flagged (bound)")


def test_levels_are_pooled_apart_and_A_f_on_the_log_scale():
    recs = {f"y{i}": _record(0.25, A_f=a, group="young") for i, a in enumerate((4, 8, 16))}
    recs |= {f"o{i}": _record(0.35, A_f=8.0, group="old") for i in range(3)}
    t = population_estimates(recs, {s: r["group"] for s, r in recs.items()})
    young = t[(t["level"] == "young") & (t["parameter"] == "A_f")].iloc[0]
    # exp of the mean of ln 4, ln 8, ln 16: the spread (ln 2) is 700 times the errors, so the
    # random-effects weights are equal to 1e-5
    assert young["estimate"] == pytest.approx(8.0, rel=1e-4)
    old = t[(t["level"] == "old") & (t["parameter"] == "tau_d_s")].iloc[0]
    assert old["estimate"] == pytest.approx(0.35)
    assert sorted(t["level"].unique()) == ["old", "young"]
