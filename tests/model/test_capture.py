"""The capture-range map against eq. 16, and the paper's claims A-D."""

import numpy as np

from pllsway import PLLModel
from pllsway.model.capture import capture_map, check_claims


def test_capture_map_follows_eq16():
    m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=4.0,
                 g=(1.0, 0.0, 0.0))
    F, A = np.linspace(0.2, 1.0, 41), np.linspace(0.25, 2.0, 8)
    cmap = capture_map(m, F, A)
    lam = 2 * 2 * np.pi * (F[None, :] - 0.6) / (A[:, None] * 4.0)
    assert cmap.locked[np.abs(lam) < 0.5].all()          # well inside eq. 16: locks
    assert not cmap.locked[np.abs(lam) > 1.5].any()      # well outside: does not
    # the edge of the locked region lies within a few grid cells of eq. 16's
    cell = F[1] - F[0]
    for i, a in enumerate(A):
        fl = F[cmap.locked[i]]
        half = a * 4.0 / (4 * np.pi)
        assert abs(fl.max() - (0.6 + half)) <= 3 * cell or fl.max() >= F[-1] - cell
    claims = {c["claim"]: c["passed"] for c in check_claims(cmap)}
    assert claims == {"A": True, "B": True, "C": True, "D": True}


# A model fitted to a demo subject (S8 of `pllsway demo`, seed 0): a loop gain A_f of 28
# with tau_f = 0.24 s leaves a 2 omega ripple of 2.4 rad peak to peak in the phase error
# below F_q; this is where the capture map showed unlocked "islands" inside its lock region.
RIPPLY = PLLModel(tau_d_s=0.3005, f_q_hz=0.72086, A_q_mm=0.51, phi_q_rad=-1.0417,
                  tau_f_s=0.23998, A_f=27.909, g=(11.64, 3.372, -10.73))
FS = 100.0


def _phase_error(model, f, amplitude, duration_s):
    t = np.arange(int(duration_s * FS)) / FS
    amp = amplitude(t) if callable(amplitude) else amplitude
    r = model.simulate(amp * np.sin(2 * np.pi * f * t), FS)
    return t, r.phase - 2 * np.pi * f * t


def _period_means(e, f):
    """The phase error averaged over whole platform periods (cancels every harmonic)."""
    n = int(round(FS / f))
    k = e.size // n
    return e[:k * n].reshape(k, n).mean(axis=1), n / FS


def test_islands_were_the_ripple_biasing_the_lock_criterion():
    """The islands were an artefact of the lock test, not of grid, length or dynamics.

    At f = 0.151 Hz, A = 0.311 mm the loop has locked by 10 s: the phase error averaged
    over platform periods stops moving (drift < 1e-5 Hz, independent of the criterion), yet
    its raw ripple is > 2 rad peak to peak, which biased a least-squares trend of the raw
    error by 2.5 mHz at 40 s (> the 2 mHz tolerance). With the trend taken after a moving
    average over one period (`phase_drift_hz`), the point is locked and the offset is
    tiny (1e-4 Hz: 20x inside the tolerance, with room for the residual of a period that is
    not a whole number of samples).
    """
    f, a = 0.150931, 0.311
    t, e = _phase_error(RIPPLY, f, a, 40.0)
    means, period = _period_means(e[t >= 10], f)
    drift_hz = (means[-1] - means[0]) / ((means.size - 1) * period) / (2 * np.pi)
    assert abs(drift_hz) < 1e-5
    assert np.ptp(e[t >= 20]) > 2.0
    cmap = capture_map(RIPPLY, [f, f + 0.03], [a], duration_s=40.0)
    assert cmap.locked[0, 0]
    assert abs(cmap.mean_freq_hz[0, 0] - f) < 1e-4


def test_unlocked_region_inside_hold_in_is_real_dynamics():
    """The large unlocked patch at high amplitude (S8's map above 1.2 mm) is the model's:
    starting locked at 0.3 mm and raising the amplitude to 1.16 mm, inside eq. 16's hold-in
    range (half-width 2.6 Hz), the loop loses lock and slips cycles for good (eq. 16
    neglects the ripple, which here is as large as omega)."""
    f, a = 0.571, 1.156
    assert abs(f - RIPPLY.f_q_hz) < a * RIPPLY.A_f / (4 * np.pi)  # inside eq. 16
    t, e = _phase_error(RIPPLY, f, lambda t: np.where(t < 60, 0.3 + (a - 0.3) * t / 60, a),
                        240.0)
    means, period = _period_means(e, f)
    early = means[int(10 / period):int(50 / period)]
    late = means[int(140 / period):]
    # locked while the amplitude is small: the phase error moves with the lock phase as
    # the amplitude grows (eq. 15), by well under half a cycle, and slips no cycle
    assert np.ptp(early) < np.pi
    # at the end it slips a cycle every few seconds: a mean offset beyond -0.1 Hz
    assert (late[-1] - late[0]) / ((late.size - 1) * period) / (2 * np.pi) < -0.1
