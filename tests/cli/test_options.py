"""Bad input through the command line: exit code 2, one line on stderr that names the file
(or the flag) and the problem, no traceback, and nothing written. A corpus of malformed
inputs to fit, simulate and import, then cases of single commands."""

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway.cli import main

from lab_files import write_c3d, write_mat_v5

FS = 100.0


def _signal_csv(columns: dict) -> str:
    names = list(columns)
    rows = zip(*[columns[c] for c in names])
    return ",".join(names) + "\n" + "".join(",".join(f"{v:.6f}" for v in r) + "\n" for r in rows)


def good_cohort(root):
    """A valid one-subject cohort: 20 s quiet standing and one 30 s trial at 0.5 Hz."""
    rng = np.random.default_rng(0)
    sub = root / "cohort" / "S1"
    sub.mkdir(parents=True)
    tq = np.arange(2000) / FS
    quiet = 3 * np.sin(2 * np.pi * 0.2 * tq) + rng.normal(0, 1, tq.size)
    (sub / "quiet.csv").write_text(_signal_csv({"time_s": tq, "cop_mm": quiet}))
    t = np.arange(3000) / FS
    plat = 1.2 * np.sin(2 * np.pi * 0.5 * t)
    cop = 2 * np.cos(2 * np.pi * 0.5 * t) + rng.normal(0, 1, t.size)
    (sub / "trial_1.csv").write_text(_signal_csv({"time_s": t, "platform_mm": plat,
                                                  "cop_mm": cop}))
    return sub


def edit_trial(fn):
    """A case that rewrites trial_1.csv of the good cohort."""
    def make(root):
        sub = good_cohort(root)
        path = sub / "trial_1.csv"
        lines = path.read_text().splitlines()
        path.write_text(fn(lines))
        return ["fit", root / "cohort", "--out", root / "out"], "trial_1.csv", root / "out"
    return make


def edit_rows(row, col, value):
    def fn(lines):
        cells = lines[row].split(",")
        cells[col] = value
        lines[row] = ",".join(cells)
        return "\n".join(lines) + "\n"
    return edit_trial(fn)


def column_values(col, func):
    def fn(lines):
        out = [lines[0]]
        for i, line in enumerate(lines[1:]):
            cells = line.split(",")
            cells[col] = f"{func(i, float(cells[col])):.6f}"
            out.append(",".join(cells))
        return "\n".join(out) + "\n"
    return edit_trial(fn)


def fit_case(prepare, name):
    def make(root):
        sub = good_cohort(root)
        prepare(root, sub)
        return ["fit", root / "cohort", "--out", root / "out"], name, root / "out"
    return make


def model_case(change, name="model.json", raw=None):
    def make(root):
        d = {"tau_d_s": 0.2, "f_q_hz": 0.6, "A_q_mm": 0.5, "phi_q_rad": 0.0, "tau_f_s": 0.3,
             "A_f": 6.0, "g": [1.0, 0.0, 0.0], "ar_coeffs": [], "ar_sigma2_mm2": 0.0}
        change(d)
        (root / "model.json").write_text(raw if raw is not None else json.dumps(d))
        t = np.arange(1000) / FS
        (root / "plat.csv").write_text(_signal_csv({"time_s": t,
                                                    "platform_mm": np.sin(2 * np.pi * 0.5 * t)}))
        return (["simulate", "--model", root / "model.json", "--platform", root / "plat.csv",
                 "--out", root / "sim.csv"], name, root / "sim.csv")
    return make


def import_case(write, args, name):
    def make(root):
        path = write(root)
        return (["import", path, "--subject", "X", "--out", root / "cohort", *args], name,
                root / "cohort" / "X")
    return make


def _truncated_c3d(root):
    write_c3d(root / "p.c3d")
    (root / "cut.c3d").write_bytes((root / "p.c3d").read_bytes()[:1500])
    return root / "cut.c3d"


def _truncated_mat(root):
    write_mat_v5(root / "g.mat", np.ones(100), np.ones((200, 1)), np.ones((200, 1)), FS)
    (root / "cut.mat").write_bytes((root / "g.mat").read_bytes()[:150])
    return root / "cut.mat"


