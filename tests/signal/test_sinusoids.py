"""Sinusoid extraction (paper eq. 5-10) against known signals and the literal algorithm."""

import numpy as np
import pytest
from scipy.signal import lfilter

from pllsway import PllswayInputError, extract_sinusoid

from reference import FS, literal_extract, literal_rho

N = 12000  # a 120 s trial at 100 Hz, as in the paper


def tone(f, amp, phase, n=N, fs=FS):
    return amp * np.cos(2 * np.pi * f * np.arange(n) / fs + phase)


def test_pure_sinusoid_is_recovered_exactly():
    s = extract_sinusoid(tone(0.6123, 1.7, 0.9), FS)
    # frequency: refinement precision 1e-4 Hz; phase: the lag moves in whole samples, so
    # the phase is quantised to 2 pi f / fs (0.038 rad here), half of that is the bound.
    assert s.freq == pytest.approx(0.6123, abs=1e-4)
    assert abs(s.phase - 0.9) <= np.pi * 0.6123 / FS + 2 * np.pi * 1e-4 * N / FS
    assert s.amplitude == pytest.approx(1.7, rel=1e-3)
    assert s.rho > 0.9999
    assert s.snr_db > 30


@pytest.mark.parametrize("phase", [-3.0, -1.0, 0.04, 0.5, 2.5])
def test_sinusoid_in_white_noise(rng, phase):
    y = tone(0.75, 1.0, phase) + rng.normal(0, 1.0, N)
    s = extract_sinusoid(y, FS)
    # SNR -3 dB over 120 s: the frequency error of a tone in white noise is far below one
    # DFT bin (1/120 Hz); phase to a few lag steps (2 pi f / fs = 2.7 deg each) plus noise.
    assert s.freq == pytest.approx(0.75, abs=2e-3)
    assert abs(np.angle(np.exp(1j * (s.phase - phase)))) < np.radians(8)
    assert s.amplitude == pytest.approx(1.0, rel=0.1)
    assert 0 < s.rho < 1


def test_sinusoid_in_ar_noise(rng):
    # AR(2) low-pass noise (d(k) = v(k) + 1.6 d(k-1) - 0.65 d(k-2)), power mostly below 0.3 Hz
    d = lfilter([1], [1, -1.6, 0.65], rng.normal(0, 0.1, N + 500))[500:]
    y = tone(0.9, 0.8, -0.7) + d
    s = extract_sinusoid(y, FS, band=(0.3, 1.1))
    assert s.freq == pytest.approx(0.9, abs=2e-3)
    assert abs(np.angle(np.exp(1j * (s.phase + 0.7)))) < np.radians(8)
    assert s.amplitude == pytest.approx(0.8, rel=0.1)


def test_at_frequency_agrees_with_search(rng):
    y = tone(0.55, 2.0, 1.2) + rng.normal(0, 0.5, N)
    searched = extract_sinusoid(y, FS)
    at = extract_sinusoid(y, FS, at=0.55)
    # the search lands within 1e-4 Hz of 0.55, so lag and phase agree to one lag step
    assert abs(at.lag - searched.lag) <= 1
    assert abs(np.angle(np.exp(1j * (at.phase - searched.phase)))) <= 2 * np.pi * 0.55 / FS + 1e-9
    assert at.amplitude == pytest.approx(searched.amplitude, rel=0.01)
    assert at.freq == 0.55


def test_amplitude_is_nonnegative_and_scales(rng):
    y = tone(0.7, 1.0, 0.3) + rng.normal(0, 0.3, N)
    a = extract_sinusoid(y, FS)
    b = extract_sinusoid(3.0 * y, FS)
    assert a.amplitude >= 0
    assert b.amplitude == pytest.approx(3 * a.amplitude, rel=1e-9)
    assert b.freq == a.freq and b.lag == a.lag


def test_phase_near_zero_is_not_snapped_by_the_overlap_normalisation():
    # with the full-length (1/N) normalisation, lag 0 wins over the true lag whenever the
    # phase lies within arccos(1 - P/N) above zero; the overlap form does not (the documented
    # normalisation of the extraction, docs/conventions.md).
    f, n = 0.45, 12000
    # a leading phase of 6 deg: its lag lies near a whole period P, where the 1/N form loses
    # the overlap P/N; 6 deg is inside arccos(1 - P/N) = 11 deg (P = 222, N = 12000)
    true_phase = np.radians(6.0)
    y = tone(f, 1.0, true_phase, n=n)
    good = extract_sinusoid(y, FS, at=f)
    full = extract_sinusoid(y, FS, at=f, normalization="full")
    step = np.degrees(2 * np.pi * f / FS)
    assert abs(np.degrees(good.phase - true_phase)) <= step / 2 + 1e-9
    assert full.lag == 0 and abs(np.degrees(full.phase)) < 1e-9


