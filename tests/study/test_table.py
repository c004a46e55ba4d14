"""Table I: rows from model.json contents, marks, and the summary rows."""

import math

import pytest

from pllsway.study.table import (
    DESIGN_MARK,
    FLAG_MARK,
    format_table,
    table_row,
    table_with_summary,
)


def _model(subject, tau, verdict="adequate", flagged=(), design=("f_q_hz",)):
    return {"subject": subject, "tau_d_s": tau, "f_q_hz": 0.7, "A_q_mm": 1.0,
            "tau_f_s": 0.2, "A_f": 10.0, "lock_pct": 100.0, "E_theta_deg": 10.0,
            "E_a_mm": 0.5, "basis": {k: "design" for k in design},
            "adequacy": {"verdict": verdict},
            "flagged": {k: {"kind": "range", "reason": "r"} for k in flagged}}


def test_marks_come_from_model_json():
    row = table_row(_model("S1", 0.3, verdict="inadequate", flagged=("tau_d_s",)))
    assert row["design_determined"] == "f_q_hz"
    assert row["adequate"] == "no" and row["flagged"] == "tau_d_s"
    assert table_row(_model("S2", 0.3, verdict="undetermined"))["adequate"] == ""


def test_flagged_values_are_left_out_of_mean_std_and_counted():
    rows = [table_row(_model("a", 0.2)), table_row(_model("b", 0.3)),
            table_row(_model("c", 2.0, flagged=("tau_d_s",)))]
    mean, std, n = table_with_summary(rows)[-3:]
    assert (mean["subject"], std["subject"], n["subject"]) == ("mean", "std", "n")
    assert mean["tau_d_s"] == pytest.approx(0.25) and n["tau_d_s"] == 2
    assert std["tau_d_s"] == pytest.approx(math.sqrt(0.005))  # sample std of 0.2, 0.3
    assert n["f_q_hz"] == 3 and mean["design_determined"] == "f_q_hz"


def test_printed_table_marks_values_and_explains_the_marks():
    rows = table_with_summary([table_row(_model("a", 0.2)),
                               table_row(_model("c", 2.0, flagged=("tau_d_s",)))])
    text = format_table(rows)
    lines = text.splitlines()
    row_c = next(line for line in lines if line.split()[0] == "c")
    assert f"2.00{FLAG_MARK}" in row_c and f"0.70{DESIGN_MARK}" in row_c
    assert row_c.split()[-1] == "yes"
    assert any(line.startswith(DESIGN_MARK) for line in lines)
    assert any(line.startswith(FLAG_MARK) for line in lines)
    n_row = next(line for line in lines if line.split()[0] == "n")
    assert n_row.split()[1:3] == ["1", "2"]  # tau_d: one unflagged; F_q: both


def test_warning_summary_counts_by_kind():
    from pllsway.study.table import warning_counts, warning_summary

    a = {"warnings": ["w1", "w2"], "adequacy": {"verdict": "inadequate"},
         "flagged": {"tau_d_s": {"kind": "adequacy"}, "f_q_hz": {"kind": "adequacy"}}}
    b = {"warnings": ["w"], "adequacy": {"verdict": "adequate"},
         "flagged": {"A_f": {"kind": "range"}}}
    c = {"warnings": [], "adequacy": {"verdict": "adequate"}, "flagged": {}}
    lines = warning_summary({"a": warning_counts(a), "b": warning_counts(b),
                             "c": warning_counts(c)}, "OUT/SUBJECT/model.json")
    assert lines[0] == ("warnings: 2 of 3 subject(s) have warnings; adequacy: 2 adequate, "
                        "1 inadequate")
    assert lines[1] == ("flagged values (left out of mean and std): 2 of a model "
                        "inadequate or undetermined, 1 outside the plausible range")
    assert "OUT/SUBJECT/model.json" in lines[2]
    assert warning_summary({"c": warning_counts(c)}) == []
