"""MATLAB files (v5 and v7.3) in the paper's layout: round trips and refusals."""

import numpy as np
import pytest

from pllsway import PllswayInputError
from pllsway.io.matlab import MatOptions, read_mat

from lab_files import write_mat_v5, write_mat_v73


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


def test_mat_sampling_rate_must_be_one_plausible_number(tmp_path):
    """fs = [] used to be an IndexError (exit 1); fs = 1e300 failed later in the
    segmentation with a message that did not name the file."""
    import scipy.io

    U, Y = np.ones((200, 1)), np.ones((200, 1))
    for fs, problem in ((np.zeros((0, 0)), r"must be one number \(the sampling rate, Hz\), "
                                           r"got shape \(0, 0\)"),
                        (np.array([[100.0, 200.0]]), "must be one number"),
                        (1e300, r"sampling rate 1e\+300 Hz is implausible"),
                        (-5.0, "sampling rate -5 Hz is not a positive number")):
        f = tmp_path / "fs.mat"
        scipy.io.savemat(f, {"U": U, "Y": Y, "fs": fs})
        with pytest.raises(PllswayInputError, match=rf"fs.mat: field 'fs': {problem}"):
            read_mat(f, MatOptions())


@pytest.mark.parametrize("fmt", ["v5-compressed", "v7.3"])
def test_declared_sizes_are_checked_before_reading(tmp_path, fmt, monkeypatch):
    """A 3 MB compressed MAT used to reach 6.4 GB, a 117 kB HDF5 file asked for 14.9 GiB:
    the size a variable declares is compared with the input limit before it is read. The
    limit is lowered here so that a small file shows it (8 MB of zeros compress to kB)."""
    import h5py
    import scipy.io

    from pllsway.io.input_files import MAX_INPUT_BYTES_ENV

    monkeypatch.setenv(MAX_INPUT_BYTES_ENV, str(4_000_000))
    f = tmp_path / "big.mat"
    U = np.zeros((1_000_000, 1))  # 8 MB as float64, twice the limit
    if fmt == "v5-compressed":
        scipy.io.savemat(f, {"U": U, "Y": np.ones((10, 1)), "fs": 100.0}, do_compression=True)
    else:
        write_mat_v73(f, np.ones(10), np.ones((10, 1)), np.ones((10, 1)), 100.0)
        with h5py.File(f, "r+") as fh:
            del fh["U"]
            d = fh.create_dataset("U", shape=(1, 1_000_000), dtype="f8", compression="gzip")
            d.attrs["MATLAB_class"] = np.bytes_("double")
    assert f.stat().st_size < 400_000  # small on disk: only the declared size is large
    with pytest.raises(PllswayInputError, match=r"big.mat: field 'U': declares 1000000 values "
                                                r"\(8000000 bytes as float64\), more than "
                                                r"the 4000000 bytes"):
        read_mat(f, MatOptions())


def test_all_undefined_mat_signal_names_the_file(tmp_path):
    rng = np.random.default_rng(1)
    f = tmp_path / "nan.mat"
    platform = 10 * np.sin(2 * np.pi * 0.2 * np.arange(3000) / 100.0)
    write_mat_v5(f, rng.normal(size=100), platform.reshape(-1, 1),
                 np.full((3000, 1), np.nan), 100.0)
    from pllsway.app.importer import import_recording

    with pytest.raises(PllswayInputError, match=r"nan.mat: field 'cop': all 3000 samples are "
                                                r"undefined"):
        import_recording(f, "S1")