def test_short_tilt_record_frequency_is_unbiased():
    # the 1/N form biases the frequency of short records (docs/conventions.md): at 0.1 Hz
    # over 60 s the overlap form gives 0.1000, the 1/N form 0.0988.
    y = tone(0.1, 4.0, 0.0, n=6000)
    s = extract_sinusoid(y, FS, band=(0.05, 5.0))
    assert s.freq == pytest.approx(0.1, abs=2e-4)


@pytest.mark.parametrize("case", ["random", "drift", "few_cycles", "two_tones"])
def test_fast_search_equals_literal_algorithm(case):
    rng = np.random.default_rng(7)
    n = 3000 if case == "few_cycles" else 6000
    t = np.arange(n) / FS
    y = {
        "random": rng.normal(size=n),
        "drift": 0.5 * np.cos(2 * np.pi * 0.62 * t + 0.4) + 0.05 * t + rng.normal(0, 0.3, n),
        "few_cycles": np.cos(2 * np.pi * 0.31 * t - 2.0) + rng.normal(0, 0.2, n),
        "two_tones": np.cos(2 * np.pi * 0.5 * t) + 0.8 * np.cos(2 * np.pi * 0.93 * t + 1)
        + rng.normal(0, 0.5, n),
    }[case]
    band = (0.25, 1.2)
    fast = extract_sinusoid(y, FS, band=band)
    f_lit, rho_lit, lag_lit = literal_extract(y, FS, band)
    assert fast.freq == pytest.approx(f_lit, abs=1e-4)
    assert fast.rho == pytest.approx(rho_lit, abs=1e-9)
    assert fast.lag == lag_lit


def test_full_normalisation_search_matches_literal(rng):
    # the textbook normalisation over the whole record (normalization="full"), on the grid
    # and in the refinement alike
    n = 3000
    t = np.arange(n) / FS
    y = 1.2 * np.cos(2 * np.pi * 0.6 * t + 0.7) + rng.normal(0, 1, n) + 0.02 * t  # on a bin
    fast = extract_sinusoid(y, FS, normalization="full")
    f_lit, rho_lit, lag_lit = literal_extract(y, FS, (0.25, 1.2), normalization="full")
    assert fast.freq == pytest.approx(f_lit, abs=1e-4)
    assert fast.rho == pytest.approx(rho_lit, abs=1e-9)
    assert fast.lag == lag_lit


@pytest.mark.parametrize("f", [0.3, 0.5123, 0.97])
def test_correlation_at_one_frequency_matches_np_correlate(f, rng):
    y = rng.normal(size=4000) + np.cos(2 * np.pi * f * np.arange(4000) / FS + 0.3)
    s = extract_sinusoid(y, FS, at=f)
    rho, J = literal_rho(y, f, FS)
    assert s.rho == pytest.approx(rho, abs=1e-10)
    assert s.lag == J


def test_all_lags_option_matches_literal(rng):
    y = rng.normal(size=1500) + np.cos(2 * np.pi * 0.8 * np.arange(1500) / FS)
    s = extract_sinusoid(y, FS, at=0.8, lags="all")
    rho, J = literal_rho(y, 0.8, FS, lags="all")
    assert s.rho == pytest.approx(rho, abs=1e-10) and s.lag == J


def test_rho_bounded_and_phase_wrapped(rng):
    for _ in range(5):
        s = extract_sinusoid(rng.normal(size=2000), FS)
        assert -1 <= s.rho <= 1
        assert -np.pi < s.phase <= np.pi


@pytest.mark.parametrize("y, kwargs, match", [
    (np.ones(1000), {}, "y is constant"),
    (np.r_[np.zeros(10), np.nan, np.zeros(10)], {}, "NaN/Inf value"),
    (np.random.default_rng(0).normal(size=100), {"band": (0.1, 0.5)}, "too short"),
    (np.random.default_rng(0).normal(size=1000), {"band": (1.0, 0.5)}, "band="),
    (np.random.default_rng(0).normal(size=1000), {"at": 0.05}, "at=0.05 Hz must lie"),
    (np.random.default_rng(0).normal(size=1000), {"lags": "some"}, "lags='some'"),
])
def test_bad_input_is_named(y, kwargs, match):
    with pytest.raises(PllswayInputError, match=match):
        extract_sinusoid(y, FS, **kwargs)
