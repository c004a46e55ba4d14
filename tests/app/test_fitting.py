"""The Python API (app.fitting, app.results): a fit in memory equals the files the command
line writes, and reads back equal; results show themselves; options are checked by name."""

import filecmp
import json
from dataclasses import fields

import matplotlib
import numpy as np
import pandas as pd
import pytest

import pllsway
from pllsway.fit.lock import LockCriterion
from pllsway.fit.nls import NLSOptions
from pllsway.fit.paper import PaperOptions
from pllsway.fit.subject import FitOptions
from pllsway.options import OPTION_NAMES

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def memory_fit(demo_fit):
    """The demo cohort fitted in memory with the defaults (method paper), on every core."""
    return pllsway.fit_cohort(demo_fit / "cohort", jobs=None)


def _data_files(folder):
    return sorted(p.relative_to(folder) for p in folder.rglob("*")
                  if p.is_file() and p.name != "pllsway-run.json")


def test_save_writes_the_bytes_of_pllsway_fit(memory_fit, demo_fit, tmp_path):
    out = memory_fit.save(tmp_path / "fit")
    cli = demo_fit / "fit"
    assert _data_files(out) == _data_files(cli)
    # a byte-for-byte match of every file: the same functions produce the same text
    mismatch = [p for p in _data_files(cli) if not filecmp.cmp(out / p, cli / p, shallow=False)]
    assert mismatch == []


def test_read_fit_round_trips_to_an_equal_object(memory_fit, demo_fit, tmp_path):
    back = pllsway.read_fit(memory_fit.save(tmp_path / "fit"))
    assert back == memory_fit
    assert pllsway.read_fit(demo_fit / "fit") == memory_fit
    # equality can fail: one changed value in one subject's record breaks it
    s1 = back.subjects["S1"]
    changed = dict(s1.record, tau_d_s=s1.record["tau_d_s"] + 1e-9)
    other = type(s1)(record=changed, trials=s1.trials, texts=s1.texts)
    assert other != s1


def test_table_has_one_row_per_subject_and_the_summary_apart(memory_fit, demo_fit):
    t = memory_fit.table
    assert list(t.index) == [f"S{i}" for i in range(1, 10)]
    assert t["tau_d_s"].dtype == float
    s = memory_fit.summary_frame()
    assert list(s.index) == ["mean", "std", "n"]
    # the mean row is the mean over the subjects neither undetermined nor flagged
    # flagged values are masked, so a column's mean is Table I's mean row
    for col in ("tau_d_s", "E_theta_deg"):
        assert s.loc["mean", col] == pytest.approx(t[col].mean(), rel=1e-9), col
    # the values as fitted are table.csv's numbers, as pandas reads the file itself
    raw = pd.read_csv(demo_fit / "fit" / "table.csv").set_index("subject")
    kept = memory_fit.to_frame(flagged="keep")
    np.testing.assert_allclose(kept["A_f"], raw.loc[t.index, "A_f"], rtol=0)
    flagged = [sid for sid in t.index if "A_f" in t.loc[sid, "flagged"]]
    assert t.loc[flagged, "A_f"].isna().all()


def test_summaries_are_text_and_frames_alike(memory_fit):
    # summary() is text for both (what is printed), summary_frame() a DataFrame for both
    text = memory_fit.summary()
    assert isinstance(text, str) and text.startswith(memory_fit.format_table())
    s1 = memory_fit.subjects["S1"]
    assert isinstance(s1.summary(), str)
    frame = s1.summary_frame()
    assert frame.loc["tau_d_s", "value"] == s1.record["tau_d_s"]
    assert frame.loc["A_q_mm", "unit"] == "mm" and frame.loc["tau_d_s", "unit"] == "s"
    # a short repr, whatever the cohort's size (the dataclass one was 51 kB on the demo)
    assert len(repr(memory_fit)) < 200 and "9 subjects (S1, S2" in repr(memory_fit)
    assert repr(s1).startswith("<SubjectFit S1: method paper, ") and len(repr(s1)) < 200


