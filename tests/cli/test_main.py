"""The commands end to end: synth, fit, simulate, demo; the documented files and fields."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway import PLLModel
from pllsway.cli import main
from pllsway.fit.subject import TRIAL_COLUMNS
from pllsway.study.table import MARK_COLUMNS, TABLE_COLUMNS

# the documented key order of model.json and column orders of trials.csv and table.csv
# (docs/conventions.md)
MODEL_KEYS = ["subject", "fs_hz", "method", "tau_d_s", "f_q_hz", "A_q_mm", "phi_q_rad",
              "tau_f_s", "A_f", "g", "ar_coeffs", "ar_sigma2_mm2", "n_trials", "n_locked",
              "warnings"]
DOCUMENTED_TRIAL_COLUMNS = ["trial", "f_platform_hz", "A_platform_mm", "phi_platform_rad",
                            "f_cop_hz", "rho_max", "locked", "theta_deg", "B_mm",
                            "theta_model_deg", "B_model_mm", "lambda"]
DOCUMENTED_TABLE_COLUMNS = ["subject", "tau_d_s", "f_q_hz", "A_q_mm", "tau_f_s", "A_f",
                            "lock_pct", "E_theta_deg", "E_a_mm", "design_determined",
                            "adequate"]
ADEQUACY_KEYS = ["verdict", "p_chance", "aicc_pll", "aicc_linear", "preferred", "reason"]

SPEC = """subject,label,tau_d_s,f_q_hz,A_q_mm,phi_q_rad,tau_f_s,A_f,g1,g2,g3,noise_sd_mm,\
noise_peaks_hz,noise_peak_radius,noise_drift_pole,trials
A1,F30,0.2,0.6,0.5,0.0,0.5,6.0,2.0,0.0,0.3,0.8,0.4 0.9,0.99,0.9,0.45@1.0 0.55@1.2 0.7@1.0 0.8@1.4
B2,M40,0.3,0.7,0.8,1.0,0.4,8.0,2.5,0.0,0.3,1.0,0.4 0.9,0.99,0.9,0.5@1.0 0.6@1.0 0.75@1.2 0.85@1.0
"""


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def spec_fit(tmp_path_factory):
    """A two-subject cohort of SPEC (seed 3) and its fit, with both commands' results."""
    root = tmp_path_factory.mktemp("e2e")
    spec = root / "spec.csv"
    spec.write_text(SPEC)
    r1 = run("synth", spec, "--out", root / "cohort", "--seed", 3)
    r2 = run("fit", root / "cohort", "--out", root / "out")
    return root, spec, r1, r2


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_fit_writes_every_documented_file_and_field(spec_fit):
    root, _, r1, r2 = spec_fit
    assert r1.exit_code == 0 and r2.exit_code == 0, r2.output
    for sub in ("A1", "B2"):
        model = json.loads((root / "out" / sub / "model.json").read_text())
        assert list(model)[: len(MODEL_KEYS)] == MODEL_KEYS
        assert model["subject"] == sub and model["method"] == "paper"
        assert model["fs_hz"] == pytest.approx(100.0)
        assert len(model["g"]) == 3 and model["n_trials"] == 4
        rows = read_csv(root / "out" / sub / "trials.csv")
        assert list(rows[0])[: len(DOCUMENTED_TRIAL_COLUMNS)] == DOCUMENTED_TRIAL_COLUMNS
        assert list(rows[0]) == list(TRIAL_COLUMNS)
        assert len(rows) == 4
    table = read_csv(root / "out" / "table.csv")
    assert list(table[0])[: len(DOCUMENTED_TABLE_COLUMNS)] == DOCUMENTED_TABLE_COLUMNS
    assert list(table[0]) == list(TABLE_COLUMNS + MARK_COLUMNS)
    assert [r["subject"] for r in table] == ["A1", "B2", "mean", "std", "n"]
    # the mean and std average the subjects whose tau_d is not flagged, and n says how many
    vals = np.array([float(r["tau_d_s"]) for r in table[:2]
                     if "tau_d_s" not in r["flagged"].split()])
    assert int(table[4]["tau_d_s"]) == vals.size
    if vals.size:
        assert float(table[2]["tau_d_s"]) == pytest.approx(vals.mean(), rel=1e-9)
    if vals.size > 1:
        assert float(table[3]["tau_d_s"]) == pytest.approx(vals.std(ddof=1), rel=1e-9)
    for sub in ("A1", "B2"):
        model = json.loads((root / "out" / sub / "model.json").read_text())
        assert set(model["basis"]) == set(MODEL_KEYS[3:10])  # tau_d_s .. g
        assert set(model["basis_reason"]) == set(model["basis"])
        assert list(model["adequacy"])[: len(ADEQUACY_KEYS)] == ADEQUACY_KEYS
    assert "E_theta deg" in r2.output and "mean" in r2.output


def test_same_seed_gives_identical_files(spec_fit, tmp_path):
    root, spec, _, _ = spec_fit
    assert run("synth", spec, "--out", tmp_path / "cohort", "--seed", 3).exit_code == 0
    assert run("fit", tmp_path / "cohort", "--out", tmp_path / "out").exit_code == 0
    names = ["table.csv", "A1/model.json", "A1/trials.csv", "B2/model.json", "B2/trials.csv"]
    for name in names:
        assert (tmp_path / "out" / name).read_bytes() == (root / "out" / name).read_bytes()
    for name in ["A1/quiet.csv", "A1/trial_1.csv", "B2/trial_4.csv"]:
        assert (tmp_path / "cohort" / name).read_bytes() == (root / "cohort" / name).read_bytes()
    assert run("synth", spec, "--out", tmp_path / "other", "--seed", 4).exit_code == 0
    assert (tmp_path / "other" / "A1" / "quiet.csv").read_bytes() != \
        (root / "cohort" / "A1" / "quiet.csv").read_bytes()


