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


def _designs(n, seed):
    """Random locked designs of 3-7 trials (0.2-1.5 Hz, 1-40 mm, |lambda| < 0.95) with
    eq.-15 phases plus 1-10 deg of noise; one in five with a parameter held fixed."""
    import numpy as np

    from pllsway.fit.nls import _predict, _Problem

    rng = np.random.default_rng(seed)
    while n:
        f = rng.uniform(0.2, 1.5, rng.integers(3, 8))
        A = rng.choice([2.0, 5.0, 10.0, 20.0], f.size) * rng.uniform(0.5, 2)
        tau, f_q, a_f = rng.uniform(0, 0.6), rng.uniform(0.3, 1.0), rng.uniform(0.05, 3)
        pred, lam = _predict(tau, f_q, a_f, f, A)
        inside = np.abs(lam) < 0.95
        if inside.sum() < 3:
            continue
        theta = np.angle(np.exp(1j * (pred[inside] + np.radians(
            rng.choice([1.0, 5.0, 10.0]) * rng.standard_normal(inside.sum())))))
        fixed = [{}, {}, {}, {}, {"tau_d_s": tau}, {"f_q_hz": f_q}, {"A_f": a_f}][
            rng.integers(7) if rng.random() < 0.35 else 0]
        n -= 1
        yield _Problem(theta, f[inside], A[inside], NLSOptions(fixed=fixed))


@pytest.mark.slow  # 12 s: make test-slow (CI runs it)
def test_the_search_finds_the_minimum_that_a_blind_grid_of_starts_finds():
    """The eq.-15 fit (every start descended together, the best finished by least_squares)
    ends at a cost no higher than the 36 starts of the blind grid each finished by
    least_squares (the search before), on 60 random designs. Measured on 587 such designs:
    one ended 0.4 % higher, five lower. The geometric starts alone (three least_squares
    runs) come within the same cost on all but 4 of 587; here at most 2 of 60 may miss."""
    from pllsway.fit.nls import _best_fit, _fit_phases

    higher = geometric_higher = 0
    for problem in _designs(60, seed=3):
        grid = _best_fit(problem, problem.starts(9)).cost
        limit = grid * (1 + 1e-6) + 1e-12  # least_squares stops at ftol = 1e-8
        higher += _fit_phases(problem, 9).cost > limit
        geometric_higher += _best_fit(problem, problem.geometric_starts()).cost > limit
    assert higher <= 1
    assert geometric_higher <= 2


def test_a_geometric_start_is_the_truth_on_noise_free_phases():
    """With a delay on the start grid (10 ms steps) and phases exactly of eq. 15, the
    straight line A lambda = (4 pi / A_f)(f - F_q) holds exactly at that delay, so one start
    is the truth (to round-off), fixed parameters or not."""
    import numpy as np

    from pllsway.fit.nls import _predict, _Problem

    f = np.array([0.4, 0.55, 0.7, 0.85, 1.0])
    A = np.array([10.0, 5.0, 20.0, 10.0, 20.0])
    truth = {"tau_d_s": 0.23, "f_q_hz": 0.62, "A_f": 1.5}
    theta, lam = _predict(*truth.values(), f, A)
    assert np.all(np.abs(lam) < 1 / 1.1)  # the start's margin does not move it
    for fixed in ({}, {"tau_d_s": 0.23}, {"f_q_hz": 0.62}, {"A_f": 1.5}):
        problem = _Problem(np.angle(np.exp(1j * theta)), f, A, NLSOptions(fixed=fixed))
        best = problem.geometric_starts()[0]
        np.testing.assert_allclose(best, problem.x_of(truth), atol=1e-9)


def test_without_the_noise_model_the_fit_is_the_same_and_has_no_noise():
    """noise_model=False (a bootstrap replicate) leaves out only the quiet record's AR
    noise model: every other field of the identification is the same number."""
    from dataclasses import asdict

    truth, trials = TRUTHS[1]
    data = subject(truth, trials, noise_sd=0.3, seed=2)
    meas = [measure_trial(t.platform, t.cop, data.fs) for t in data.trials]
    kw = dict(options=NLSOptions(refine=False), platforms=[t.platform for t in data.trials])
    full = identify_nls(meas, data.quiet, data.fs, **kw)
    bare = identify_nls(meas, data.quiet, data.fs, noise_model=False, **kw)
    assert full.noise is not None and bare.noise is None
    assert {k: v for k, v in asdict(bare).items() if k != "noise"} == {
        k: v for k, v in asdict(full).items() if k != "noise"}


