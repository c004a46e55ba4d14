"""Method "nls", the parametric bootstrap, and lock p-values."""

import os

import numpy as np
import pytest
from scipy import stats

from pllsway import PLLModel, PllswayInputError, evaluate_model, measure_trial
from pllsway.fit.bootstrap import bootstrap_fit
from pllsway.fit.lock import lock_pvalue
from pllsway.fit.nls import NLSOptions, identify_nls
from pllsway.fit.data import SubjectData, TrialData
from pllsway.fit.subject import FitOptions, fit_subject
from pllsway.signal.noise import ARNoise

FS = 100.0
# three subjects: different delays, centre frequencies and loop gains; trials spread over
# the hold-in range (|lambda| up to ~0.8) at two or more amplitudes (FINDINGS.md: that makes
# tau_d, F_q and A_f identifiable). tau_f near eq. 17's value keeps every trial captured.
TRUTHS = [
    (PLLModel(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.8, phi_q_rad=0.4, tau_f_s=1.0, A_f=8.0,
              g=(1.5, 0.1, 0.3)), [(0.4, 1.2), (0.5, 0.6), (0.7, 1.0), (0.85, 1.5), (0.62, 0.5)]),
    (PLLModel(tau_d_s=0.18, f_q_hz=0.75, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=6.0,
              g=(1.0, 0.0, 0.2)), [(0.5, 1.6), (0.65, 0.7), (0.9, 0.8), (1.0, 1.5)]),
    (PLLModel(tau_d_s=0.33, f_q_hz=0.55, A_q_mm=0.3, phi_q_rad=1.0, tau_f_s=1.2, A_f=6.0,
              g=(2.0, 0.0, 0.4)), [(0.35, 1.0), (0.45, 0.5), (0.6, 1.4), (0.75, 0.9)]),
]


def platform(f, A, n=12000):
    t = np.arange(n) / FS
    return A * np.minimum(t / 2.0, 1.0) * np.sin(2 * np.pi * f * t)


def subject(truth, trials, noise_sd=0.0, seed=0):
    rng = np.random.default_rng(seed)
    plats = [platform(f, A) for f, A in trials]
    if noise_sd:
        noise = ARNoise(coeffs=(-0.9,), sigma2=noise_sd ** 2 * (1 - 0.81))
        m = PLLModel(**{**truth.to_dict(), "ar_coeffs": noise.coeffs,
                        "ar_sigma2_mm2": noise.sigma2})
        cops = [m.simulate(u, FS, noise=True, seed=rng).cop for u in plats]
        quiet = m.simulate(np.zeros(6000), FS, noise=True, seed=rng).cop
    else:
        cops = [truth.simulate(u, FS).cop for u in plats]
        quiet = truth.simulate(np.zeros(6000), FS).cop + rng.normal(0, 0.05, 6000)
    trials_ = tuple(TrialData(name=str(i), platform=u, cop=y)
                    for i, (u, y) in enumerate(zip(plats, cops)))
    return SubjectData(subject="T", fs=FS, quiet=quiet, trials=trials_)


@pytest.mark.parametrize("k", range(len(TRUTHS)))
def test_nls_recovers_noise_free_subjects(k):
    truth, trials = TRUTHS[k]
    data = subject(truth, trials)
    # the steady-state phases do not depend on tau_f: it is given, as a user would fix it
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": truth.tau_f_s}))
    fit = fit_subject(data, opts)
    idn = fit.identification
    assert fit.lock_pct == 100.0
    assert abs(idn.tau_d_s - truth.tau_d_s) < 0.010           # issue 6: within 10 ms
    assert abs(idn.f_q_hz - truth.f_q_hz) < 0.02               # within 0.02 Hz
    assert abs(idn.A_f / truth.A_f - 1) < 0.20                 # within 20 %
    assert fit.evaluation.E_theta_deg < 2.0                    # E_theta below 2 deg