def test_simulate_drives_a_fitted_model(demo_fit, tmp_path):
    t = np.arange(3000) / 100.0
    u = 1.2 * np.sin(2 * np.pi * 0.55 * t)
    plat = tmp_path / "plat.csv"
    plat.write_text("time_s,platform_mm\n" + "".join(f"{a:.2f},{b:.9g}\n" for a, b in zip(t, u)))
    out = tmp_path / "sim.csv"
    r = run("simulate", "--model", demo_fit / "fit" / "S1" / "model.json", "--platform", plat,
            "--out", out)
    assert r.exit_code == 0, r.output
    rows = read_csv(out)
    assert list(rows[0]) == ["time_s", "platform_mm", "cop_mm"] and len(rows) == 3000
    model = PLLModel.from_dict(json.loads((demo_fit / "fit" / "S1" / "model.json").read_text()))
    expected = model.simulate(np.array([float(x["platform_mm"]) for x in rows]), 100.0).cop
    got = np.array([float(x["cop_mm"]) for x in rows])
    np.testing.assert_allclose(got, expected, rtol=1e-8, atol=1e-9)  # 10 significant digits


def test_demo_prints_nine_subjects_with_mean_and_std(tmp_path):
    # the demo's report (with the workers it starts ahead) is tested where the demo is
    # interrupted (tests/app/test_report.py) and by `make demo`
    r = run("demo", "--out", tmp_path / "demo", "--no-report")
    assert r.exit_code == 0, r.output
    table = read_csv(tmp_path / "demo" / "fit" / "table.csv")
    assert [row["subject"] for row in table] == [f"S{i}" for i in range(1, 10)] + ["mean", "std",
                                                                               "n"]
    # docs/demo.md: eq. 17 must give back Table I's T_f column (the lowest locked frequency)
    paper_tf = [0.22, 0.20, 0.16, 0.16, 0.16, 0.26, 0.19, 0.24, 0.20]
    assert [round(float(row["tau_f_s"]), 2) for row in table[:9]] == paper_tf
    # and subjects 3 and 5 lock in 2 of 4 trials, the rest in all
    assert [float(row["lock_pct"]) for row in table[:9]] == [100, 100, 50, 100, 50, 100, 100,
                                                             100, 100]
    for line in ("Table I", "mean", "std"):
        assert line in r.output
    # docs/demo.md shows the table as the demo prints it, footnotes and all
    doc = (Path(__file__).parents[2] / "docs" / "demo.md").read_text(encoding="utf-8")
    shown = doc.split("`pllsway demo` prints")[1].split("```\n")[1]
    printed = r.output.split("Table I of the demo cohort (method 'paper'):\n")[1]
    assert printed.startswith(shown), "docs/demo.md's Table I is not what the demo prints"


@pytest.mark.slow  # make test's 5 min: 8-13 s, a robustness check
def test_output_does_not_depend_on_the_locale(demo_fit, tmp_path):
    """Under LC_ALL=C with PYTHONUTF8=0 a non-ASCII cohort path used to end in
    UnicodeEncodeError (exit 1): Python decoded file names as ASCII. The command restarts
    itself in UTF-8 mode, so the files are those of a UTF-8 locale, byte for byte; a name
    whose bytes are not UTF-8 is refused for its subject (it could not be read back)."""
    import os
    import shutil
    import subprocess
    import sys

    cohort = tmp_path / "coh\u00e9"
    shutil.copytree(demo_fit / "cohort" / "S1", cohort / "S\u00e9")
    shutil.copytree(demo_fit / "cohort" / "S1", os.fsdecode(os.fsencode(cohort) + b"/S\xe9"))
    runs = {}
    for name, env in (("C", {"LC_ALL": "C", "PYTHONUTF8": "0"}),
                      ("UTF-8", {"LC_ALL": "C.UTF-8"})):
        out = tmp_path / f"out-{name}-\u00e9"
        r = subprocess.run([sys.executable, "-m", "pllsway.cli", "fit", os.fsencode(cohort),
                            "-o", os.fsencode(out)], capture_output=True, timeout=300,
                           env={**os.environ, **env})
        assert r.returncode == 3, r.stderr  # the non-UTF-8 name fails its subject only
        assert b"is not UTF-8 text; rename it" in r.stderr
        runs[name] = out
    for f in ("table.csv", "S\u00e9/model.json", "S\u00e9/trials.csv", "errors.csv"):
        assert (runs["C"] / f).read_bytes() == (runs["UTF-8"] / f).read_bytes()
    assert json.loads((runs["C"] / "S\u00e9" / "model.json").read_text(
        encoding="utf-8"))["subject"] == "S\u00e9"


def test_the_command_line_starts_without_the_numerical_libraries():
    """`pllsway --help` took 0.75-1.9 s, importing scipy, pandas and the fitting code to
    show option defaults; they now come from `pllsway.defaults` and each command imports
    its work when it runs (`make bench` times the start against numpy + click)."""
    import subprocess
    import sys

    probe = ("import sys\nfrom pllsway.cli.main import main\n"
             "print(' '.join(m for m in ('scipy', 'pandas', 'matplotlib', 'numba', 'h5py', "
             "'ezc3d', 'tqdm', 'pllsway.fit', 'pllsway.app.fitting') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == ""
