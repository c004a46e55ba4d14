"""`pllsway.app.describe` (`pllsway info`): small lab files written here, whose channels,
units, sampling rate and duration the tests know, are described as they are: every column
with the unit its header names ("?" where none), its range and what is not a number; the
rate and duration from a time column in s or ms; C3D channels, rate and plates; MATLAB
variables with their shapes; and the text a user reads."""

import numpy as np
import pytest

from pllsway.app.describe import FileDescription, describe_file
from pllsway.errors import PllswayInputError
from pllsway.io.delimited import DelimitedOptions

from lab_files import write_c3d, write_mat_v5


def write_csv(path, header, rows, sep=","):
    path.write_text("\n".join([sep.join(header)] + [sep.join(map(str, r)) for r in rows])
                    + "\n", encoding="utf-8")
    return path


def test_csv_columns_units_ranges_rate_and_duration(tmp_path):
    n, fs = 250, 50.0
    t = np.arange(n) / fs
    platform = np.round(2 * np.sin(2 * np.pi * 0.5 * t), 6)
    cop = np.round(3 + np.cos(2 * np.pi * 0.5 * t), 6)
    force = np.full(n, 700.0)
    path = write_csv(tmp_path / "trial.csv", ["time_s", "platform_mm", "cop_mm", "Fz (N)"],
                     zip(np.round(t, 4), platform, cop, force))
    d = describe_file(path)
    assert isinstance(d, FileDescription) and d.format == "csv" and d.path == str(path)
    assert [f["name"] for f in d.fields] == ["time_s", "platform_mm", "cop_mm", "Fz (N)"]
    assert [f["unit"] for f in d.fields] == ["s", "mm", "mm", "?"]  # N is no unit it reads
    assert d.fields[0]["detail"] == f"{n} numbers, 0 to {t[-1]:.6g}"
    assert d.fields[1]["detail"] == f"{n} numbers, {platform.min():.6g} to {platform.max():.6g}"
    assert d.rate_hz == pytest.approx(fs, rel=1e-9)  # time written to 4 decimals: exact 0.02
    assert d.duration_s == pytest.approx(n / fs, rel=1e-9)  # n samples of 1/fs each
    assert any("time column 'time_s'" in note for note in d.notes)


def test_a_time_column_in_ms_gives_the_rate_in_hz(tmp_path):
    ms = np.arange(0, 500, 4)  # 4 ms steps: 250 Hz, 125 samples
    path = write_csv(tmp_path / "lab.txt", ["Time (ms)", "COPx[cm]"],
                     zip(ms, np.linspace(-1, 1, ms.size)), sep="\t")
    d = describe_file(path)
    assert d.format == "csv"  # a .txt file is delimited text
    assert [f["unit"] for f in d.fields] == ["ms", "cm"]
    assert d.rate_hz == pytest.approx(250.0, rel=1e-12)  # integer ms: exact steps
    assert d.duration_s == pytest.approx(ms.size / 250.0, rel=1e-12)


def test_text_and_gaps_are_said_and_no_time_column_is_noted(tmp_path):
    path = write_csv(tmp_path / "notes.csv", ["label", "cop_mm"],
                     [("quiet", 1.0), ("quiet", ""), ("quiet", 3.0), ("quiet", "n/a")])
    d = describe_file(path)
    label, cop = d.fields
    assert label["unit"] == "?" and label["detail"] == "text, e.g. 'quiet'"
    assert cop["detail"] == "2 numbers, 1 to 3, 2 empty or not numeric"
    assert d.rate_hz is None and d.duration_s is None
    assert any("no column names a time unit" in note for note in d.notes)


def test_separator_and_skipped_lines_are_the_options_given(tmp_path):
    path = tmp_path / "export.dat"
    path.write_text("C:\\lab\\export.dat\ntime_s;cop_mm\n0;1\n0.1;2\n0.2;3\n0.3;4\n",
                    encoding="utf-8")
    d = describe_file(path, fmt="csv", delimited=DelimitedOptions(sep=";", skiprows=1))
    assert [f["name"] for f in d.fields] == ["time_s", "cop_mm"]
    assert d.fields[1]["detail"] == "4 numbers, 1 to 4"
    assert d.rate_hz == pytest.approx(10.0, rel=1e-12)  # 0.1 s steps (to float rounding)


def test_text_shows_rate_duration_and_one_row_per_field(tmp_path):
    d = FileDescription("x.csv", "csv", [{"name": "time_s", "unit": "s", "detail": "3 numbers"},
                                         {"name": "cop_mm", "unit": "mm", "detail": "d"}],
                        100.0, 12.3456, ["a note"])
    lines = d.to_text().splitlines()
    assert lines[0] == "x.csv: csv"
    assert lines[1] == "  rate 100 Hz, duration 12.35 s"
    assert lines[3].split() == ["0", "time_s", "s", "3", "numbers"]
    assert lines[4].split() == ["1", "cop_mm", "mm", "d"]
    assert lines[-1] == "  note: a note"
    no_rate = FileDescription("y.mat", "mat", [{"name": "Q", "unit": "?", "detail": "double"}])
    assert "rate" not in no_rate.to_text()


def test_mat_variables_with_shapes_and_no_units(tmp_path):
    path = tmp_path / "s1.mat"
    write_mat_v5(path, np.zeros(300), np.zeros((300, 2)), np.zeros((300, 2)), 100.0)
    d = describe_file(path)
    assert d.format == "mat" and d.rate_hz is None
    fields = {f["name"]: f for f in d.fields}
    assert set(fields) == {"Q", "U", "Y", "fs"}
    assert all(f["unit"] == "?" for f in d.fields)  # MATLAB files state no units
    assert "(300, 2)" in fields["U"]["detail"] and "double" in fields["U"]["detail"]
    assert "(1, 1)" in fields["fs"]["detail"]
    assert any("MATLAB files state no units" in n for n in d.notes)


def test_c3d_channels_rate_duration_and_plates(tmp_path):
    path = tmp_path / "fp.c3d"
    write_c3d(path, n_frames=200, ratio=10, kind=2, point_rate=100.0)
    d = describe_file(path)
    assert d.format == "c3d"
    assert [f["name"] for f in d.fields] == ["FX", "FY", "FZ", "MX", "MY", "MZ"]
    assert [f["unit"] for f in d.fields] == ["N"] * 6
    assert d.rate_hz == pytest.approx(1000.0)  # points at 100 Hz, 10 analog samples each
    assert d.duration_s == pytest.approx(2.0)  # 200 frames at 100 Hz
    text = " | ".join(d.notes)
    assert "force plates: 1 (types 2)" in text
    assert "points: 1 markers at 100.0 Hz, unit mm" in text


def test_a_missing_file_is_refused(tmp_path):
    with pytest.raises(PllswayInputError, match="nope.csv"):
        describe_file(tmp_path / "nope.csv")


def test_a_header_only_file_lists_its_columns(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("time_s,cop_mm\n", encoding="utf-8")
    d = describe_file(path)
    assert [f["name"] for f in d.fields] == ["time_s", "cop_mm"] and d.rate_hz is None