def test_refinement_by_simulation_removes_the_ripple_bias():
    # the paper's short tau_f (0.2 s): the 2 omega ripple and the start-up move the simulated
    # phase away from eq. 15, so the formula's fit is off although the data are the model's
    truth = PLLModel(**{**TRUTHS[0][0].to_dict(), "tau_f_s": 0.2})
    data = subject(truth, TRUTHS[0][1])
    fixed = {"tau_f_s": truth.tau_f_s}
    plain = fit_subject(data, FitOptions(method="nls", nls=NLSOptions(fixed=fixed)))
    refined = fit_subject(data, FitOptions(method="nls",
                                           nls=NLSOptions(fixed=fixed, refine=True)))
    p, r = plain.identification, refined.identification
    rec = r.details["refine"]
    assert rec["kept"] and rec["rms_simulated_after_deg"] < 0.25 * rec["rms_simulated_before_deg"]
    # the formula misses tau_d by ~8 ms and F_q by ~0.01 Hz here (measured); simulating the
    # model that made the data must do clearly better: a quarter of those errors, and the
    # mean phase error of eq. 27 below half the formula's
    assert abs(p.tau_d_s - truth.tau_d_s) > 0.004 and abs(p.f_q_hz - truth.f_q_hz) > 0.005
    assert abs(r.tau_d_s - truth.tau_d_s) < 0.002
    assert abs(r.f_q_hz - truth.f_q_hz) < 0.0025
    assert abs(r.A_f / truth.A_f - 1) < 0.05
    assert refined.evaluation.E_theta_deg < 0.5 * plain.evaluation.E_theta_deg


def test_refinement_is_skipped_without_two_spare_trials():
    truth, trials = TRUTHS[1]  # four trials for three phase parameters: one spare
    fit = fit_subject(subject(truth, trials),
                      FitOptions(method="nls", nls=NLSOptions(refine=True)))
    idn = fit.identification
    assert "refine" not in idn.details
    assert any("refinement by simulation skipped" in w for w in idn.warnings)


def test_paper_chain_is_biased_on_the_same_subject():
    truth, trials = TRUTHS[0]
    fit = fit_subject(subject(truth, trials))
    idn = fit.identification
    # the reason "nls" exists: the paper's A_f is a design rule, not an estimate
    assert abs(idn.A_f / truth.A_f - 1) > 0.2 or abs(idn.f_q_hz - truth.f_q_hz) > 0.02


def test_two_locked_trials_say_what_is_undetermined():
    truth, trials = TRUTHS[0]
    data = subject(truth, trials[:2])
    fit = fit_subject(data, FitOptions(method="nls"))
    idn = fit.identification
    assert idn.n_locked == 2
    assert idn.tau_d_s is None and idn.f_q_hz is None and idn.A_f is None
    assert any("2 locked trial(s) for 3 free phase parameters" in w for w in idn.warnings)
    # fixing one parameter leaves two for two trials: determined, and said to be exact
    fixed = fit_subject(data, FitOptions(method="nls", nls=NLSOptions(
        fixed={"tau_d_s": 0.25, "tau_f_s": 1.0})))
    assert fixed.identification.f_q_hz is not None
    assert any("no residual" in w for w in fixed.identification.warnings)


def test_bootstrap_intervals_are_seeded_and_bracket_the_estimate():
    truth, trials = TRUTHS[0]
    data = subject(truth, trials, noise_sd=1.0, seed=3)
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": 1.0}), replicates=24,
                      seed=5)
    a, b = (bootstrap_fit(data, fit_subject(data, opts)) for _ in range(2))
    assert a.ci.intervals == b.ci.intervals
    for key in ("tau_d_s", "f_q_hz", "A_f"):
        lo, hi = a.ci.intervals[key]
        est = getattr(a.identification, key)
        assert lo <= hi and lo <= est * 1.05 + 1e-9 and est * 0.95 - 1e-9 <= hi, key
    d = a.to_dict()["ci"]
    assert d["replicates"] == 24 and set(d["tau_d_s"]) == {"lower", "upper"}


@pytest.mark.slow
def test_bootstrap_coverage():
    """Over many noisy subjects the 95 % intervals hold tau_d and F_q 85-99 % of the time."""
    n_subjects = int(os.environ.get("PLLSWAY_COVERAGE_SUBJECTS", "50"))
    replicates = int(os.environ.get("PLLSWAY_COVERAGE_REPLICATES", "200"))
    truth, trials = TRUTHS[0]
    hits = {"tau_d_s": 0, "f_q_hz": 0}
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": 1.0}),
                      replicates=replicates, seed=11)
    done = 0
    for s in range(n_subjects):
        data = subject(truth, trials, noise_sd=1.0, seed=100 + s)
        fit = bootstrap_fit(data, fit_subject(data, opts))
        if fit.ci is None:
            continue
        done += 1
        for key in hits:
            iv = fit.ci.intervals[key]
            hits[key] += bool(iv and iv[0] <= getattr(truth, key) <= iv[1])
    assert done >= 0.9 * n_subjects
    for key, h in hits.items():
        assert 0.85 <= h / done <= 0.99, (key, h, done)


