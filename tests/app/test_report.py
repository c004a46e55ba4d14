"""`pllsway report`: report.html shows exactly the subjects of the fit, escapes text from
the inputs, embeds every figure, renders undetermined values one way, states the claims as
`pllsway capture-map` does, flags intervals, stays small, and opens in a real browser on the
demo and on real tilting-platform subjects."""

import html
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import pllsway
from pllsway.cli import main

from conftest import dataset, needs_data, run_cli

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
IMG = re.compile(r'<img alt="([^"]*)" src="data:image/webp;base64,([^"]*)"')
HOSTILE = "a<b>&c"
#: The demo subjects of the reported cohort: S3 has undetermined values (E_a) and a model
#: its adequacy verdict does not keep; S7 and S9, kept, share the platform frequencies of
#: the cohort Fig. 3 (0.5 and 0.75 Hz)
REPORTED = ("S3", "S7", "S9")
N = len(REPORTED)


@pytest.fixture(scope="module")
def reported(demo_fit, tmp_path_factory):
    """Two subjects of the demo cohort, one subject folder renamed, fitted into a folder
    that held an earlier fit of other subjects, and its report (at 100 dpi: the files'
    resolution is tested in test_plotting), with every figure format."""
    root = tmp_path_factory.mktemp("report")
    for sid in REPORTED:
        shutil.copytree(demo_fit / "cohort" / sid, root / "cohort" / sid)
    # a hostile folder name: text from inputs must be escaped in the report
    (root / "cohort" / "S9").rename(root / "cohort" / HOSTILE)
    shutil.copytree(demo_fit / "cohort" / "S1", root / "earlier" / "OLD1")
    run_cli("fit", root / "earlier", "--out", root / "fit")
    run_cli("report", root / "fit", "--dpi", 100)
    run_cli("fit", root / "cohort", "--out", root / "fit")
    run_cli("report", root / "fit", "--dpi", 100, "--formats", "png,svg,pdf")
    return root


def subject_ids(text):
    return [html.unescape(s) for s in re.findall(r'<details id="subject-([^"]*)">', text)]


def test_report_shows_exactly_the_subjects_of_this_fit(reported):
    text = (reported / "fit" / "report.html").read_text()
    fit = pllsway.read_fit(reported / "fit")
    assert subject_ids(text) == list(fit.subjects)
    assert len(fit.subjects) == N and "OLD1" not in text
    assert not list((reported / "fit" / "figures").glob("OLD1*"))


def test_report_is_escaped_offline_and_has_every_figure(reported):
    text = (reported / "fit" / "report.html").read_text()
    assert "a&lt;b&gt;&amp;c" in text and "<b>&c" not in text  # escaped
    imgs = IMG.findall(text)
    per_subject = ("Fig. 1:", "Fig. 5:", "Fig. 6:", "with the measured trials")
    for sid in pllsway.read_fit(reported / "fit").subjects:
        alts = [a for a, _ in imgs if f"subject {html.escape(sid)}" in a]
        assert all(any(p in a for a in alts) for p in per_subject), (sid, alts)
    assert "http" not in text.replace("https://", "")  # nothing to fetch: works offline
    figures = reported / "fit" / "figures"
    for name in ("fig03_common_frequencies", "fig07_phase_vs_lambda", "fig08_gain",
                 "fig09_residual_phase", "fig10_dual_frequency", "capture_map"):
        assert (figures / f"{name}.png").is_file() and (figures / f"{name}.svg").is_file()
    pngs = sorted(figures.glob("*.png"))
    assert len(pngs) == 6 + 5 * N  # the cohort's and five per subject (Fig. 3 as a file)
    pdf = (figures / "figures.pdf").read_bytes()
    assert len(re.findall(rb"/Type /Page\b", pdf)) == len(pngs)  # a page per figure


