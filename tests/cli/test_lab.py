"""The commands that read lab files (`pllsway.cli.lab`): `import` writes a cohort subject and
says what it found, `quiet` prints (and writes as JSON) the quiet-standing analysis of each
file, `design` prints the paper's two PSD peaks and trials spread over a model's hold-in
range (eq. 16, 29); bad input is exit 2 with one line naming the problem, nothing written.

The records are synthetic, with the frequencies and amplitudes the tests look for."""

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway.cli import main

FS = 100.0
MODEL = {"tau_d_s": 0.2, "f_q_hz": 0.6, "A_q_mm": 0.5, "phi_q_rad": 0.0, "tau_f_s": 0.3,
         "A_f": 6.0, "g": [1.0, 0.0, 0.0], "ar_coeffs": [], "ar_sigma2_mm2": 0.0}


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _write(path, columns: dict):
    names = list(columns)
    rows = zip(*[columns[c] for c in names])
    path.write_text(",".join(names) + "\n"
                    + "".join(",".join(f"{v:.6f}" for v in r) + "\n" for r in rows))
    return path


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """Two lab records of 60 s at 100 Hz, in the cohort's column names.

    ``q.csv``: quiet standing, 2 mm at 0.45 Hz and 1 mm at 0.85 Hz in 0.3 mm of noise.
    ``walk_0.5hz.csv``: 15 s standing still (0.8 mm at 0.6 Hz), then the platform moves
    1 mm at 0.5 Hz and the CoP follows it with 2 mm.
    """
    root = tmp_path_factory.mktemp("lab")
    rng = np.random.default_rng(7)
    t = np.arange(int(60 * FS)) / FS
    quiet = (2 * np.cos(2 * np.pi * 0.45 * t) + np.cos(2 * np.pi * 0.85 * t + 0.3)
             + rng.normal(0, 0.3, t.size))
    _write(root / "q.csv", {"time_s": t, "cop_mm": quiet})
    still = t < 15
    platform = np.where(still, 0.0, np.sin(2 * np.pi * 0.5 * (t - 15)))
    cop = (np.where(still, 0.0, 2 * np.cos(2 * np.pi * 0.5 * (t - 15)))
           + 0.8 * np.cos(2 * np.pi * 0.6 * t) + rng.normal(0, 0.3, t.size))
    _write(root / "walk_0.5hz.csv", {"time_s": t, "platform_mm": platform, "cop_mm": cop})
    (root / "model.json").write_text(json.dumps(MODEL))
    return root


def _refused(r, *says):
    """Exit 2, one line on stderr saying each of `says`, nothing on stdout."""
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 2, r.output
    assert len(lines) == 1 and lines[0].startswith("pllsway: error: "), r.stderr
    assert all(s in lines[0] for s in says), lines[0]
    assert r.stdout == ""


def test_the_commands_are_the_group_s():
    from pllsway.cli.lab import design_cmd, import_cmd, quiet_cmd

    for name, cmd in (("import", import_cmd), ("quiet", quiet_cmd), ("design", design_cmd)):
        assert main.commands[name] is cmd


# -- import -------------------------------------------------------------------------------

def test_import_writes_the_subject_and_says_what_it_found(lab, tmp_path):
    r = invoke("import", lab / "walk_0.5hz.csv", "--subject", "P1", "-o", tmp_path)
    assert r.exit_code == 0, r.output
    folder = tmp_path / "P1"
    assert sorted(p.name for p in folder.iterdir()) == ["quiet.csv", "subject.toml",
                                                        "trial_walk_0.5hz.csv"]
    first, last = r.stdout.splitlines()
    m = re.fullmatch(r"P1: trial walk_0\.5hz: platform at (\S+) Hz \(name: 0\.5 Hz\)", first)
    # the platform moves at 0.5 Hz, noise-free: measured to the extraction's 1e-4 Hz
    assert m and float(m[1]) == pytest.approx(0.5, abs=1e-3)
    assert last == f"P1: quiet standing from {lab / 'walk_0.5hz.csv'}; wrote {folder}"
    assert r.stderr == ""
    with open(folder / "trial_walk_0.5hz.csv") as fh:
        assert fh.readline().strip() == "time_s,platform_mm,cop_mm"


