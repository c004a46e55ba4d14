"""The files of a fit (`pllsway.io.fit_files`): model.json, trials.csv and table.csv written
as docs/conventions.md says (fixed key order, null and empty cells for undetermined values,
true/false) and parsed back with their types; a subject's files read back checked, with
the file that is wrong named."""

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.fit_files import (
    MODEL_FILE,
    TABLE_FILE,
    TRIALS_FILE,
    parse_table,
    parse_trials,
    read_subject_fit_texts,
    read_table,
    subject_fit_texts,
    table_text,
    write_fit_texts,
    write_subject_fit,
    write_table,
)
from pllsway.study.table import MARK_COLUMNS, TABLE_COLUMNS, table_row, table_with_summary

NAN = float("nan")
COLUMNS = ("trial", "f_platform_hz", "A_platform_mm", "locked", "theta_deg", "B_mm")


def _record(subject="S1", **change):
    """A subject's model.json contents: a model, counts, an undetermined value (NaN)."""
    d = {"subject": subject, "fs_hz": 100.0, "method": "paper", "tau_d_s": 0.25,
         "f_q_hz": 0.6, "A_q_mm": 0.5, "phi_q_rad": 0.1, "tau_f_s": 0.2, "A_f": 6.0,
         "g": [1.0, 0.0, 0.2], "ar_coeffs": [-0.9], "ar_sigma2_mm2": 0.01, "n_trials": 3,
         "n_locked": 2, "warnings": ["a warning"], "lock_pct": 200 / 3, "E_theta_deg": 5.5,
         "E_a_mm": NAN}
    d.update(change)
    return d


@dataclass
class _Estimate:
    """What `subject_fit_texts` takes of a `SubjectEstimate`."""

    record: dict
    rows: list
    subject: str = "S1"
    trial_columns: tuple = COLUMNS

    def to_dict(self):
        return dict(self.record)

    def trial_rows(self):
        return self.rows


# trial names that look like numbers or booleans: text columns must stay text
ROWS = [{"trial": "007", "f_platform_hz": 0.5, "A_platform_mm": 1.0, "locked": True,
         "theta_deg": -40.0, "B_mm": 2.0},
        {"trial": "true", "f_platform_hz": 0.75, "A_platform_mm": 1.25, "locked": False,
         "theta_deg": NAN, "B_mm": 1.5},
        {"trial": "1e3", "f_platform_hz": 1 / 3, "A_platform_mm": 2.0, "locked": True,
         "theta_deg": -91.5, "B_mm": 0.5}]


@pytest.fixture
def estimate():
    return _Estimate(_record(), ROWS)


def test_model_json_is_the_record_in_order_with_null_for_undetermined(estimate):
    texts = subject_fit_texts(estimate)
    assert set(texts) == {MODEL_FILE, TRIALS_FILE}
    d = json.loads(texts[MODEL_FILE])
    assert list(d) == list(_record())  # the record's key order, as given
    assert d["E_a_mm"] is None and "NaN" not in texts[MODEL_FILE]
    assert d["lock_pct"] == 200 / 3  # shortest round-trip float: the same double back
    assert "inputs" not in d
    d = json.loads(subject_fit_texts(estimate, {"trial_1.csv": "ab12"})[MODEL_FILE])
    assert list(d)[-1] == "inputs" and d["inputs"] == {"trial_1.csv": "ab12"}


def test_trials_csv_has_one_line_per_trial_in_the_documented_cells(estimate):
    lines = subject_fit_texts(estimate)[TRIALS_FILE].splitlines()
    assert lines[0] == ",".join(COLUMNS)
    # 10 significant digits, true/false, an empty cell for an undetermined value
    assert lines[1:] == ["007,0.5,1,true,-40,2", "true,0.75,1.25,false,,1.5",
                         "1e3,0.3333333333,2,true,-91.5,0.5"]