@pytest.mark.slow  # make test's 5 min: 8-13 s, a robustness check
def test_by_default_each_figure_is_drawn_once_and_the_report_is_the_same_in_any_process(
        reported, tmp_path, monkeypatch):
    """The default report writes PNG only and draws each figure once (the embedded copy is
    resampled from it); drawn in forked processes it is byte for byte the report drawn in
    one (figures, HTML), and it holds the same figures as the report with every format."""
    from pllsway.app import figstyle, report

    fit = tmp_path / "fit"
    shutil.copytree(reported / "fit", fit)
    draws = []
    raster = figstyle.figure_raster
    monkeypatch.setattr(report, "figure_raster", lambda fig, dpi: draws.append(dpi)
                        or raster(fig, dpi))
    seen: list = []

    def progress(parts):  # a progress bar's view: the parts, counted as they are drawn
        for part in parts:
            seen.append(len(draws))
            yield part

    one = report.build_report(fit, cohort=reported / "cohort", dpi=100, jobs=1,
                              progress=progress).read_text()
    assert len(seen) == N and seen == sorted(seen)  # one step a subject, in order
    pngs = sorted((fit / "figures").glob("*.png"))
    assert len(draws) == len(pngs) == 6 + 5 * N and set(draws) == {100}
    assert not list((fit / "figures").glob("*.svg"))
    assert not (fit / "figures" / "figures.pdf").exists()  # the earlier report's is gone
    assert report.report_jobs(9, ("png",)) == min(11, len(os.sched_getaffinity(0)))
    assert report.report_jobs(9, ("png", "pdf")) == 1  # its pages are added in one process
    first = {p.name: p.read_bytes() for p in pngs}
    seen.clear()
    many = report.build_report(fit, cohort=reported / "cohort", dpi=100, jobs=2,
                               progress=progress).read_text()
    assert len(seen) == N + 2  # every subject, Fig. 3 and the other cohort figures
    assert many == one
    assert {p.name: p.read_bytes() for p in sorted((fit / "figures").glob("*.png"))} == first
    every = (reported / "fit" / "report.html").read_text()
    assert [a for a, _ in IMG.findall(one)] == [a for a, _ in IMG.findall(every)]


@pytest.mark.slow  # 9 s of worker pools: make test-slow (CI runs it)
def test_workers_started_ahead_draw_each_report_anew_or_are_replaced(demo_fit, tmp_path,
                                                                   monkeypatch):
    """`drawing_workers` started before a report draw it as one process does, from a
    relative path given after the working directory changed, and draw the next report of
    the same folder from the folder's new fit (a worker keeps what it read only for the
    report it read it for). A pool that broke leaves its parts to this process
    (tests/app/test_workers.py)."""
    from pllsway.app import report

    monkeypatch.setattr(report, "usable_cores", lambda: 2)  # drawn by 2 even on one core
    for name, sid in (("first", "S1"), ("second", "S5")):
        shutil.copytree(demo_fit / "cohort" / sid, tmp_path / name / sid)
    with report.drawing_workers(1) as workers:
        assert workers.wait_started(120)  # started: they draw beside this process
        monkeypatch.chdir(tmp_path)  # the workers keep the directory they started in
        run_cli("fit", "first", "--out", "fit")
        first = report.build_report("fit", dpi=50, workers=workers).read_text()
        assert subject_ids(first) == ["S1"]
        run_cli("fit", "second", "--out", "fit", "--force")
        second = report.build_report("fit", dpi=50, workers=workers).read_text()
    assert subject_ids(second) == ["S5"]
    assert second == report.build_report("fit", dpi=50, jobs=1).read_text()


