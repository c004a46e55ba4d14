"""The table of synthetic-subject parameters that `pllsway synth` reads
(`pllsway.io.spec_table`): each row a `SubjectSpec` with its model, noise and trials
(`FREQ@AMPLITUDE`, FREQ in Hz or psd1 / psd2); a bad row is refused in one message naming
the file, the row and the field."""

import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.spec_table import SPEC_COLUMNS, demo_spec_path, read_spec_table
from pllsway.model.pll import PLLModel
from pllsway.study.synth import SubjectSpec, TrialSpec

HEADER = ("subject,label,tau_d_s,f_q_hz,A_q_mm,phi_q_rad,tau_f_s,A_f,g1,g2,g3,noise_sd_mm,"
          "noise_peaks_hz,noise_peak_radius,noise_drift_pole,trials")
ROW_A = "A1,F30,0.2,0.6,0.5,0.1,0.5,6.0,2.0,0.0,0.3,0.8,0.4 0.9,0.99,0.9,0.45@1.0 psd1@1.2"
ROW_B = "B2, M40 ,0.3,0.7,0.8,-1.0,0.4,8.0,2.5,0.1,0.2,1.0,0.35,0.98 ,0.0,psd2@0.5"


def _table(tmp_path, *rows, header=HEADER, name="spec.csv"):
    path = tmp_path / name
    path.write_text("\n".join((header,) + rows) + "\n")
    return path


def _with(row, column, value):
    """`row` with the cell of `column` replaced."""
    cells = row.split(",")
    cells[HEADER.split(",").index(column)] = value
    return ",".join(cells)


def test_each_row_is_a_subject_spec(tmp_path):
    specs = read_spec_table(_table(tmp_path, ROW_A, ROW_B))
    assert [type(s) for s in specs] == [SubjectSpec, SubjectSpec]
    a, b = specs
    assert a.subject == "A1" and a.metadata == {"label": "F30"}
    assert a.model == PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.1,
                               tau_f_s=0.5, A_f=6.0, g=(2.0, 0.0, 0.3))
    assert (a.noise_sd_mm, a.noise_peaks_hz, a.noise_drift_pole) == (0.8, (0.4, 0.9), 0.9)
    assert a.noise_peak_radius == 0.99  # one radius for all peaks: a number
    assert b.subject == "B2" and b.metadata == {"label": "M40"}  # the label stripped
    assert b.model.g == (2.5, 0.1, 0.2) and b.model.phi_q_rad == -1.0
    assert (b.noise_peaks_hz, b.noise_peak_radius, b.noise_drift_pole) == ((0.35,), 0.98, 0.0)


def test_trials_are_frequency_at_amplitude_with_psd_peaks_by_name(tmp_path):
    a, b = read_spec_table(_table(tmp_path, ROW_A, ROW_B))
    assert a.trials == (TrialSpec(f_hz=0.45, amplitude_mm=1.0),
                        TrialSpec(f_hz="psd1", amplitude_mm=1.2))
    assert b.trials == (TrialSpec(f_hz="psd2", amplitude_mm=0.5),)
    assert isinstance(a.trials[0].f_hz, float)


def test_one_radius_per_peak_is_a_tuple(tmp_path):
    row = _with(ROW_A, "noise_peak_radius", "0.99 0.995")
    (a,) = read_spec_table(_table(tmp_path, row))
    assert a.noise_peak_radius == (0.99, 0.995)


def test_comments_and_spaces_around_column_names_are_allowed(tmp_path):
    header = " , ".join(HEADER.split(","))
    path = _table(tmp_path, "# a comment line", ROW_A, "# another", header=header)
    assert [s.subject for s in read_spec_table(path)] == ["A1"]


def test_columns_may_come_in_any_order(tmp_path):
    cols, cells = HEADER.split(","), ROW_A.split(",")
    order = list(reversed(range(len(cols))))
    path = _table(tmp_path, ",".join(cells[i] for i in order),
                  header=",".join(cols[i] for i in order))
    assert read_spec_table(path) == read_spec_table(_table(tmp_path, ROW_A, name="b.csv"))