def test_import_without_a_quiet_part_warns_on_stderr(lab, tmp_path):
    r = invoke("import", lab / "walk_0.5hz.csv", "--subject", "P1", "-o", tmp_path,
               "--segment", "none")  # the whole file is the trial
    assert r.exit_code == 0, r.output
    assert r.stderr.splitlines() == ["pllsway: warning: no quiet-standing part found: A_q, "
                                     "phi_q, g and the noise model will be undetermined"]
    assert r.stdout.splitlines()[-1].startswith("P1: quiet standing from nothing; wrote")
    assert sorted(p.name for p in (tmp_path / "P1").iterdir()) == ["subject.toml",
                                                                   "trial_walk_0.5hz.csv"]


def test_import_replaces_a_subject_only_with_force(lab, tmp_path):
    (tmp_path / "P1").mkdir()
    (tmp_path / "P1" / "notes.txt").write_text("mine")
    r = invoke("import", lab / "walk_0.5hz.csv", "--subject", "P1", "-o", tmp_path)
    _refused(r, str(tmp_path / "P1"), "subject folder exists; pass --force to replace the "
             "files an import writes there")
    assert [p.name for p in (tmp_path / "P1").iterdir()] == ["notes.txt"]
    (tmp_path / "P1" / "raw").mkdir()
    (tmp_path / "P1" / "raw" / "session.c3d").write_bytes(b"the lab's original")
    (tmp_path / "P1" / "trial_old.csv").write_text("an earlier import's trial")
    r = invoke("import", lab / "walk_0.5hz.csv", "--subject", "P1", "-o", tmp_path, "--force")
    assert r.exit_code == 0, r.output
    # the files an import writes are replaced (an earlier import's trial is gone); the
    # user's own are left alone (force deleted them, raw data included)
    assert sorted(p.name for p in (tmp_path / "P1").iterdir()) == [
        "notes.txt", "quiet.csv", "raw", "subject.toml", "trial_walk_0.5hz.csv"]
    assert (tmp_path / "P1" / "notes.txt").read_text() == "mine"
    assert (tmp_path / "P1" / "raw" / "session.c3d").read_bytes() == b"the lab's original"


def test_import_with_force_into_a_linked_subject_folder_writes_through_the_link(lab,
                                                                                tmp_path):
    # "Cannot call rmtree on a symbolic link": the folder is kept, the link too
    store = tmp_path / "store" / "P1"
    store.mkdir(parents=True)
    (store / "notes.txt").write_text("mine")
    cohort = tmp_path / "cohort"
    cohort.mkdir()
    (cohort / "P1").symlink_to(store)
    r = invoke("import", lab / "walk_0.5hz.csv", "--subject", "P1", "-o", cohort, "--force")
    assert r.exit_code == 0, r.output
    assert (cohort / "P1").is_symlink()
    assert sorted(p.name for p in store.iterdir()) == ["notes.txt", "quiet.csv",
                                                      "subject.toml", "trial_walk_0.5hz.csv"]


def test_import_of_a_missing_file_writes_nothing(tmp_path):
    r = invoke("import", tmp_path / "nope.csv", "--subject", "P1", "-o", tmp_path / "c")
    _refused(r, str(tmp_path / "nope.csv"), "file not found")
    assert not (tmp_path / "c").exists()


def test_import_needs_its_subject_and_out():
    r = invoke("import", "a.csv", "-o", "c")
    assert r.exit_code == 2 and "Missing option '--subject'" in r.output


# -- quiet --------------------------------------------------------------------------------

