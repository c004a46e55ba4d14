"""`pllsway import`: lab files to a cohort folder that fits, and the tilt recordings end to
end."""

import csv
import json
import tomllib

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway.cli import main

from conftest import dataset, needs_data
from lab_files import FS, standing_signals, write_c3d, write_mat_v5

TILT = dataset("mosickosci-tilt")
TILT_OPTIONS = ["--sep", "\\t", "--skiprows", "1", "--encoding", "latin-1", "--time-col", "0",
                "--platform-col", "1", "--cop-col", "7", "--name-hz", r"-f(\d)\.",
                "--name-hz-scale", "0.1"]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _write_csv(path, t, platform, cop):
    path.write_text("time_s,plat_mm,cop_cm\n" + "".join(
        f"{a:.2f},{b:.6f},{c / 10:.7f}\n" for a, b, c in zip(t, platform, cop)))


def test_import_csv_writes_a_fittable_subject(tmp_path):
    t, platform, cop = standing_signals(int(100 * FS), f_platform=0.5)
    files = []
    for name, f in (("run_0.5Hz.csv", 0.5), ("run_0p75hz.csv", 0.6)):  # second name is wrong
        _, p, c = standing_signals(int(100 * FS), f_platform=f)
        _write_csv(tmp_path / name, t, p, c)
        files.append(tmp_path / name)
    r = CliRunner().invoke(main, ["import", *map(str, files), "--subject", "P01", "--out",
                                  str(tmp_path / "cohort"), "--time-col", "time_s",
                                  "--platform-col", "plat_mm", "--cop-col", "cop_cm"])
    assert r.exit_code == 0, r.output
    assert "the name says 0.75 Hz but the platform moves at 0.6 Hz" in r.stderr
    sub = tmp_path / "cohort" / "P01"
    assert sorted(p.name for p in sub.iterdir()) == ["quiet.csv", "subject.toml",
                                                     "trial_run_0.5Hz.csv", "trial_run_0p75hz.csv"]
    meta = tomllib.loads((sub / "subject.toml").read_text())
    part = meta["parts"]["trial_run_0.5Hz"]
    assert part["file"].endswith("run_0.5Hz.csv") and part["cop_unit"] == "cm"
    assert part["segmentation"]["f_hz"] == pytest.approx(0.5, abs=1e-3)
    with open(sub / "trial_run_0.5Hz.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["time_s", "platform_mm", "cop_mm"]
    assert len(rows) == part["samples"][1] - part["samples"][0]
    k = part["samples"][0]
    assert float(rows[0]["cop_mm"]) == pytest.approx(cop[k], abs=1e-5)  # cm -> mm
    fit = run("fit", tmp_path / "cohort", "--out", tmp_path / "fit")
    assert fit.exit_code == 0, fit.output
    assert (tmp_path / "fit" / "P01" / "model.json").is_file()


def test_import_mat_and_c3d(tmp_path):
    rng = np.random.default_rng(1)
    t = np.arange(6000) / FS
    U = np.column_stack([np.sin(2 * np.pi * f * t) for f in (0.5, 0.7)])
    Y = U * 2 + rng.normal(0, 0.5, U.shape)
    write_mat_v5(tmp_path / "s.mat", rng.normal(size=3000), U, Y, FS)
    r = run("import", tmp_path / "s.mat", "--subject", "M1", "--out", tmp_path / "c",
            "--segment", "none")
    assert r.exit_code == 0, r.output
    names = sorted(p.name for p in (tmp_path / "c" / "M1").iterdir())
    assert names == ["quiet.csv", "subject.toml", "trial_s_2.csv", "trial_s_3.csv"]
    write_c3d(tmp_path / "p.c3d", n_frames=3000)
    r = run("import", tmp_path / "p.c3d", "--subject", "C1", "--out", tmp_path / "c",
            "--ap-axis", "x", "--platform-marker", "plat:x", "--segment", "none")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "c" / "C1" / "trial_p.csv").is_file()


