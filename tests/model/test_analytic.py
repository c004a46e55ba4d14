"""The analytic steady state: the hold-in range (eq. 16), lambda (eq. 29), the lock phase."""

import numpy as np
import pytest

from pllsway import hold_in_halfwidth_hz, lock_phase, normalized_frequency


def test_hold_in_halfwidth_is_eq16():
    assert hold_in_halfwidth_hz(2.0, 4.0) == pytest.approx(2.0 * 4.0 / 2 / (2 * np.pi))
    # at the edge of the hold-in range lambda = 1 and the PLL phase is -90 deg
    f_edge = 0.6 + hold_in_halfwidth_hz(2.0, 4.0)
    assert normalized_frequency(f_edge, 2.0, 0.6, 4.0) == pytest.approx(1.0)
    assert np.degrees(lock_phase(f_edge, 2.0, 0.6, 4.0)) == pytest.approx(-90.0)
    assert np.isnan(lock_phase(f_edge + 0.01, 2.0, 0.6, 4.0))
