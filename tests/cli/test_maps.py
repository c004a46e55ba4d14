"""`pllsway capture-map`: the map of a fitted model as CSV and SVG."""

import csv

from click.testing import CliRunner

from pllsway.cli import main


def test_capture_map_command_writes_csv_and_svg(demo_fit, tmp_path):
    r = CliRunner().invoke(main, ["capture-map", "--model", str(demo_fit / "fit" / "S1" /
                                                                 "model.json"),
                                  "--out", str(tmp_path / "cap"), "--amplitudes", "0.2:2:4",
                                  "--freqs", "0.2:1.2:11"])
    assert r.exit_code == 0, r.output
    with open(tmp_path / "cap" / "capture_map.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 44
    assert (tmp_path / "cap" / "capture_map.svg").stat().st_size > 1000


def test_a_capture_map_that_fails_half_written_leaves_the_earlier_three_files(demo_fit,
                                                                              tmp_path,
                                                                              monkeypatch):
    # the CSV, PNG and SVG were written one by one: a run killed (or out of disk) after
    # the CSV left a new table beside old figures
    import errno

    import pllsway.io.fit_folder as fit_folder

    args = ["capture-map", "--model", str(demo_fit / "fit" / "S1" / "model.json"), "--out",
            str(tmp_path / "cap"), "--amplitudes", "0.2:2:4", "--freqs", "0.2:1.2:11"]
    assert CliRunner().invoke(main, args).exit_code == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "cap").iterdir()}
    real = fit_folder.atomic_write_bytes

    def full_at_the_figure(path, data):
        if path.name == "capture_map.png":
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, data)

    monkeypatch.setattr(fit_folder, "atomic_write_bytes", full_at_the_figure)
    r = CliRunner().invoke(main, [*args[:-4], "--amplitudes", "0.2:2:5", "--freqs",
                                  "0.2:1.2:12"])
    assert r.exit_code == 4, r.output  # the environment's failure
    assert {p.name: p.read_bytes() for p in (tmp_path / "cap").iterdir()} == before