@pytest.mark.slow
def test_an_abandoned_report_leaves_nothing_drawing_behind_it(demo_fit, tmp_path,
                                                             monkeypatch):
    """A report abandoned while workers draw (here an alarm in the parent) stops them:
    nothing is written into its stage folder after it is removed, and the earlier figures
    stay as they were."""
    import signal
    import time

    from pllsway.app import report

    monkeypatch.setattr(report, "usable_cores", lambda: 2)  # drawn by 2 even on one core
    fit = tmp_path / "fit"
    shutil.copytree(demo_fit / "fit", fit)
    figures = fit / "figures"
    before = sorted(p.name for p in figures.iterdir()) if figures.exists() else []

    class Abandoned(Exception):
        pass

    def alarm(signum, frame):
        raise Abandoned

    with report.drawing_workers(1) as workers:
        assert workers.wait_started(120)  # started and warm (the initializer ran)
        old = signal.signal(signal.SIGALRM, alarm)
        # a few parts in, many left (a warm machine drew the whole report in 1.5 s)
        signal.setitimer(signal.ITIMER_REAL, 0.8)
        try:
            with pytest.raises(Abandoned):
                report.build_report(fit, cohort=demo_fit / "cohort", dpi=60, workers=workers)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
        time.sleep(3)  # what a worker still drawing would have written by now
        stage = figures / ".pllsway-stage"  # where the report draws (pllsway.io.swap)
        assert not stage.exists(), sorted(p.name for p in stage.iterdir())
        assert not list(fit.glob(".*pllsway*")), list(fit.glob(".*pllsway*"))
    assert (sorted(p.name for p in figures.iterdir()) if figures.exists() else []) == before


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["synthesis", "report"])
def test_ctrl_c_ends_the_demo_with_one_line(tmp_path, moment):
    """Ctrl-C in a terminal reaches the demo and its drawing workers (one process group),
    while the workers start and wait (the demo synthesises its cohort) or while they draw:
    exit 130, "interrupted", no worker's traceback, no stage folder left."""
    import signal
    import sys
    import time

    out = tmp_path / "d"
    proc = subprocess.Popen([sys.executable, "-m", "pllsway.cli", "demo", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        # the first subject written: the parent's compiled simulation is loaded (a Ctrl-C
        # that lands while numba loads it is lost in a ctypes callback)
        sign = out / ("cohort/S1" if moment == "synthesis" else "fit/table.csv")
        deadline = time.time() + 120
        while not sign.exists() and time.time() < deadline:
            time.sleep(0.02)
        assert sign.exists(), f"the demo did not reach its {moment}"
        time.sleep(0.3 if moment == "synthesis" else 1.0)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err.decode()
    assert b"interrupted" in err and b"Traceback" not in err, err.decode()
    assert not list(out.glob("**/.pllsway-stage")) and not list(out.glob("**/.pllsway-old"))


def test_undetermined_values_read_one_way(reported):
    text = (reported / "fit" / "report.html").read_text()
    cells = re.findall(r"<td[^>]*>([^<]*)</td>", text)
    assert "None" not in cells and "-" not in cells and "nan" not in cells
    assert "undetermined" in cells  # the demo has undetermined values (S3, S5: E_a)


def test_claims_are_the_ones_capture_map_states(reported, tmp_path):
    text = (reported / "fit" / "report.html").read_text()
    sid = re.search(r"observations A-D on subject (\S+)&#x27;s model|"
                    r"observations A-D on subject (\S+)'s model", text)
    sid = html.unescape(sid.group(1) or sid.group(2))
    # each claim is named in words (what the paper observes), then decided
    in_report = re.findall(r'<li class="(?:pass|fail)">([ABCD]) \([^)]*\): (pass|fail)', text)
    r = CliRunner().invoke(main, ["capture-map", "--model",
                                  str(reported / "fit" / sid / "model.json"),
                                  "-o", str(tmp_path / "map"), "--amplitudes", "0.2:1:3",
                                  "--dpi", "60"])
    assert r.exit_code == 0, r.output
    from_cli = re.findall(r"^claim ([ABCD]) \([^)]*\): (pass|fail)", r.output, re.M)
    assert len(from_cli) == 4 and in_report[:4] == from_cli


def test_each_subject_and_the_cohort_have_warnings_and_provenance(reported):
    text = (reported / "fit" / "report.html").read_text()
    sections = text.split('<details id="subject-')[1:]
    assert all("<h4>Warnings</h4>" in s for s in sections)
    fit = pllsway.read_fit(reported / "fit")
    for sec, sf in zip(sections, fit.subjects.values()):
        for w in sf.warnings:
            assert html.escape(w) in sec
        assert "determined by" in sec  # each parameter's provenance
        verdict = (sf.record.get("adequacy") or {}).get("verdict") or "undetermined"
        assert f"adequacy {verdict}" in sec
    cohort = text.split("<h2>Warnings</h2>")[1].split("<h2>")[0]
    assert "subject(s) have warnings" in cohort
    assert "<th>status</th><td class='t'>finished</td>" in text


def test_a_report_of_100_subjects_stays_under_5_mb(reported):
    """What a subject adds (its folded section, figures included) times 100, plus what the
    cohort part takes, is under 5 MB (the demo's subjects have 4 trials each, as the
    paper's)."""
    text = (reported / "fit" / "report.html").read_text()
    sections = re.findall(r'<details id="subject-.*?</details>', text, re.S)
    per_subject = sum(map(len, sections)) / len(sections)
    rest = len(text) - sum(map(len, sections))
    assert rest + 100 * per_subject < 5e6, (rest, per_subject)


def test_interval_remarks_say_why_an_interval_excludes_its_estimate():
    from pllsway.fit.bootstrap import interval_remarks

    record = {"E_theta_deg": 12.9, "tau_d_s": 0.3,
              "ci": {"level": 0.95, "replicates": 40,
                     "E_theta_deg": {"lower": 0.7, "upper": 9.1},
                     "tau_d_s": {"lower": 0.25, "upper": 0.35},
                     "flags": {"A_f": "zero width"}}}
    remarks = interval_remarks(record)
    assert set(remarks) == {"E_theta_deg", "A_f"}
    assert "excludes the estimate 12.9" in remarks["E_theta_deg"]
    assert "lack of fit" in remarks["E_theta_deg"]


def _dom(page: Path, profile: Path):
    dom = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                          "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                          "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    console = [ln for ln in dom.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    assert not [ln for ln in console if "rror" in ln], console
    m = re.search(r'data-figures="([^"]+)"', dom.stdout)
    assert m and m.group(1).endswith(" ok"), m and m.group(1)  # every image decoded
    return dom.stdout, int(m.group(1).split()[0])


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_report_opens_in_chromium(reported, tmp_path):
    """Headless Chromium loads the report, every figure decodes, only this fit's subjects
    are in the page, and a screenshot is kept as an artefact (tests/artifacts/report.png)."""
    page = reported / "fit" / "report.html"
    dom, n_images = _dom(page, tmp_path / "profile")
    fit = pllsway.read_fit(reported / "fit")
    assert n_images == 6 + 4 * len(fit.subjects)
    assert subject_ids(dom) == list(fit.subjects)
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "report.png"
    subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                    "--window-size=1200,2400", f"--screenshot={shot}", page.as_uri()],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 10_000


@needs_data
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_report_of_real_tilt_subjects_opens_in_chromium(tmp_path):
    """Two subjects of the shared tilting-platform recordings (most parameters
    undetermined, degrees for the platform): the report opens, its figures decode, it
    holds these two subjects only, and the figures say deg where the platform is meant."""
    raw = dataset("mosickosci-tilt")
    cohort = tmp_path / "cohort"
    for s in ("s001", "s002"):
        files = sorted(raw.glob(f"{s}-yo-*.brute"))
        run_cli("import", *files, "--subject", f"{s}-yo", "--out", cohort, "--sep", "\\t",
                "--skiprows", 1, "--encoding", "latin-1", "--time-col", 0,
                "--platform-col", 1, "--cop-col", 7)
    run_cli("fit", cohort, "--out", tmp_path / "fit", "--cop-band", 0.05, 0.6)
    run_cli("report", tmp_path / "fit", "--dpi", 80)
    text = (tmp_path / "fit" / "report.html").read_text()
    assert "RuntimeWarning" not in text
    dom, n_images = _dom(tmp_path / "fit" / "report.html", tmp_path / "profile")
    # each subject's Fig. 1, 5 and 6, and the cohort's figures that have something to draw
    # (no model: Fig. 7 has no lambda to draw, and says so in place of an image)
    assert subject_ids(dom) == ["s001-yo", "s002-yo"] and n_images >= 2 * 3 + 1
    assert "Fig. 7: phase shift against normalised frequency" in text
    assert "not drawn, no locked trial with a model" in text
    fig = pllsway.read_fit(tmp_path / "fit").subjects["s001-yo"].plot_extraction(0)
    assert fig.axes[1].get_ylabel() == "platform (deg)"


def test_report_never_writes_through_a_link_and_rereads_records_as_the_fit_did(demo_fit,
                                                                               tmp_path):
    """figures/ as a link to someone's folder is refused (nothing there is deleted); a fit
    made with --max-gap reads its records again the same way for Fig. 1; text from
    model.json is escaped, numbers included."""
    cohort = tmp_path / "cohort"
    shutil.copytree(demo_fit / "cohort" / "S1", cohort / "S1")
    trial = cohort / "S1" / "trial_1.csv"
    lines = trial.read_text().splitlines()
    cells = lines[100].split(",")
    lines[100] = ",".join([cells[0], ""] + cells[2:])  # one empty sample
    trial.write_text("\n".join(lines) + "\n")
    run_cli("fit", cohort, "-o", tmp_path / "fit", "--max-gap", 0.5)
    record = tmp_path / "fit" / "S1" / "model.json"
    record.write_text(record.read_text().replace('"n_locked": 4', '"n_locked": "<i>4</i>"'))
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "thesis_fig.png").write_bytes(b"mine")
    (tmp_path / "fit" / "figures").symlink_to(theirs)
    r = CliRunner().invoke(main, ["report", str(tmp_path / "fit"), "--dpi", "60"])
    assert r.exit_code == 2 and "is a link" in r.output
    assert (theirs / "thesis_fig.png").read_bytes() == b"mine"
    (tmp_path / "fit" / "figures").unlink()
    run_cli("report", tmp_path / "fit", "--dpi", 60)
    assert (tmp_path / "fit" / "figures" / "S1_fig01_extraction.png").is_file()
    text = (tmp_path / "fit" / "report.html").read_text()
    assert "<i>4</i>" not in text and "&lt;i&gt;4&lt;/i&gt;" in text


def test_a_subject_may_not_take_the_name_of_the_fit_s_own_files(demo_fit, tmp_path):
    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "cohort" / "figures")
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "cohort"), "-o", str(tmp_path / "o")])
    assert r.exit_code == 2 and "figures" in r.output and not (tmp_path / "o").exists()


