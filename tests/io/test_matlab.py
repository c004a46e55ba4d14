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
