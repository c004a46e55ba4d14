"""`pllsway.app.trial_table`: a trials table from whatever holds it (DataFrame, rows, a fit),
the lock flag as trials.csv writes it (text), the platform's unit and amplitude per row (mm
or deg from the column it is in, also in a cohort that mixes both), frequencies grouped by
single linkage, the figure's "subject ..., method ..." label, and the model's parameters."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pllsway import PLLModel
from pllsway.app.trial_table import (
    FREQUENCY_TOL_HZ,
    amplitude_column,
    frequency_groups,
    locked_mask,
    model_parameters,
    platform_amplitude,
    platform_unit,
    source_label,
    trials_frame,
)
from pllsway.io.fit_files import parse_trials

#: A trials.csv as a fit writes it (docs/data-dictionary.md): `true`/`false`, empty cells
#: for undetermined model columns (the third trial has no model value).
TRIALS_CSV = """\
trial,f_platform_hz,A_platform_deg,locked,theta_deg,B_mm,theta_model_deg,B_model_mm,lambda
a,0.2,1.5,true,-30,2.5,-28,2.4,-0.7
b,0.4,1.5,false,-120,0.8,-100,1.1,0.2
c,0.404,3,true,-60,3.5,,,
"""


def test_a_written_trials_csv_gives_what_the_figures_read(tmp_path):
    path = tmp_path / "trials.csv"
    path.write_text(TRIALS_CSV, encoding="utf-8")
    for df in (parse_trials(path), pd.read_csv(path), pd.read_csv(path, dtype=str)):
        df = trials_frame(df)
        assert {"f_platform_hz", "locked", "theta_deg", "B_mm", "theta_model_deg",
                "B_model_mm", "lambda"} <= set(df.columns)
        assert amplitude_column(df) == "A_platform_deg"
        assert platform_unit(df).tolist() == ["deg"] * 3  # a tilting platform
        np.testing.assert_array_equal(locked_mask(df), [True, False, True])
        np.testing.assert_array_equal(platform_amplitude(df), [1.5, 1.5, 3.0])
        # 0.4 and 0.404 Hz are one frequency (within 0.01 Hz), labelled by their median
        np.testing.assert_allclose(frequency_groups(df["f_platform_hz"]),
                                   [0.2, 0.402, 0.402], atol=1e-12)  # rounded to 3 digits


def test_trials_frame_takes_a_frame_rows_or_a_fit():
    df = pd.DataFrame({"f_platform_hz": [0.5], "locked": [True]})
    assert trials_frame(df) is df
    assert trials_frame(SimpleNamespace(trials=df)) is df  # SubjectFit, CohortFit
    est = SimpleNamespace(trial_rows=lambda: [{"f_platform_hz": 0.5, "locked": True}])
    pd.testing.assert_frame_equal(trials_frame(est), df)  # SubjectEstimate
    rows = [{"f_platform_hz": 0.5, "locked": True}, {"f_platform_hz": 0.7, "locked": False}]
    assert trials_frame(rows)["f_platform_hz"].tolist() == [0.5, 0.7]
    assert trials_frame([]).empty


def test_trials_frame_refuses_rows_that_are_not_dicts():
    with pytest.raises(TypeError, match="not a list of tuple"):
        trials_frame([(0.5, True)])


def test_locked_mask_reads_bool_and_text_flags():
    assert locked_mask(pd.DataFrame({"locked": [True, False]})).tolist() == [True, False]
    text = pd.DataFrame({"locked": ["true", "False", "TRUE", "", None]})
    assert locked_mask(text).tolist() == [True, False, True, False, False]
    assert locked_mask(text).dtype == bool


def test_units_and_amplitudes_of_a_cohort_mixing_mm_and_deg():
    # what CohortFit.trials gives for one translating and one tilting subject: both
    # columns, each empty on the other subject's rows
    mm = pd.DataFrame({"subject": "m", "A_platform_mm": [1.0, 2.0]})
    deg = pd.DataFrame({"subject": "t", "A_platform_deg": [0.5]})
    both = pd.concat([mm, deg], ignore_index=True)
    assert platform_unit(both).tolist() == ["mm", "mm", "deg"]
    np.testing.assert_array_equal(platform_amplitude(both), [1.0, 2.0, 0.5])
    assert amplitude_column(both) == "A_platform_mm"  # the first, as documented
    assert platform_unit(mm).tolist() == ["mm", "mm"]


def test_a_table_without_amplitude_is_mm_and_nan():
    df = pd.DataFrame({"f_platform_hz": [0.5, 0.6]})
    assert platform_unit(df).tolist() == ["mm", "mm"]
    assert np.isnan(platform_amplitude(df)).all()


def test_frequency_groups_link_neighbours_and_keep_nan():
    f = [0.3, 0.2, 0.205, np.nan, 0.209, 0.5]
    got = frequency_groups(f)
    # 0.2, 0.205, 0.209: each within 0.01 Hz of the next, one group, median 0.205
    np.testing.assert_allclose(got[[1, 2, 4]], 0.205, atol=1e-12)
    assert got[0] == 0.3 and got[5] == 0.5 and np.isnan(got[3])
    assert FREQUENCY_TOL_HZ == 0.01


def test_frequency_groups_split_at_the_tolerance():
    # 0.25 and 0.5 are exact in binary: a gap of exactly tol starts a new group
    np.testing.assert_array_equal(frequency_groups([0.25, 0.5], tol_hz=0.25), [0.25, 0.5])
    np.testing.assert_array_equal(frequency_groups([0.25, 0.5], tol_hz=0.5), [0.375, 0.375])
    assert frequency_groups([]).size == 0


def test_source_label_of_a_fit_names_subject_and_method():
    fit = SimpleNamespace(subject="S1", method="paper")
    assert source_label(fit) == "subject S1, method paper"
    assert source_label(SimpleNamespace(method="nls")) == "method nls"
    assert source_label([]) == ""


def test_source_label_of_a_frame_names_its_one_subject():
    assert source_label(pd.DataFrame({"subject": ["s", "s"]})) == "subject s"
    assert source_label(pd.DataFrame({"subject": ["s", "t"]})) == ""  # two: none named


def test_model_parameters_from_a_dict_a_model_or_the_fit():
    d = {"tau_d_s": 0.2, "f_q_hz": 0.6}
    assert model_parameters(None, d) is d
    assert model_parameters(SimpleNamespace(record=d), None) is d  # the fit's model.json
    assert model_parameters(pd.DataFrame(), None) == {}
    m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                 g=(1.0, 0.2, 0.0))
    got = model_parameters(None, m)
    assert set(got) == {"tau_d_s", "f_q_hz", "A_f", "A_q_mm", "g"}
    assert (got["tau_d_s"], got["f_q_hz"], got["A_f"], got["A_q_mm"]) == (0.2, 0.6, 4.0, 0.5)
    assert tuple(got["g"]) == (1.0, 0.2, 0.0)


def test_source_label_of_a_frame_reads_its_method_column_too():
    df = pd.DataFrame({"subject": ["s", "s"], "method": ["nls", "nls"]})
    assert source_label(df) == "subject s, method nls"
    mixed = pd.DataFrame({"subject": ["a", "b"], "method": ["nls", "paper"]})
    assert source_label(mixed) == ""  # neither names one subject or one method