def _struct_mat(root):
    import scipy.io

    scipy.io.savemat(root / "s.mat", {"U": {"a": np.ones(3)}, "Y": np.ones((3, 1)), "fs": 100.0})
    return root / "s.mat"


def _csv_export(root):
    t = np.arange(2000) / FS
    (root / "e.csv").write_text(_signal_csv({"t_s": t, "p_mm": np.sin(t), "c_mm": np.cos(t)}))
    return root / "e.csv"


def _unitless_export(root):
    t = np.arange(2000) / FS
    (root / "u.csv").write_text(_signal_csv({"t": t, "cop": np.cos(t)}))
    return root / "u.csv"


def _mkdir(path):
    path.mkdir(parents=True)


def _no_trials(root, sub):
    (sub / "trial_1.csv").unlink()


def _other_rate(root, sub):
    tq = np.arange(1000) / 50.0
    (sub / "quiet.csv").write_text(_signal_csv({"time_s": tq, "cop_mm": np.sin(tq) * 3}))


def _quiet_missing_column(root, sub):
    (sub / "quiet.csv").write_text("time_s,cop\n0,1\n0.01,2\n")


def _bad_toml(root, sub):
    (sub / "subject.toml").write_text("age = = 3\n")


def _latin1_toml(root, sub):
    (sub / "subject.toml").write_bytes("name = \"J\u00e9r\u00f4me\"\n".encode("latin-1"))


def _deep_toml(root, sub):  # RecursionError inside tomllib (exit 1 before)
    (sub / "subject.toml").write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")


def _huge_int_toml(root, sub):  # ValueError past Python's 4300-digit limit (exit 1 before)
    (sub / "subject.toml").write_text("a = " + "1" * 5000 + "\n")


def _slow_sampling(root, sub):  # 5 Hz: the 5 Hz platform search band failed unnamed
    for name in ("quiet.csv", "trial_1.csv"):
        lines = (sub / name).read_text().splitlines()
        (sub / name).write_text("\n".join(lines[:1] + lines[1::20]) + "\n")


def _mat_fs(fs):
    def write(root):
        import scipy.io

        t = np.arange(3000) / FS
        scipy.io.savemat(root / "fs.mat", {"U": 10 * np.sin(2 * np.pi * 0.2 * t)[:, None],
                                           "Y": np.cos(t)[:, None], "fs": fs})
        return root / "fs.mat"
    return write


def _huge_platform_case(root):
    args, _, out = model_case(lambda d: None)(root)
    t = np.arange(1000) / FS
    (root / "plat.csv").write_text(_signal_csv({"time_s": t, "platform_mm":
                                                1e300 * np.sin(2 * np.pi * 0.5 * t)}))
    return args, "plat.csv: field 'platform_mm': peak-to-peak 2e+300 mm is implausible", out


def _output_over(target):
    """simulate writing over its own input (the model was replaced by CSV) or a folder."""
    def make(root):
        args, _, out = model_case(lambda d: None)(root)
        if target == "folder":
            (root / "sim.csv").mkdir()
            return args, "sim.csv: output path exists and is not a regular file", \
                root / "sim.csv" / "x"
        args[args.index(root / "sim.csv")] = root / target
        return args, f"{target}: output path is the input", out
    return make


def _fit_with(*options, name):
    return lambda root: (good_cohort(root) and
                         ["fit", root / "cohort", "--out", root / "out", *options], name,
                         root / "out")


def _tilt_typo(root, sub):  # was read as "unknown", the typo never named
    for name in ("trial_1.csv",):
        path = sub / name
        path.write_text(path.read_text().replace("platform_mm", "platform_deg", 1))
    (sub / "subject.toml").write_text('tilt_convention = "toes_down"\n')


def _occupied(root, sub):
    (root / "out").mkdir()
    (root / "out" / "notes.txt").write_text("mine")


def _garbage(root, sub):
    (sub / "trial_1.csv").write_bytes(b"\xff\xfe\x00\x81" * 200)


