"""Delimited text exports: units from headers, refusals, and the Santos & Duarte recordings."""

import numpy as np
import pytest

from pllsway import PllswayInputError
from pllsway.io.delimited import DelimitedOptions, read_delimited, read_table

from conftest import dataset, needs_data
from lab_files import FS, standing_signals


def write_tsv(path, t, platform, cop, header=("temps (en ms)", "Angle(m)", "COPx[cm]")):
    lines = ["C:\\lab\\export.txt", "\t".join(header)]
    lines += [f"{a * 1000:.0f}\t{b / 1000:.9f}\t{c / 10:.7f}" for a, b, c in zip(t, platform, cop)]
    path.write_text("\n".join(lines) + "\n", encoding="latin-1")


def test_delimited_round_trip_converts_units(tmp_path):
    t, platform, cop = standing_signals(2000)
    f = tmp_path / "x.txt"
    write_tsv(f, t, platform, cop)
    rec = read_delimited(f, DelimitedOptions(sep="\t", skiprows=1, encoding="latin-1",
                                             time_col="0", platform_col="1", cop_col="2"))
    assert rec.fs == pytest.approx(FS)
    assert rec.platform_unit == "mm"
    # ms -> s, m -> mm, cm -> mm; the writer kept 9 and 7 decimals
    np.testing.assert_allclose(rec.platform, platform, atol=1e-5)
    np.testing.assert_allclose(rec.cop_mm, cop, atol=1e-5)
    assert rec.provenance["time_unit"] == "ms" and rec.provenance["cop_unit"] == "cm"


def test_tilt_platform_stays_in_degrees(tmp_path):
    t, platform, cop = standing_signals(500)
    f = tmp_path / "tilt.csv"
    f.write_text("time_s,angle_deg,cop_mm\n" + "".join(
        f"{a:.2f},{b:.6f},{c:.6f}\n" for a, b, c in zip(t, platform, cop)))
    rec = read_delimited(f, DelimitedOptions(time_col="time_s", platform_col="angle_deg",
                                             cop_col="cop_mm", platform_unit="deg",
                                             time_unit="s", cop_unit="mm"))
    assert rec.platform_unit == "deg"
    np.testing.assert_allclose(rec.platform, platform, atol=1e-6)


@pytest.mark.parametrize("opts, match", [
    ({"cop_col": "cop", "fs": 100.0}, "unit unknown: the header 'cop' names none"),
    ({"cop_col": "cop", "cop_unit": "cm", "time_col": "t"},
     "unit unknown: the header 't' names none"),
    ({"cop_col": "missing", "cop_unit": "mm", "fs": 100.0}, "no column 'missing'"),
    ({"cop_col": "cop", "cop_unit": "mm"}, "no time column: pass `time_col` or `fs`"),
])
def test_delimited_refuses_to_guess(tmp_path, opts, match):
    f = tmp_path / "a.csv"
    f.write_text("t,cop\n0,1\n10,2\n20,3\n")
    with pytest.raises(PllswayInputError, match=match):
        read_delimited(f, DelimitedOptions(**opts))


def test_delimited_non_uniform_time_is_refused(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("time_s,cop_mm\n0,1\n0.01,2\n0.05,3\n0.06,4\n")
    with pytest.raises(PllswayInputError, match="sampling is not uniform"):
        read_delimited(f, DelimitedOptions(time_col="time_s", cop_col="cop_mm",
                                           time_unit="s", cop_unit="mm"))


def _bds_metrics(ap_mm, ml_mm):
    """COPvelo (cm/s) and COParea (cm^2) as the data set defines them for BDSinfoCOP.txt:
    the path length of (COPx, COPy) over the duration, and the area of its 95 % prediction
    ellipse."""
    from scipy import stats

    x, y = ap_mm / 10, ml_mm / 10
    n = x.size
    velo = np.sum(np.hypot(np.diff(x), np.diff(y))) / (n / 100)
    lam = np.linalg.eigvalsh(np.cov(x, y, ddof=1))
    q = stats.f.ppf(0.95, 2, n - 2) * (n - 1) * 2 * (n + 1) / (n * (n - 2))
    return velo, np.pi * np.prod(np.sqrt(lam * q))


@needs_data
def test_santos_duarte_units_and_axes_match_the_authors_metrics():
    import pandas as pd

    folder = dataset("santos-duarte-2016-bds")
    info = pd.read_csv(folder / "BDSinfoCOP.txt", sep="\t").set_index("Trial")
    for k in range(1, 13):
        f = folder / f"BDS{k:05d}.txt"
        opt = dict(sep="\t", time_col="Time[s]")
        ap = read_delimited(f, DelimitedOptions(cop_col="COPx[cm]", **opt))
        ml = read_delimited(f, DelimitedOptions(cop_col="COPy[cm]", **opt))
        assert ap.fs == pytest.approx(100.0) and ap.cop_mm.size == 6000
        velo, area = _bds_metrics(ap.cop_mm, ml.cop_mm)
        row = info.loc[f"BDS{k:05d}"]
        # cm read as mm would be off by 10x (velo) and 100x (area); the authors' own numbers
        # are reproduced to their printed precision
        assert velo == pytest.approx(row["COPvelo"], rel=1e-6)
        assert area == pytest.approx(row["COParea"], rel=1e-6)


def test_a_column_chosen_by_name_that_the_header_names_twice_is_refused(tmp_path):
    """pandas renames the second copy NAME.1, so the first was read silently; which copy
    holds the CoP cannot be known. Chosen by index, it is unambiguous."""
    t = np.arange(300) / 100.0
    f = tmp_path / "dup.tsv"
    f.write_text("time_s\tplat_mm\tcop_mm\tcop_mm\n" + "".join(
        f"{a}\t{np.sin(a)}\t{np.cos(a)}\t0\n" for a in t))
    opt = DelimitedOptions(time_col="time_s", platform_col="plat_mm", cop_col="cop_mm")
    with pytest.raises(PllswayInputError, match=r"dup.tsv: field 'cop': the header names "
                                                r"column 'cop_mm' 2 times"):
        read_delimited(f, opt)
    second = read_delimited(f, DelimitedOptions(time_col="time_s", platform_col="plat_mm",
                                                cop_col="3", cop_unit="mm"))
    np.testing.assert_array_equal(second.cop_mm, np.zeros(t.size))


def test_a_header_after_a_path_line_is_pointed_to(tmp_path):
    """A file that starts with the path it was saved at (the public tilt study's, from
    Windows) and then a tab-separated header: the reader names the header line and the
    option, instead of reading two bogus columns."""
    p = tmp_path / "s001.brute"
    rows = "\r\n".join(f"{10 * i}\t{0.01 * i:.3f}\t{0.1 * i:.3f}" for i in range(20))
    p.write_text("C:\\Users\\lab\\Desktop\\Posture oscillation\\s001.brute\r\n"
                 "temps (en ms)\tAngle(degre)\tBarycentre x (mm)\r\n" + rows + "\r\n")
    with pytest.raises(PllswayInputError, match=r"line 2 looks like the header .*"
                                                r"`skiprows` 1"):
        read_table(p, DelimitedOptions())
    df = read_table(p, DelimitedOptions(skiprows=1))
    assert list(df.columns) == ["temps (en ms)", "Angle(degre)", "Barycentre x (mm)"]
    # a file whose first line is its header is read as before
    q = tmp_path / "plain.csv"
    q.write_text("time_s,cop_mm\n" + "\n".join(f"{0.01 * i},{i}" for i in range(5)) + "\n")
    assert list(read_table(q, DelimitedOptions()).columns) == ["time_s", "cop_mm"]
