"""Readers of lab files: synthetic round trips and the public recordings in ../shared/data."""

from pathlib import Path

import numpy as np
import pytest

from pllsway import PllswayInputError
from pllsway.io.c3d import C3DOptions, plate_cop, read_c3d
from pllsway.io.delimited import DelimitedOptions, read_delimited
from pllsway.io.matlab import MatOptions, read_mat
from pllsway.io.recording import interpolate_gaps, unit_from_header

from lab_files import FS, standing_signals, write_c3d, write_mat_v5, write_mat_v73

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data is not present")


# ---------------------------------------------------------------- delimited text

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


@pytest.mark.parametrize("header, expected", [
    ("COPx[cm]", "cm"), ("temps (en ms)", "ms"), ("Angle(degre)", "deg"),
    ("Barycentre y (mm)", "mm"), ("Time[s]", "s"), ("Fz[N]", None), ("cop", None),
    ("time_s", "s"), ("platform_deg", "deg"), ("cop_mm", "mm"), ("axis_x", None)])
def test_units_read_from_headers(header, expected):
    assert unit_from_header(header) == expected


@pytest.mark.parametrize("opts, match", [
    ({"cop_col": "cop", "fs": 100.0}, "unit unknown: the header 'cop' names none"),
    ({"cop_col": "cop", "cop_unit": "cm", "time_col": "t"},
     "unit unknown: the header 't' names none"),
    ({"cop_col": "missing", "cop_unit": "mm", "fs": 100.0}, "no column 'missing'"),
    ({"cop_col": "cop", "cop_unit": "mm"}, "no time column: pass --time-col or --fs"),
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


def test_interpolate_gaps_fills_short_and_refuses_long():
    x = np.arange(100.0)
    x[10:13] = np.nan
    filled, k = interpolate_gaps(x, 100.0, 0.05, source="f", field_name="cop")
    assert k == 3 and np.allclose(filled, np.arange(100.0))
    x[40:60] = np.nan
    with pytest.raises(PllswayInputError, match="the longest gap is 0.2 s"):
        interpolate_gaps(x, 100.0, 0.05, source="f", field_name="cop")


# ---------------------------------------------------------------- MATLAB

@pytest.mark.parametrize("writer", [write_mat_v5, write_mat_v73])
def test_mat_paper_layout_round_trip(tmp_path, writer):
    rng = np.random.default_rng(0)
    Q = rng.normal(size=600)
    U, Y = rng.normal(size=(1200, 4)), rng.normal(size=(1200, 4))
    f = tmp_path / "subject.mat"
    writer(f, Q, U, Y, 100.0)
    recs = read_mat(f, MatOptions())
    assert len(recs) == 5 and recs[0].platform is None
    np.testing.assert_array_equal(recs[0].cop_mm, Q)
    for i, rec in enumerate(recs[1:]):
        assert rec.fs == 100.0 and rec.platform_unit == "mm"
        np.testing.assert_array_equal(rec.platform, U[:, i])
        np.testing.assert_array_equal(rec.cop_mm, Y[:, i])


def test_mat_refuses_structs_and_truncation(tmp_path):
    import scipy.io

    f = tmp_path / "s.mat"
    scipy.io.savemat(f, {"U": {"a": np.ones(3)}, "Y": np.ones((3, 1)), "fs": 100.0})
    with pytest.raises(PllswayInputError, match="field 'U': is not a plain numeric array"):
        read_mat(f, MatOptions())
    good = tmp_path / "g.mat"
    write_mat_v5(good, np.ones(10), np.ones((20, 2)), np.ones((20, 2)), 100.0)
    cut = tmp_path / "cut.mat"
    cut.write_bytes(good.read_bytes()[:200])
    with pytest.raises(PllswayInputError, match="cannot read as a MATLAB v5 file"):
        read_mat(cut, MatOptions())


# ---------------------------------------------------------------- C3D

@pytest.mark.parametrize("kind", [1, 2])
def test_c3d_round_trip_and_antialiased_resampling(tmp_path, kind):
    f = tmp_path / "plate.c3d"
    t, x, y = write_c3d(f, kind=kind)
    rec = read_c3d(f, C3DOptions(ap_axis="x", fs_out=100.0, platform_marker="plat:x"))
    assert rec.fs == 100.0 and rec.cop_mm.size == 300
    # 1000 -> 100 Hz: the 0.3 Hz CoP passes the anti-alias filter untouched; edges of a
    # polyphase filter ring, so the first and last 0.2 s are left out; float32 storage
    np.testing.assert_allclose(rec.cop_mm[20:-20], x[::10][20:-20], atol=2e-3)
    rec_y = read_c3d(f, C3DOptions(ap_axis="-y"))
    np.testing.assert_allclose(rec_y.cop_mm[20:-20], -y[::10][20:-20], atol=2e-3)
    np.testing.assert_allclose(rec.platform, 2.0 * np.sin(2 * np.pi * 0.5 * np.arange(300) / 100),
                               atol=1e-5)


def test_c3d_needs_the_anterior_axis_and_rejects_truncation(tmp_path):
    f = tmp_path / "plate.c3d"
    write_c3d(f)
    with pytest.raises(PllswayInputError, match="pass --ap-axis"):
        read_c3d(f, C3DOptions())
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(f.read_bytes()[:1500])
    with pytest.raises(PllswayInputError, match="cannot read as C3D"):
        read_c3d(cut, C3DOptions(ap_axis="x"))


@needs_data
@pytest.mark.parametrize("name", ["BMC_Gait.c3d", "ezc3d-testFiles_Qualisys.c3d",
                                  "ezc3d-testFiles_Kistler.c3d", "ezc3d-testFiles_FP_Type1.c3d",
                                  "ezc3d-testFiles_FP_Type3.c3d", "ezc3d-testFiles_BTS.c3d"])
def test_c3d_cop_equals_ezc3d(name):
    import ezc3d

    path = DATA / "c3d-forceplate-samples" / name
    c = ezc3d.c3d(str(path), extract_forceplat_data=True)
    compared = 0
    for i, plate in enumerate(c["data"]["platform"]):
        cop, _, (R, centre) = plate_cop(c, i, path, min_force_n=1e-6)
        with np.errstate(invalid="ignore"):  # unloaded samples are NaN
            ours = R[:, :2] @ cop + centre[:, None]    # plate frame -> lab frame
        ref = np.asarray(plate["center_of_pressure"])
        ok = np.isfinite(ours[0]) & np.isfinite(ref[0])
        # the same equations in double precision: agreement to round-off of the lab range
        np.testing.assert_allclose(ours[:2, ok], ref[:2, ok], atol=1e-9, rtol=1e-9)
        compared += ok.sum()
    assert compared > 0


# ---------------------------------------------------------------- Santos & Duarte

def _bds_metrics(ap_mm, ml_mm):
    """COPvelo (cm/s) and COParea (cm^2) as BDSinfoCOP.txt defines them (SOURCE.md)."""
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

    folder = DATA / "santos-duarte-2016-bds"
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
