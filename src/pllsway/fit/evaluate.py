"""Evaluation of a fitted model against its trials (paper eq. 27-28).

Each trial's measured platform signal (mean removed) drives the fitted model, noise-free.
The model's CoP is measured the way the data are: the phase psi_pi at the platform
frequency by eq. 8, theta_pi = psi_pi - phi_i - 90 deg, and lock by the same criterion.
The model amplitude B_pi is the steady-state peak of the model CoP, as in the paper
(Results A: "the peak value of x_q(t) was used"), taken over the last
`steady_state_fraction` of the record, after the loop and the 0.1 Hz smoothing filters have
settled.

E_theta = mean |wrap(theta_i - theta_pi)| (deg) and E_a = mean |B_i - B_pi| (mm) over the
locked trials, the only ones with a meaningful theta_i.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._phase import ls_phase_shift, phase_shift, wrap
from .._threads import one_blas_thread
from ..defaults import DEFAULT_COP_BAND_HZ
from ..model.pll import PLLModel
from ..signal.sinusoids import extract_sinusoid
from .lock import LockCriterion
from .measure import TrialMeasurement

__all__ = ["ModelTrial", "Evaluation", "evaluate_model", "DEFAULT_STEADY_STATE_FRACTION"]

#: Fraction of each trial, at its end, counted as steady state for the peak amplitude.
#: Half of a 120 s trial (60 s) is several time constants of the 0.1 Hz smoothing filter
#: and of the loop.
DEFAULT_STEADY_STATE_FRACTION = 0.5


@dataclass(frozen=True)
class ModelTrial:
    """The model's response to one trial's platform signal.

    Attributes
    ----------
    name : str
        Trial name.
    theta_model_rad : float
        Model phase shift theta_pi, rad (lag phases, eq. 8, as the data's theta_rad).
    theta_model_ls_rad : float
        The same from continuous least-squares phases of model CoP and platform (as the
        data's theta_ls_rad; what method "nls" compares).
    B_model_mm : float
        Steady-state peak of the model CoP, mm (NaN when g is undetermined).
    f_model_hz : float
        Frequency found in the model CoP by the CoP search, Hz.
    rho_model : float
        Peak correlation of the model CoP.
    model_locked : bool
        Whether the model's CoP locks by the data's criterion.
    """

    name: str
    theta_model_rad: float
    B_model_mm: float
    f_model_hz: float
    rho_model: float
    model_locked: bool
    theta_model_ls_rad: float = float("nan")

    @property
    def theta_model_deg(self) -> float:
        """Model phase shift, deg."""
        return float(np.degrees(self.theta_model_rad))


@dataclass(frozen=True)
class Evaluation:
    """Fit quality of one subject (eq. 27-28).

    Attributes
    ----------
    trials : list of ModelTrial
    E_theta_deg : float
        Mean absolute phase error over locked trials, deg (NaN without locked trials).
    E_a_mm : float
        Mean absolute amplitude error over locked trials, mm (NaN when g is undetermined).
    lock_pct : float
        Percentage of the trials the data show phase locked.
    """

    trials: list
    E_theta_deg: float
    E_a_mm: float
    lock_pct: float


def _model_trial(model, platform, meas: TrialMeasurement, cop_band, lock, ss_fraction,
                 model_lock=True):
    fs = meas.fs
    r = model.simulate(np.asarray(platform, float) - np.mean(platform), fs)
    amplitude_known = model.g is not None
    y = r.cop if amplitude_known else r.x_p
    at = extract_sinusoid(y, fs, at=meas.f_platform_hz)
    start = int(round((1 - ss_fraction) * y.size))
    B = float(np.max(np.abs(r.cop[start:]))) if amplitude_known else float("nan")
    f_model = rho = float("nan")
    locked = False
    if model_lock:
        search = extract_sinusoid(y, fs, band=cop_band)
        f_model, rho = search.freq, search.rho
        locked = lock.is_locked(meas.f_platform_hz, f_model, rho, fs, y.size)
    return ModelTrial(
        name=meas.name, theta_model_rad=phase_shift(at.phase, meas.phi_platform_rad),
        B_model_mm=B, f_model_hz=f_model, rho_model=rho, model_locked=locked,
        theta_model_ls_rad=ls_phase_shift(y, platform, fs, meas.f_platform_hz),
    )


@one_blas_thread
def evaluate_model(model: PLLModel, platforms, measurements: list[TrialMeasurement], *,
                   cop_band=DEFAULT_COP_BAND_HZ, lock: LockCriterion | None = None,
                   steady_state_fraction: float = DEFAULT_STEADY_STATE_FRACTION,
                   model_lock: bool = True) -> Evaluation:
    """Drive `model` with each trial's platform signal and compare with the data.

    Parameters
    ----------
    model : PLLModel
        Fitted model.
    platforms : list of ndarray
        Each trial's platform samples, mm, in the order of `measurements`.
    measurements : list of TrialMeasurement
        The data's measurements of the same trials.
    cop_band : (float, float), optional
        CoP search band for the model's own lock test, Hz.
    lock : LockCriterion, optional
        Lock thresholds (default: the paper's).
    steady_state_fraction : float, optional
        Final fraction of each trial used for the peak amplitude B_pi.
    model_lock : bool, optional
        Test whether the model itself locks (its own frequency search in `cop_band`: the
        model trials' f_model_hz, rho_model and model_locked). False leaves them NaN, NaN
        and False and saves two thirds of the evaluation: a bootstrap replicate needs only
        E_theta and E_a.

    Returns
    -------
    Evaluation
    """
    lock = lock or LockCriterion()
    rows = [_model_trial(model, p, m, cop_band, lock, steady_state_fraction, model_lock)
            for p, m in zip(platforms, measurements, strict=True)]
    locked = [(m, r) for m, r in zip(measurements, rows) if m.locked]
    if locked:
        e_theta = float(np.degrees(np.mean(
            [abs(wrap(m.theta_rad - r.theta_model_rad)) for m, r in locked])))
        e_a = float(np.mean([abs(m.B_mm - r.B_model_mm) for m, r in locked]))
    else:
        e_theta = e_a = float("nan")
    lock_pct = 100.0 * sum(m.locked for m in measurements) / max(1, len(measurements))
    return Evaluation(trials=rows, E_theta_deg=e_theta, E_a_mm=e_a, lock_pct=lock_pct)
