"""Method "nls": the joint fit of eq. 15, what it leaves undetermined, and its API."""

import pytest

from pllsway import evaluate_model, measure_trial
from pllsway.fit.nls import NLSOptions, identify_nls
from pllsway.fit.pipeline import estimate_with_intervals
from pllsway.fit.subject import FitOptions

from known_subjects import FS, TRUTHS, platform, subject


@pytest.mark.parametrize("k", range(len(TRUTHS)))
def test_nls_recovers_noise_free_subjects(k):
    truth, trials = TRUTHS[k]
    data = subject(truth, trials)
    # the steady-state phases do not depend on tau_f: it is given, as a user would fix it
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": truth.tau_f_s}))
    fit = estimate_with_intervals(data, opts)
    idn = fit.identification
    assert fit.lock_pct == 100.0
    assert abs(idn.tau_d_s - truth.tau_d_s) < 0.010           # within 10 ms
    assert abs(idn.f_q_hz - truth.f_q_hz) < 0.02               # within 0.02 Hz
    assert abs(idn.A_f / truth.A_f - 1) < 0.20                 # within 20 %
    assert fit.evaluation.E_theta_deg < 2.0                    # E_theta below 2 deg


def test_refinement_runs_when_the_phases_determine_the_parameters_and_only_then():
    truth, trials = TRUTHS[1]  # four trials for three phase parameters: one spare
    fit = estimate_with_intervals(subject(truth, trials), FitOptions(method="nls"))
    assert fit.identification.details["refine"]["signal"] == "cop"  # on by default
    # F_q held below the truth ends on its bound: not determined, so not refined
    bounded = estimate_with_intervals(subject(truth, trials), FitOptions(
        method="nls", nls=NLSOptions(bounds={"f_q_hz": (0.3, 0.4)})))
    idn = bounded.identification
    assert "refine" not in idn.details
    assert any("refinement by simulation skipped: f_q_hz" in w for w in idn.warnings)


def test_two_locked_trials_say_what_is_undetermined():
    truth, trials = TRUTHS[0]
    data = subject(truth, trials[:2])
    fit = estimate_with_intervals(data, FitOptions(method="nls"))
    idn = fit.identification
    assert idn.n_locked == 2
    assert idn.tau_d_s is None and idn.f_q_hz is None and idn.A_f is None
    assert any("2 locked trial(s) for 3 free phase parameters" in w for w in idn.warnings)
    # fixing one parameter leaves two for two trials: determined, and said to be exact
    fixed = estimate_with_intervals(data, FitOptions(method="nls", nls=NLSOptions(
        fixed={"tau_d_s": 0.25, "tau_f_s": 1.0})))
    assert fixed.identification.f_q_hz is not None
    assert any("no degree of freedom is left" in w and "RMS phase residual" in w
               for w in fixed.identification.warnings)


def test_nls_api_without_quiet_trial():
    truth, trials = TRUTHS[2]
    plats = [platform(f, A) for f, A in trials]
    meas = [measure_trial(u, truth.simulate(u, FS).cop, FS) for u in plats]
    idn = identify_nls(meas, None, None, options=NLSOptions(fixed={"tau_f_s": 1.2}))
    assert abs(idn.tau_d_s - truth.tau_d_s) < 0.01 and idn.g is not None  # g from B_i
    ev = evaluate_model(idn.model, plats, meas)
    assert ev.E_theta_deg < 2.0


@pytest.mark.parametrize("fixed", [{}, {"tau_d_s": 0.2}, {"A_f": 6.0}])
def test_the_closed_form_jacobian_of_eq_15_equals_central_differences(fixed):
    """The analytic Jacobian of the phase and penalty residuals equals a central difference
    to 1e-6 (the differences err by ~1e-10; a wrong term errs by O(1)) at points inside the
    hold-in range and beyond it
    (|lambda| > 1, where the penalty rows take over), with and without fixed parameters."""
    import numpy as np

    from pllsway.fit.nls import _Problem

    f = np.array([0.45, 0.55, 0.62, 0.70, 0.80])
    A = np.array([1.0, 1.5, 1.0, 2.0, 1.0])
    theta = np.array([0.3, -0.2, -0.9, -1.4, -2.0])
    problem = _Problem(theta, f, A, NLSOptions(fixed=fixed))
    for point in ({"tau_d_s": 0.25, "f_q_hz": 0.6, "A_f": 8.0},    # every |lambda| < 1
                  {"tau_d_s": 0.1, "f_q_hz": 0.5, "A_f": 2.0}):    # some |lambda| > 1
        x = np.array([np.log(point[k]) if k == "A_f" else point[k] for k in problem.free])
        numeric = np.column_stack([
            (problem.residuals(x + h) - problem.residuals(x - h)) / 2e-6
            for h in np.eye(x.size) * 1e-6])
        np.testing.assert_allclose(problem.jacobian(x), numeric, rtol=1e-6, atol=1e-6)
