"""Evaluation of a model on the measured trials (eq. 27-28)."""

import numpy as np

from pllsway import evaluate_model

from known_subjects import TRUTH


def test_true_model_reproduces_its_own_trials(noise_free_subject):
    plats, meas, _ = noise_free_subject
    ev = evaluate_model(TRUTH, plats, meas)
    # the same model measured the same way: equal phases. Amplitudes differ by design
    # (paper, Results A): B_i is the LS amplitude of the whole trial, which includes the 2 s
    # ramp and the ~10 s settling of the 0.1 Hz envelope filter, B_pi the steady-state
    # peak; over 120 s that is a few per cent, 5 % is the bound.
    assert ev.E_theta_deg < 1e-9
    assert ev.E_a_mm < 0.05 * np.mean([m.B_mm for m in meas])
    assert ev.lock_pct == 100.0
    assert all(t.model_locked for t in ev.trials)


def test_without_the_models_own_lock_test_the_errors_are_the_same(noise_free_subject):
    """model_lock=False (a bootstrap replicate) leaves out only the model's own frequency
    search: E_theta, E_a and each model phase are the same numbers, f_model_hz and rho_model
    NaN."""
    plats, meas, _ = noise_free_subject
    full = evaluate_model(TRUTH, plats, meas)
    bare = evaluate_model(TRUTH, plats, meas, model_lock=False)
    assert (bare.E_theta_deg, bare.E_a_mm) == (full.E_theta_deg, full.E_a_mm)
    assert [t.theta_model_ls_rad for t in bare.trials] == [
        t.theta_model_ls_rad for t in full.trials]
    assert all(np.isnan(t.f_model_hz) and np.isnan(t.rho_model) and not t.model_locked
               for t in bare.trials)
