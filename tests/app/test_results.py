"""The results of a fit (`pllsway.app.results`), built from small synthetic model.json and
trials.csv texts: a `SubjectFit` is equal to another when its files are, and its summary
lists every Table I parameter with its unit, basis, interval and flag; a `CohortFit` splits
table.csv into subjects and summary rows, gathers trials and warnings, learns its cohort
folder (`with_cohort`), and `save` then `read_fit` give it back equal; a damaged subject
folder is refused naming the file. (A real fit, saved and read back, is in test_fitting.)"""

import json
import math
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from pllsway.app.results import CohortFit, SubjectFit, read_fit
from pllsway.errors import PllswayInputError
from pllsway.fit.data import SubjectData, TrialData
from pllsway.io.fit_files import MODEL_FILE, TABLE_FILE, TRIALS_FILE
from pllsway.io.outputs import RUN_MARKER, csv_text, json_text
from pllsway.model.pll import PLLModel

# Table I's columns and their units (docs/conventions.md, docs/data-dictionary.md)
UNITS = {"tau_d_s": "s", "f_q_hz": "Hz", "A_q_mm": "mm", "tau_f_s": "s",
         "A_f": "rad/s per mm", "lock_pct": "%", "E_theta_deg": "deg", "E_a_mm": "mm"}
TRIAL_COLUMNS = ("trial", "f_platform_hz", "A_platform_mm", "locked", "theta_deg", "B_mm")


def _record(subject="S1", **change):
    """A subject's model.json contents: a complete model, Table I's measures, marks."""
    d = {"subject": subject, "fs_hz": 100.0, "method": "paper", "tau_d_s": 0.25,
         "f_q_hz": 0.6, "A_q_mm": 0.5, "phi_q_rad": 0.1, "tau_f_s": 0.2, "A_f": 6.0,
         "g": [1.0, 0.0, 0.2], "ar_coeffs": [-0.9], "ar_sigma2_mm2": 0.01, "n_trials": 3,
         "n_locked": 2, "warnings": [], "platform_unit": "mm",
         "basis": {"tau_d_s": "data", "f_q_hz": "design", "A_q_mm": "quiet"},
         "adequacy": {"verdict": "adequate", "reason": "the PLL explains the phases"},
         "flagged": {}, "lock_pct": 200 / 3, "E_theta_deg": 5.5, "E_a_mm": 0.125,
         "options": {"method": "paper", "cop_band_hz": [0.25, 1.2]}}
    d.update(change)
    return d


def _trials(theta=-40.0):
    rows = [{"trial": "1", "f_platform_hz": 0.5, "A_platform_mm": 1.0, "locked": True,
             "theta_deg": theta, "B_mm": 2.0},
            {"trial": "2", "f_platform_hz": 0.75, "A_platform_mm": 1.2, "locked": True,
             "theta_deg": -95.0, "B_mm": 1.5},
            {"trial": "3", "f_platform_hz": 1.0, "A_platform_mm": 1.0, "locked": False,
             "theta_deg": None, "B_mm": 0.8}]
    return csv_text(rows, TRIAL_COLUMNS)


def _fit(subject="S1", theta=-40.0, **change):
    return SubjectFit.from_texts({MODEL_FILE: json_text(_record(subject, **change)),
                                  TRIALS_FILE: _trials(theta)})


def _cohort(**extra):
    """Three subjects: S3's tau_d flagged (left out of the mean), S2 with a warning."""
    fits = [_fit("S1", tau_d_s=0.2),
            _fit("S2", tau_d_s=0.3, warnings=["two trials unlocked"], A_q_mm=None),
            _fit("S3", tau_d_s=0.7, flagged={"tau_d_s": {"kind": "range", "reason": "x"}})]
    return CohortFit.from_subjects(fits, **extra)


# -- SubjectFit ---------------------------------------------------------------------------

def test_subject_fits_are_equal_when_their_files_are():
    a, b = _fit(), _fit()
    assert a == b and a is not b
    other = SubjectFit(record=a.record, trials=a.trials, texts=a.texts, estimate="x",
                       source="elsewhere")  # what is not in the files does not count
    assert other == a
    assert _fit(tau_d_s=0.2500001) != a  # one value of model.json
    assert _fit(theta=-40.5) != a  # one cell of trials.csv
    assert a != a.record and a != "S1"
    with pytest.raises(TypeError):
        hash(a)


