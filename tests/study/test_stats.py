"""Statistics of the cohort figures."""

import numpy as np
import pytest
from scipy import stats

from pllsway.study.stats import linear_fit


def test_linear_fit_matches_scipy():
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=30), rng.normal(size=30)
    y = 0.7 * x + 0.3 * y
    slope, icpt, r2 = linear_fit(x, y)
    ref = stats.linregress(x, y)
    assert slope == pytest.approx(ref.slope) and icpt == pytest.approx(ref.intercept)
    assert r2 == pytest.approx(ref.rvalue ** 2)


def _cohort(rng, residual):
    """Trials of 12 subjects at 0.4-1.0 Hz, two amplitudes; theta from `residual`."""
    trials, models = [], {}
    for s in range(12):
        tau, f_q, A_f = 0.25, rng.uniform(0.6, 0.8), 8.0
        models[str(s)] = {"tau_d_s": tau, "f_q_hz": f_q}
        for f in (0.45, 0.55, 0.65, 0.75, 0.85):
            for A in (0.8, 1.6):
                d = residual(f, A, f_q, A_f)
                theta = np.degrees(d - 2 * np.pi * f * tau)
                trials.append({"subject": str(s), "f_platform_hz": f, "A_platform": A,
                               "theta_deg": theta, "locked": True})
    return trials, models


def test_observations_c_and_d_hold_for_pll_phases_and_not_for_random_ones():
    from pllsway.model.analytic import residual_phase
    from pllsway.study.stats import observation_tests

    rng = np.random.default_rng(0)
    pll = lambda f, A, f_q, A_f: float(residual_phase(f, A, f_q, A_f)  # noqa: E731
                                       + rng.normal(0, 0.05))
    out = observation_tests(*_cohort(rng, pll))
    assert out["C"]["n"] == 120 and out["C"]["p"] < 1e-6
    assert out["D"]["groups"] == 5 and out["D"]["tau"] < 0 and out["D"]["p"] < 1e-3
    # residuals unrelated to F_q and A: each test rejects at 5 % about 5 % of the time
    rejected = {"C": 0, "D": 0}
    for seed in range(40):
        r = np.random.default_rng(seed)
        out = observation_tests(*_cohort(r, lambda *a, r=r: float(r.uniform(-1, 1))))
        for k in rejected:
            rejected[k] += out[k]["p"] < 0.05
    # binomial(40, 0.05): 6 or more has probability 0.05
    assert rejected["C"] <= 6 and rejected["D"] <= 6, rejected
