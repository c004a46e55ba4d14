"""Synthetic subjects (`pllsway.study.synth.synthesize_subject`): the platform is
A sin(2 pi f t) after a raised-cosine ramp, the noise is the AR model designed from its poles
with the requested stationary sd, "psd1" / "psd2" trials sit at the quiet record's two
largest PSD peaks, the truth holds the model, and the output depends on the seed alone."""

import numpy as np
import pytest
from scipy import signal

from pllsway.errors import PllswayInputError
from pllsway.model.pll import PLLModel
from pllsway.signal.spectrum import psd_peaks
from pllsway.study.synth import SubjectSpec, TrialSpec, design_noise, synthesize_subject

FS = 100.0
# A_q = 0: with the platform still the model's amplitude G is A_q (x_A = 0, omega =
# omega_q), so quiet standing is the AR noise alone
MODEL = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.0, phi_q_rad=0.3, tau_f_s=1.0, A_f=8.0,
                 g=(1.0, 0.5, 0.0))


ONE_TRIAL = (TrialSpec(0.7, 1.5),)


def spec(trials=ONE_TRIAL, **kw):
    base = dict(subject="S9", model=MODEL, trials=trials, noise_sd_mm=0.5,
                noise_peaks_hz=(0.5,), noise_peak_radius=0.95, noise_drift_pole=0.0,
                quiet_s=30.0, trial_s=12.0, ramp_s=2.0, metadata={"label": "synthetic"})
    base.update(kw)
    return SubjectSpec(**base)


def ar_polynomial(peaks_hz, radii, drift_pole):
    """1 + a_1 z^-1 + ... with poles at the drift pole and r exp(+-i 2 pi f / fs)."""
    poles = [drift_pole] if drift_pole else []
    for f, r in zip(peaks_hz, radii):
        w = 2 * np.pi * f / FS
        poles += [r * np.exp(1j * w), r * np.exp(-1j * w)]
    return np.real(np.poly(poles))


def autocovariance(a, sigma2, n):
    """gamma(0..n-1) of the AR process 1 / a(z) driven by white noise of variance sigma2,
    from its impulse response (long enough for the poles used here to have died out)."""
    h = signal.lfilter([1.0], a, np.r_[1.0, np.zeros(4 * n + 20000)])
    H = np.fft.rfft(h, 2 * h.size)
    return sigma2 * np.fft.irfft(np.abs(H) ** 2)[:n]


# -- the platform


def test_platform_is_a_sine_after_a_raised_cosine_ramp():
    trials = (TrialSpec(0.7, 1.5), TrialSpec(0.43, 3.0))
    data, _ = synthesize_subject(spec(trials, ramp_s=2.5), FS, seed=1)
    t = np.arange(int(round(12.0 * FS))) / FS
    for tr, ts in zip(data.trials, trials):
        u = ts.amplitude_mm * np.sin(2 * np.pi * ts.f_hz * t)
        env = np.where(t < 2.5, 0.5 * (1 - np.cos(np.pi * t / 2.5)), 1.0)
        after = t >= 2.5
        # float rounding of sin at arguments up to 2 pi f t = 54 rad
        np.testing.assert_allclose(tr.platform[after], u[after], rtol=0, atol=1e-12)
        np.testing.assert_allclose(tr.platform[~after], (env * u)[~after], rtol=0,
                                   atol=1e-12)
        assert tr.platform[0] == 0.0  # the ramp starts from rest
        assert tr.platform_unit == "mm" and tr.cop.shape == tr.platform.shape


def test_records_have_the_requested_lengths_and_names():
    data, _ = synthesize_subject(spec((TrialSpec(0.7, 1.0), TrialSpec(0.9, 1.0)),
                                      quiet_s=15.0, trial_s=8.0), FS, seed=1)
    assert data.quiet.size == 1500
    assert [t.name for t in data.trials] == ["1", "2"]
    assert all(t.platform.size == t.cop.size == 800 for t in data.trials)
    assert (data.subject, data.fs, data.metadata) == ("S9", FS, {"label": "synthetic"})


# -- the noise


def test_noise_model_has_the_designed_poles_and_sd():
    peaks, radii, drift = (0.45, 0.85), (0.998, 0.999), 0.995
    _, truth = synthesize_subject(spec(noise_peaks_hz=peaks, noise_peak_radius=radii,
                                       noise_drift_pole=drift, noise_sd_mm=0.7), FS, seed=2)
    a = ar_polynomial(peaks, radii, drift)
    # coefficients of a product of five factors: rounding
    np.testing.assert_allclose(truth["ar_coeffs"], a[1:], rtol=0, atol=1e-12)
    # the variance of these poles near 1 is ~1e14 sigma2: so ill-conditioned that the
    # coefficients' rounding moves it by 1e-8, so it is computed from the truth's own
    var = autocovariance(np.r_[1.0, truth["ar_coeffs"]], truth["ar_sigma2_mm2"], 1)[0]
    assert np.sqrt(var) == pytest.approx(0.7, rel=1e-12)  # float rounding of the sums