def test_a_subject_id_from_model_json_never_leaves_the_folder(demo_fit, tmp_path):
    """model.json's "subject" is text from a file: "../../X" or an absolute path must not
    become a path (figures used to be written there)."""
    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "cohort" / "S1")
    shutil.copytree(demo_fit / "cohort" / "S2", tmp_path / "cohort" / "S2")
    run_cli("fit", tmp_path / "cohort", "-o", tmp_path / "a" / "b" / "fit")
    for sid, evil in (("S1", "../../../X"), ("S2", str(tmp_path / "abs"))):
        record = tmp_path / "a" / "b" / "fit" / sid / "model.json"
        record.write_text(record.read_text().replace(f'"subject": "{sid}"',
                                                     f'"subject": "{evil}"'))
    before = {p for p in tmp_path.rglob("*") if "fit" not in p.parts}
    run_cli("report", tmp_path / "a" / "b" / "fit", "--dpi", 50)
    assert {p for p in tmp_path.rglob("*") if "fit" not in p.parts} == before
    names = [p.name for p in (tmp_path / "a" / "b" / "fit" / "figures").iterdir()]
    assert not any("/" in n or n.startswith("..") for n in names)


def test_a_failed_report_leaves_the_earlier_figures(demo_fit, tmp_path, monkeypatch):
    """A report that failed half-way used to leave 24 new figure files among the old."""
    from pllsway.app import report

    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "cohort" / "S1")
    run_cli("fit", tmp_path / "cohort", "-o", tmp_path / "fit")
    run_cli("report", tmp_path / "fit", "--dpi", 50)
    figures = tmp_path / "fit" / "figures"
    before = {p.name: p.read_bytes() for p in figures.iterdir()}

    def broken(*args, **kwargs):
        raise RuntimeError("a bug half-way")

    monkeypatch.setattr(report, "_cohort_figures", broken)
    with pytest.raises(RuntimeError):
        # in this process (the patch is this process's): the subject's figures are drawn
        report.build_report(tmp_path / "fit", dpi=60, jobs=1)
    assert {p.name: p.read_bytes() for p in figures.iterdir()} == before
    assert [p.name for p in (tmp_path / "fit").iterdir() if p.name.startswith(".")] == []