def _remove(key):
    return lambda d: d.pop(key)


def _set(key, value):
    return lambda d: d.update({key: value})


CORPUS = {
    "cohort folder missing": lambda root: (["fit", root / "nowhere", "--out", root / "out"],
                                           "nowhere", root / "out"),
    "cohort folder empty": lambda root: (_mkdir(root / "empty") or
                                         ["fit", root / "empty", "--out", root / "out"],
                                         "empty", root / "out"),
    "subject without trials": fit_case(_no_trials, "S1"),
    "empty file": edit_trial(lambda lines: ""),
    "header only": edit_trial(lambda lines: lines[0] + "\n"),
    "missing column": edit_trial(lambda lines: "\n".join(
        [",".join(x.split(",")[:2]) for x in lines]) + "\n"),
    "misspelled column": edit_trial(lambda lines: "\n".join(
        [lines[0].replace("cop_mm", "cop_m")] + lines[1:]) + "\n"),
    "wrong separator": edit_trial(lambda lines: "\n".join(x.replace(",", ";") for x in lines)),
    "non-numeric value": edit_rows(50, 2, "abc"),
    "NaN in a signal": edit_rows(80, 2, "nan"),
    "Inf in a signal": edit_rows(81, 1, "inf"),
    "empty cell": edit_rows(82, 2, ""),
    "time not increasing": edit_rows(100, 0, "0.5"),
    "time not uniform": column_values(0, lambda i, v: v * (1.0 if i < 1500 else 1.05)),
    "rates differ between files": fit_case(_other_rate, "quiet.csv"),
    "record too short": edit_trial(lambda lines: "\n".join(lines[:301]) + "\n"),
    "constant signal": column_values(2, lambda i, v: 1.0),
    "all-zero platform": column_values(1, lambda i, v: 0.0),
    "platform does not move": column_values(1, lambda i, v: 0.01 * np.sin(i / 10)),
    "metres read as mm": column_values(2, lambda i, v: v / 1000),
    "absurdly large CoP": column_values(2, lambda i, v: v * 1000),
    "quiet.csv missing column": fit_case(_quiet_missing_column, "quiet.csv"),
    "both platform units": edit_trial(lambda lines: "\n".join(
        [lines[0] + ",platform_deg"] + [x + ",0" for x in lines[1:]]) + "\n"),
    "invalid subject.toml": fit_case(_bad_toml, "subject.toml"),
    "tilt_convention typo": fit_case(_tilt_typo, "subject.toml: field 'tilt_convention': "
                                                 "tilt_convention 'toes_down' must be one of"),
    "latin-1 subject.toml": fit_case(_latin1_toml, "subject.toml: is not UTF-8 text (byte "
                                                   "0xe9 at offset 9)"),
    "deeply nested subject.toml": fit_case(_deep_toml, "subject.toml: invalid TOML: nested "
                                                       "too deeply"),
    "5000-digit integer in subject.toml": fit_case(_huge_int_toml, "subject.toml: invalid "
                                                   "TOML: a whole number of more than"),
    "sampled too slowly for the bands": fit_case(_slow_sampling, "trial_1.csv: field "
                                                 "'time_s': sampled at 5 Hz"),
    "binary garbage": fit_case(_garbage, "trial_1.csv"),
    "conflicting band": lambda root: (good_cohort(root) and
                                      ["fit", root / "cohort", "--out", root / "out",
                                       "--cop-band", "1.0", "0.5"], "--cop-band", root / "out"),
    "--fix without nls": lambda root: (good_cohort(root) and
                                       ["fit", root / "cohort", "--out", root / "out",
                                        "--fix", "tau_d_s=0.2"], "--fix", root / "out"),
    "output folder holds other files": fit_case(_occupied, "out"),
    "--out is the cohort": lambda root: (good_cohort(root) and
                                         ["fit", root / "cohort", "--out", root / "cohort"],
                                         "is, holds or lies in the cohort folder",
                                         root / "cohort" / "table.csv"),
    "--out inside the cohort": lambda root: (good_cohort(root) and
                                             ["fit", root / "cohort", "--out",
                                              root / "cohort" / "fit", "--force"],
                                             "--out", root / "cohort" / "fit"),
    "model.json missing key": model_case(_remove("A_f")),
    "model.json wrong type": model_case(_set("tau_d_s", "0.2")),
    "model.json negative tau_f": model_case(_set("tau_f_s", -0.2)),
    "model.json A_f <= 0": model_case(_set("A_f", 0.0)),
    "model.json truncated": model_case(lambda d: None, raw='{"tau_d_s": 0.2, "f_q'),
    "model.json null g": model_case(_set("g", None)),
    "model.json nested too deeply": model_case(
        lambda d: None, raw='{"tau_d_s": ' + "[" * 100_000 + "]" * 100_000 + "}",
        name="model.json: invalid JSON: nested too deeply"),
    "model.json 5000-digit integer": model_case(
        lambda d: None, raw='{"tau_d_s": ' + "1" * 5000 + "}",
        name="model.json: invalid JSON: a whole number of more than"),
    "model.json not an object": model_case(lambda d: None, raw="[1, 2]",
                                           name="model.json: is not a model"),
    "simulate platform absurd": _huge_platform_case,
    "simulate -o its model": _output_over("model.json"),
    "simulate -o its platform": _output_over("plat.csv"),
    "simulate -o a folder": _output_over("folder"),
    "fit -o empty": lambda root: (good_cohort(root) and ["fit", root / "cohort", "--out", ""],
                                  "'--out': must not be empty", root / "table.csv"),
    "--fix nan": _fit_with("--method", "nls", "--fix", "tau_d_s=nan",
                           name="--fix tau_d_s=nan is outside the physical range"),
    "--bound 1e300": _fit_with("--method", "nls", "--bound", "f_q_hz=0.1:1e300",
                               name="--bound f_q_hz=1e+300 is outside the physical range"),
    "--ci --replicates 0": _fit_with("--ci", "--replicates", "0",
                                     name="--replicates 0 must be >= 2"),
    "--lock-surrogates too many": _fit_with("--lock-surrogates", "100000000",
                                            name="--lock-surrogates 100000000 must lie in"),
    "design with a negative amplitude": lambda root: (
        model_case(lambda d: None)(root) and good_cohort(root) and
        ["design", root / "cohort" / "S1" / "quiet.csv", "--model", root / "model.json",
         "--max-amplitude=-1"], "--max-amplitude", root / "x"),
    "capture-map amplitude absurd": lambda root: (
        model_case(lambda d: None)(root) and
        ["capture-map", "--model", root / "model.json", "-o", root / "map", "--amplitudes",
         "1e9"], "--amplitudes must be finite, > 0 and <= 500", root / "map"),
    "capture-map grid too large": lambda root: (
        model_case(lambda d: None)(root) and
        ["capture-map", "--model", root / "model.json", "-o", root / "map", "--amplitudes",
         "0.1:2:10000000"], "2 <= N <= 10000", root / "map"),
    "unknown --encoding": import_case(_csv_export, ["--time-col", "t_s", "--cop-col", "c_mm",
                                                    "--encoding", "bogus"],
                                      "--encoding 'bogus' is not a text encoding"),
    "--skiprows past the end": import_case(_csv_export, ["--time-col", "t_s", "--cop-col",
                                                         "c_mm", "--skiprows", "100000"],
                                           "e.csv: cannot parse"),
    "--segment to inf": import_case(_csv_export, ["--time-col", "t_s", "--cop-col", "c_mm",
                                                  "--platform-col", "p_mm", "--segment",
                                                  "0:inf"], "both finite"),
    "MAT fs empty": import_case(_mat_fs(np.zeros((0, 0))), [], "fs.mat: field 'fs': must be "
                                                              "one number"),
    "MAT fs absurd": import_case(_mat_fs(1e300), [], "fs.mat: field 'fs': sampling rate "
                                                     "1e+300 Hz is implausible"),
    "truncated C3D": import_case(_truncated_c3d, ["--ap-axis", "x"], "cut.c3d"),
    "truncated MAT": import_case(_truncated_mat, [], "cut.mat"),
    "MAT struct": import_case(_struct_mat, [], "s.mat"),
    "bad --segment syntax": import_case(_csv_export, ["--time-col", "t_s", "--cop-col", "c_mm",
                                                      "--segment", "x:y"], "--segment"),
    "unit missing": import_case(_unitless_export, ["--time-col", "t", "--cop-col", "cop",
                                                   "--time-unit", "s"], "u.csv"),
    "subject id escapes": lambda root: (["import", _csv_export(root), "--subject", "../evil",
                                         "--out", root / "cohort", "--time-col", "t_s",
                                         "--cop-col", "c_mm"], "--subject",
                                        root / "evil"),
}