def test_a_fit_in_one_process_and_in_a_pool_are_equal(memory_fit, demo_fit):
    # memory_fit ran in a pool (jobs=None: every core); here in this process alone
    serial = pllsway.fit_cohort(demo_fit / "cohort")
    assert serial == memory_fit
    subjects = [serial.subjects[s].data for s in ("S1", "S2")]
    pooled = pllsway.fit_cohort(subjects, jobs=2)
    # the records kept: the very objects given, not copies back from a worker
    assert all(f.data is d for f, d in zip(pooled.subjects.values(), subjects))
    assert pooled == pllsway.fit_cohort(subjects, jobs=1)


def test_trials_of_every_subject_in_one_frame(memory_fit):
    tr = memory_fit.trials
    assert tr.columns[0] == "subject"
    assert len(tr) == sum(len(f.trials) for f in memory_fit.subjects.values())
    assert tr["locked"].dtype == bool
    s1 = memory_fit.subjects["S1"]
    # the trials frame holds the estimate's own measurements (10 significant digits)
    est = s1.estimate.measurements
    np.testing.assert_allclose(s1.trials["theta_deg"], [m.theta_deg for m in est], rtol=1e-9)


def test_subject_fit_knows_its_model_warnings_and_summary(memory_fit):
    s6 = memory_fit.subjects["S6"]
    assert isinstance(s6.model, pllsway.PLLModel)
    assert s6.model.tau_d_s == s6.record["tau_d_s"]
    text = s6.summary()
    assert "tau_d_s" in text and "rad/s per mm" in text and "adequacy" in text
    assert memory_fit.warnings.keys() <= memory_fit.subjects.keys()
    assert all(isinstance(w, str) for ws in memory_fit.warnings.values() for w in ws)
    assert memory_fit.warning_summary()[0].startswith("warnings:")


def test_plots_take_the_results(memory_fit):
    s1 = memory_fit.subjects["S1"]
    fig = s1.plot_phase()
    locked = s1.trials[s1.trials["locked"]]
    xs = fig.axes[0].lines[0].get_xdata()
    assert sorted(xs) == sorted(locked["f_platform_hz"])
    assert pllsway.plotting.plot_phase_vs_frequency(s1.estimate).axes[0].lines[0] \
        .get_xdata().size == len(locked)
    # data and model points, their two lines, and the A_f rule's lambda = -0.707 column
    assert len(pllsway.plotting.plot_phase_vs_lambda(memory_fit).axes[0].lines) == 5
    with pytest.raises(TypeError, match="SubjectFit"):
        pllsway.plotting.plot_phase_vs_frequency(s1.estimate.measurements)
    fig = s1.plot_extraction("1")
    assert "trial 1" in fig.axes[0].get_title()


def test_plot_extraction_reads_the_cohort_of_a_fit_read_back(demo_fit):
    back = pllsway.read_fit(demo_fit / "fit")
    assert back.cohort == demo_fit / "cohort"
    fig = back.subjects["S2"].plot_extraction(0)
    assert sum(len(ax.lines) for ax in fig.axes[:2]) == 4  # CoP, platform, their sinusoids


def test_simulation_result_presents_itself():
    m = pllsway.PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=0.2,
                         A_f=5.0, g=(1.0, 0.5, 0.0))
    t = np.arange(2000) / 100.0
    r = m.simulate(np.sin(2 * np.pi * 0.6 * t), 100.0)
    df = r.to_dataframe()
    assert df.index.name == "time_s" and df.index[1] == pytest.approx(0.01)
    np.testing.assert_array_equal(df["cop_mm"], r.cop)
    np.testing.assert_allclose(df["F_hz"], r.x_F / (2 * np.pi))
    fig = r.plot()
    assert len(fig.axes) == 2  # the signals, and F(t) on its own axis


def test_options_by_name_are_checked():
    with pytest.raises(pllsway.PllswayInputError, match="unknown option 'replicate'"):
        pllsway.fit_options("nls", replicate=40)
    o = pllsway.fit_options("nls", replicates=40, refine=False, rho_threshold=0.3)
    assert (o.replicates, o.nls.refine, o.lock.rho_threshold) == (40, False, 0.3)
    # every option a FitOptions has (and its parts) can be set by name, and no other
    names = {f.name for f in fields(FitOptions)} - {"method", "lock", "paper", "nls"}
    for cls in (LockCriterion, PaperOptions, NLSOptions):
        names |= {f.name for f in fields(cls)}
    assert set(OPTION_NAMES) == names


