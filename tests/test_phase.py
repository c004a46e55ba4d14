"""Phase arithmetic (`pllsway._phase`): circular statistics."""

import pytest

from pllsway._phase import circular_mean_deg, circular_std_deg


def test_circular_statistics():
    assert circular_mean_deg([170, -170]) == pytest.approx(180.0)  # not 0, as a mean would be
    assert circular_std_deg([10, 10, 10]) == pytest.approx(0.0, abs=1e-4)  # round-off
