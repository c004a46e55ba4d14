"""Who is who through import, fit, read_fit, the report and `pllsway compare`, on a small
two-condition cohort whose effect is known (condition "closed" has 1.5 times the output
amplitude: A_q and g scaled, so the gain B/A is 1.5 times larger at every frequency)."""

import csv
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

import pllsway
from pllsway.cli.main import main
from pllsway.io.cohort_folder import write_subject
from pllsway.study.synth import SubjectSpec, TrialSpec, synthesize_subject

from conftest import run_cli

GAIN = 1.5
FREQS = (0.4, 0.6, 0.8)


def _model(i: int, scale: float = 1.0):
    return pllsway.PLLModel(tau_d_s=0.2 + 0.02 * i, f_q_hz=0.6, A_q_mm=0.8 * scale,
                            phi_q_rad=0.3, tau_f_s=0.2, A_f=8.0 + i,
                            g=(1.0 * scale, 0.0, 0.2 * scale))


@pytest.fixture(scope="module")
def two_conditions(tmp_path_factory):
    """Five participants x {open, closed}, three 40 s trials each; participants.csv gives
    each participant's group and age."""
    root = tmp_path_factory.mktemp("conditions")
    cohort = root / "cohort"
    for i in range(5):
        for cond, scale in (("open", 1.0), ("closed", GAIN)):
            spec = SubjectSpec(subject=f"p{i}-{cond}", model=_model(i, scale),
                               trials=tuple(TrialSpec(f, 1.5) for f in FREQS),
                               noise_sd_mm=0.3, quiet_s=30.0, trial_s=40.0,
                               metadata={"participant": f"p{i}", "condition": cond})
            data, _ = synthesize_subject(spec, 100.0, seed=[i, len(cond)])
            write_subject(cohort / spec.subject, data)
    (cohort / "participants.csv").write_text(
        "participant,group,age\n" + "".join(f"p{i},{'young' if i < 3 else 'old'},{20 + 9 * i}\n"
                                            for i in range(5)))
    run_cli("fit", cohort, "--out", root / "fit", "--pool", "group")
    return root


def test_who_is_who_reaches_every_output(two_conditions):
    fit = pllsway.read_fit(two_conditions / "fit")
    rec = fit.subjects["p3-closed"].record
    assert (rec["participant"], rec["condition"], rec["group"]) == ("p3", "closed", "old")
    assert rec["covariates"] == {"age": 47.0}
    trials = fit.subjects["p3-closed"].trials
    assert set(trials["participant"]) == {"p3"} and set(trials["condition"]) == {"closed"}
    with open(two_conditions / "fit" / "table.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    subjects = [r for r in rows if r["subject"] not in ("mean", "std", "n")]
    assert {(r["subject"], r["group"]) for r in subjects} >= {("p0-open", "young")}
    # the summary rows average within a level: two conditions x two groups, three rows each
    summary = [r for r in rows if r["subject"] in ("mean", "std", "n")]
    assert sorted({(r["condition"], r["group"]) for r in summary}) == [
        ("closed", "old"), ("closed", "young"), ("open", "old"), ("open", "young")]
    assert len(summary) == 12
    n_rows = [r for r in summary if r["subject"] == "n"]
    assert sorted(int(float(r["lock_pct"])) for r in n_rows) == [2, 2, 3, 3]


@pytest.mark.slow  # a report of ten subjects: 10 s
def test_the_report_says_who_is_who_and_compares_the_levels(two_conditions):
    run_cli("report", two_conditions / "fit", "--dpi", 60)
    html = (two_conditions / "fit" / "report.html").read_text()
    assert "<th>condition</th>" in html and "<th>group</th>" in html
    assert "Subject p0-open (participant p0, condition open, group young)" in html
    # the conditions and the groups, each compared and drawn; phases per condition
    assert "<h3>Conditions and groups</h3>" in html
    assert "condition open against closed (paired" in html
    assert "group young against old (unpaired" in html
    assert "Gain and phase per frequency and condition: 2 conditions" in html
    assert "<th>condition</th><th>group</th><th>f_platform_hz</th>" in html


def test_compare_finds_the_known_gain_ratio(two_conditions, tmp_path):
    out = tmp_path / "comparisons.csv"
    run_cli("compare", two_conditions / "fit", "--levels", "open,closed", "-o", out,
            "--figure", tmp_path / "responses.png")
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:11] == ["f_hz", "quantity", "level_a", "level_b", "estimate",
                                  "ci_lower", "ci_upper", "p", "p_adjusted", "n", "test"]
    gains = [r for r in rows if r["quantity"] == "gain"]
    assert sorted(round(float(r["f_hz"]), 2) for r in gains) == list(FREQS)
    # noise of 0.3 mm against responses of ~1 mm: 10 % on each ratio
    assert all(abs(float(r["estimate"]) / GAIN - 1) < 0.1 for r in gains)
    # five pairs: every ratio above 1 gives the smallest two-sided sign-flip p, 2 / 32
    assert all(float(r["p"]) == pytest.approx(2 / 32) for r in gains)
    assert all(r["n"] == "5" and r["level_b"] == "closed" for r in rows)
    assert (tmp_path / "responses.png").stat().st_size > 1000


