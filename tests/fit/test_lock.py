"""Lock p-values against the subject's quiet-standing noise: surrogates and the exact null."""

import numpy as np
from scipy import stats

from pllsway.fit.lock import lock_pvalue
from pllsway.signal.noise import ARNoise

FS = 100.0


def test_lock_pvalues_are_uniform_under_the_null_and_small_for_a_response():
    noise = ARNoise(coeffs=(-1.6, 0.65), sigma2_mm2=0.05)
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
    noise = ARNoise(coeffs=(-1.6, 0.65), sigma2_mm2=0.05)
    rng = np.random.default_rng(3)
    t = np.arange(3000) / FS
    for amp in (0.0, 0.01, 0.02, 0.04):
        y = noise.synthesize(3000, rng) + amp * np.cos(2 * np.pi * 0.55 * t)
        exact = lock_pvalue(y, FS, 0.55, noise)
        mc = lock_pvalue(y, FS, 0.55, noise, n_surrogates=1999, rng=rng)
        # Monte-Carlo standard error of mc: sqrt(p (1 - p) / 2000) <= 0.011; 4 of them
        assert abs(exact - mc) <= 4 * np.sqrt(max(exact * (1 - exact), 1e-4) / 2000) + 1e-3


def test_exact_lock_pvalues_are_uniform_under_the_null():
    noise = ARNoise(coeffs=(-1.9, 0.95), sigma2_mm2=0.02)  # a resonant sway spectrum near 0.5 Hz
    rng = np.random.default_rng(4)
    ps = [lock_pvalue(noise.synthesize(4000, rng), FS, 0.5, noise) for _ in range(300)]
    # continuous p-values: a KS test at 1 % against U(0, 1)
    assert stats.kstest(ps, "uniform").pvalue > 0.01


def test_thephasor_noise_covariance_is_the_toeplitz_quadratic_form():
    """The 2 x 2 covariance of (Re Y, Im Y) computed through a circulant embedding equals
    B' T B with T built densely by scipy.linalg.toeplitz, at even and odd lengths and at a
    frequency off the DFT grid (rtol 1e-12: round-off of FFTs of a few hundred points)."""
    from scipy.linalg import toeplitz

    from pllsway.fit.lock import phasor_noise_covariance

    noise = ARNoise(coeffs=(-1.6, 0.7), sigma2_mm2=0.01)
    for n, f in ((300, 0.5), (301, 0.7137), (257, 2.0)):
        c = np.exp(-2j * np.pi * f / 100.0 * np.arange(n))
        c -= c.mean()
        basis = np.stack([c.real, c.imag], axis=1)
        dense = basis.T @ toeplitz(noise.autocovariance(n)) @ basis
        np.testing.assert_allclose(phasor_noise_covariance(n, 100.0, f, noise), dense, rtol=1e-12,
                                   atol=1e-12 * np.abs(dense).max())
