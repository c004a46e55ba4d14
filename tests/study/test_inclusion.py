"""One rule for what a cohort analysis uses: flagged values and models not kept stay out."""

import numpy as np
import pandas as pd

from pllsway.study.inclusion import (
    left_out_text,
    model_kept,
    model_trials,
    usable_records,
    usable_value,
)


def _rec(verdict, **values):
    return {"adequacy": {"verdict": verdict}, "flagged": {}, **values}


def test_only_adequate_and_indistinguishable_models_are_kept():
    assert [model_kept(_rec(v)) for v in
            ("adequate", "indistinguishable", "inadequate", "undetermined", None)] == [
        True, True, False, False, False]


def test_flagged_and_undetermined_values_are_not_usable():
    rec = _rec("adequate", tau_d_s=0.3, f_q_hz=None, A_f=8.0,
               flagged={"A_f": {"kind": "bound", "reason": "on a bound"}})
    assert usable_records({"S1": rec}, ("tau_d_s", "f_q_hz", "A_f")) == {
        "S1": {"tau_d_s": 0.3, "f_q_hz": None, "A_f": None}}
    assert usable_value(rec, "tau_d_s") == 0.3


def test_the_model_columns_of_a_model_not_kept_are_blanked_and_said():
    trials = pd.DataFrame({"subject": ["S1", "S1", "S2"], "theta_deg": [-10.0, -50.0, -30.0],
                           "theta_model_deg": [-12.0, -48.0, -31.0],
                           "B_model_mm": [1.0, 2.0, 3.0], "lambda": [-0.5, 0.5, 0.0]})
    df, dropped = model_trials(trials, {"S1": _rec("inadequate"), "S2": _rec("adequate")})
    assert dropped == {"S1": "inadequate"}
    assert df.loc[df.subject == "S1", ["theta_model_deg", "B_model_mm", "lambda"]].isna().all(
        axis=None)
    np.testing.assert_array_equal(df["theta_deg"], trials["theta_deg"])  # the data stay
    assert df.loc[2, "theta_model_deg"] == -31.0
    assert "S1" in left_out_text(dropped) and "inadequate" in left_out_text(dropped)
    assert left_out_text({}) == ""
