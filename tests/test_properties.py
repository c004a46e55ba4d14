"""Property-based tests (hypothesis) on extraction and the AR fit."""

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pllsway import PllswayInputError, extract_sinusoid, fit_ar, yule_walker

FS = 100.0
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
signals = arrays(np.float64, st.integers(min_value=4, max_value=1500), elements=finite)
# derandomized: CI explores the same 60 examples every run (a new random example could fail
# a landing nobody can reproduce); cases found by exploring are pinned with @example
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(y=signals)
def test_extraction_raises_only_the_documented_error(y):
    try:
        s = extract_sinusoid(y, FS, band=(0.05, 5.0))
    except PllswayInputError:
        return
    assert s.amplitude >= 0
    assert -np.pi < s.phase <= np.pi
    assert -1.0 <= s.rho <= 1.0
    assert 0.05 <= s.freq <= 5.0 or s.freq >= 2 * FS / y.size


@SETTINGS
@given(y=signals, a=st.floats(min_value=1e-3, max_value=1e3))
@example(y=np.r_[1.0, 1.0, np.zeros(463)], a=1e-3)  # flat correlation: ties in refinement
def test_extraction_is_scale_equivariant(y, a):
    try:
        s = extract_sinusoid(y, FS, band=(0.05, 5.0))
    except PllswayInputError:
        return
    sa = extract_sinusoid(a * y, FS, band=(0.05, 5.0))
    # the correlation is normalised, so the same frequency and lag win; the LS amplitude
    # scales exactly (relative round-off only). The frequency to round-off: where the
    # correlation is flat (y = [1, 1, 0, ...] found this) refinement grids that overlap reach
    # the same frequency by different additions, 1 ulp apart, and rounding picks either
    assert sa.freq == pytest.approx(s.freq, rel=1e-12) and sa.lag == s.lag
    assert np.isclose(sa.amplitude, a * s.amplitude, rtol=1e-9, atol=1e-12 * a)


@SETTINGS
@given(y=signals, f=st.floats(min_value=0.1, max_value=10.0))
def test_extraction_at_a_frequency(y, f):
    try:
        s = extract_sinusoid(y, FS, at=f)
    except PllswayInputError:
        return
    assert s.freq == f and s.amplitude >= 0 and -1 <= s.rho <= 1
    assert 0 <= s.lag < max(1, int(np.ceil(FS / f)))


@SETTINGS
@given(d=signals, order=st.integers(min_value=1, max_value=8))
def test_ar_fit_raises_only_the_documented_error(d, order):
    try:
        m = yule_walker(d, order)
    except PllswayInputError:
        return
    assert m.order == order and m.sigma2_mm2 >= 0 and np.all(np.isfinite(m.coeffs))
    # biased autocorrelation keeps the Toeplitz system positive definite: a stable filter
    # (poles inside the unit circle, up to round-off for near-deterministic input)
    poles = np.roots(np.r_[1.0, m.coeffs])
    assert np.all(np.abs(poles) < 1 + 1e-6)


@SETTINGS
@given(d=signals)
def test_aic_fit_raises_only_the_documented_error(d):
    try:
        m = fit_ar(d, max_order=6)
    except PllswayInputError:
        return
    assert m.order in range(1, 7) and m.sigma2_mm2 >= 0