@needs_data
def test_tilt_recordings_import_segment_and_fit(tmp_path):
    cohort = tmp_path / "cohort"
    warnings = []
    for s in ("s001", "s002", "s003"):
        for cond in ("yo", "yf"):
            files = sorted(TILT.glob(f"{s}-{cond}-f*.brute"))
            assert len(files) == 3
            # the files do not state the tilt's sign: s001-yo leaves it to the default
            sign = [] if (s, cond) == ("s001", "yo") else ["--tilt-sign", "toes-up"]
            r = run("import", *files, "--subject", f"{s}-{cond}", "--out", cohort,
                    "--participant", s, "--condition", cond, "--group", "adults",
                    *TILT_OPTIONS, *sign)
            assert r.exit_code == 0, r.output
            warnings += r.stderr.splitlines()
    # the default sign is "unknown", said once; the mislabelled file is reported
    assert warnings == [
        "pllsway: warning: tilting platform: the files do not state the sign of the tilt angle "
        "(tilt_convention unknown); theta and tau_d are defined only up to 180 deg without it",
        "pllsway: warning: s002-yf-f2.brute: the name says 0.2 Hz but the "
        "platform moves at 0.1 Hz (measured); the measured frequency is used"]
    assert 'tilt_convention = "toes-up"' in (cohort / "s002-yo" / "subject.toml").read_text()
    with open(cohort / "s001-yo" / "trial_s001-yo-f4.csv") as fh:
        header = fh.readline().strip().split(",")
    assert header == ["time_s", "platform_deg", "cop_mm"]
    r = run("fit", cohort, "--out", tmp_path / "fit", "--cop-band", "0.05", "0.6")
    assert r.exit_code == 0, r.output
    model = json.loads((tmp_path / "fit" / "s001-yo" / "model.json").read_text())
    assert model["platform_unit"] == "deg" and model["A_f_unit"] == "rad/s per deg"
    assert model["tilt_convention"] == "unknown"
    assert "depend on the convention" in model["phase_reference"]
    assert any("unknown sign convention" in w for w in model["warnings"])
    other = json.loads((tmp_path / "fit" / "s002-yo" / "model.json").read_text())
    assert other["tilt_convention"] == "toes-up"
    with open(tmp_path / "fit" / "s001-yo" / "trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert "A_platform_deg" in rows[0]
    assert [round(float(r["f_platform_hz"]), 3) for r in rows] == [0.1, 0.2, 0.4]
    assert all(3.7 < float(r["A_platform_deg"]) < 4.1 for r in rows)  # +-4 deg tilt
    # who is who, from the import's flags through the fit
    assert (model["participant"], model["condition"], model["group"]) == ("s001", "yo",
                                                                        "adults")
    assert {(r["participant"], r["condition"]) for r in rows} == {("s001", "yo")}
    # compared by measured frequency: s002-yf's "f2" file moved at 0.1 Hz (the data's
    # README), so at 0.2 Hz two participants have both conditions, at 0.1 and 0.4 Hz three
    r = run("compare", tmp_path / "fit", "--levels", "yo,yf", "-o", tmp_path / "c.csv")
    assert r.exit_code == 0, r.output
    with open(tmp_path / "c.csv") as fh:
        n = {(round(float(x["f_hz"]), 1), x["quantity"]): int(x["n"]) for x in csv.DictReader(fh)}
    assert (n[(0.1, "gain")], n[(0.2, "gain")], n[(0.4, "gain")]) == (3, 2, 3)


def test_a_segment_given_by_hand_imports_and_says_the_frequency_is_not_measured(demo_fit,
                                                                                 tmp_path):
    """--segment START:END ended in "internal error: TypeError" (the report printed a
    frequency that a hand-made segment does not measure), after the folder was written."""
    trial = demo_fit / "cohort" / "S1" / "trial_1.csv"
    r = run("import", trial, "--subject", "A", "--out", tmp_path / "c", "--time-col",
            "time_s", "--platform-col", "platform_mm", "--cop-col", "cop_mm",
            "--segment", "30:40")
    assert r.exit_code == 0, r.output
    assert "platform frequency not measured (a --segment given by hand)" in r.output
    with open(tmp_path / "c" / "A" / "trial_trial_1.csv") as fh:
        assert sum(1 for _ in fh) == 1 + 1000  # 10 s at 100 Hz, and the header


def test_files_in_the_cohort_format_need_no_column_options(demo_fit, tmp_path):
    """`pllsway quiet cohort/S1/quiet.csv` asked for --cop-col and then --time-col although
    the file names time_s and cop_mm (design read the same file without them)."""
    sub = demo_fit / "cohort" / "S1"
    r = run("quiet", sub / "quiet.csv")
    assert r.exit_code == 0, r.output
    assert r.output.splitlines()[1].startswith("quiet.csv")
    r = run("import", sub / "trial_1.csv", sub / "quiet.csv", "--subject", "Z", "--out",
            tmp_path / "c")
    assert r.exit_code == 0, r.output
    with open(tmp_path / "c" / "Z" / "quiet.csv") as fh, open(sub / "quiet.csv") as orig:
        assert sum(1 for _ in fh) == sum(1 for _ in orig)  # the whole quiet record
    r = run("quiet", sub / "trial_1.csv")  # a trial that starts moving at once: no quiet part
    assert r.exit_code == 2 and r.stdout == ""  # no table header before the error
    assert "no quiet-standing part" in r.stderr


def test_files_whose_clocks_differ_by_20_ppm_are_imported_together(tmp_path):
    # crystal clocks differ by tens of ppm: such files were refused as "different sampling
    # rates"; rates 1 % apart still are
    files = []
    for name, scale in (("a_0.5Hz.csv", 1.0), ("b_0.6Hz.csv", 1 + 20e-6),
                        ("c_0.7Hz.csv", 1.01)):
        t, p, c = standing_signals(int(100 * FS), f_platform=float(name[2:5]))
        path = tmp_path / name
        path.write_text("time_s,plat_mm,cop_cm\n" + "".join(
            f"{a * scale:.7f},{b:.6f},{x / 10:.7f}\n" for a, b, x in zip(t, p, c)))
        files.append(path)
    args = ["--time-col", "time_s", "--platform-col", "plat_mm", "--cop-col", "cop_cm"]
    r = run("import", *files[:2], "--subject", "P01", "--out", tmp_path / "cohort", *args)
    assert r.exit_code == 0, r.output
    r = run("import", files[0], files[2], "--subject", "P02", "--out", tmp_path / "cohort",
            *args)
    assert r.exit_code == 2 and "more than 0.1% apart" in r.output