def test_groups_are_compared_unpaired_and_a_covariate_is_correlated(two_conditions):
    fit = pllsway.read_fit(two_conditions / "fit")
    t = fit.compare("group", levels=("young", "old"))
    assert not t.attrs["paired"] and (t["test"].str.startswith("unpaired")).all()
    assert "both levels" not in " ".join(t.attrs["notes"])
    c = fit.compare("condition", levels=("open", "closed"), covariate="age")
    cor = c[c["covariate"] == "age"]
    assert len(cor) == 2 * 2 * len(FREQS)  # two levels x gain and phase x frequencies
    assert cor["n"].eq(5).all()


def test_bad_requests_are_one_line_and_exit_2(two_conditions, tmp_path):
    for args, said in ((["--levels", "open,shut"], "--levels: condition has no level shut"),
                       (["--levels", "open"], "--levels 'open' must be two levels"),
                       (["--covariate", "height"], "--covariate: no participant has"),
                       (["--by", "group", "--paired"], "--paired")):
        out = tmp_path / "c.csv"
        r = CliRunner().invoke(main, ["compare", str(two_conditions / "fit"), "-o", str(out),
                                      *args])
        assert r.exit_code == 2, r.output
        assert said in r.output and len(r.output.strip().splitlines()) == 1, r.output
        assert not out.exists()


def test_participants_table_errors_name_the_file_and_field(tmp_path, two_conditions):
    cohort = tmp_path / "cohort"
    shutil.copytree(two_conditions / "cohort", cohort)
    (cohort / "participants.csv").write_text("participant,group\np1,young\np1,old\n")
    r = CliRunner().invoke(main, ["fit", str(cohort), "-o", str(tmp_path / "f")])
    assert r.exit_code in (2, 3)
    assert "participants.csv" in r.output and "listed twice" in r.output
    (cohort / "participants.csv").write_text("participant,group\np0,old\n")
    (cohort / "p0-open" / "subject.toml").write_text(
        'participant = "p0"\ncondition = "open"\ngroup = "young"\n')
    r = CliRunner().invoke(main, ["fit", str(cohort), "-o", str(tmp_path / "g")])
    assert "p0-open" in r.output and "group" in r.output and "disagrees" in r.output


def test_a_pooled_fit_writes_the_population_of_each_level(two_conditions, tmp_path):
    with open(two_conditions / "fit" / "population.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:8] == ["level", "parameter", "estimate", "ci_lower", "ci_upper",
                                 "sd_between", "n_subjects", "basis"]
    assert sorted({(r["level"], r["parameter"]) for r in rows}) == sorted(
        (g, k) for g in ("old", "young") for k in ("tau_d_s", "f_q_hz", "A_f"))
    for r in rows:  # a value, or none and why
        assert (r["basis"] == "data") == (r["estimate"] != "")
        assert r["reason"]
    fit = pllsway.read_fit(two_conditions / "fit")
    assert fit.pool == "group"
    fit.save(tmp_path / "again")
    assert (tmp_path / "again" / "population.csv").read_text() == (
        two_conditions / "fit" / "population.csv").read_text()


