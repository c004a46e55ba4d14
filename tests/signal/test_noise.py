"""AR noise (paper eq. 3-4): Yule-Walker against a known process and statsmodels."""

import numpy as np
import pytest
from scipy.signal import lfilter
from statsmodels.regression.linear_model import yule_walker as sm_yule_walker

from pllsway import ARNoise, PllswayInputError, fit_ar, yule_walker

# eq. 4 sign: d(k) = v(k) - a1 d(k-1) - a2 d(k-2); a = (-1.5, 0.7) is a stable
# resonant AR(2) (poles of modulus sqrt(0.7))
A_TRUE = (-1.5, 0.7)
SIGMA2 = 0.25


def ar2(n, seed=0):
    v = np.random.default_rng(seed).normal(0, np.sqrt(SIGMA2), n)
    return lfilter([1.0], np.r_[1.0, A_TRUE], v)


def test_recovers_known_ar2():
    d = ar2(200_000)
    m = yule_walker(d, 2)
    # standard error of YW coefficients ~ sqrt((1 - a2^2) / N) = 0.0016 here; 5 sigma
    assert m.coeffs == pytest.approx(A_TRUE, abs=0.01)
    assert m.sigma2 == pytest.approx(SIGMA2, rel=0.02)


def test_agrees_with_statsmodels():
    d = ar2(20_000, seed=3)
    for order in (1, 2, 5):
        ours = yule_walker(d, order)
        phi, sigma = sm_yule_walker(d, order=order, method="mle", result_object=False)
        # same estimator (biased autocovariance): equal to round-off; paper sign a = -phi
        np.testing.assert_allclose(ours.coeffs, -phi, atol=1e-10)
        assert ours.sigma2 == pytest.approx(sigma ** 2, rel=1e-9)


def test_aic_order_is_the_argmin_of_akaikes_criterion():
    d = ar2(50_000, seed=5)
    chosen = fit_ar(d, max_order=8)
    # AIC = N ln(sigma^2) + 2 n, with sigma^2 from statsmodels' estimator
    aic = [d.size * np.log(sm_yule_walker(d, order=n, method="mle",
                                          result_object=False)[1] ** 2) + 2 * n
           for n in range(1, 9)]
    assert chosen.order == 1 + int(np.argmin(aic))
    assert chosen.order >= 2  # never under-fits a strongly resonant AR(2)
    assert chosen.coeffs[:2] == pytest.approx(A_TRUE, abs=0.03)


def test_synthesis_is_seeded_and_has_the_model_variance():
    m = ARNoise(coeffs=A_TRUE, sigma2=SIGMA2)
    a = m.synthesize(100_000, np.random.default_rng(1))
    b = m.synthesize(100_000, np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    # variance of an AR(2) (Box & Jenkins): sigma2 (1 + a2) / ((1 - a2)((1 + a2)^2 - a1^2))
    a1, a2 = A_TRUE
    var = SIGMA2 * (1 + a2) / ((1 - a2) * ((1 + a2) ** 2 - a1 ** 2))
    assert m.variance() == pytest.approx(var, rel=1e-6)
    assert np.var(a) == pytest.approx(var, rel=0.05)  # 100k strongly correlated samples


def test_refit_of_synthesised_noise_gives_the_model_back():
    m = ARNoise(coeffs=A_TRUE, sigma2=SIGMA2)
    d = m.synthesize(200_000, np.random.default_rng(2))
    assert yule_walker(d, 2).coeffs == pytest.approx(A_TRUE, abs=0.01)


@pytest.mark.parametrize("d, order, match", [
    (np.ones(100), 2, "d is constant"),
    (np.random.default_rng(0).normal(size=10), 10, "order=10 must be smaller"),
    (np.random.default_rng(0).normal(size=100), 0, "order=0 must be a positive integer"),
])
def test_bad_input(d, order, match):
    with pytest.raises(PllswayInputError, match=match):
        yule_walker(d, order)


@pytest.mark.parametrize("coeffs", [(-0.9,), (-1.6, 0.65), (-0.995,), (-1.2, 0.3, 0.1, -0.05)])
def test_autocovariance_agrees_with_statsmodels(coeffs):
    from statsmodels.tsa.arima_process import arma_acovf

    model = ARNoise(coeffs=coeffs, sigma2=0.3)
    ref = arma_acovf(np.r_[1.0, coeffs], [1.0], nobs=2000, sigma2=0.3)
    # both exact; the tolerance is rounding relative to the variance
    np.testing.assert_allclose(model.autocovariance(2000), ref, rtol=0, atol=1e-9 * ref[0])
    assert model.autocovariance(1)[0] == pytest.approx(model.variance(), rel=1e-9)
