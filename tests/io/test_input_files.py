"""Input files are looked at before they are opened: a pipe, a folder or an oversized file
is refused in one line naming it, and nothing blocks (a FIFO used to hang the fit)."""

import os
import shutil
import subprocess
import sys

import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.input_files import MAX_INPUT_BYTES_ENV, check_input_file


def fit(cohort, out, **env):
    return subprocess.run([sys.executable, "-m", "pllsway.cli", "fit", str(cohort), "-o",
                           str(out)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, **env})


@pytest.fixture
def cohort(demo_fit, tmp_path):
    for s in ("S1", "S2"):
        shutil.copytree(demo_fit / "cohort" / s, tmp_path / "cohort" / s)
    return tmp_path / "cohort"


@pytest.mark.parametrize("name", ["trial_2.csv", "subject.toml", "quiet.csv"])
def test_a_fifo_is_refused_not_waited_on(cohort, tmp_path, name):
    target = cohort / "S1" / name
    target.unlink(missing_ok=True)
    os.mkfifo(target)
    r = fit(cohort, tmp_path / "out")  # a hang would end in TimeoutExpired
    assert r.returncode == 3, r.stderr  # S2 is fitted, S1 fails
    assert f"{name}: is not a regular file" in (tmp_path / "out" / "errors.csv").read_text()


@pytest.mark.slow  # 7-8 s: make test is near its 5 minutes
def test_folders_empty_names_and_oversized_files_are_refused(cohort, tmp_path):
    with pytest.raises(PllswayInputError, match="is a folder, not a file"):
        check_input_file(cohort)
    (cohort / "S1" / "trial_x.csv").symlink_to(tmp_path / "nowhere")
    with pytest.raises(PllswayInputError, match="is a link to nothing"):
        check_input_file(cohort / "S1" / "trial_x.csv")
    (cohort / "S1" / "trial_x.csv").unlink()
    shutil.copy(cohort / "S1" / "trial_1.csv", cohort / "S1" / "trial_.csv")
    r = fit(cohort, tmp_path / "o1")
    assert "trial_.csv: a trial file needs a name" in (tmp_path / "o1" / "errors.csv").read_text()
    (cohort / "S1" / "trial_.csv").unlink()
    size = (cohort / "S2" / "trial_1.csv").stat().st_size
    r = fit(cohort, tmp_path / "o2", **{MAX_INPUT_BYTES_ENV: str(size - 1)})
    assert r.returncode == 2  # every subject has a file that large: none is fitted
    assert f"more than the {size - 1} bytes an input file may take" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = fit(cohort, tmp_path / "o3", **{MAX_INPUT_BYTES_ENV: "lots"})
    assert r.returncode == 2 and f"{MAX_INPUT_BYTES_ENV}='lots'" in r.stderr


def test_a_column_named_twice_is_an_error(cohort, tmp_path):
    """A duplicated cop_mm used to be read silently from the first copy (a trial could flip
    from locked to unlocked); which copy is meant cannot be known."""
    trial = cohort / "S1" / "trial_1.csv"
    lines = trial.read_text().splitlines()
    trial.write_text("\n".join([lines[0] + ",cop_mm"] + [ln + ",0" for ln in lines[1:]]) + "\n")
    fit(cohort, tmp_path / "out")
    errors = (tmp_path / "out" / "errors.csv").read_text()
    assert "trial_1.csv: field 'cop_mm': column(s) named twice in the header: cop_mm" in errors


def test_links_out_of_the_cohort_and_link_loops_fail_their_subject(cohort, tmp_path):
    """A trial file linked to a file elsewhere on the machine had its first line copied
    into errors.csv; a subject folder that is a link loop was skipped silently."""
    secret = tmp_path / "secret.csv"
    secret.write_text("time_s,platform_mm,the-secret-line\n0,1,2\n")
    (cohort / "S2" / "trial_1.csv").unlink()
    (cohort / "S2" / "trial_1.csv").symlink_to(secret)
    (cohort / "S3").symlink_to("S3")  # a loop
    (cohort / "S4").symlink_to(tmp_path / "nowhere")
    elsewhere = tmp_path / "store" / "S1"  # a subject folder that is a link: allowed
    shutil.copytree(cohort / "S1", elsewhere)
    (cohort / "S5").symlink_to(elsewhere)
    r = fit(cohort, tmp_path / "out")
    assert r.returncode == 3, r.stderr
    errors = (tmp_path / "out" / "errors.csv").read_text()
    assert "the-secret-line" not in errors and "the-secret-line" not in r.stderr
    assert ("S2/trial_1.csv: is a link that leads out of its subject folder and cohort"
            in errors)
    assert "S3: subject folder is a link loop" in errors
    assert "S4: subject folder is a link to nothing" in errors
    assert (tmp_path / "out" / "S5" / "model.json").is_file()
    assert (tmp_path / "out" / "S1" / "model.json").is_file()