def test_a_subject_fit_holds_its_files():
    f = _fit(warnings=["w1", "w2"])
    assert f.subject == "S1" and f.method == "paper"
    assert f.record == _record(warnings=["w1", "w2"])
    assert f.to_dict() == f.record and f.to_dict() is not f.record
    assert list(f.trials.columns) == list(TRIAL_COLUMNS)
    assert list(f.trials["trial"]) == ["1", "2", "3"] and f.trials["locked"].dtype == bool
    assert math.isnan(f.trials["theta_deg"][2])  # undetermined: an empty cell
    assert f.warnings == ["w1", "w2"] and _fit(warnings=None).warnings == []
    assert f.estimate is None and f.source is None and f.data is None


def test_parameters_are_table_i_s_values_with_none_undetermined():
    p = _fit(A_q_mm=None).parameters
    assert list(p) == list(UNITS)
    assert p["tau_d_s"] == 0.25 and p["A_q_mm"] is None and p["lock_pct"] == 200 / 3


def test_the_model_is_there_only_when_every_parameter_is():
    m = _fit().model
    assert isinstance(m, PLLModel)
    assert (m.tau_d_s, m.f_q_hz, m.A_f, m.g) == (0.25, 0.6, 6.0, (1.0, 0.0, 0.2))
    assert _fit(A_f=None).model is None  # A_f undetermined
    assert _fit(g=None).model.g is None  # a model of the phase alone: g undetermined
    assert _fit(tau_d_s=-0.01).model is None  # an estimate outside the physical range


def _line(summary, key):
    lines = [ln for ln in summary.splitlines() if ln.split()[:1] == [key]]
    assert len(lines) == 1, summary
    return lines[0]


def test_summary_lists_every_table_i_parameter_with_its_unit():
    text = _fit(A_q_mm=None).summary()
    assert text.splitlines()[0] == "Subject S1: method paper, 2 of 3 trials locked"
    values = {"tau_d_s": "0.25", "f_q_hz": "0.6", "A_q_mm": "undetermined", "tau_f_s": "0.2",
              "A_f": "6", "lock_pct": "66.67", "E_theta_deg": "5.5", "E_a_mm": "0.125"}
    for key, unit in UNITS.items():  # the value to 4 significant digits, then the unit
        line = _line(text, key)
        assert re.match(rf"{key}\s+{re.escape(values[key])}\s+{re.escape(unit)}(\s|$)",
                        line), line
    assert "phi_q_rad" not in text and "ar_coeffs" not in text  # not in Table I
    (verdict,) = [ln for ln in text.splitlines() if ln.startswith("adequacy: ")]
    # the verdict, its reason, and what it does not say (item: "adequate" is not "right")
    assert verdict.startswith("adequacy: adequate (the PLL explains the phases); ")
    assert "not that the values are right" in verdict


def test_summary_says_the_basis_and_the_flag_of_each_value():
    text = _fit(flagged={"A_f": {"kind": "bound", "reason": "on a bound"}}).summary()
    assert _line(text, "f_q_hz").split()[-1] == "design"
    assert _line(text, "A_q_mm").split()[-1] == "quiet"
    assert _line(text, "A_f").split()[-1] == "bound"
    assert _line(text, "tau_f_s").split()[-1] == "s"  # no basis, no flag: the unit ends it


def test_a_tilting_platform_s_loop_gain_is_per_degree():
    text = _fit(platform_unit="deg").summary()
    assert "rad/s per deg" in _line(text, "A_f") and "per mm" not in text


def test_summary_lists_warnings_and_an_undetermined_verdict():
    text = _fit(warnings=["trial 3 unlocked", "a <b>"], adequacy=None).summary()
    lines = text.splitlines()
    assert lines[-2:] == ["warning: trial 3 unlocked", "warning: a <b>"]
    assert any(ln.startswith("adequacy: undetermined ()") for ln in lines)
    assert "a &lt;b&gt;" in _fit(warnings=["a <b>"])._repr_html_()  # escaped for HTML
    assert str(_fit()) == _fit().summary()