def test_a_figure_only_written_is_pointed_to_where_it_is():
    """A subject's Fig. 3 is written, not embedded: the report names its PNG, else its SVG,
    else its page of figures.pdf (it named a NAME.pdf that no report writes)."""
    from types import SimpleNamespace

    from pllsway.app.report import _file_of

    for formats, where in ((("png", "pdf"), "figures/S1_fig03.png"),
                           (("svg", "pdf"), "figures/S1_fig03.svg"),
                           (("pdf",), "a page of figures/figures.pdf")):
        assert _file_of("S1_fig03", SimpleNamespace(formats=formats)) == where


@pytest.mark.slow  # make test's 5 min: 8-13 s, a robustness check
def test_a_moved_fit_finds_its_records_and_a_report_without_them_is_refused(demo_fit,
                                                                           tmp_path):
    """The run marker names the cohort relative to the fit folder: the fit and its cohort
    moved together, read from another working folder, still give Fig. 1 (the marker's
    absolute path is gone). Records that cannot be found stop the report with exit 2 and
    one line, unless --skip-missing-records."""
    first = tmp_path / "lab"
    shutil.copytree(demo_fit / "cohort" / "S1", first / "cohort" / "S1")
    shutil.copytree(demo_fit / "cohort" / "S2", first / "cohort" / "S2")
    run_cli("fit", first / "cohort", "-o", first / "fit")
    moved = tmp_path / "moved"
    first.rename(moved)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    cwd = os.getcwd()
    os.chdir(elsewhere)
    try:
        run_cli("report", moved / "fit", "--dpi", 60, "--formats", "png")
        assert (moved / "fit" / "figures" / "S1_fig01_extraction.png").is_file()
        shutil.rmtree(moved / "cohort" / "S2")
        r = CliRunner().invoke(main, ["report", str(moved / "fit"), "--dpi", "60"])
        assert r.exit_code == 2, r.output
        assert "S2" in r.output and "--skip-missing-records" in r.output
        assert len(r.output.strip().splitlines()) == 1
        run_cli("report", moved / "fit", "--dpi", 60, "--skip-missing-records")
    finally:
        os.chdir(cwd)