def _check_refused(tmp_path, case, code, stderr):
    """Exit 2, one line naming what is wrong, no traceback, nothing written."""
    lines = stderr.strip().splitlines()
    assert code == 2, (code, stderr)
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


@pytest.mark.parametrize("case", sorted(CORPUS))
def test_malformed_input(tmp_path, case):
    """Every case of the corpus, in this process (the command's own error handling, as a
    process runs it: `test_malformed_input_in_a_process` runs some as processes)."""
    args, name, must_not_exist = CORPUS[case](tmp_path)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    r = CliRunner().invoke(main, [str(a) for a in args])
    line = _check_refused(tmp_path, case, r.exit_code, r.stderr)
    assert name in line, line
    after = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    assert after == before, "something was written"
    if case != "output folder holds other files":
        assert not must_not_exist.exists()
    CORPUS_MESSAGES[case] = line.replace(str(tmp_path), "<tmp>")


@pytest.mark.parametrize("case", ["truncated C3D", "truncated MAT", "latin-1 subject.toml",
                                  "subject id escapes"])
def test_malformed_input_in_a_process(tmp_path, case):
    """Some cases as the user runs them, a process of their own: the same one line on
    stderr and exit status 2 (the parsers of C3D and MAT v7.3 run in a child process)."""
    args, name, _ = CORPUS[case](tmp_path)
    proc = subprocess.run([sys.executable, "-m", "pllsway.cli", *map(str, args)],
                          capture_output=True, text=True)
    assert name in _check_refused(tmp_path, case, proc.returncode, proc.stderr)


