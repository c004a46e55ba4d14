"""The PLL-or-linear comparison: calibrated under each model, and able to tell them apart."""

import numpy as np
import pytest

from pllsway.fit.model_comparison import compare_phase_models
from pllsway.fit.nls import DEFAULT_BOUNDS
from pllsway.model.analytic import lock_phase

# a spread design: five trials across the hold-in range of F_q = 0.6 Hz, A_f = 8, at two
# amplitudes (lambda from -0.6 to 0.6)
F = np.array([0.36, 0.45, 0.6, 0.83, 0.79])
A = np.array([1.6, 0.8, 1.6, 0.8, 1.6])
TRUE = dict(tau_d_s=0.25, f_q_hz=0.6, A_f=8.0)
SD = np.radians(2.0)  # phase noise of a 100 s trial with a few mm of sway


def _pll_phases():
    return lock_phase(F, A, TRUE["f_q_hz"], TRUE["A_f"], TRUE["tau_d_s"])


def _linear_phases():
    return np.radians(100.0) - 2 * np.pi * F * 0.6


def test_the_pll_fit_recovers_eq_15_parameters():
    """Noise-free phases of eq. 15: the PLL fits them exactly (RSS ~ 0, far below the
    linear model's), the statistic is large and the PLL is kept."""
    r = compare_phase_models(_pll_phases(), F, A, np.full(F.size, SD ** 2),
                             bounds=DEFAULT_BOUNDS, draws=49)
    assert r.rss_pll < 1e-6  # the fit converges to the truth: no residual is left
    assert r.rss_linear > 10
    assert r.p_pll > 0.5 and r.p_linear <= 0.05


def test_noise_free_linear_phases_are_fitted_exactly_by_the_linear_model():
    r = compare_phase_models(_linear_phases(), F, A, np.full(F.size, SD ** 2),
                             bounds=DEFAULT_BOUNDS, draws=49)
    assert r.rss_linear < 1e-12
    assert r.linear_tau_s == pytest.approx(0.6, abs=1e-9)
    assert r.linear_phase_deg == pytest.approx(100.0, abs=1e-7)
    assert r.p_pll <= 0.05  # the PLL cannot follow an amplitude-independent phase


@pytest.mark.parametrize("truth", ["pll", "linear"])
def test_each_p_value_rejects_its_own_model_at_most_at_its_level(truth):
    """Under each model, the p-value that tests it falls below 0.1 in at most about 10 % of
    60 noisy phase sets (binomial sd 3.9 %: at most 22 %, 3 sd; the test is conservative,
    since the bootstrap's noise is never below the stated variances), while the other model
    is rejected in most. The power is asked at 1 deg of phase noise (a long trial or a
    quiet subject): at 2 deg five trials reject the wrong model in only 50-80 % of sets,
    which is what the verdict "indistinguishable" is for."""
    rng = np.random.default_rng(5)
    clean = _pll_phases() if truth == "pll" else _linear_phases()
    own, other = [], []
    for _ in range(60):
        theta = clean + rng.normal(0, SD / 2, F.size)
        r = compare_phase_models(theta, F, A, np.full(F.size, (SD / 2) ** 2),
                                 bounds=DEFAULT_BOUNDS, seed=int(rng.integers(1e6)), draws=99)
        own.append(r.p_pll if truth == "pll" else r.p_linear)
        other.append(r.p_linear if truth == "pll" else r.p_pll)
    assert np.mean(np.array(own) < 0.1) <= 0.22
    assert np.mean(np.array(other) < 0.05) >= 0.8


def test_fixed_parameters_are_not_fitted():
    """With F_q and A_f fixed at the truth only the delay is free: a wrong fixed F_q leaves a
    residual that the free fit does not have."""
    theta = _pll_phases()
    right = compare_phase_models(theta, F, A, None, bounds=DEFAULT_BOUNDS, draws=19,
                                 fixed={"f_q_hz": 0.6, "A_f": 8.0})
    wrong = compare_phase_models(theta, F, A, None, bounds=DEFAULT_BOUNDS, draws=19,
                                 fixed={"f_q_hz": 0.7, "A_f": 8.0})
    assert right.rss_pll < 1e-12
    assert wrong.rss_pll > 1e-3


def test_the_comparison_is_reproducible_by_its_seed():
    theta = _pll_phases() + np.radians([1.0, -2.0, 0.5, 1.5, -1.0])
    a, b = (compare_phase_models(theta, F, A, np.full(F.size, SD ** 2),
                                 bounds=DEFAULT_BOUNDS, seed=3, draws=49) for _ in range(2))
    assert a == b