def test_lock_pvalues_are_uniform_under_the_null_and_small_for_a_response():
    noise = ARNoise(coeffs=(-1.6, 0.65), sigma2=0.05)
    rng = np.random.default_rng(0)
    quiet_model = noise  # the subject's own noise, known here
    ps = [lock_pvalue(noise.synthesize(3000, rng), FS, 0.55, quiet_model, n_surrogates=99,
                      rng=rng) for _ in range(120)]
    # uniform on the grid k / 100: a KS test at 1 % (discreteness makes it conservative)
    assert stats.kstest(ps, "uniform").pvalue > 0.01
    t = np.arange(3000) / FS
    response = noise.synthesize(3000, rng) + 0.8 * np.cos(2 * np.pi * 0.55 * t)
    assert lock_pvalue(response, FS, 0.55, quiet_model, n_surrogates=199, rng=rng) <= 0.01


def test_exact_lock_pvalue_is_the_limit_of_the_surrogates():
    noise = ARNoise(coeffs=(-1.6, 0.65), sigma2=0.05)
    rng = np.random.default_rng(3)
    t = np.arange(3000) / FS
    for amp in (0.0, 0.01, 0.02, 0.04):
        y = noise.synthesize(3000, rng) + amp * np.cos(2 * np.pi * 0.55 * t)
        exact = lock_pvalue(y, FS, 0.55, noise)
        mc = lock_pvalue(y, FS, 0.55, noise, n_surrogates=1999, rng=rng)
        # Monte-Carlo standard error of mc: sqrt(p (1 - p) / 2000) <= 0.011; 4 of them
        assert abs(exact - mc) <= 4 * np.sqrt(max(exact * (1 - exact), 1e-4) / 2000) + 1e-3


def test_exact_lock_pvalues_are_uniform_under_the_null():
    noise = ARNoise(coeffs=(-1.9, 0.95), sigma2=0.02)  # a resonant sway spectrum near 0.5 Hz
    rng = np.random.default_rng(4)
    ps = [lock_pvalue(noise.synthesize(4000, rng), FS, 0.5, noise) for _ in range(300)]
    # continuous p-values: a KS test at 1 % against U(0, 1)
    assert stats.kstest(ps, "uniform").pvalue > 0.01


def test_trials_csv_carries_lock_p():
    truth, trials = TRUTHS[1]
    fit = fit_subject(subject(truth, trials, noise_sd=0.5, seed=2))
    rows = fit.trial_rows()
    assert all(0 < r["lock_p"] <= 1 for r in rows)
    assert all(r["lock_p"] < 0.05 for r in rows)  # clear responses at every trial


def test_nls_api_without_quiet_trial():
    truth, trials = TRUTHS[2]
    plats = [platform(f, A) for f, A in trials]
    meas = [measure_trial(u, truth.simulate(u, FS).cop, FS) for u in plats]
    idn = identify_nls(meas, None, None, options=NLSOptions(fixed={"tau_f_s": 1.2}))
    assert abs(idn.tau_d_s - truth.tau_d_s) < 0.01 and idn.g is not None  # g from B_i
    ev = evaluate_model(idn.model, plats, meas)
    assert ev.E_theta_deg < 2.0


def test_bias_corrected_interval_undoes_a_shifted_bootstrap():
    from pllsway.fit.bootstrap import _levels

    rng = np.random.default_rng(8)
    est, b, sd = 8.0, 0.25, 0.5  # z0 = -0.5: both corrected levels well inside (0, 1)
    reps = rng.normal(est + b, sd, 200_000)  # replicates biased by +b around the estimate
    lo, hi = _levels(reps, est, 0.025, "bc")
    # for a normal bootstrap distribution shifted by b, z0 = -b / sd and the bias-corrected
    # interval is est - b +- 1.96 sd (Efron 1981). The lower level is Phi(-2.96) = 0.0015,
    # where the sample quantile's standard error is ~0.009: 0.04 is four of them
    np.testing.assert_allclose(np.quantile(reps, [lo, hi]),
                               [est - b - 1.96 * sd, est - b + 1.96 * sd], atol=0.04)
    # centred replicates (z0 = 0): the percentile interval
    assert _levels(reps, float(np.median(reps)), 0.025, "bc") == pytest.approx((0.025, 0.975),
                                                                                abs=1e-3)
    assert _levels(reps, est, 0.025, "percentile") == (0.025, 0.975)


def test_ci_method_is_recorded_and_checked():
    truth, trials = TRUTHS[0]
    data = subject(truth, trials, noise_sd=1.0, seed=3)
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": 1.0}), replicates=12,
                      seed=5, ci_method="bc")
    fit = bootstrap_fit(data, fit_subject(data, opts))
    assert fit.to_dict()["ci"]["method"] == "bc"
    assert fit.to_dict()["options"]["ci_method"] == "bc"
    with pytest.raises(PllswayInputError, match="ci_method=.bca. must be one of percentile, bc"):
        FitOptions(ci_method="bca")
