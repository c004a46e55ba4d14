"""Per-trial measurement (`measure_trial`): platform frequency and amplitude, the lock."""

import pytest

from known_subjects import TRIALS


def test_all_noise_free_trials_lock(noise_free_subject):
    _, meas, _ = noise_free_subject
    assert all(m.locked for m in meas)
    for m, (f, A) in zip(meas, TRIALS):
        assert m.f_platform_hz == pytest.approx(f, abs=2e-4)
        assert m.A_platform == pytest.approx(A, rel=0.02)  # the ramp removes ~1 %


def test_a_trial_measured_without_the_cop_search_keeps_every_other_value():
    """`cop_search=False` (a bootstrap replicate, which keeps the data's locks) drops only the
    CoP's own frequency search: the phase, amplitude and platform values are those of the
    full measurement, since they come from the extraction at the platform frequency."""
    import math

    import numpy as np

    from pllsway import measure_trial

    fs, n = 100.0, 6000
    k = np.arange(n)
    rng = np.random.default_rng(3)
    u = 20.0 * np.sin(2 * np.pi * 0.5 * k / fs)
    y = 3.0 * np.cos(2 * np.pi * 0.5 * k / fs - 1.0) + rng.standard_normal(n)
    full = measure_trial(u, y, fs).to_dict()
    quick = measure_trial(u, y, fs, cop_search=False).to_dict()
    assert full["locked"] and not quick["locked"]
    assert math.isnan(quick["f_cop_hz"]) and math.isnan(quick["rho_max"])
    for key in ("f_cop_hz", "rho_max", "locked"):
        full.pop(key), quick.pop(key)
    assert quick == full