def _array_descent(problem, X, iterations=30):
    """The descent of `nls._descend` as numpy array operations over every start (its form
    before it was compiled): the reference its compiled twin is checked against."""
    import numpy as np

    X = X.copy()
    r = problem.residuals_many(X)
    cost = np.sum(r * r, axis=1)
    mu = np.full(len(X), 1e-2)
    for _ in range(iterations):
        J = problem.jacobian_many(X)
        JtJ = np.einsum("smi,smj->sij", J, J)
        grad = np.einsum("smi,sm->si", J, r)
        scale = np.einsum("sii->si", JtJ) + 1e-12
        damped = JtJ + mu[:, None, None] * scale[:, :, None] * np.eye(X.shape[1])
        step = np.linalg.solve(damped, -grad[..., None])[..., 0]
        trial = np.clip(X + step, problem.lo, problem.hi)
        r_new = problem.residuals_many(trial)
        c_new = np.sum(r_new * r_new, axis=1)
        better = c_new < cost
        X[better], r[better], cost[better] = trial[better], r_new[better], c_new[better]
        mu = np.clip(np.where(better, mu / 3, mu * 4), 1e-9, 1e9)
    return X, cost


def test_the_compiled_descent_is_the_twin_of_the_array_form_of_eq_15():
    """`fit._descent` computes eq. 15's residuals and Jacobian as `_Problem` does, to
    rounding (1e-13: the same formulas summed in another order, on values of a few rad and
    Jacobian entries up to ~1e3), and takes each start through the same Levenberg-Marquardt
    steps as the array form. Rounding can tip a step's accept-or-refuse comparison along a
    near-tie and send a start elsewhere (measured: 2 of 13744 starts), so 1 % of end points
    may differ by more than 1e-6; the rest agree to 1e-6 (measured: 99 % within 1e-8)."""
    import numpy as np

    from pllsway.fit._descent import eq15_residuals
    from pllsway.fit.nls import _PENALTY, _descend

    far = starts_seen = 0
    for problem in _designs(40, seed=11):
        starts = np.array(problem.geometric_starts() + problem.starts(6))
        args, m2 = problem.compiled(), 2 * problem.theta.size
        beyond = starts.copy()  # a tenth of each loop gain: |lambda| > 1, the penalty rows
        if "A_f" in problem.free:
            beyond[:, problem.free.index("A_f")] -= np.log(10.0)
        for x in np.vstack([starts, beyond]):
            r, J = np.empty(m2), np.empty((m2, len(problem.free)))
            eq15_residuals(x, *args, _PENALTY, r, J)
            np.testing.assert_allclose(r, problem.residuals(x), rtol=0, atol=1e-13)
            np.testing.assert_allclose(J, problem.jacobian(x), rtol=1e-13, atol=1e-13)
        (X, cost), (X_ref, cost_ref) = _descend(problem, starts), _array_descent(problem,
                                                                                 starts)
        close = np.max(np.abs(X - X_ref), axis=1) <= 1e-6
        far += np.sum(~close)
        starts_seen += len(starts)
        np.testing.assert_allclose(cost[close], cost_ref[close], rtol=1e-9, atol=1e-15)
    assert far <= 0.01 * starts_seen


def test_an_exactly_determined_fit_does_not_promise_intervals_it_lacks():
    # two trials, two free phase parameters, intervals asked for: one model.json said both
    # "no confidence intervals" and that "the bootstrap intervals (ci) give its uncertainty"
    truth, trials = TRUTHS[0]
    fit = estimate_with_intervals(subject(truth, trials[:2]), FitOptions(
        method="nls", replicates=10, nls=NLSOptions(fixed={"tau_d_s": 0.25, "tau_f_s": 1.0})))
    warnings = fit.to_dict()["warnings"]  # every warning model.json holds
    assert "give its uncertainty" not in " ".join(warnings)
    if fit.ci is None or not fit.ci.intervals:
        assert not any("intervals" in w and "give" in w for w in warnings), warnings