def test_fit_in_memory_subjects_and_failures(demo_fit, tmp_path):
    from pllsway.io.spec_table import demo_spec_path, read_spec_table
    from pllsway.study.synth import synthesize_subject

    spec = read_spec_table(demo_spec_path())[5]
    data, _ = synthesize_subject(spec, 100.0, seed=[1, 2])
    fit = pllsway.fit_cohort([data])
    assert list(fit.subjects) == [spec.subject] and fit.subjects[spec.subject].source is None
    # a bad subject fails alone, listed with its reason
    bad = tmp_path / "cohort"
    (bad / "S1").mkdir(parents=True)
    for f in (demo_fit / "cohort" / "S1").iterdir():
        (bad / "S1" / f.name).write_bytes(f.read_bytes())
    (bad / "X").mkdir()
    (bad / "X" / "trial_1.csv").write_text("time_s,cop_mm\n0,1\n")
    fit = pllsway.fit_cohort(bad)
    assert list(fit.subjects) == ["S1"]
    assert fit.failures[0]["subject"] == "X" and "platform" in fit.failures[0]["error"]
    saved = fit.save(tmp_path / "out")
    assert pllsway.read_fit(saved) == fit
    assert json.loads((saved / "pllsway-run.json").read_text())["failed"] == ["X"]


def test_cohort_reads_subjects_on_use(demo_fit):
    c = pllsway.read_cohort(demo_fit / "cohort")
    assert len(c) == 9 and c.ids[0] == "S1"
    s = c["S3"]
    assert isinstance(s, pllsway.SubjectData) and s.subject == "S3"
    # the subjects by id, as a CohortFit holds its fits: the same keys, read on look-up
    assert list(c.subjects) == c.ids and "S3" in c.subjects and "S10" not in c.subjects
    assert c.subjects["S3"].subject == "S3" and len(c.subjects) == 9
    with pytest.raises(pllsway.PllswayInputError, match="no subject 'S10'"):
        c["S10"]