CI = {"level": 0.95, "replicates": 200, "tau_d_s": {"lower": 0.2, "upper": 0.31},
      "A_f": {"lower": 6.0, "upper": 6.0}, "E_theta_deg": {"lower": 1.0, "upper": 2.0},
      "flags": {"A_f": "zero width: the replicates all agree"}}


def test_intervals_are_read_from_the_record_s_ci():
    f = _fit(ci=CI)
    assert f.intervals == {"tau_d_s": (0.2, 0.31), "A_f": (6.0, 6.0),
                           "E_theta_deg": (1.0, 2.0)}  # level, replicates, flags left out
    assert _fit().intervals == {} and _fit(ci=None).intervals == {}


def test_summary_shows_intervals_and_what_to_know_about_them():
    text = _fit(ci=CI).summary()
    assert "[0.2, 0.31]" in _line(text, "tau_d_s")
    assert "[6, 6]" in _line(text, "A_f")
    assert "[" not in _line(text, "f_q_hz")  # no interval: none shown
    assert "interval of A_f: zero width: the replicates all agree" in text.splitlines()
    # E_theta 5.5 deg above its interval [1, 2]: the model misses something in the data
    remark = [ln for ln in text.splitlines() if ln.startswith("interval of E_theta_deg: ")]
    assert len(remark) == 1 and "excludes the estimate 5.5" in remark[0]


def test_read_data_gives_the_records_fitted_or_reads_them_again(tmp_path):
    data = SubjectData(subject="S1", fs=50.0, quiet=None, trials=(TrialData(
        name="a", platform=np.sin(np.arange(1000) / 8), cop=np.cos(np.arange(1000) / 8)),))
    f = _fit()
    with pytest.raises(PllswayInputError, match="the cohort folder is not known") as err:
        f.read_data()
    assert err.value.parameter == "data"
    assert SubjectFit(record=f.record, trials=f.trials, texts=f.texts,
                      data=data).read_data() is data
    # from its cohort folder, with the read options of the fit (an empty cell: max_gap_s)
    folder = tmp_path / "S1"
    folder.mkdir()
    t = np.arange(1000) / 50.0
    lines = ["time_s,platform_mm,cop_mm"] + [f"{x!r},{2 * math.sin(x)!r},{3 * math.cos(x)!r}"
                                             for x in t.tolist()]
    lines[10] = lines[10].rsplit(",", 1)[0] + ","
    (folder / "trial_a.csv").write_text("\n".join(lines) + "\n")
    kept = SubjectFit(record=f.record, trials=f.trials, texts=f.texts, source=folder)
    with pytest.raises(PllswayInputError, match="max_gap_s"):
        kept.read_data()
    again = SubjectFit(record=f.record, trials=f.trials, texts=f.texts, source=folder,
                       read_options={"max_gap_s": 0.1}).read_data()
    assert again.subject == "S1" and again.trials[0].cop.size == 1000


def test_a_trial_that_is_not_there_is_refused_by_name():
    data = SubjectData(subject="S1", fs=50.0, quiet=None, trials=(TrialData(
        name="a", platform=np.sin(np.arange(1000) / 8), cop=np.cos(np.arange(1000) / 8)),))
    for trial in ("b", 1, -2, 0.0):
        with pytest.raises(PllswayInputError, match=r"is not one of \['a'\]") as err:
            _fit().plot_extraction(trial, data=data)
        assert err.value.parameter == "trial"


def test_without_a_model_there_is_no_capture_map_and_no_simulation():
    f = _fit(A_f=None)
    with pytest.raises(PllswayInputError, match="no model"):
        f.capture_map()
    assert f.simulate_trials() == []  # the records are not even needed


# -- CohortFit ----------------------------------------------------------------------------