def test_written_texts_read_back_the_same(estimate, tmp_path):
    d = write_subject_fit(tmp_path, estimate, {"trial_1.csv": "ab12"})
    folder = tmp_path / "S1"
    assert sorted(p.name for p in folder.iterdir()) == [MODEL_FILE, TRIALS_FILE]
    assert d == json.loads((folder / MODEL_FILE).read_text(encoding="utf-8"))
    assert d["inputs"] == {"trial_1.csv": "ab12"}
    assert read_subject_fit_texts(folder) == subject_fit_texts(estimate,
                                                               {"trial_1.csv": "ab12"})


def test_write_fit_texts_writes_each_text_under_its_name(tmp_path):
    write_fit_texts(tmp_path, {"a.txt": "one\n", "b.csv": "x\n1\n"})
    assert (tmp_path / "a.txt").read_text() == "one\n"
    assert (tmp_path / "b.csv").read_text() == "x\n1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.csv"]  # no temporaries


def test_parse_trials_keeps_text_parses_bools_and_empty_cells_are_nan(estimate, tmp_path):
    text = subject_fit_texts(estimate)[TRIALS_FILE]
    df = parse_trials(text)
    assert list(df.columns) == list(COLUMNS)
    assert list(df["trial"]) == ["007", "true", "1e3"]  # text, not 7, True, 1000.0
    assert df["locked"].dtype == bool and list(df["locked"]) == [True, False, True]
    assert df["theta_deg"].dtype == float and math.isnan(df["theta_deg"][1])
    # 10 significant digits: 1/3 back within half a unit of the 10th digit
    assert df["f_platform_hz"][2] == pytest.approx(1 / 3, rel=5e-10)
    (tmp_path / TRIALS_FILE).write_text(text, encoding="utf-8")
    assert parse_trials(tmp_path / TRIALS_FILE).equals(df)  # a path reads the same


def _table_rows():
    """Table I rows of two subjects (one flagged, one with an undetermined value)."""
    a = table_row(_record("A", basis={"f_q_hz": "design"}, adequacy={"verdict": "adequate"}))
    b = table_row(_record("true", tau_d_s=0.35, A_q_mm=None,
                          flagged={"A_f": {"kind": "range"}}))
    return table_with_summary([a, b])


def test_table_csv_has_the_documented_columns_and_rows(tmp_path):
    rows = _table_rows()
    write_table(tmp_path, rows)
    text = (tmp_path / TABLE_FILE).read_text(encoding="utf-8")
    assert text == table_text(rows)
    lines = text.splitlines()
    assert lines[0].split(",") == list(TABLE_COLUMNS + MARK_COLUMNS)
    assert [ln.split(",")[0] for ln in lines[1:]] == ["A", "true", "mean", "std", "n"]
    cells = dict(zip(lines[0].split(","), lines[2].split(",")))
    assert cells["A_q_mm"] == "" and cells["flagged"] == "A_f" and cells["adequate"] == ""


def test_parse_table_keeps_subjects_and_marks_as_text():
    df = parse_table(table_text(_table_rows()))
    assert list(df["subject"]) == ["A", "true", "mean", "std", "n"]  # "true" stays text
    assert list(df["adequate"]) == ["yes", "", "", "", ""]  # an empty mark is "", not NaN
    assert list(df["design_determined"][:2]) == ["f_q_hz", ""]
    assert df["tau_d_s"].dtype == float and math.isnan(df["A_q_mm"][1])
    # the mean of 0.25 and 0.35 and the sample std, to table.csv's 10 significant digits
    assert df["tau_d_s"][2] == pytest.approx(0.3, rel=5e-10)
    assert df["tau_d_s"][3] == pytest.approx(np.std([0.25, 0.35], ddof=1), rel=5e-10)
    assert df["tau_d_s"][4] == 2 and df["A_q_mm"][4] == 1


def test_read_table_gives_floats_and_text(tmp_path):
    write_table(tmp_path, _table_rows())
    rows = read_table(tmp_path / TABLE_FILE)
    assert [r["subject"] for r in rows] == ["A", "true", "mean", "std", "n"]
    assert rows[0]["tau_d_s"] == 0.25 and isinstance(rows[4]["tau_d_s"], float)
    assert math.isnan(rows[1]["A_q_mm"]) and rows[1]["flagged"] == "A_f"


