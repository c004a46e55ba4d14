"""`pllsway info`, `pllsway datasets`, and what every command's --help promises: an example,
-o for --out, one syntax for lists."""

import shlex

import pytest
from click.testing import CliRunner

from pllsway.cli import main
from pllsway.cli.main import EXAMPLES
from pllsway.cli.options import number_list
from pllsway.errors import PllswayInputError

from conftest import dataset, needs_data


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@needs_data
def test_info_shows_columns_units_rate_and_duration():
    f = dataset("mosickosci-tilt") / "s001-yo-f2.brute"
    r = invoke("info", f, "--sep", "\t", "--skiprows", "1", "--encoding", "latin-1")
    assert r.exit_code == 0, r.output
    # the upstream documentation: time in ms every 10 ms, 18001 samples; angle in degrees
    assert "rate 100 Hz, duration 180.01 s" in r.output
    lines = r.output.splitlines()
    assert any("Angle(degre)" in ln and " deg " in ln for ln in lines)
    assert any("Barycentre y (mm)" in ln and " mm " in ln for ln in lines)
    assert any("Capteur (Kg)(Nord Ouest)" in ln and " ? " in ln for ln in lines)


@needs_data
def test_info_of_a_c3d_lists_its_channels_and_plates():
    r = invoke("info", dataset("c3d-forceplate-samples") / "ezc3d-testFiles_FP_Type1.c3d")
    assert r.exit_code == 0, r.output
    # the sample's documentation: 4 type-1 plates, analog at 200 Hz, CoP channels PX, PY
    assert "rate 200 Hz" in r.output and "force plates: 4 (types 1, 1, 1, 1)" in r.output
    assert any(ln.split()[1:3] == ["PX1", "m"] for ln in r.output.splitlines()[3:]
               if len(ln.split()) > 2)


def test_info_refuses_a_missing_file_in_one_line(tmp_path):
    r = invoke("info", tmp_path / "nope.csv")
    assert r.exit_code == 2
    assert r.output.strip().count("\n") == 0 and "nope.csv" in r.output
    import os

    os.mkfifo(tmp_path / "pipe.c3d")  # said "file not found"; reading it would block
    for name, problem in (("pipe.c3d", "is not a regular file"), ("", "is a folder")):
        r = invoke("info", tmp_path / name)
        assert r.exit_code == 2 and problem in r.output, r.output


@needs_data
def test_datasets_list_and_fetch(tmp_path, monkeypatch):
    monkeypatch.setenv("PLLSWAY_DATASETS_CACHE", str(tmp_path))
    r = invoke("datasets", "fetch", "santos-duarte-2016-bds", "--pattern", "BDS00001.txt")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "santos-duarte-2016-bds" / "BDS00001.txt").is_file()
    r = invoke("datasets", "list")
    assert "santos-duarte-2016-bds: 14 files" in r.output and "1 cached" in r.output
    assert invoke("datasets", "fetch", "nope").exit_code == 2


def test_every_command_has_an_example_and_minus_o():
    for name, cmd in main.commands.items():
        text = invoke(name, "--help").output
        assert "Examples:" in text and f"pllsway {name}" in text, name
        if any("--out" in p.opts for p in cmd.params):
            assert any(p.opts == ["-o", "--out"] for p in cmd.params), name
    assert set(EXAMPLES) == set(main.commands)
    # and every subcommand of a group
    for name, group in main.commands.items():
        for sub in getattr(group, "commands", {}):
            text = invoke(name, sub, "--help").output
            assert "Examples:" in text and f"pllsway {name} {sub}" in text, (name, sub)


def test_lists_take_commas_or_a_range():
    assert number_list("0.5,1.5", "--amplitudes") == (0.5, 1.5)
    assert number_list("0.1:2:3", "--amplitudes") == (0.1, 1.05, 2.0)
    for bad in ("0.5 1.5", "2:1:3", "0.1:2:1", "a,b", "nan"):
        with pytest.raises(PllswayInputError, match="--amplitudes"):
            number_list(bad, "--amplitudes")


@pytest.mark.slow  # every command's example, the two design ones included: 10 s
def test_the_examples_on_the_demo_files_run_as_written(demo_fit, tmp_path, monkeypatch):
    import shutil

    monkeypatch.chdir(tmp_path)
    for sid in ("S1", "S2"):  # the examples' cohort: two demo subjects (a report is slow)
        shutil.copytree(demo_fit / "cohort" / sid, tmp_path / "cohort" / sid)
    (tmp_path / "demo-output").mkdir()
    (tmp_path / "demo-output" / "cohort").symlink_to(tmp_path / "cohort")
    for line in (EXAMPLES["fit"][0], EXAMPLES["design"][0], EXAMPLES["capture-map"][0],
                 EXAMPLES["datasets"][0], EXAMPLES["report"][0]):
        r = CliRunner().invoke(main, shlex.split(line)[1:])
        assert r.exit_code == 0, (line, r.output)
    assert (tmp_path / "map" / "capture_map.csv").is_file()
    assert (tmp_path / "fit" / "report.html").is_file()