def test_import_pllsway_loads_no_heavy_module():
    import subprocess
    import sys

    code = ("import sys, pllsway; pllsway.__version__; print(sorted(m for m in ('scipy', "
            "'pandas', 'matplotlib', 'numba', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_capture_map_of_a_subject_covers_its_trials(memory_fit):
    s6 = memory_fit.subjects["S6"]
    cmap = s6.capture_map(n_freqs=9, n_amplitudes=3, duration_s=20.0)
    f = s6.trials["f_platform_hz"]
    assert cmap.freqs_hz.min() <= f.min() and cmap.freqs_hz.max() >= f.max()
    assert cmap.A_f == s6.record["A_f"] and cmap.f_q_hz == s6.record["f_q_hz"]
    # eq. 16 at the grid's largest amplitude: the centre frequency locks
    centre = abs(cmap.freqs_hz - cmap.f_q_hz).argmin()
    assert cmap.locked[-1, centre]


@pytest.mark.parametrize("change, problem", [
    ({"tau_d_s": "NaN"}, "field 'tau_d_s': wrong type str"),
    ({"tau_d_s": True}, "field 'tau_d_s': wrong type bool"),
    ({"g": [1.0]}, r"field 'g': g=\[1.0\] must be 3 numbers"),
    ({"ar_coeffs": "abc"}, "field 'ar_coeffs': wrong type str"),
    ({"tau_d_s": 10 ** 400}, "field 'tau_d_s': is too large for a number"),
    ({"fs_hz": -100}, "field 'fs_hz': sampling rate -100 Hz is not a positive number"),
])
def test_a_fit_with_a_hostile_model_json_is_refused_by_name(demo_fit, tmp_path, change,
                                                              problem):
    """`pllsway report` on a fit whose model.json was edited used to end in TypeError,
    ValueError or OverflowError (exit 1), or in a message naming no file."""
    import shutil

    from pllsway import PllswayInputError, read_fit

    out = tmp_path / "fit"
    shutil.copytree(demo_fit / "fit", out)
    path = out / "S1" / "model.json"
    d = json.loads(path.read_text())
    d.update(change)
    path.write_text(json.dumps(d))
    with pytest.raises(PllswayInputError, match=rf"S1/model.json: {problem}"):
        read_fit(out)


def test_a_fit_may_hold_undetermined_and_implausible_values(demo_fit, tmp_path):
    """What a fit itself writes is read back: null (undetermined) values, and estimates
    outside the physical ranges (the paper's method can give tau_d < 0; it is flagged),
    which have no PLLModel."""
    import shutil

    from pllsway import read_fit

    out = tmp_path / "fit"
    shutil.copytree(demo_fit / "fit", out)
    path = out / "S1" / "model.json"
    d = json.loads(path.read_text())
    d.update({"tau_d_s": -0.002, "g": None})
    path.write_text(json.dumps(d))
    lines = (out / "table.csv").read_text().splitlines(keepends=True)
    col = lines[0].split(",").index("tau_d_s")  # the table says what model.json says
    row = lines[1].split(",")
    row[col] = "-0.002"
    (out / "table.csv").write_text("".join([lines[0], ",".join(row), *lines[2:]]))
    fit = read_fit(out)
    assert fit.subjects["S1"].record["tau_d_s"] == -0.002 and fit.subjects["S1"].model is None


def test_a_subject_named_like_a_summary_row_is_refused_before_any_fit():
    # an empty SubjectData would fail its fit: the refusal comes first, naming the row
    named = pllsway.SubjectData(subject="std", fs=100.0, quiet=None, trials=())
    with pytest.raises(pllsway.PllswayInputError, match="Table I's summary rows"):
        pllsway.fit_cohort([named])


def test_no_demo_subject_is_called_inadequate(demo_fit):
    """Every demo subject is a PLL by construction (synthesised from the model), so the
    verdict's rejections would all be false: at its 5 % level, nine subjects give none in
    63 % of cohorts and at most one in 93 %. Under method paper the chain took F_q and A_f
    from the design, and judged with those S1 and S4 were rejected as linear systems."""
    verdicts = {sid: json.loads((demo_fit / "fit" / sid / "model.json").read_text())
                ["adequacy"]["verdict"] for sid in (f"S{i}" for i in range(1, 10))}
    assert sum(v == "inadequate" for v in verdicts.values()) <= 1, verdicts


def test_a_spike_is_said_where_it_is_and_despike_removes_it(demo_fit, tmp_path):
    # one +300 mm CoP sample per trial took the lock of a simulated subject from 4 of 4 to
    # 2 of 4 and moved F_q and A_f, without a word: now each trial's note names the sample,
    # and despike gives back the clean fit
    import shutil

    cohort = tmp_path / "cohort"
    shutil.copytree(demo_fit / "cohort" / "S1", cohort / "S1")
    for trial in sorted((cohort / "S1").glob("trial_*.csv")):
        lines = trial.read_text().splitlines(keepends=True)
        t, u, y = lines[4001].rstrip("\n").split(",")
        lines[4001] = f"{t},{u},{float(y) + 300:.9g}\n"  # sample 4000, at 40 s
        trial.write_text("".join(lines))
    clean = pllsway.fit_subject(demo_fit / "cohort" / "S1")
    kept = pllsway.fit_cohort(cohort).subjects["S1"]
    said = [w for w in kept.warnings if "spike" in w]
    assert len(said) == 4 and all("sample 4000 (t = 40.00 s, +3" in w for w in said)
    assert all("`despike`" in w for w in said)
    fixed = pllsway.fit_cohort(cohort, despike=True).subjects["S1"]
    assert all("replaced" in w for w in fixed.warnings if "spike" in w)
    # one sample of 12000 interpolated: the clean fit's lock and values, to a fraction of
    # the phase resolution
    assert fixed.record["lock_pct"] == clean.record["lock_pct"] == 100
    for key in ("tau_d_s", "f_q_hz", "A_f"):
        assert fixed.record[key] == pytest.approx(clean.record[key], rel=0.02), key


def test_subjects_in_memory_with_a_trial_twice_are_refused(demo_fit):
    # a cohort folder refuses a copied trial file; records built in memory are the same
    # recording counted twice all the same
    from dataclasses import replace

    data = pllsway.read_cohort(demo_fit / "cohort")["S1"]
    twice = replace(data, trials=(*data.trials, replace(data.trials[0], name="copy")))
    with pytest.raises(pllsway.PllswayInputError,
                       match="trial 'copy' is the same recording as trial '1'"):
        pllsway.fit_subject(twice)