def test_the_table_has_the_subjects_and_the_summary_the_rest():
    fit = _cohort()
    t = fit.table
    assert list(t.index) == ["S1", "S2", "S3"] and t.index.name == "subject"
    # S3's flagged tau_d is masked, so that a mean over the column is Table I's mean row
    assert list(t["tau_d_s"][:2]) == [0.2, 0.3] and math.isnan(t.loc["S3", "tau_d_s"])
    assert math.isnan(t.loc["S2", "A_q_mm"])
    assert list(t["flagged"]) == [[], [], ["tau_d_s"]]
    assert list(t["design_determined"]) == [["f_q_hz"]] * 3
    raw = fit.to_frame(flagged="keep")
    assert list(raw["tau_d_s"]) == [0.2, 0.3, 0.7]
    assert str(t["adequate"].dtype) == "boolean"
    with pytest.raises(PllswayInputError, match="flagged"):
        fit.to_frame(flagged="drop")
    s = fit.summary_frame()
    assert list(s.index) == ["mean", "std", "n"]
    # the flagged 0.7 is left out: the mean and sample std of 0.2 and 0.3, over n = 2
    # (table.csv's 10 significant digits)
    assert s.loc["mean", "tau_d_s"] == pytest.approx(0.25, rel=5e-10)
    assert t["tau_d_s"].mean() == pytest.approx(s.loc["mean", "tau_d_s"], rel=5e-10)
    assert s.loc["std", "tau_d_s"] == pytest.approx(np.std([0.2, 0.3], ddof=1), rel=5e-10)
    assert s.loc["n", "tau_d_s"] == 2 and s.loc["n", "A_q_mm"] == 2  # S2's is undetermined
    assert s.loc["n", "f_q_hz"] == 3


def test_a_subject_named_like_a_summary_row_is_refused():
    # its row of Table I would read as the summary row "mean"
    with pytest.raises(PllswayInputError, match="summary rows"):
        CohortFit.from_subjects([_fit("S1"), _fit("mean")])


def test_trials_of_every_subject_in_one_frame():
    fit = _cohort()
    tr = fit.trials
    assert list(tr.columns) == ["subject", *TRIAL_COLUMNS]
    assert list(tr["subject"]) == ["S1"] * 3 + ["S2"] * 3 + ["S3"] * 3
    assert list(tr["trial"]) == ["1", "2", "3"] * 3 and tr["locked"].dtype == bool
    empty = CohortFit(subjects={}, table_text="")
    assert isinstance(empty.trials, pd.DataFrame) and empty.trials.empty


def test_warnings_by_subject_and_their_summary():
    fit = _cohort()
    assert fit.warnings == {"S2": ["two trials unlocked"]}
    lines = fit.warning_summary()
    assert lines[0].startswith("warnings: 1 of 3 subject(s) have warnings")
    assert "1 outside the plausible range" in lines[1]  # S3's flagged tau_d
    assert lines[-1] == "read them in model.json (warnings, flagged, adequacy)"
    assert CohortFit.from_subjects([_fit("S1")]).warning_summary() == []


def test_the_printed_table_names_each_subject_and_the_summary_rows():
    text = str(_cohort())
    first = [ln.split()[0] for ln in text.splitlines()[2:] if ln and not ln.startswith("-")]
    assert first[:6] == ["S1", "S2", "S3", "mean", "std", "n"]


def test_cohort_fits_are_equal_when_their_files_are():
    assert _cohort() == _cohort()
    changed = CohortFit.from_subjects([_fit("S1", tau_d_s=0.2), _fit("S2", tau_d_s=0.31)])
    assert changed != CohortFit.from_subjects([_fit("S1", tau_d_s=0.2),
                                               _fit("S2", tau_d_s=0.3)])
    failed = [{"subject": "X", "kind": "input", "error": "bad"}]
    assert _cohort(failures=failed) != _cohort()
    assert _cohort() != "table"


def test_with_cohort_gives_each_subject_its_folder(tmp_path):
    (tmp_path / "S1").mkdir()
    (tmp_path / "S3").mkdir()
    fit = _cohort()
    kept = fit.with_cohort(tmp_path)
    assert kept.cohort == tmp_path and fit.cohort is None  # a new fit; this one unchanged
    assert {s: f.source for s, f in kept.subjects.items()} == {
        "S1": tmp_path / "S1", "S2": None, "S3": tmp_path / "S3"}
    assert kept == fit  # the files are the same
    with pytest.raises(PllswayInputError, match="not a folder"):
        fit.with_cohort(tmp_path / "nowhere")


# -- save and read_fit --------------------------------------------------------------------

