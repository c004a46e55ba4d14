"""An opened cohort folder (`pllsway.io.cohort`): `read_cohort` lists the subject folders
sorted by name without reading them, a `Cohort` reads a subject when asked for it, refuses
an unknown one naming those there are, and passes its reading options (`max_gap_s`,
`drop_bad_trials`) and the search limits on to `read_subject`."""

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.fit.data import SubjectData
from pllsway.io.cohort import Cohort, read_cohort

FS = 50.0
SECONDS = 20.0


def _csv(path, header, *columns):
    """A CSV file of `columns` under `header`, every value written exactly (repr)."""
    lines = [",".join(header)] + [",".join(repr(float(x)) for x in row)
                                  for row in zip(*columns)]
    path.write_text("\n".join(lines) + "\n")


def _subject(folder, *, f_hz=0.5, trials=("a",)):
    """A subject of 20 s trials at `f_hz` (2 mm of platform, 3 mm of CoP) at 50 Hz."""
    folder.mkdir(parents=True)
    t = np.arange(int(SECONDS * FS)) / FS
    for name in trials:
        _csv(folder / f"trial_{name}.csv", ["time_s", "platform_mm", "cop_mm"], t,
             2 * np.sin(2 * np.pi * f_hz * t), 3 * np.cos(2 * np.pi * f_hz * t))
    return t


def _break(path, line=5, cell="x"):
    """Replace the CoP cell of one line of a CSV file."""
    lines = path.read_text().splitlines()
    lines[line] = lines[line].rsplit(",", 1)[0] + "," + cell
    path.write_text("\n".join(lines) + "\n")


def test_subjects_are_listed_sorted_and_nothing_else(tmp_path):
    for sid in ("C", "A", "B"):  # made out of order: the listing sorts them
        (tmp_path / sid).mkdir()
    (tmp_path / ".cache").mkdir()  # a dot folder is not a subject
    (tmp_path / "README.txt").write_text("notes")  # nor is a file beside them
    cohort = read_cohort(tmp_path)
    assert list(cohort.subjects) == cohort.ids == ["A", "B", "C"]
    assert cohort.folders == (tmp_path / "A", tmp_path / "B", tmp_path / "C")
    assert len(cohort) == 3 and cohort.path == tmp_path


def test_listing_reads_no_subject(tmp_path):
    _subject(tmp_path / "A")
    (tmp_path / "B").mkdir()  # no trial file: reading it fails, listing it does not
    cohort = read_cohort(tmp_path)
    assert list(cohort.subjects) == ["A", "B"]
    with pytest.raises(PllswayInputError, match="no trial_<name>.csv file") as err:
        cohort["B"]
    assert str(tmp_path / "B") in str(err.value)


def test_a_subject_read_on_use_holds_its_files(tmp_path):
    t = _subject(tmp_path / "A", f_hz=0.4)
    data = read_cohort(tmp_path)["A"]
    assert isinstance(data, SubjectData) and data.subject == "A"
    assert data.fs == pytest.approx(FS, rel=1e-12)  # (N - 1) / (t_last - t_first)
    assert [tr.name for tr in data.trials] == ["a"]
    # written with repr: read back exact to the last digit
    np.testing.assert_allclose(data.trials[0].platform, 2 * np.sin(2 * np.pi * 0.4 * t),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(data.trials[0].cop, 3 * np.cos(2 * np.pi * 0.4 * t),
                               rtol=0, atol=1e-12)


def test_iteration_reads_one_subject_at_a_time_in_order(tmp_path):
    for sid in ("B", "A"):
        _subject(tmp_path / sid)
    _subject(tmp_path / "C")
    _break(tmp_path / "C" / "trial_a.csv")
    it = iter(read_cohort(tmp_path))
    assert [next(it).subject, next(it).subject] == ["A", "B"]  # C not read yet
    with pytest.raises(PllswayInputError, match="non-numeric value 'x'"):
        next(it)


def test_an_unknown_subject_is_refused_naming_the_ones_there_are(tmp_path):
    for sid in ("S2", "S1"):
        (tmp_path / sid).mkdir()
    cohort = read_cohort(tmp_path)
    with pytest.raises(PllswayInputError) as err:
        cohort.read("S3")
    assert err.value.problem == "no subject 'S3' (there are S1, S2)"
    assert err.value.source == tmp_path and err.value.parameter == "subject"
    with pytest.raises(PllswayInputError, match="no subject 's1'"):
        cohort["s1"]  # ids are folder names: case matters


def test_max_gap_s_is_passed_on_to_the_reader(tmp_path):
    t = _subject(tmp_path / "A")
    _break(tmp_path / "A" / "trial_a.csv", line=10, cell="")  # sample 9 of the CoP empty
    with pytest.raises(PllswayInputError, match="empty, NaN or Inf"):
        read_cohort(tmp_path)["A"]
    cohort = read_cohort(tmp_path, max_gap_s=0.1)
    assert cohort.max_gap_s == 0.1
    cop = cohort["A"].trials[0].cop
    expected = 3 * (np.cos(2 * np.pi * 0.5 * t[8]) + np.cos(2 * np.pi * 0.5 * t[10])) / 2
    assert cop[9] == pytest.approx(expected, abs=1e-12)  # linear between exact neighbours


def test_drop_bad_trials_is_passed_on_to_the_reader(tmp_path):
    _subject(tmp_path / "A", trials=("a", "b"))
    _break(tmp_path / "A" / "trial_b.csv")
    with pytest.raises(PllswayInputError, match="trial_b.csv"):
        read_cohort(tmp_path)["A"]
    cohort = read_cohort(tmp_path, drop_bad_trials=True)
    assert cohort.drop_bad_trials is True
    data = cohort["A"]
    assert [tr.name for tr in data.trials] == ["a"]
    assert any("trial_b.csv dropped" in n for n in data.notes)


def test_read_passes_the_search_limits_on(tmp_path):
    _subject(tmp_path / "A")
    cohort = read_cohort(tmp_path)
    assert len(cohort.read("A").trials) == 1  # no limits: the 20 s trial at 50 Hz is read
    # two periods of 0.05 Hz are 40 s: the 20 s trial is too short for that search
    with pytest.raises(PllswayInputError, match="fewer than 2 periods"):
        cohort.read("A", lowest_hz=0.05)
    # a search up to 30 Hz needs 60 Hz sampling
    with pytest.raises(PllswayInputError, match="sampled at 50 Hz"):
        cohort.read("A", highest_hz=30.0)


def test_repr_names_the_folder_and_at_most_six_subjects(tmp_path):
    for k in range(1, 8):
        (tmp_path / f"S{k}").mkdir()
    text = repr(read_cohort(tmp_path))
    assert text == f"Cohort({str(tmp_path)!r}, 7 subjects: S1, S2, S3, S4, S5, S6, ...)"
    assert "S7" not in text


def test_a_cohort_can_be_made_from_its_folders(tmp_path):
    _subject(tmp_path / "A")
    cohort = Cohort(path=tmp_path, folders=(tmp_path / "A",))
    assert list(cohort.subjects) == ["A"] and cohort["A"].subject == "A"
    assert (cohort.max_gap_s, cohort.drop_bad_trials) == (0.0, False)


def test_a_missing_or_empty_cohort_folder_is_refused(tmp_path):
    with pytest.raises(PllswayInputError, match="cohort folder not found"):
        read_cohort(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(PllswayInputError, match="holds no subject folder"):
        read_cohort(tmp_path / "empty")
