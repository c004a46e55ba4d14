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