def test_save_then_read_fit_gives_the_fit_back(tmp_path):
    cohort = tmp_path / "cohort"
    for sid in ("S1", "S2"):
        (cohort / sid).mkdir(parents=True)
    failed = [{"subject": "X", "kind": "input", "error": "X/trial_1.csv: bad, very"}]
    fit = _cohort(failures=failed, cohort=cohort)
    out = fit.save(tmp_path / "fit")
    assert (out / "S2" / MODEL_FILE).read_text() == fit.subjects["S2"].texts[MODEL_FILE]
    assert (out / TABLE_FILE).read_text() == fit.table_text
    back = read_fit(out)
    assert back == fit
    assert list(back.subjects) == ["S1", "S2", "S3"] and back.failures == failed
    assert back.cohort == cohort
    assert back.subjects["S1"].source == cohort / "S1" and back.subjects["S3"].source is None
    assert back.run["command"] == "fit" and back.run["subjects"] == ["S1", "S2", "S3"]
    assert back.run["failed"] == ["X"] and back.run["cohort"] == str(cohort)
    assert back.subjects["S1"].estimate is None  # a fit read from files has none


def test_a_changed_file_reads_back_unequal(tmp_path):
    fit = _cohort()
    out = fit.save(tmp_path / "fit")
    path = out / "S2" / TRIALS_FILE
    path.write_text(path.read_text().replace("-95", "-96"))
    assert read_fit(out) != fit


def test_save_over_an_earlier_fit_leaves_none_of_it(tmp_path):
    out = _cohort(failures=[{"subject": "X", "kind": "input", "error": "bad"}]).save(
        tmp_path / "fit")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(PllswayInputError, match="holds files a fit did not write"):
        CohortFit.from_subjects([_fit("S9")]).save(out)
    CohortFit.from_subjects([_fit("S9")]).save(out, force=True)
    assert sorted(p.name for p in out.iterdir()) == ["S9", "notes.txt", RUN_MARKER,
                                                     TABLE_FILE]  # errors.csv gone too
    assert list(read_fit(out).subjects) == ["S9"]


def test_an_empty_fit_is_not_saved(tmp_path):
    with pytest.raises(PllswayInputError, match="no subject to save"):
        CohortFit(subjects={}, table_text="").save(tmp_path / "fit")
    assert not (tmp_path / "fit").exists()


@pytest.fixture
def saved(tmp_path):
    return _cohort().save(tmp_path / "fit")


@pytest.mark.parametrize("damage, name, problem", [
    (lambda s: (s / MODEL_FILE).unlink(), MODEL_FILE, "file not found"),
    (lambda s: (s / TRIALS_FILE).unlink(), TRIALS_FILE, "file not found"),
    (lambda s: (s / MODEL_FILE).write_text('{"subject": '), MODEL_FILE, "invalid JSON"),
    (lambda s: (s / MODEL_FILE).write_text("[]"), MODEL_FILE, "not a JSON object"),
    (lambda s: (s / TRIALS_FILE).write_text("trial,theta_deg\n1,abc\n"), TRIALS_FILE,
     "not a pllsway fit"),
    (lambda s: (s / MODEL_FILE).write_bytes(b'{"subject": "\xff"}'), MODEL_FILE,
     "is not UTF-8 text"),
])
def test_a_damaged_subject_folder_is_refused_naming_the_file(saved, damage, name, problem):
    damage(saved / "S2")
    with pytest.raises(PllswayInputError, match=problem) as err:
        read_fit(saved)
    assert str(err.value.source) == str(saved / "S2" / name)
    assert str(err.value).startswith(f"{saved / 'S2' / name}: ")


def test_a_subject_of_the_table_without_its_folder_is_refused(saved):
    shutil.rmtree(saved / "S3")
    with pytest.raises(PllswayInputError, match="file not found") as err:
        read_fit(saved)
    assert str(saved / "S3") in str(err.value)


def test_a_folder_that_is_no_fit_is_refused(tmp_path):
    with pytest.raises(PllswayInputError, match="no table.csv"):
        read_fit(tmp_path)


def test_a_fit_read_back_keeps_the_run_s_read_options(saved):
    marker = json.loads((saved / RUN_MARKER).read_text())
    marker["read_options"] = {"max_gap_s": 0.25, "drop_bad_trials": True}
    (saved / RUN_MARKER).write_text(json.dumps(marker))
    back = read_fit(saved)
    assert all(f.read_options == {"max_gap_s": 0.25, "drop_bad_trials": True}
               for f in back.subjects.values())