def test_the_demo_table_is_the_paper_s_nine_subjects():
    specs = read_spec_table(demo_spec_path())
    assert [s.subject for s in specs] == [f"S{k}" for k in range(1, 10)]
    # Table I of Schilling & Robinson (2010): S1's tau_d 0.25 s, F_q 0.55 Hz, A_f 6.2
    s1 = specs[0].model
    assert (s1.tau_d_s, s1.f_q_hz, s1.A_q_mm, s1.tau_f_s, s1.A_f) == (0.25, 0.55, 0.1, 0.22,
                                                                      6.2)
    assert all(len(s.trials) == 4 for s in specs)


def _refused(path):
    with pytest.raises(PllswayInputError) as err:
        read_spec_table(path)
    assert str(err.value.source).startswith(str(path))  # the file is named (and the row)
    assert str(err.value).startswith(f"{path}: ")
    return err.value


@pytest.mark.parametrize("column", SPEC_COLUMNS)
def test_a_missing_column_is_refused_by_name(tmp_path, column):
    cols = HEADER.split(",")
    keep = [i for i, c in enumerate(cols) if c != column]
    path = _table(tmp_path, ",".join(ROW_A.split(",")[i] for i in keep),
                  header=",".join(cols[i] for i in keep))
    err = _refused(path)
    assert err.field == column and err.problem == "missing column"


def test_a_missing_noise_drift_pole_column_is_refused_by_name(tmp_path):
    cols = HEADER.split(",")
    keep = [i for i, c in enumerate(cols) if c != "noise_drift_pole"]
    path = _table(tmp_path, ",".join(ROW_A.split(",")[i] for i in keep),
                  header=",".join(cols[i] for i in keep))
    err = _refused(path)
    assert err.field == "noise_drift_pole" and err.problem == "missing column"


@pytest.mark.parametrize("column, value, field, problem", [
    ("A_f", "six", "A_f", "row 3: non-numeric value 'six'"),
    ("noise_sd_mm", "", "noise_sd_mm", "row 3: non-numeric value ''"),
    ("tau_f_s", "-0.5", "tau_f_s", "row 3: "),  # outside the model's physical range
    ("tau_d_s", "nan", "tau_d_s", "row 3: "),
    ("noise_peaks_hz", "0.4;0.9", "noise_peaks_hz",
     "row 3: noise_peaks_hz and noise_peak_radius must be space-separated numbers"),
    ("noise_peak_radius", "0.9 0.9 0.9", "noise_peak_radius", "row 3: 3 radii for 2 peaks"),
    ("trials", "0.5", "trials", "row 3: trial '0.5' must be FREQ@AMPLITUDE"),
    ("trials", "psd3@1", "trials", "row 3: trial 'psd3@1' must be FREQ@AMPLITUDE"),
    ("trials", "0.5@1@2", "trials", "row 3: trial '0.5@1@2' must be FREQ@AMPLITUDE"),
    ("trials", " ", "trials", "row 3: no trial"),
    ("subject", "../x", "subject", "must be a plain name"),
])
def test_a_bad_row_is_refused_naming_row_and_field(tmp_path, column, value, field, problem):
    # the second data row is the file's line 3 (the header is line 1)
    err = _refused(_table(tmp_path, ROW_A, _with(ROW_A, column, value)))
    assert err.field == field and problem in str(err)


def test_a_bad_subject_id_names_its_row(tmp_path):
    err = _refused(_table(tmp_path, _with(ROW_A, "subject", ".hidden")))
    assert f"{tmp_path / 'spec.csv'}: row 2" in str(err)


@pytest.mark.parametrize("text, problem", [("", "file is empty"),
                                           (HEADER + "\n", "no subject row"),
                                           (HEADER + "\n# only a comment\n", "no subject row")])
def test_an_empty_table_is_refused(tmp_path, text, problem):
    path = tmp_path / "spec.csv"
    path.write_text(text)
    assert _refused(path).problem == problem


def test_a_missing_file_is_refused(tmp_path):
    assert "file not found" in _refused(tmp_path / "nowhere.csv").problem
