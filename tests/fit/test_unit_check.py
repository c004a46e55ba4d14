"""A platform in cm written as mm shows in the gains B/A (`pllsway.fit.unit_check`)."""

from types import SimpleNamespace

import pllsway
from pllsway.fit.unit_check import GAIN_RANGE, gain_unit_warnings


def _trials(*gains, A=1.0):
    return [SimpleNamespace(B_mm=g * A, A_platform=A) for g in gains]


def test_gains_of_standing_subjects_say_nothing():
    # the demo's medians span 0.8-16 (mm/mm): inside the range, with a factor 3 to spare
    assert gain_unit_warnings(_trials(0.8, 1.0, 1.3), "mm") == []
    assert gain_unit_warnings(_trials(12.0, 16.0, 26.0), "mm") == []


def test_a_gain_ten_times_a_subject_s_says_the_unit_may_be_wrong():
    said = gain_unit_warnings(_trials(150.0, 160.0, 9000.0), "mm")
    assert len(said) == 1 and "160 times as far" in said[0] and "cm written as mm" in said[0]
    low = gain_unit_warnings(_trials(0.001, 0.002, 0.003), "mm")
    assert len(low) == 1 and "0.002 times" in low[0]
    assert GAIN_RANGE[0] < 0.5 / 3 and GAIN_RANGE[1] > 15 * 3  # 3x outside what subjects do


def test_a_tilt_has_no_gain_range_here():
    assert gain_unit_warnings(_trials(500.0), "deg") == []


def test_a_platform_in_cm_written_as_mm_is_said_in_the_fit(demo_fit, tmp_path):
    # demo S4 responds with a median gain of 6: with its platform a tenth as large (cm
    # written as mm) the fit warns; as recorded it does not. Of the demo's nine so
    # mistaken, S4 is caught by its gain, S3, S5 and S8 are refused as platforms that do
    # not move (their smallest trials, 0.09-0.25 mm, become 0.009-0.025), and S1, S2, S6,
    # S7 and S9 (gains 8-44 once mistaken) pass unseen: the check is a net, not a proof
    import shutil

    shutil.copytree(demo_fit / "cohort" / "S4", tmp_path / "S4")
    for trial in (tmp_path / "S4").glob("trial_*.csv"):
        lines = trial.read_text().splitlines()
        rows = [lines[0]] + [",".join([t, f"{float(u) / 10:.9g}", y]) for t, u, y in
                             (ln.split(",") for ln in lines[1:])]
        trial.write_text("\n".join(rows) + "\n")
    said = [w for w in pllsway.fit_subject(tmp_path / "S4").warnings if "times as far" in w]
    assert len(said) == 1 and "cm written as mm" in said[0]
    clean = pllsway.fit_subject(demo_fit / "cohort" / "S4").warnings
    assert not [w for w in clean if "times as far" in w]
