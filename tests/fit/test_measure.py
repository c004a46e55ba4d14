"""Per-trial measurement (`measure_trial`): platform frequency and amplitude, the lock."""

import pytest

from known_subjects import TRIALS


def test_all_noise_free_trials_lock(noise_free_subject):
    _, meas, _ = noise_free_subject
    assert all(m.locked for m in meas)
    for m, (f, A) in zip(meas, TRIALS):
        assert m.f_platform_hz == pytest.approx(f, abs=2e-4)
        assert m.A_platform == pytest.approx(A, rel=0.02)  # the ramp removes ~1 %
