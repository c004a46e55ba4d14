"""The cohort folder, pllsway's input format (`pllsway.io.cohort_folder`, written down in
docs/conventions.md): one folder a subject with quiet.csv and trial_<name>.csv files, fs
read from time_s, the platform in mm or deg; what it refuses it refuses with the file and the
field named; what `write_subject` writes reads back the same."""

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.cohort_folder import read_subject, subject_folders, write_subject

FS = 50.0


def _csv(path, header, *columns):
    """A CSV file of `columns` under `header`, every value written exactly (repr)."""
    lines = [",".join(header)] + [",".join(repr(float(x)) for x in row)
                                  for row in zip(*columns)]
    path.write_text("\n".join(lines) + "\n")


def _subject(folder, seconds=40.0, f=0.5, unit="mm"):
    """A subject of one trial at `f` Hz (2 mm of platform, 3 mm of CoP) and a quiet record."""
    folder.mkdir(parents=True)
    t = np.arange(int(seconds * FS)) / FS
    _csv(folder / "quiet.csv", ["time_s", "cop_mm"], t, 2 * np.sin(2 * np.pi * 0.4 * t))
    _csv(folder / "trial_a.csv", ["time_s", f"platform_{unit}", "cop_mm"], t,
         2 * np.sin(2 * np.pi * f * t), 3 * np.cos(2 * np.pi * f * t))
    return t


def test_a_subject_reads_its_records_and_rate_from_the_files(tmp_path):
    t = _subject(tmp_path / "S1")
    data = read_subject(tmp_path / "S1")
    assert data.subject == "S1" and data.fs == pytest.approx(FS, rel=1e-12)
    assert [tr.name for tr in data.trials] == ["a"]
    np.testing.assert_allclose(data.trials[0].platform, 2 * np.sin(2 * np.pi * 0.5 * t),
                               atol=1e-12)  # written with repr: exact to the last digit
    np.testing.assert_allclose(data.quiet, 2 * np.sin(2 * np.pi * 0.4 * t), atol=1e-12)
    assert data.trials[0].platform_unit == "mm"


def test_a_tilting_platform_is_in_degrees(tmp_path):
    _subject(tmp_path / "S1", unit="deg")
    assert read_subject(tmp_path / "S1").trials[0].platform_unit == "deg"


def test_what_write_subject_writes_reads_back_the_same(tmp_path):
    """Signals are written with 9 significant digits (`SIGNAL_FLOAT_FORMAT`): back within
    half a unit of the 9th digit, 5e-9 relative to the value."""
    from pllsway.io.outputs import SIGNAL_FLOAT_FORMAT

    assert SIGNAL_FLOAT_FORMAT == "{:.9g}"
    _subject(tmp_path / "in" / "S1")
    data = read_subject(tmp_path / "in" / "S1")
    write_subject(tmp_path / "out" / "S1", data)
    again = read_subject(tmp_path / "out" / "S1")
    assert again.fs == pytest.approx(data.fs, rel=1e-9) and len(again.trials) == 1
    for a, b in ((again.trials[0].cop, data.trials[0].cop), (again.quiet, data.quiet)):
        assert np.all(np.abs(a - b) <= 5e-9 * np.abs(b) + 1e-300)


def test_the_cohort_lists_its_subject_folders_and_nothing_beside_them(tmp_path):
    for s in ("S2", "S1"):
        _subject(tmp_path / s)
    (tmp_path / "README.txt").write_text("notes")
    assert [p.name for p in subject_folders(tmp_path)] == ["S1", "S2"]
    with pytest.raises(PllswayInputError, match="no subject folder"):
        subject_folders(tmp_path / "S1" / ".." / "S1")  # a subject folder is not a cohort


@pytest.mark.parametrize("damage, field, message", [
    (lambda p: p.write_text(p.read_text().replace(",", ";")), None, "separated by semicolons"),
    (lambda p: p.write_text(p.read_text().replace("cop_mm", "cop")), None, "cop_mm"),
    (lambda p: p.write_text("\n".join(ln if i != 5 else ln.rsplit(",", 1)[0] + ",x"
                                      for i, ln in enumerate(p.read_text().splitlines()))),
     "cop_mm", "non-numeric value 'x' at line 6"),
    (lambda p: p.write_text("\n".join(ln if i != 5 else ln.rsplit(",", 1)[0] + ","
                                      for i, ln in enumerate(p.read_text().splitlines()))),
     "cop_mm", "`max_gap_s` interpolates"),
])
def test_a_damaged_trial_is_refused_naming_its_file_and_field(tmp_path, damage, field,
                                                               message):
    _subject(tmp_path / "S1")
    trial = tmp_path / "S1" / "trial_a.csv"
    damage(trial)
    with pytest.raises(PllswayInputError, match=message) as err:
        read_subject(tmp_path / "S1")
    assert err.value.source is not None and str(trial) in str(err.value)
    assert field is None or err.value.field == field


