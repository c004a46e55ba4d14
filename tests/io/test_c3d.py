"""C3D force plates: synthetic round trips, refusals, and the CoP of public C3D files against
ezc3d's."""

import numpy as np
import pytest

from pllsway import PllswayInputError
from pllsway.io.c3d import C3DOptions, plate_cop, read_c3d

from conftest import dataset, needs_data
from lab_files import write_c3d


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
    with pytest.raises(PllswayInputError, match="pass `ap_axis`"):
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

    path = dataset("c3d-forceplate-samples") / name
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


def test_plates_whose_corners_are_all_zero_read_without_a_warning(tmp_path):
    """Some files store zero corners; the plate frame divided by their zero norm and Python
    printed a RuntimeWarning line among pllsway's own. The CoP in the plate frame does not
    need the corners, so the import succeeds with nothing on stderr but its report."""
    import subprocess
    import sys

    f = tmp_path / "zero.c3d"
    t, x, _ = write_c3d(f, corners=np.zeros((4, 3)))
    r = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-c",
                        "import sys, numpy as np\n"
                        "from pllsway.io.c3d import C3DOptions, read_c3d\n"
                        "rec = read_c3d(sys.argv[1], C3DOptions(ap_axis='x', plate=1))\n"
                        "print(rec.cop_mm.size)", str(f)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "300", r.stderr
    assert r.stderr == ""


@needs_data
def test_the_kistler_sample_says_its_point_units_are_empty():
    """The unmodified Kistler sample (its POINT:UNITS is an empty list) gave "internal
    error: IndexError"; the CoP of a file without a length unit cannot be given in mm."""
    path = dataset("c3d-forceplate-samples") / "ezc3d-testFiles_Kistler.c3d"
    with pytest.raises(PllswayInputError, match=r"Kistler.c3d: field 'POINT:UNITS': "
                                                r"POINT:UNITS is empty"):
        read_c3d(path, C3DOptions(ap_axis="x", plate=1))


def test_the_time_limit_grows_with_the_file_not_a_fixed_minute(tmp_path):
    # a corrupt 9 kB file that made the parser spin waited the fixed 60 s
    from pllsway.io.c3d import C3D_TIME_BASE_S, C3D_TIME_LIMIT_S, c3d_time_limit

    small = tmp_path / "small.c3d"
    small.write_bytes(b"\0" * 9216)
    assert c3d_time_limit(small) == pytest.approx(C3D_TIME_BASE_S + 2.0 * 0.009216)
    assert c3d_time_limit(small) < 20  # a third of the old fixed limit
    big = tmp_path / "big.c3d"
    with open(big, "wb") as fh:
        fh.truncate(int(1e9))  # sparse: 1 GB of file, no disk
    assert c3d_time_limit(big) == C3D_TIME_LIMIT_S
