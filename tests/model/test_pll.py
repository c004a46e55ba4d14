"""The PLL model (Fig. 2 and 4): steady state against eq. 15-16, ripple, lock, Fig. 3, Fig. 10;
model.json round trip, batch signals."""

import json

import numpy as np
import pytest
from scipy.signal import welch

from pllsway import (
    PLLModel,
    PllswayInputError,
    extract_sinusoid,
    lock_phase,
    normalized_frequency,
)

from reference import ls_phase, wrap_deg

FS = 100.0
# tau_f = 3 s attenuates the 2 omega ripple by |1 + i 2 omega tau_f| >= 17 at 0.45 Hz, the
# regime eq. 14 assumes; A_f = 4 keeps the loop far from parametric resonance.
MODEL = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.3, tau_f_s=3.0, A_f=4.0,
                 g=(0.0, 0.0, 0.0))


def sine(f, A, n, fs=FS):
    return A * np.sin(2 * np.pi * f * np.arange(n) / fs)


def steady_phase_deg(model, f, A, n=6000):
    u = sine(f, A, n)
    r = model.simulate(u, FS)
    h = slice(n // 2, None)  # second half: 30 s, ten loop time constants (2 tau_f = 6 s)
    return float(np.degrees(ls_phase(r.x_p[h], f, FS) - ls_phase(u[h], f, FS)) - 90), r


def test_quiet_standing_is_the_qs_oscillator():
    r = MODEL.simulate(np.zeros(3000), FS)
    k = np.arange(3000)
    np.testing.assert_allclose(r.x_p, np.cos(2 * np.pi * 0.6 * k / FS + 0.3), atol=1e-12)
    np.testing.assert_allclose(r.cop, 1.0 * r.x_p, atol=1e-12)   # a = A_q when x_A = 0
    np.testing.assert_allclose(r.x_F, 2 * np.pi * 0.6, rtol=1e-12)
    np.testing.assert_allclose(r.x_A, 0.0, atol=1e-12)


@pytest.mark.parametrize("f", [0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75])
@pytest.mark.parametrize("A", [1.0, 1.5, 2.0])
def test_steady_state_phase_is_eq15_minus_delay(f, A):
    lam = normalized_frequency(f, A, MODEL.f_q_hz, MODEL.A_f)
    assert abs(lam) <= 0.5  # well inside the hold-in range (eq. 16)
    theta, r = steady_phase_deg(MODEL, f, A)
    expected = np.degrees(lock_phase(f, A, MODEL.f_q_hz, MODEL.A_f, MODEL.tau_d_s))
    # continuous LS phase, so no lag quantisation; what is left is the attenuated ripple
    # (phase modulation < 0.05 rad, second order in the fundamental): 1 deg is ample
    assert abs(wrap_deg(theta - expected)) < 1.0
    # Fig. 3: the smoothed frequency F = x_F / 2 pi settles on the platform frequency
    assert abs(r.F[-1000:].mean() - f) < 1e-3


def test_paper_tau_f_rule_leaves_a_ripple_that_shifts_the_phase():
    # with the paper's rule tau_f = 1 / (2 omega_min) the loop filter attenuates the 2 omega
    # term by only ~1.4x, and the phase departs from eq. 15 by several degrees (the ripple,
    # docs/conventions.md).
    f, A = 0.45, 2.0
    ripple = PLLModel(tau_d_s=0.0, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.0,
                      tau_f_s=1 / (2 * 2 * np.pi * 0.4), A_f=8.0, g=(0, 0, 0))
    smooth = PLLModel(**{**ripple.to_dict(), "tau_f_s": 3.0})
    exp = np.degrees(lock_phase(f, A, 0.6, 8.0))
    th_ripple, r = steady_phase_deg(ripple, f, A, n=12000)
    th_smooth, _ = steady_phase_deg(smooth, f, A, n=12000)
    assert abs(wrap_deg(th_ripple - exp)) > 2.5
    assert abs(wrap_deg(th_smooth - exp)) < 1.0
    # the oscillator phase is modulated at 2 omega by a large fraction of a radian
    dev = r.phase[6000:] - 2 * np.pi * f * np.arange(6000, 12000) / FS
    assert np.ptp(dev) > 0.5


@pytest.mark.parametrize("f, A", [(0.9, 0.5), (0.35, 0.5), (1.0, 1.0)])
def test_no_lock_outside_hold_in_range(f, A):
    lam = normalized_frequency(f, A, MODEL.f_q_hz, MODEL.A_f)
    assert abs(lam) > 1.25
    r = MODEL.simulate(sine(f, A, 12000), FS)
    cop = extract_sinusoid(r.x_p, FS, band=(0.25, 1.2))
    # cycle slips: the oscillator's frequency is not the platform's (tolerance: the
    # paper's lock threshold fs / (2 P) = 0.004 Hz, here exceeded many times over)
    assert abs(cop.freq - f) > 0.02
    assert abs(r.omega[6000:].mean() / (2 * np.pi) - f) > 0.02


def test_dual_frequency_input_violates_superposition():
    # Fig. 10: subject 7 of Table I, u = 2 cos(2 pi 0.5 t) + 2 cos(2 pi 0.9 t); amplitude
    # held at A_q (g = 0) so the spectrum shows the loop alone.
    m = PLLModel(tau_d_s=0.18, f_q_hz=0.62, A_q_mm=0.6, phi_q_rad=0.0, tau_f_s=0.19, A_f=2.9,
                 g=(0, 0, 0))
    t = np.arange(2 ** 15) / FS
    u1, u2 = 2 * np.cos(2 * np.pi * 0.5 * t), 2 * np.cos(2 * np.pi * 0.9 * t)

    def peaks(u):
        f, p = welch(m.simulate(u, FS).cop, FS, window="hamming", nperseg=4096)
        return p[np.argmin(abs(f - 0.5))], p[np.argmin(abs(f - 0.9))]

    p1, p2, p3 = peaks(u1), peaks(u2), peaks(u1 + u2)
    att_09 = 10 * np.log10(p2[1] / p3[1])
    att_05 = 10 * np.log10(p1[0] / p3[0])
    # superposition would give the single-input peaks back (0 dB); the loop locks on 0.5 Hz
    # and the 0.9 Hz peak falls by more than 6 dB, more than the 0.5 Hz one
    assert att_09 > 6.0
    assert att_09 > att_05 + 3.0


def test_delay_shifts_the_phase_by_omega_tau():
    no_delay = PLLModel(**{**MODEL.to_dict(), "tau_d_s": 0.0})
    th0, _ = steady_phase_deg(no_delay, 0.55, 1.5)
    th1, _ = steady_phase_deg(MODEL, 0.55, 1.5)
    assert wrap_deg(th1 - th0) == pytest.approx(-360 * 0.55 * 0.2, abs=0.2)


def test_amplitude_follows_eq23():
    m = PLLModel(**{**MODEL.to_dict(), "g": (1.5, 0.2, 0.3)})
    r = m.simulate(sine(0.5, 1.2, 6000), FS)
    dw = r.x_F - m.omega_q
    np.testing.assert_allclose(r.a, 1.0 + 1.5 * r.x_A + 0.2 * dw + 0.3 * r.x_A * dw)
    # the compiled loop and the Python formula (amplitude_gain) are the same G
    np.testing.assert_allclose(m.amplitude(r.x_A, r.x_F), r.a, rtol=1e-12)
    # envelope detector: (pi/2)|u| low-passed gives the platform amplitude (eq. 20)
    assert r.x_A[-1000:].mean() == pytest.approx(1.2, rel=0.01)


def test_noise_is_seeded():
    m = PLLModel(**{**MODEL.to_dict(), "ar_coeffs": (-0.9,), "ar_sigma2_mm2": 0.1})
    u = sine(0.5, 1.0, 2000)
    a = m.simulate(u, FS, noise=True, seed=4).cop
    b = m.simulate(u, FS, noise=True, seed=4).cop
    c = m.simulate(u, FS, noise=True, seed=5).cop
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    np.testing.assert_allclose(a - m.simulate(u, FS).cop, m.simulate(u, FS, noise=True,
                                                                      seed=4).noise)


def test_model_dict_round_trip():
    m = PLLModel(tau_d_s=0.25, f_q_hz=0.55, A_q_mm=0.1, phi_q_rad=-1.0, tau_f_s=0.22,
                 A_f=6.2, g=(1.0, 0.1, -0.2), ar_coeffs=(-1.2, 0.4), ar_sigma2_mm2=0.3)
    d = json.loads(json.dumps(m.to_dict()))
    assert PLLModel.from_dict(d) == m
    d["subject"] = "S1"  # extra model.json keys are ignored
    assert PLLModel.from_dict(d) == m


@pytest.mark.parametrize("change, match", [
    ({"tau_f_s": -0.1}, "tau_f_s=-0.1 is not physical"),
    ({"A_f": 0.0}, "A_f=0.0 is not physical"),
    ({"g": [1, 2]}, "g=.* must be 3 finite numbers"),
    ({"f_q_hz": "0.5"}, "field 'f_q_hz': wrong type str"),
])
def test_from_dict_rejects_bad_models(change, match):
    d = {**MODEL.to_dict(), **change}
    with pytest.raises(PllswayInputError, match=match):
        PLLModel.from_dict(d, source="model.json")


def test_from_dict_names_a_missing_key():
    d = MODEL.to_dict()
    del d["A_f"]
    with pytest.raises(PllswayInputError, match="model.json: field 'A_f': missing key"):
        PLLModel.from_dict(d, source="model.json")


def test_from_dict_says_which_parameter_the_fit_left_undetermined():
    """A model.json whose F_q is null (undetermined by the fit) is no model: the message
    names the parameter and what to do, not a type."""
    d = {**MODEL.to_dict(), "f_q_hz": None, "A_f": None}
    with pytest.raises(PllswayInputError, match="field 'f_q_hz': undetermined") as err:
        PLLModel.from_dict(d, source="model.json")
    assert "f_q_hz, A_f" in str(err.value) and "`fixed`" in str(err.value)
    assert "NoneType" not in str(err.value)


def test_batch_keeps_only_the_signals_asked_for():
    from pllsway.model.pll import simulate_batch

    U = sine(0.5, 1.0, 800)[None, :].repeat(3, axis=0)
    full = simulate_batch(MODEL, U, FS)
    part = simulate_batch(MODEL, U, FS, signals=("phase", "x_p"))
    np.testing.assert_array_equal(part.phase, full.phase)
    np.testing.assert_array_equal(part.x_p, full.x_p)
    assert part.cop is None and part.x_F is None
    with pytest.raises(PllswayInputError, match="signals"):
        simulate_batch(MODEL, U, FS, signals=("phase", "phi"))


def test_a_model_refuses_values_no_body_has():
    """`simulate` accepted NaN or unstable AR coefficients and A_f or g of 1e308 and wrote
    empty or 1e306 cells (exit 0); the model now refuses them, naming the field."""
    import pytest

    from pllsway import PLLModel
    from pllsway.errors import PllswayInputError

    base = dict(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.2, A_f=5.0,
                g=(1.0, 0.0, 0.0))
    PLLModel(**base, ar_coeffs=(-0.9,), ar_sigma2_mm2=0.01)  # stable: pole at 0.9
    for change, field in (({"A_f": 1e308}, "A_f"), ({"tau_d_s": float("nan")}, "tau_d_s"),
                          ({"g": (1e308, 0, 0)}, "g"), ({"f_q_hz": 50.0}, "f_q_hz"),
                          ({"ar_coeffs": (float("nan"),)}, "ar_coeffs"),
                          ({"ar_coeffs": (-1.1,)}, "ar_coeffs"),  # pole at 1.1: unstable
                          ({"ar_coeffs": (0.0,) * 1001}, "ar_coeffs")):
        with pytest.raises(PllswayInputError) as exc:
            PLLModel(**{**base, **change})
        assert exc.value.field == field