def test_an_empty_sample_is_interpolated_only_up_to_max_gap(tmp_path):
    _subject(tmp_path / "S1")
    trial = tmp_path / "S1" / "trial_a.csv"
    lines = trial.read_text().splitlines()
    lines[10] = lines[10].rsplit(",", 1)[0] + ","  # one empty CoP sample (0.02 s)
    trial.write_text("\n".join(lines) + "\n")
    data = read_subject(tmp_path / "S1", max_gap_s=0.1)
    t8, t10 = 8 / FS, 10 / FS  # lines[10] is sample 9: its neighbours are samples 8 and 10
    expected = 3 * (np.cos(2 * np.pi * 0.5 * t8) + np.cos(2 * np.pi * 0.5 * t10)) / 2
    assert data.trials[0].cop[9] == pytest.approx(expected, abs=1e-9)  # linear between them


def test_rates_that_differ_between_files_are_refused(tmp_path):
    _subject(tmp_path / "S1")
    t = np.arange(2000) / 100.0
    _csv(tmp_path / "S1" / "quiet.csv", ["time_s", "cop_mm"], t, np.sin(t))
    with pytest.raises(PllswayInputError, match="sampling rates differ"):
        read_subject(tmp_path / "S1")


def test_a_platform_that_does_not_move_or_a_unit_that_is_wrong_is_refused(tmp_path):
    _subject(tmp_path / "S1")
    t = np.arange(int(40 * FS)) / FS
    trial = tmp_path / "S1" / "trial_a.csv"
    _csv(trial, ["time_s", "platform_mm", "cop_mm"], t, 0.02 * np.sin(t), np.sin(t))
    with pytest.raises(PllswayInputError, match="does not move"):  # 0.04 mm of travel
        read_subject(tmp_path / "S1")
    _csv(trial, ["time_s", "platform_mm", "cop_mm"], t, 2 * np.sin(t), 0.003 * np.sin(t))
    with pytest.raises(PllswayInputError, match="implausible"):
        read_subject(tmp_path / "S1")  # metres written as mm


def test_a_bad_trial_can_be_dropped_with_a_note(tmp_path):
    _subject(tmp_path / "S1")
    (tmp_path / "S1" / "trial_b.csv").write_text("time_s,platform_mm,cop_mm\n0,0,x\n")
    with pytest.raises(PllswayInputError):
        read_subject(tmp_path / "S1")
    data = read_subject(tmp_path / "S1", drop_bad_trials=True)
    assert [tr.name for tr in data.trials] == ["a"]
    assert any("trial_b.csv dropped (`drop_bad_trials`)" in n for n in data.notes)


def test_what_the_import_warned_about_stays_with_the_subject(tmp_path):
    """subject.toml's warnings (written by `pllsway import`, e.g. a file named 0.2 Hz whose
    platform moves at 0.4 Hz) become the subject's notes, so its fit's warnings carry them;
    a warnings field that is not a list of text is refused by name."""
    _subject(tmp_path / "S1")
    said = "s002-yf-f2.brute: the name says 0.2 Hz but the platform moves at 0.1 Hz"
    (tmp_path / "S1" / "subject.toml").write_text(f'warnings = ["{said}"]\n')
    assert read_subject(tmp_path / "S1").notes == (f"import: {said}",)
    (tmp_path / "S1" / "subject.toml").write_text("warnings = 5\n")
    with pytest.raises(PllswayInputError, match="field 'warnings': must be a list of text"):
        read_subject(tmp_path / "S1")


def test_rates_a_clock_apart_are_one_rate(tmp_path):
    # a 20 ppm clock difference between trial files (normal for crystal clocks) was refused
    # because rates had to agree to 1e-6 Hz
    _subject(tmp_path / "S1")
    other = tmp_path / "S1" / "trial_a.csv"
    t = np.arange(int(40 * FS)) / (FS * (1 + 20e-6))
    _csv(tmp_path / "S1" / "trial_b.csv", ["time_s", "platform_mm", "cop_mm"], t,
         np.sin(2 * np.pi * 0.5 * t), 3 * np.cos(2 * np.pi * 0.5 * t))
    assert other.is_file()
    data = read_subject(tmp_path / "S1")
    assert data.fs == pytest.approx(FS, rel=3e-5)  # the median of the files' rates
    assert len(data.trials) == 2


def test_the_same_recording_as_two_trials_is_refused(tmp_path):
    # the same recording as four trials (identical sha256) was fitted as four: F_q moved
    # and the intervals narrowed; a copy under another name is no new trial
    import shutil

    _subject(tmp_path / "S1")
    shutil.copy(tmp_path / "S1" / "trial_a.csv", tmp_path / "S1" / "trial_b.csv")
    with pytest.raises(PllswayInputError, match="the same recording as trial_a.csv") as err:
        read_subject(tmp_path / "S1")
    assert "trial_b.csv" in str(err.value) and err.value.field == "cop_mm"
    data = read_subject(tmp_path / "S1", drop_bad_trials=True)  # or the copy left out
    assert [t.name for t in data.trials] == ["a"]
    assert any("trial_b.csv dropped" in n and "same recording" in n for n in data.notes)


def test_a_trial_of_three_samples_is_too_short_not_a_unit_mistake(tmp_path):
    # it was refused as "is the unit wrong (metres or cm written as mm)?"
    _subject(tmp_path / "S1")
    t = np.arange(3) / FS
    _csv(tmp_path / "S1" / "trial_a.csv", ["time_s", "platform_mm", "cop_mm"], t,
         np.sin(t), np.cos(t))
    with pytest.raises(PllswayInputError, match="3 samples .* too short for a trial") as err:
        read_subject(tmp_path / "S1")
    assert err.value.field == "time_s"
