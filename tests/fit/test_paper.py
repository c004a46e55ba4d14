"""Method "paper" (eq. 17-26): the identification by hand, what it leaves undetermined and
why, and its bias."""

import numpy as np
import pytest

from pllsway import fit_ar, identify_paper
from pllsway.fit.measure import TrialMeasurement
from pllsway.fit.pipeline import estimate_with_intervals

from known_subjects import FS, TRUTHS, subject
from reference import literal_rho


def test_identification_is_eq17_to_26_by_hand(noise_free_subject):
    _, meas, quiet = noise_free_subject
    idn = identify_paper(meas, quiet, FS)
    assert idn.warnings == []
    w = np.array([2 * np.pi * m.f_platform_hz for m in meas])
    th = np.array([m.theta_rad for m in meas])
    A = np.array([m.A_platform for m in meas])
    B = np.array([m.B_mm for m in meas])
    tau_f = np.max(1 / (2 * w))                                   # eq. 17
    tau_d = -(th @ w) / (w @ w)                                   # eq. 21, the documented sign
    p1, p2 = np.linalg.lstsq(np.column_stack([w, np.ones_like(w)]), th + w * tau_d,
                             rcond=None)[0]
    w_q = -p2 / p1                                                # eq. 22
    alpha = np.max(np.abs(w - w_q) / np.maximum(A, 0.2))          # eq. 18
    A_f = 2 * alpha / np.sin(np.pi / 4)                           # eq. 19
    f_q = w_q / (2 * np.pi)
    _, J = literal_rho(quiet, f_q, FS)                            # eq. 8 at omega_q
    phi_q = -2 * np.pi * J * f_q / FS
    z = np.cos(2 * np.pi * f_q * np.arange(quiet.size) / FS + phi_q)
    A_q = (quiet - quiet.mean()) @ z / (z @ z)                    # eq. 9
    D = np.column_stack([A, w - w_q, A * (w - w_q)])              # eq. 24
    g = np.linalg.inv(D.T @ D) @ D.T @ (B - A_q)                  # eq. 25-26
    assert idn.tau_f_s == pytest.approx(tau_f, rel=1e-12)
    assert idn.tau_d_s == pytest.approx(tau_d, rel=1e-12)
    assert idn.f_q_hz == pytest.approx(f_q, rel=1e-10)
    assert idn.A_f == pytest.approx(A_f, rel=1e-10)
    assert idn.A_q_mm == pytest.approx(A_q, rel=1e-9)
    assert np.angle(np.exp(1j * (idn.phi_q_rad - phi_q))) == pytest.approx(0, abs=1e-9)
    np.testing.assert_allclose(idn.g, g, rtol=1e-8)
    # eq. 3-4: the noise model is the AR fit of the residual d = y - x_q
    expected = fit_ar(quiet - quiet.mean() - A_q * z)
    np.testing.assert_allclose(idn.noise.coeffs, expected.coeffs, rtol=1e-9)


def _meas(f, A, theta_deg, B, locked=True):
    return TrialMeasurement(name=f"{f}", fs=FS, n=12000, f_platform_hz=f, A_platform=A,
                            phi_platform_rad=-np.pi / 2, rho_platform=0.99, f_cop_hz=f,
                            rho_max=0.5, locked=locked, psi_cop_rad=0.0, B_mm=B,
                            theta_rad=np.radians(theta_deg))


QUIET = np.cos(2 * np.pi * 0.6 * np.arange(6000) / FS) + \
    np.random.default_rng(1).normal(0, 0.5, 6000)


def test_one_locked_trial_leaves_f_q_undetermined():
    idn = identify_paper([_meas(0.5, 1, -30, 2), _meas(0.75, 1, -80, 2, locked=False)],
                         QUIET, FS)
    assert idn.tau_d_s is not None and idn.f_q_hz is None and idn.A_f is None
    assert idn.model is None
    assert any("F_q undetermined" in w for w in idn.warnings)


def test_two_locked_trials_leave_g_undetermined():
    idn = identify_paper([_meas(0.5, 1, -30, 2), _meas(0.75, 1, -80, 2.5)], QUIET, FS)
    assert idn.f_q_hz is not None and idn.g is None
    assert any(w.startswith("g undetermined") for w in idn.warnings)
    assert idn.model is not None and idn.model.g is None


def test_rising_residual_phase_is_non_physical():
    # theta rising with frequency: after the delay, the residual line has p1 >= 0
    idn = identify_paper([_meas(0.4, 1, -100, 2), _meas(0.6, 1, -20, 2),
                          _meas(0.8, 1, 10, 2)], QUIET, FS)
    assert idn.f_q_hz is None
    assert any("non-physical residual-phase slope" in w for w in idn.warnings)


def test_negative_gain_inside_domain_is_reported():
    trials = [_meas(0.4, 0.5, 20, 3.0), _meas(0.5, 1.5, -20, 0.2), _meas(0.7, 0.5, -70, 0.1),
              _meas(0.8, 1.5, -100, 3.0)]
    idn = identify_paper(trials, QUIET, FS)
    assert idn.g is not None
    assert any("amplitude gain G (eq. 23) is negative" in w for w in idn.warnings)


def test_without_quiet_trial_amplitude_parameters_are_undetermined():
    idn = identify_paper([_meas(0.5, 1, -30, 2), _meas(0.75, 1, -80, 2.5),
                          _meas(0.6, 1, -50, 2.2)], None)
    assert idn.A_q_mm is None and idn.g is None and idn.noise is None
    assert any("no quiet-standing trial" in w for w in idn.warnings)


def test_paper_chain_is_biased_on_the_same_subject():
    truth, trials = TRUTHS[0]
    fit = estimate_with_intervals(subject(truth, trials))
    idn = fit.identification
    # the reason "nls" exists: the paper's A_f is a design rule, not an estimate
    assert abs(idn.A_f / truth.A_f - 1) > 0.2 or abs(idn.f_q_hz - truth.f_q_hz) > 0.02