def _rows(stdout):
    """The table `quiet` prints: its header's first word, then the cells of each row."""
    lines = stdout.splitlines()
    end = next(i for i, ln in enumerate(lines) if ln.startswith("edge: "))  # the notes
    return lines[0].split()[0], [ln.split() for ln in lines[1:end]]


def test_quiet_prints_a_row_per_file_and_writes_json(lab, tmp_path):
    out = tmp_path / "q.json"
    r = invoke("quiet", lab / "q.csv", lab / "walk_0.5hz.csv", "--json", out)
    assert r.exit_code == 0, r.output
    head, rows = _rows(r.stdout)
    assert head == "file" and [row[0] for row in rows] == ["q.csv", "walk_0.5hz.csv"]
    res = json.loads(out.read_text())
    assert list(res) == ["q.csv", "walk_0.5hz.csv"]
    # the largest oscillation of the quiet record, 2 mm at 0.45 Hz: within a DFT bin of
    # the 60 s record (1/60 Hz); the amplitude, a least-squares fit over 6000 samples of
    # 0.3 mm noise, within a few hundredths of a mm (0.15: room for the other sinusoid)
    q = res["q.csv"]
    assert q["f_q_hz"] == pytest.approx(0.45, abs=1 / 60)
    assert q["A_q_mm"] == pytest.approx(2.0, abs=0.15)
    # the walk's quiet part is its first 15 s (0.8 mm at 0.6 Hz), not the 0.5 Hz response:
    # within a DFT bin of 15 s, and the amplitude as above
    w = res["walk_0.5hz.csv"]
    assert w["f_q_hz"] == pytest.approx(0.6, abs=1 / 15)
    assert w["A_q_mm"] == pytest.approx(0.8, abs=0.15)
    # the printed row is the JSON's numbers, rounded; the columns are explained under it
    assert float(rows[0][1]) == pytest.approx(q["f_q_hz"], abs=5e-4)
    assert "edge: yes when F_q lies within one DFT bin" in r.stdout and "dist: " in r.stdout
    assert float(rows[0][2]) == pytest.approx(q["A_q_mm"], abs=5e-3)


def test_quiet_searches_the_band_it_is_given(lab):
    r = invoke("quiet", lab / "q.csv", "--band", "0.7", "1.0")
    assert r.exit_code == 0, r.output
    # only the 1 mm oscillation at 0.85 Hz lies in 0.7-1.0 Hz: within a DFT bin (1/60 Hz)
    assert float(_rows(r.stdout)[1][0][1]) == pytest.approx(0.85, abs=1 / 60)


def test_quiet_refuses_to_write_its_json_over_an_input(lab, tmp_path):
    target = tmp_path / "q.csv"
    target.write_bytes((lab / "q.csv").read_bytes())
    r = invoke("quiet", target, "--json", target)
    _refused(r, str(target), "output path is the input FILES")
    assert target.read_bytes() == (lab / "q.csv").read_bytes()
    (tmp_path / "folder").mkdir()
    r = invoke("quiet", target, "--json", tmp_path / "folder")
    _refused(r, "output path exists and is not a regular file")


def test_quiet_of_a_missing_file_prints_no_table_and_writes_no_json(lab, tmp_path):
    r = invoke("quiet", lab / "q.csv", tmp_path / "nope.csv", "--json", tmp_path / "q.json")
    _refused(r, str(tmp_path / "nope.csv"), "file not found")
    assert not (tmp_path / "q.json").exists()


def test_quiet_refuses_a_band_that_is_not_numbers(lab):
    r = invoke("quiet", lab / "q.csv", "--band", "0.2", "nan")
    assert r.exit_code == 2 and "'nan' is not a finite number" in r.stderr


# -- design -------------------------------------------------------------------------------

def _design_rows(stdout):
    """{design: (tau_d half-width ms, determined)} from the printed table."""
    out = {}
    for line in stdout.splitlines():
        m = re.match(r"(paper|spread|optimised|yours)\s+(\d+)\s+(\d+)\s+([\d.e+inf]+) ms(\*?)",
                     line)
        if m:
            out[m[1]] = (float(m[4]), m[5] != "*", int(m[2]), float(m[3]))
    return out


