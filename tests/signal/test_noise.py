"""AR noise (paper eq. 3-4): Yule-Walker and Burg against known processes and statsmodels."""

import numpy as np
import pytest
from scipy.signal import lfilter
from statsmodels.regression.linear_model import yule_walker as sm_yule_walker

from pllsway import ARNoise, PllswayInputError, fit_ar, yule_walker
from pllsway.signal.noise import burg, ljung_box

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
    assert m.sigma2_mm2 == pytest.approx(SIGMA2, rel=0.02)


def test_agrees_with_statsmodels():
    d = ar2(20_000, seed=3)
    for order in (1, 2, 5):
        ours = yule_walker(d, order)
        phi, sigma = sm_yule_walker(d, order=order, method="mle", result_object=False)
        # same estimator (biased autocovariance): equal to round-off; paper sign a = -phi
        np.testing.assert_allclose(ours.coeffs, -phi, atol=1e-10)
        assert ours.sigma2_mm2 == pytest.approx(sigma ** 2, rel=1e-9)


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
    m = ARNoise(coeffs=A_TRUE, sigma2_mm2=SIGMA2)
    a = m.synthesize(100_000, np.random.default_rng(1))
    b = m.synthesize(100_000, np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    # variance of an AR(2) (Box & Jenkins): sigma2 (1 + a2) / ((1 - a2)((1 + a2)^2 - a1^2))
    a1, a2 = A_TRUE
    var = SIGMA2 * (1 + a2) / ((1 - a2) * ((1 + a2) ** 2 - a1 ** 2))
    assert m.variance() == pytest.approx(var, rel=1e-6)
    assert np.var(a) == pytest.approx(var, rel=0.05)  # 100k strongly correlated samples


def test_refit_of_synthesised_noise_gives_the_model_back():
    m = ARNoise(coeffs=A_TRUE, sigma2_mm2=SIGMA2)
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

    model = ARNoise(coeffs=coeffs, sigma2_mm2=0.3)
    ref = arma_acovf(np.r_[1.0, coeffs], [1.0], nobs=2000, sigma2=0.3)
    # both exact; the tolerance is rounding relative to the variance
    np.testing.assert_allclose(model.autocovariance(2000), ref, rtol=0, atol=1e-9 * ref[0])
    assert model.autocovariance(1)[0] == pytest.approx(model.variance(), rel=1e-9)


def _drift(seed, n=6000):
    """Quiet-standing-like drift: an AR(2) resonating at 0.02-0.12 Hz, poles at radius
    0.985-0.997 (fs 100 Hz), unit innovation variance."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    r, f0 = rng.uniform(0.985, 0.997), rng.uniform(0.02, 0.12)
    a = (-2 * r * np.cos(2 * np.pi * f0 / 100), r * r)
    return a, lfilter([1], [1, *a], rng.normal(size=n + 2000))[2000:]


def test_burg_agrees_with_statsmodels():
    from statsmodels.regression.linear_model import burg as sm_burg

    for seed in range(3):
        _, d = _drift(seed)
        rho, _ = sm_burg(d - d.mean(), 4, demean=False)
        # same recursion: coefficients to rounding (statsmodels' rho has the other sign)
        np.testing.assert_allclose(burg(d, 4).coeffs, -rho, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("seed", range(6))
def test_burg_recovers_drift_noise_where_yule_walker_does_not(seed):
    from scipy.signal import freqz

    a, d = _drift(seed)
    m = fit_ar(d, method="burg")
    # 60 s of drift: the innovation variance within 5 % (its sampling sd is ~2 %)
    assert m.sigma2_mm2 == pytest.approx(1.0, rel=0.05)
    assert m.order <= 8  # whiteness comes at a low order, not at the bound (12)
    # the spectrum above 1 Hz within 15 %: 60 s hold only a few cycles of the resonance,
    # whose skirt below 1 Hz no estimator pins down from them
    w = 2 * np.pi * np.linspace(1.0, 10.0, 50) / 100
    _, h_true = freqz([1], [1, *a], worN=w)
    _, h_fit = freqz([1], [1, *m.coeffs], worN=w)
    np.testing.assert_allclose(m.sigma2_mm2 * abs(h_fit) ** 2, abs(h_true) ** 2, rtol=0.15)
    # the paper's estimator on the same record: the variance is many times too large
    assert fit_ar(d).sigma2_mm2 > 3.0


@pytest.mark.parametrize("seed", range(3))
def test_burg_spectrum_of_a_long_drift_record_is_within_a_few_per_cent(seed):
    from scipy.signal import freqz

    a, d = _drift(seed, n=60000)  # 600 s
    m = fit_ar(d, method="burg")
    assert m.sigma2_mm2 == pytest.approx(1.0, rel=0.02)  # sampling sd ~0.6 %
    w = 2 * np.pi * np.linspace(0.5, 10.0, 100) / 100
    _, h_true = freqz([1], [1, *a], worN=w)
    _, h_fit = freqz([1], [1, *m.coeffs], worN=w)
    # 600 s: within 8 % above 0.5 Hz (nearer the resonance, poles this close to the unit
    # circle make the spectrum's skirt sensitive to the fourth decimal of the coefficients)
    np.testing.assert_allclose(m.sigma2_mm2 * abs(h_fit) ** 2, abs(h_true) ** 2, rtol=0.08)


def test_ljung_box_agrees_with_statsmodels():
    from statsmodels.stats.diagnostic import acorr_ljungbox

    _, d = _drift(0)
    v = burg(d, 1).innovations(d)
    ours = ljung_box(v, 20, fitted=1)
    theirs = float(acorr_ljungbox(v, lags=[20], model_df=1)["lb_pvalue"].iloc[0])
    assert ours == pytest.approx(theirs, rel=1e-6)