CORPUS_MESSAGES: dict = {}


def test_corpus_is_large_enough():
    assert len(CORPUS) >= 30


@pytest.mark.parametrize("make, args, match", [
    (None, ["fit", "{tmp}/nowhere", "--out", "{tmp}/o"], "nowhere: cohort folder not found"),
    ("missing_column", ["fit", "{tmp}/c", "--out", "{tmp}/o"],
     "trial_1.csv: field 'cop_mm': missing column"),
    ("occupied", ["fit", "{cohort}", "--out", "{tmp}/busy"],
     "busy holds files a fit did not write (notes.txt)"),
    (None, ["simulate", "--model", "{tmp}/m.json", "--platform", "{tmp}/p.csv", "--out",
            "{tmp}/s.csv"], "m.json: file not found"),
])
def test_bad_input_gives_one_line_and_exit_2(demo_fit, tmp_path, make, args, match):
    if make == "missing_column":
        (tmp_path / "c" / "s1").mkdir(parents=True)
        (tmp_path / "c" / "s1" / "trial_1.csv").write_text("time_s,platform_mm\n0,1\n0.01,2\n")
    if make == "occupied":
        (tmp_path / "busy").mkdir()
        (tmp_path / "busy" / "notes.txt").write_text("mine")
    argv = [a.format(tmp=tmp_path, cohort=demo_fit / "cohort") for a in args]
    proc = subprocess.run([sys.executable, "-m", "pllsway.cli", *argv], capture_output=True,
                          text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and match in lines[0] and "Traceback" not in proc.stderr
    if make == "occupied":
        assert sorted(p.name for p in (tmp_path / "busy").iterdir()) == ["notes.txt"]


@pytest.mark.parametrize("content, args, match", [
    ("time_s,cop\n0,1\n0.01,2\n", ["--time-col", "time_s", "--cop-col", "cop",
                                   "--platform-col", "cop", "--time-unit", "s"],
     "field 'cop': unit unknown"),
    ("time_s;cop_mm\n0;1\n0.01;2\n", ["--sep", ",", "--time-col", "time_s", "--cop-col",
                                      "cop_mm"], "no column 'time_s'"),
    ("time_s,cop_mm\n0,1\n0.01,2\n0.05,3\n", ["--time-col", "time_s", "--cop-col", "cop_mm",
                                              "--time-unit", "s", "--cop-unit", "mm"],
     "sampling is not uniform"),
])
def test_bad_files_give_one_line_and_exit_2(tmp_path, content, args, match):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    proc = subprocess.run([sys.executable, "-m", "pllsway.cli", "import", str(f), "--subject",
                           "X", "--out", str(tmp_path / "c"), *args], capture_output=True,
                          text=True)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "bad.csv" in lines[0] and match in lines[0]
    assert not (tmp_path / "c" / "X").exists()


def test_truncated_c3d_gives_exit_2(tmp_path):
    write_c3d(tmp_path / "p.c3d")
    (tmp_path / "cut.c3d").write_bytes((tmp_path / "p.c3d").read_bytes()[:1500])
    proc = subprocess.run([sys.executable, "-m", "pllsway.cli", "import",
                           str(tmp_path / "cut.c3d"), "--subject", "X", "--out",
                           str(tmp_path / "c"), "--ap-axis", "x"], capture_output=True, text=True)
    assert proc.returncode == 2 and "cut.c3d: cannot read as C3D" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args,message", [
    (["--cop-band", "1.0", "0.5"], "--cop-band (1, 0.5) needs 0 < lo < hi (Hz)"),
    # a pair written as one list, as every list option is: read as the same two numbers
    (["--cop-band", "1.0,0.5"], "--cop-band (1, 0.5) needs 0 < lo < hi (Hz)"),
    (["--cop-band=1.0,0.5"], "--cop-band (1, 0.5) needs 0 < lo < hi (Hz)"),
    (["--ar-order", "x"], "--ar-order 'x' must be 'aic' or a positive integer"),
    (["--ci", "--replicates", "1"], "--replicates 1 must be >= 2"),
    (["--lock-alpha", "2"], "--lock-alpha 2 must lie in (0, 1)"),
    (["--jobs", "0"], "--jobs 0 must be a whole number >= 1"),
    (["--method", "nls", "--bound", "A_f=5:1"], "--bound A_f=(5, 1) need lo < hi"),
    (["--method", "nls", "--fix", "f_x=1"],
     "--fix: 'f_x' cannot be fixed or bounded; the phase parameters are tau_d_s, f_q_hz, A_f"),
])
def test_library_messages_name_the_flag(tmp_path, args, message):
    # the library names the parameter (cop_band=...); the command line says the flag
    good_cohort(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "pllsway.cli", "fit", str(tmp_path / "cohort"),
                           "--out", str(tmp_path / "out"), *args], capture_output=True,
                          text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"pllsway: error: {message}"
    assert not (tmp_path / "out").exists()