def test_cohort_figures_leave_out_the_models_their_verdicts_reject():
    """Fig. 7 and 8 of a fit draw no model value of an inadequate subject and say so; Fig. 9
    leaves out the trials of a subject whose tau_d is flagged."""
    import matplotlib

    matplotlib.use("Agg")
    from pllsway.app.plotting import plot_gain, plot_phase_vs_lambda, plot_residual_phase

    fits = [_fit("S1"), _fit("S2", adequacy={"verdict": "inadequate", "reason": "r"},
                             flagged={"tau_d_s": {"kind": "adequacy", "reason": "r"}})]
    for f in fits:  # model values and lambda at each locked trial
        f.trials["theta_model_deg"] = [-42.0, -93.0, np.nan]
        f.trials["B_mm"] = [1.2, 1.0, np.nan]
        f.trials["B_model_mm"] = [1.0, 1.1, np.nan]
        f.trials["lambda"] = [-0.4, 0.4, np.nan]
    fit = CohortFit.from_subjects(fits)
    fig7 = plot_phase_vs_lambda(fit)
    fig8 = plot_gain(fit)
    fig9 = plot_residual_phase(fit)
    for fig in (fig7, fig8):
        assert "S2" in fig.left_out and "inadequate" in fig.left_out
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert "PLL model (2 locked trials)" in labels, labels  # S1's two, not S2's
    assert "S2" in fig9.left_out


def _edited_fit(demo_fit, tmp_path, edit):
    import shutil

    out = tmp_path / "fit"
    shutil.copytree(demo_fit / "fit", out)
    edit(out)
    return out


def _edit_table(out, change):
    lines = (out / "table.csv").read_text().splitlines(keepends=True)
    (out / "table.csv").write_text("".join(change(lines)))


def _tau_edited(lines):
    head = lines[0].rstrip("\n").split(",")
    row = lines[1].rstrip("\n").split(",")
    row[head.index("tau_d_s")] = "0.9"
    return [lines[0], ",".join(row) + "\n", *lines[2:]]


EDITS = {
    "a value changed": (lambda out: _edit_table(out, _tau_edited),
                        r"tau_d_s of subject S1 is 0.9 here but 0.3\d* in its model.json"),
    "a row twice": (lambda out: _edit_table(out, lambda ls: [*ls[:2], ls[1], *ls[2:]]),
                    "subject 'S1' has two rows"),
    "a row deleted": (lambda out: _edit_table(out, lambda ls: [ls[0], *ls[1:2], *ls[3:]]),
                      r"no row for subject\(s\) S2"),
    "trials.csv garbage": (lambda out: (out / "S3" / "trials.csv").write_text("a,b\n1,2\n"),
                           "no column trial"),
    "locked not a flag": (lambda out: (out / "S3" / "trials.csv").write_text(
        (out / "S3" / "trials.csv").read_text().replace(",true,", ",maybe,", 1)),
        "could not convert string to float: 'maybe'"),
}


@pytest.mark.parametrize("edit", list(EDITS))
def test_a_fit_folder_edited_by_hand_is_refused_naming_the_file(demo_fit, tmp_path, edit):
    # each was read as it stood: an edited value shown in the report as the fit's, a
    # duplicated row read, a deleted row dropping its subject silently, a garbage
    # trials.csv ending the report with KeyError 'locked' (exit 1)
    change, message = EDITS[edit]
    out = _edited_fit(demo_fit, tmp_path, change)
    with pytest.raises(PllswayInputError, match=message):
        read_fit(out)
    from click.testing import CliRunner

    from pllsway.cli import main
    r = CliRunner().invoke(main, ["report", str(out)])
    assert r.exit_code == 2 and "pllsway: error:" in r.output, r.output


def test_names_in_two_unicode_forms_are_one_subject():
    from pllsway.io.fit_folder import check_subject_names

    with pytest.raises(PllswayInputError, match="one name written in two Unicode forms"):
        check_subject_names(["Jos\u00e9", "Jose\u0301", "S2"])
    check_subject_names(["Jos\u00e9", "S2"])  # one form alone is a name like any other
