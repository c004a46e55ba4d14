"""Adequacy: model-generated subjects are adequate; scrambled or linear phases are not."""

from dataclasses import replace

import numpy as np
import pytest

from pllsway.fit.adequacy import ADEQUACY_ALPHA, assess_adequacy, phase_variances
from pllsway.fit.evaluate import evaluate_model
from pllsway.fit.nls import DEFAULT_BOUNDS, identify_nls
from pllsway.fit.subject import FitOptions, estimate_subject
from pllsway.model.analytic import lock_phase
from pllsway.signal.noise import ARNoise

from known_subjects import FS, TRUTHS, subject

NLS = ("tau_d_s", "f_q_hz", "A_f")


def _cohort():
    """Nine subjects of the full model, spread designs, AR(1) noise of 0.3 mm std."""
    return [subject(truth, trials, noise_sd=0.3, seed=seed)
            for seed in range(3) for truth, trials in TRUTHS]


def _derangement(n, rng):
    while True:
        p = rng.permutation(n)
        if np.all(p != np.arange(n)):
            return p


@pytest.fixture(scope="module")
def cohort_fits():
    cohort = _cohort()
    return cohort, [estimate_subject(d, FitOptions(method="nls")) for d in cohort]


def test_model_generated_subjects_are_adequate(cohort_fits):
    _, fits = cohort_fits
    verdicts = [f.adequacy.verdict for f in fits]
    # each has 4-5 locked trials and phase noise of a few degrees. A PLL is rejected at the
    # test's 5 % level: one miss in nine is allowed (P(two or more) = 7 %). With 4 locked
    # trials and 3 phase parameters one degree of freedom is left to estimate the phases'
    # scatter, so the linear system often cannot be ruled out: "indistinguishable", whose
    # values are kept; the subjects with 5 trials are told apart.
    assert verdicts.count("inadequate") <= 1, verdicts
    assert verdicts.count("adequate") >= 5, verdicts
    assert all(f.adequacy.p_chance < ADEQUACY_ALPHA for f in fits
               if f.adequacy.verdict in ("adequate", "indistinguishable"))


def test_phases_shuffled_between_trials_are_not_adequate(cohort_fits):
    cohort, fits = cohort_fits
    verdicts = []
    for i, (data, fit) in enumerate(zip(cohort, fits)):
        meas = fit.measurements
        perm = _derangement(len(meas), np.random.default_rng(i))
        shuffled = [replace(m, theta_rad=meas[j].theta_rad, theta_ls_rad=meas[j].theta_ls_rad)
                    for m, j in zip(meas, perm)]
        idn = identify_nls(shuffled, data.quiet, FS)
        if idn.model is None:  # the fit itself found no model: undetermined
            verdicts.append("undetermined")
            continue
        ev = evaluate_model(idn.model, [t.platform for t in data.trials], shuffled)
        a = assess_adequacy("nls", {k: getattr(idn, k) for k in NLS},
                            [m for m in shuffled if m.locked],
                            [r.theta_model_rad for r in ev.trials], n_phase_parameters=3,
                            bounds=DEFAULT_BOUNDS, fixed={})
        verdicts.append(a.verdict)
    assert verdicts.count("adequate") <= 1, verdicts


def test_a_linear_system_is_preferred_to_the_pll(noise_free_subject):
    """Phases of a delay plus a constant phase at two amplitudes per frequency: the PLL's
    phase depends on the amplitude (eq. 15), so it cannot follow them."""
    _, meas, _ = noise_free_subject
    design = [(0.4, 0.5), (0.4, 1.5), (0.6, 0.5), (0.6, 1.5), (0.8, 0.5), (0.8, 1.5)]
    rng = np.random.default_rng(3)
    trials = [replace(meas[0], f_platform_hz=f, A_platform=A, locked=True, B_mm=1.0,
                      theta_ls_rad=float(-1.0 - 2 * np.pi * f * 0.2 + rng.normal(0, 0.02)))
              for f, A in design]
    idn = identify_nls(trials)
    model_phase = lock_phase(np.array([t.f_platform_hz for t in trials]),
                             np.array([t.A_platform for t in trials]), idn.f_q_hz, idn.A_f,
                             idn.tau_d_s)
    noise = ARNoise(coeffs=(), sigma2_mm2=1e-5)  # phase sd near 0.02 rad over 12000 samples
    a = assess_adequacy("nls", {k: getattr(idn, k) for k in NLS}, trials, model_phase,
                        n_phase_parameters=3, noise=noise, bounds=DEFAULT_BOUNDS, fixed={})
    assert a.preferred == "linear" and a.verdict == "inadequate"
    assert a.linear_tau_s == pytest.approx(0.2, abs=0.01)   # the delay it was made with
    assert a.linear_phase_deg == pytest.approx(np.degrees(-1.0), abs=1.0)


def test_phase_variance_is_that_of_a_least_squares_phase():
    """White noise of variance s2 over N samples, amplitude B: var(phase) = 2 s2 / (N B^2)."""
    from pllsway import measure_trial

    fs, n, f, B, s2 = 100.0, 6000, 0.5, 2.0, 0.25
    t = np.arange(n) / fs
    rng = np.random.default_rng(0)
    u = np.sin(2 * np.pi * f * t)
    phases = []
    for _ in range(300):
        y = B * np.cos(2 * np.pi * f * t) + rng.normal(0, np.sqrt(s2), n)
        phases.append(measure_trial(u, y, fs).theta_ls_rad)
    m = measure_trial(u, B * np.cos(2 * np.pi * f * t), fs)
    predicted = phase_variances(ARNoise(coeffs=(), sigma2_mm2=s2), [m])[0]
    # 300 draws: the sample variance is within 20 % of the truth (chi^2, 2.5 sd of 8 %)
    assert np.var(phases) == pytest.approx(predicted, rel=0.2)


def test_too_few_trials_are_undetermined(noise_free_subject):
    _, meas, _ = noise_free_subject
    a = assess_adequacy("nls", {"tau_d_s": 0.2, "f_q_hz": 0.6, "A_f": 8.0}, meas[:3],
                        [0.0, 0.0, 0.0], n_phase_parameters=3)
    assert a.verdict == "undetermined" and a.p_chance is None
    assert "no degree of freedom" in a.reason


def test_paper_three_trials_cannot_be_compared_with_a_linear_system(noise_free_subject):
    """Method paper fits tau_d alone, so 3 locked trials judge its chain against chance;
    the comparison with a linear system asks whether the phases are a PLL's, with tau_d, F_q
    and A_f free, and 3 trials cannot answer that (3 parameters, no degree of freedom)."""
    _, meas, _ = noise_free_subject
    idn = {"tau_d_s": 0.2, "f_q_hz": 0.6, "A_f": 8.0}
    f = np.array([m.f_platform_hz for m in meas[:3]])
    A = np.array([m.A_platform for m in meas[:3]])
    exact = lock_phase(f, A, idn["f_q_hz"], idn["A_f"], idn["tau_d_s"])
    locked = [replace(m, locked=True, theta_rad=float(th)) for m, th in zip(meas[:3], exact)]
    a = assess_adequacy("paper", idn, locked, exact, n_phase_parameters=1)
    # phases the chain fits exactly: no set of random phases fits better, p_chance = 1/200
    assert a.p_chance == pytest.approx(1 / 200)
    assert a.verdict == "indistinguishable" and a.p_pll is None and a.p_linear is None
    assert "3 locked trials cannot compare the PLL's 3 phase parameters" in a.reason