@pytest.mark.slow  # 15 s: make test is near its 5 minutes
def test_share_fits_each_participant_and_writes_shared_csv(two_conditions, tmp_path):
    # the two conditions differ only in output amplitude: one PLL each participant
    out = tmp_path / "shared.csv"
    said = run_cli("compare", two_conditions / "fit", "--share", "tau_d_s,f_q_hz",
                   "--replicates", 19, "-o", out).output
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    from pllsway.app.shared_table import SHARED_TABLE_COLUMNS

    assert tuple(rows[0]) == SHARED_TABLE_COLUMNS
    # per participant: tau_d and F_q once for both conditions, A_f once per condition
    assert [(r["parameter"], r["condition"]) for r in rows if r["participant"] == "p3"] == [
        ("tau_d_s", "closed+open"), ("f_q_hz", "closed+open"), ("A_f", "closed"),
        ("A_f", "open")]
    assert len(rows) == 5 * 4
    shared = [r for r in rows if r["shared"] == "true"]
    assert {r["n_locked"] for r in shared} == {"6"}
    # three frequencies at one amplitude hardly tell F_q from A_f (lambda is then a
    # straight line in f whatever they are): the fit says so rather than hide it
    assert all("weakly determined" in r["reason"] for r in rows if r["parameter"] == "f_q_hz")
    # at 0.4 Hz the full model's phase is 12-15 deg from eq. 15's (the ripple of eq. 17's
    # short tau_f), with eq. 15's sensitivities (within 8 %) in p1-p4: the bootstrap stands
    # for it, and they are tested; p0's fit lands where the lock rings (sensitivities 5x
    # eq. 15's in one condition) and it is refused, saying why
    for r in shared:
        if r["participant"] == "p0":
            assert r["p_differs"] == "" and "the full model's lock rings" in r["reason"]
            continue
        p, adj = float(r["p_differs"]), float(r["p_adjusted"])
        # a bootstrap p of 19 replicates is k / 20; Holm never lowers it
        assert round(p * 20, 9) == int(round(p * 20)) and 0.05 <= p <= 1 and adj >= p
    assert "p3: tau_d_s differs between closed+open? p = " in said
    assert "1 participant(s) not tested: the reason column" in said


def test_bad_share_requests_are_one_line_and_exit_2(two_conditions, tmp_path):
    for args, said in ((["--share", "tau"], "--share 'tau': name some of"),
                       (["--share", "tau_d_s", "--mixed"], "--mixed do not apply"),
                       (["--share", "tau_d_s", "--by", "group"], "--by must be condition"),
                       (["--replicates", "9"], "--replicates is --share's"),
                       (["--share", "tau_d_s", "--replicates", "9"], "--replicates 9 must be 0")):
        out = tmp_path / "s.csv"
        r = CliRunner().invoke(main, ["compare", str(two_conditions / "fit"), "-o", str(out),
                                      *args])
        assert r.exit_code == 2, r.output
        assert said in r.output and len(r.output.strip().splitlines()) == 1, r.output
        assert not out.exists()


@pytest.mark.slow  # 7 s: make test is near its 5 minutes
def test_population_fits_each_levels_trials_together(two_conditions, tmp_path):
    # Each condition's five subjects: tau_d 0.20-0.28 s (mean 0.24), F_q 0.6 Hz, A_f 8-12
    # (exp of the mean of ln A_f 9.9), three trials at one amplitude each
    out = tmp_path / "population.csv"
    said = run_cli("compare", two_conditions / "fit", "--population", "--by", "condition",
                   "-o", out).output
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:8] == ["level", "parameter", "estimate", "ci_lower", "ci_upper",
                                 "sd_between", "n_subjects", "basis"]
    assert sorted((r["level"], r["parameter"]) for r in rows) == sorted(
        (c, k) for c in ("closed", "open") for k in ("tau_d_s", "f_q_hz", "A_f"))
    truth = {"tau_d_s": 0.24, "f_q_hz": 0.6, "A_f": float(np.exp(np.mean(np.log(
        [8.0, 9.0, 10.0, 11.0, 12.0]))))}
    for r in rows:  # a value whose interval holds the truth, or none and why
        assert r["n_subjects"] == "5" and r["reason"]
        if r["estimate"]:
            assert r["basis"] == "data"
            assert float(r["ci_lower"]) <= truth[r["parameter"]] <= float(r["ci_upper"]), r
        else:
            assert r["basis"] == "" and r["ci_lower"] == ""
    assert f"wrote {out}" in said


def test_bad_population_requests_are_one_line_and_exit_2(two_conditions, tmp_path):
    for args, said in ((["--share", "tau_d_s"], "--share do not apply"),
                       (["--mixed"], "--mixed do not apply"),
                       (["--levels", "open,closed"], "--levels do not apply")):
        out = tmp_path / "p.csv"
        r = CliRunner().invoke(main, ["compare", str(two_conditions / "fit"), "-o", str(out),
                                      "--population", *args])
        assert r.exit_code == 2, r.output
        assert said in r.output and len(r.output.strip().splitlines()) == 1, r.output
        assert not out.exists()