@pytest.mark.slow  # two design runs with the adequacy power simulated: 6 s
def test_design_with_a_model_beats_the_paper_kind_of_design_and_writes_protocol_csv(lab,
                                                                                  tmp_path):
    from pllsway.io.protocol import read_protocol

    out = tmp_path / "protocol.csv"
    r = invoke("design", lab / "q.csv", "--model", lab / "model.json", "--trials", "4",
               "-o", out)
    assert r.exit_code == 0, r.output
    rows = _design_rows(r.stdout)
    assert set(rows) == {"paper", "spread", "optimised"}
    paper, opt = rows["paper"], rows["optimised"]
    assert opt[2] == 4 and opt[3] == paper[3] == 240  # equal platform time
    assert opt[1] and opt[0] <= paper[0] / 2
    written = read_protocol(out)
    assert written.n_trials == 4 and written.platform_time_s == 240
    # judged again as the user's own protocol, it is the optimised one
    r2 = invoke("design", lab / "q.csv", "--model", lab / "model.json", "--trials", "4",
                "--protocol", out)
    assert _design_rows(r2.stdout)["yours"][0] == pytest.approx(opt[0], rel=0.01)


def test_design_refuses_a_protocol_that_is_not_one(lab, tmp_path):
    bad = tmp_path / "p.csv"
    bad.write_text("frequency,amplitude\n0.5,1\n")
    r = invoke("design", lab / "q.csv", "--model", lab / "model.json", "--protocol", bad)
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1, r.output
    assert str(bad) in r.stderr and "f_hz" in r.stderr


def test_design_refuses_a_missing_quiet_record_or_model(lab, tmp_path):
    _refused(invoke("design", tmp_path / "nope.csv"), str(tmp_path / "nope.csv"),
             "file not found")
    r = invoke("design", lab / "q.csv", "--model", tmp_path / "m.json")
    assert r.exit_code == 2 and f"{tmp_path / 'm.json'}: file not found" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_design_refuses_a_model_with_a_missing_key(lab, tmp_path):
    model = {k: v for k, v in MODEL.items() if k != "A_f"}
    (tmp_path / "m.json").write_text(json.dumps(model))
    r = invoke("design", lab / "q.csv", "--model", tmp_path / "m.json")
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1, r.output
    assert str(tmp_path / "m.json") in r.stderr and "A_f" in r.stderr


@pytest.mark.slow  # a fit and a search over 99 candidates: 4 s
def test_design_next_proposes_a_trial_within_the_platform_s_limits(demo_fit):
    r = invoke("design-next", demo_fit / "cohort" / "S1", "--max-amplitude", "1.5")
    assert r.exit_code == 0, r.output
    first, second = r.stdout.splitlines()
    # the demo's paper-kind protocol is far from the default targets (10 ms, 0.01 Hz, 10 %:
    # its predicted tau_d half-width is 0.1 s or more), so a trial is proposed, not a stop
    assert first.startswith("next: ")
    got = dict(kv.split("=") for kv in second.split())
    # the candidates' amplitudes are the limits and their geometric mean (docs/design.md):
    # 0.375, 0.75 and 1.5 mm for --max-amplitude 1.5; the default 2 mm would give 0.5, 1
    # and 2, none of them these, so a flag that did not reach the search fails here
    assert min(abs(float(got["amplitude"]) - a) for a in (0.375, 0.75, 1.5)) < 1e-3, got
    assert float(got["duration_s"]) == 60


def test_design_next_refuses_a_target_that_is_not_key_equals_number(demo_fit):
    r = invoke("design-next", demo_fit / "cohort" / "S1", "--target", "tau_d_s")
    assert r.exit_code == 2 and "KEY=HALF_WIDTH" in r.stderr