def test_cli_message_maps_only_parameters_it_knows():
    from pllsway.cli.options import cli_message
    from pllsway.errors import PllswayInputError

    assert cli_message(PllswayInputError("cop_band=(1, 0.5) bad", parameter="cop_band")) == \
        "--cop-band (1, 0.5) bad"
    assert cli_message(PllswayInputError("x=1 bad", parameter="x")) == "x=1 bad"
    # a message about a file keeps its file and field, and is said in flags too
    err = PllswayInputError("bad", source="a.csv", field="cop_mm", parameter="cop_band")
    assert cli_message(err) == "a.csv: field 'cop_mm': --cop-band: bad"
    err = PllswayInputError("no time column: pass `time_col` or `fs`", source="a.csv")
    assert cli_message(err) == "a.csv: no time column: pass --time-col or --fs"
    # a name with no flag keeps its backticks; a message naming its flag is not prefixed
    assert cli_message(PllswayInputError("pass `platforms`")) == "pass `platforms`"
    err = PllswayInputError("the files disagree; say which with `tilt_convention`",
                            parameter="tilt_convention")
    assert cli_message(err) == "the files disagree; say which with --tilt-sign"


def test_every_parameter_a_library_message_names_has_a_flag():
    """Messages of layers 0-6 (string literals, docstrings aside) name parameters, never
    flags: a flag would be wrong in a notebook, and the command line says each parameter
    it maps (`FLAGS`) as its flag. A whole command shown to the user ("pllsway report
    --formats png") names its flags as a command does. Every name in backticks is one
    that FLAGS maps, so that no message reaches the command line in the API's words.
    The description of the options (pllsway/options.py) holds their flags as data: it is
    where FLAGS takes them from."""
    import ast
    import re
    from pathlib import Path

    from pllsway.cli.options import FLAGS

    src = Path(__file__).resolve().parents[2] / "src" / "pllsway"
    flag = re.compile(r"(?<![\w-])--[a-z]")
    command = re.compile(r"pllsway [a-z-]+( [^\s()]+)*")
    named = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*)`")
    flags, unknown = [], []
    for path in sorted(src.rglob("*.py")):
        if path.relative_to(src).parts[0] in ("cli", "options.py"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                      if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                                           ast.AsyncFunctionDef))
                      and node.body and isinstance(node.body[0], ast.Expr)
                      and isinstance(node.body[0].value, ast.Constant)}
        for node in ast.walk(tree):
            if (not isinstance(node, ast.Constant) or not isinstance(node.value, str)
                    or id(node) in docstrings):
                continue
            where = f"{path.relative_to(src)}:{node.lineno}"
            if flag.search(command.sub("", node.value)):
                flags.append(f"{where}: {node.value!r}")
            unknown += [f"{where}: {n}" for n in named.findall(node.value) if n not in FLAGS]
    assert not flags, "flags in library messages:\n" + "\n".join(flags)
    assert not unknown, "parameters without a flag in FLAGS:\n" + "\n".join(unknown)


@pytest.mark.parametrize("flag, value", [("--max-gap", "nan"), ("--rho-threshold", "nan"),
                                         ("--rho-threshold", "inf"), ("--level", "nan"),
                                         ("--seed", "-1")])
def test_numeric_options_refuse_nan_and_out_of_range(demo_fit, tmp_path, flag, value):
    """--max-gap nan used to interpolate 100 s of a 120 s trial silently, --rho-threshold
    nan to call every trial unlocked (exit 0)."""
    from click.testing import CliRunner

    from pllsway.cli import main

    r = CliRunner().invoke(main, ["fit", str(demo_fit / "cohort"), "-o", str(tmp_path / "o"),
                                  flag, value])
    assert r.exit_code == 2 and flag in r.output, r.output
    assert not (tmp_path / "o").exists()


def test_the_core_refuses_nan_where_the_command_line_would():
    from pllsway.errors import PllswayInputError
    from pllsway.fit.lock import LockCriterion
    from pllsway.io.cohort_folder import read_subject

    for bad in (float("nan"), -0.1, 1.0):
        with pytest.raises(PllswayInputError, match="rho_threshold"):
            LockCriterion(rho_threshold=bad)
    with pytest.raises(PllswayInputError, match="max_gap_s=nan must be finite"):
        read_subject(".", max_gap_s=float("nan"))


@pytest.mark.parametrize("args, says", [
    (["fit"], "Missing argument 'COHORT'. (see 'pllsway fit --help')"),
    (["fit", "x", "--bogus"], "No such option '--bogus'"),
    (["report", "x", "--dpi", "0"], "Invalid value for '--dpi'"),
])
def test_usage_errors_are_one_line_like_every_other_error(args, says):
    proc = subprocess.run([sys.executable, "-m", "pllsway.cli", *args], capture_output=True,
                          text=True)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0].startswith("pllsway: error: ") and says in lines[0]