def test_a_figure_with_nothing_to_draw_gets_no_file_and_the_report_says_why(tmp_path):
    import matplotlib.pyplot as plt

    from pllsway.app.figstyle import empty_panel
    from pllsway.app.report import _Figures

    figs = _Figures(tmp_path, 50, ("png", "svg"))
    _, ax = plt.subplots()
    note = figs.add(empty_panel(ax, "Fig. 7", "no locked trial"), "fig07_phase_vs_lambda",
                    "Fig. 7: phase shift")
    assert "Fig. 7: phase shift: not drawn, no locked trial (no figure file)" in note
    assert list(tmp_path.iterdir()) == [] and figs.skipped == ["fig07_phase_vs_lambda"]
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    assert "<img" in figs.add(fig, "fig08_gain", "Fig. 8")  # a figure with data: its files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig08_gain.png", "fig08_gain.svg"]


def test_two_reports_of_one_folder_do_not_mix_their_figures(demo_fit, tmp_path):
    # two reports at once kept 1-4 of the 26 figure files, and report.html linked to
    # missing ones: a report holds the fit folder's lock, the second is refused
    import shutil

    from pllsway.io.fit_folder import output_lock

    fit = tmp_path / "fit"
    shutil.copytree(demo_fit / "fit", fit)
    holder = subprocess.Popen(  # another process (a fit, a report) writing there
        [sys.executable, "-c", "import sys, time\nfrom pllsway.io.fit_folder import "
         "output_lock\nwith output_lock(sys.argv[1]):\n    print('held', flush=True)\n"
         "    time.sleep(60)", str(fit)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        r = CliRunner().invoke(main, ["report", str(fit), "--cohort", str(demo_fit / "cohort")])
        assert r.exit_code == 2, r.output
        assert "another pllsway run (pid" in r.output and "is writing here" in r.output
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert not (fit / "report.html").exists() and not (fit / "figures").exists()
    with output_lock(fit):  # and in one process the lock is reentrant: read_fit inside
        pass