def _written(tmp_path, estimate):
    write_subject_fit(tmp_path, estimate)
    return tmp_path / "S1"


@pytest.mark.parametrize("name", [MODEL_FILE, TRIALS_FILE])
def test_a_missing_file_is_refused_by_name(tmp_path, estimate, name):
    folder = _written(tmp_path, estimate)
    (folder / name).unlink()
    with pytest.raises(PllswayInputError, match="file not found") as err:
        read_subject_fit_texts(folder)
    assert str(err.value.source) == str(folder / name)


@pytest.mark.parametrize("text", ["[1, 2]", '"S1"', "null"])
def test_a_model_json_that_is_not_an_object_is_refused(tmp_path, estimate, text):
    folder = _written(tmp_path, estimate)
    (folder / MODEL_FILE).write_text(text)
    with pytest.raises(PllswayInputError, match=r"not a pllsway fit \(not a JSON object\)") \
            as err:
        read_subject_fit_texts(folder)
    assert str(err.value.source) == str(folder / MODEL_FILE)


def test_invalid_json_is_refused_naming_the_file(tmp_path, estimate):
    folder = _written(tmp_path, estimate)
    (folder / MODEL_FILE).write_text('{"subject": "S1", "fs_hz": ')
    with pytest.raises(PllswayInputError, match="invalid JSON") as err:
        read_subject_fit_texts(folder)
    assert str(err.value.source) == str(folder / MODEL_FILE)


@pytest.mark.parametrize("fs, problem", [
    (0, "sampling rate 0 Hz is not a positive number"),
    (1e9, "sampling rate 1e+09 Hz is implausible"),
    ("fast", "sampling rate 'fast' is not a number"),
])
def test_a_bad_fs_hz_is_refused_naming_file_and_field(tmp_path, estimate, fs, problem):
    folder = _written(tmp_path, estimate)
    d = json.loads((folder / MODEL_FILE).read_text())
    d["fs_hz"] = fs
    (folder / MODEL_FILE).write_text(json.dumps(d))
    with pytest.raises(PllswayInputError) as err:
        read_subject_fit_texts(folder)
    assert str(err.value.source) == str(folder / MODEL_FILE) and err.value.field == "fs_hz"
    assert problem in err.value.problem


@pytest.mark.parametrize("fs", [True, "100"])
def test_a_bool_or_string_fs_hz_is_refused(tmp_path, estimate, fs):
    estimate.record["fs_hz"] = fs
    folder = _written(tmp_path, estimate)
    with pytest.raises(PllswayInputError) as err:
        read_subject_fit_texts(folder)
    assert err.value.field == "fs_hz"


def test_an_undetermined_fs_hz_is_read(tmp_path, estimate):
    estimate.record["fs_hz"] = None
    folder = _written(tmp_path, estimate)
    assert json.loads(read_subject_fit_texts(folder)[MODEL_FILE])["fs_hz"] is None


def test_a_model_value_of_the_wrong_type_is_refused_by_field(tmp_path, estimate):
    estimate.record["A_f"] = "6"
    folder = _written(tmp_path, estimate)
    with pytest.raises(PllswayInputError, match="wrong type str") as err:
        read_subject_fit_texts(folder)
    assert str(err.value.source) == str(folder / MODEL_FILE) and err.value.field == "A_f"


@pytest.mark.parametrize("damage", [
    lambda text: text.replace("0.75", "fast"),  # text in a number column
    lambda text: text + "4,0.5,1,true,-40,extra\n",  # a row longer than the header
])
def test_a_trials_csv_that_cannot_be_parsed_is_refused_by_name(tmp_path, estimate, damage):
    folder = _written(tmp_path, estimate)
    path = folder / TRIALS_FILE
    path.write_text(damage(path.read_text()))
    with pytest.raises(PllswayInputError, match="not a pllsway fit") as err:
        read_subject_fit_texts(folder)
    assert str(err.value.source) == str(path)