def test_quiet_standing_noise_has_the_requested_sd():
    """The quiet records' variance over 8 seeds against the requested sd^2. Its sampling
    sd, from the AR model's autocovariance (Bartlett: var(s^2) = (2/N) sum_k (1 - |k|/N)
    gamma(k)^2 for Gaussian noise, divided by 8 for the mean of 8), is 1.3 % of sd^2: the
    tolerance is 4 of it. The mean removed lowers E[s^2] by var(mean), also computed."""
    sd, n = 0.5, 60000
    s = spec(trials=(), noise_sd_mm=sd, quiet_s=n / FS)
    var = np.mean([synthesize_subject(s, FS, seed=k)[0].quiet.var() for k in range(8)])
    a = ar_polynomial((0.5,), (0.95,), 0.0)
    unit = autocovariance(a, 1.0, 1)[0]
    gamma = autocovariance(a, sd ** 2 / unit, n)  # scaled to the requested sd
    weight = 1 - np.arange(1, n) / n
    var_of_var = 2 / n * (gamma[0] ** 2 + 2 * np.sum(weight * gamma[1:] ** 2)) / 8
    var_of_mean = (gamma[0] + 2 * np.sum(weight * gamma[1:])) / n
    assert np.sqrt(var_of_var) < 0.015 * sd ** 2  # the test is as sharp as stated
    assert var == pytest.approx(sd ** 2 - var_of_mean, abs=4 * np.sqrt(var_of_var))


def test_design_noise_refuses_a_bad_sd_or_pole():
    with pytest.raises(PllswayInputError, match=r"^noise_sd_mm=0 must be finite and > 0$"):
        design_noise(0, (0.5,), FS)
    for kw in ({"radius": 1.0}, {"radius": 0.0}, {"radius": (0.9, 1.2)},
               {"drift_pole": 1.0}, {"drift_pole": -0.1}):
        with pytest.raises(PllswayInputError, match="must lie in"):
            design_noise(0.5, (0.5, 0.8), FS, **kw)


# -- trials at the quiet-standing PSD peaks


def test_psd_trials_sit_at_the_quiet_psd_peaks():
    """Two sharp resonances, at 0.45 and 0.85 Hz (the higher one sharper, so that it stands
    as high), 300 s of quiet standing: "psd1" and "psd2" are the two largest Welch peaks of
    the quiet record returned, and those lie at the resonances within 0.05 Hz, the
    resolution of psd_peaks' 20 s segments."""
    trials = (TrialSpec("psd1", 1.0), TrialSpec("psd2", 2.0), TrialSpec(0.7, 1.0))
    data, truth = synthesize_subject(spec(trials, noise_peaks_hz=(0.45, 0.85),
                                          noise_peak_radius=(0.998, 0.999),
                                          noise_drift_pole=0.995, quiet_s=300.0), FS, seed=3)
    peaks, _ = psd_peaks(data.quiet, FS, n_peaks=2)
    f = [r["f_hz"] for r in truth["trials"]]
    assert f[:2] == [peaks[0], peaks[1]] and f[2] == 0.7
    assert sorted(f[:2]) == pytest.approx([0.45, 0.85], abs=0.05)
    assert [r["spec"] for r in truth["trials"]] == ["psd1", "psd2", "0.7"]
    # each platform is A sin(2 pi f t) at its realised frequency after the ramp
    t = np.arange(data.trials[0].platform.size) / FS
    for tr, ts, fr in zip(data.trials, trials, f):
        np.testing.assert_allclose(tr.platform[t >= 2.0], ts.amplitude_mm * np.sin(
            2 * np.pi * fr * t[t >= 2.0]), rtol=0, atol=1e-12)  # float rounding


@pytest.mark.parametrize("name", ["psd3", "psd0", "peak"])
def test_an_unknown_psd_trial_is_refused(name):
    with pytest.raises(PllswayInputError, match=f"trial frequency '{name}'"):
        synthesize_subject(spec((TrialSpec(name, 1.0),)), FS, seed=1)


# -- the truth


def test_truth_holds_the_model_and_the_realised_trials():
    s = spec((TrialSpec(0.7, 1.5), TrialSpec(0.55, 0.8)))
    _, truth = synthesize_subject(s, FS, seed=4)
    for key in ("tau_d_s", "f_q_hz", "A_q_mm", "phi_q_rad", "tau_f_s", "A_f"):
        assert truth[key] == getattr(MODEL, key)
    assert tuple(truth["g"]) == MODEL.g
    assert truth["trials"] == [
        {"trial": "1", "f_hz": 0.7, "A_mm": 1.5, "spec": "0.7"},
        {"trial": "2", "f_hz": 0.55, "A_mm": 0.8, "spec": "0.55"}]


# -- seeds


def test_the_same_seed_gives_the_same_subject():
    s = spec((TrialSpec("psd1", 1.0), TrialSpec(0.7, 1.5)))
    (d1, t1), (d2, t2) = synthesize_subject(s, FS, seed=7), synthesize_subject(s, FS, seed=7)
    np.testing.assert_array_equal(d1.quiet, d2.quiet)
    for a, b in zip(d1.trials, d2.trials):
        np.testing.assert_array_equal(a.platform, b.platform)
        np.testing.assert_array_equal(a.cop, b.cop)
    assert t1 == t2


def test_another_seed_gives_other_noise_and_the_same_platform():
    s = spec((TrialSpec(0.7, 1.5),))
    d1, _ = synthesize_subject(s, FS, seed=7)
    d2, _ = synthesize_subject(s, FS, seed=8)
    np.testing.assert_array_equal(d1.trials[0].platform, d2.trials[0].platform)
    # independent noise records of sd 0.5 mm: their difference has sd 0.7 mm
    assert np.std(d1.quiet - d2.quiet) > 0.3
    assert np.std(d1.trials[0].cop - d2.trials[0].cop) > 0.3


def test_a_bad_rate_is_refused_naming_fs():
    with pytest.raises(PllswayInputError) as info:
        synthesize_subject(spec(), 0.0, seed=1)
    assert info.value.parameter == "fs"
