"""Per-trial measurement: platform and CoP sinusoids, phase lock, phase shift, amplitude.

For each sinusoidal trial (paper, Results A):

1. the platform's frequency f_i, amplitude A_i and phase phi_i by extraction (eq. 7-9),
   searched over a wide band;
2. the CoP's frequency Omega_i and peak correlation rho_max by extraction over the CoP band;
3. phase lock when |f_i - Omega_i| < fs / (2 P) and rho_max > 0.2 (P samples in the trial);
   both thresholds are options;
4. the CoP's phase psi_i and amplitude B_i measured at the platform frequency (eq. 8-9 with
   omega = omega_i), and the phase shift theta_i = psi_i - phi_i - 90 deg wrapped to
   (-180, 180] deg (docs/conventions.md: with no delay the PLL's response to
   A sin(omega_q t) is cos(omega_q t), theta = 0).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._checks import as_signal, check_fs
from .._phase import ls_phase_shift, phase_shift
from .._threads import one_blas_thread
from ..defaults import DEFAULT_COP_BAND_HZ, DEFAULT_PLATFORM_BAND_HZ
from ..errors import PllswayInputError
from ..signal.sinusoids import Sinusoid, extract_sinusoid
from .lock import LockCriterion

__all__ = ["TrialMeasurement", "measure_trial"]


@dataclass(frozen=True)
class TrialMeasurement:
    """What the data of one trial say (one row of trials.csv, data part).

    Attributes
    ----------
    name : str
        Trial name (from ``trial_<name>.csv``).
    fs : float
        Sampling rate, Hz.
    n : int
        Samples in the trial.
    f_platform_hz, A_platform, phi_platform_rad : float
        Platform sinusoid: frequency (Hz), amplitude (mm, or deg for a tilting platform:
        trials.csv calls it ``A_platform_mm`` or ``A_platform_deg``), phase (rad).
    rho_platform : float
        Platform's rho_max (about 0.99 with a start-up transient).
    f_cop_hz, rho_max : float
        CoP frequency (Hz) and peak correlation from the CoP's own search (NaN when
        measured without it, ``measure_trial(cop_search=False)``).
    locked : bool
        Paper's lock criterion (False without the CoP's search; the fit then sets it: the
        lock test's decision, or in a bootstrap replicate the data's).
    psi_cop_rad : float
        CoP phase at the platform frequency, rad.
    B_mm : float
        CoP amplitude at the platform frequency, mm.
    theta_rad : float
        Phase shift theta, rad (from the lags of eq. 8: quantised to 2 pi f / fs).
    theta_ls_rad : float
        The same phase shift from least squares at the platform frequency (continuous in
        the data: an optimiser would see a step function in theta_rad).
    lock_p : float
        Lock p-value (`pllsway.fit.lock`), NaN until computed.
    """

    name: str
    fs: float
    n: int
    f_platform_hz: float
    A_platform: float
    phi_platform_rad: float
    rho_platform: float
    f_cop_hz: float
    rho_max: float
    locked: bool
    psi_cop_rad: float
    B_mm: float
    theta_rad: float
    theta_ls_rad: float = float("nan")
    lock_p: float = float("nan")

    @property
    def theta_deg(self) -> float:
        """Phase shift, deg."""
        return float(np.degrees(self.theta_rad))

    @property
    def omega(self) -> float:
        """Platform angular frequency omega_i, rad/s."""
        return 2 * np.pi * self.f_platform_hz

    def to_dict(self) -> dict:
        """Plain-Python dictionary (theta also in deg)."""
        d = asdict(self)
        d["theta_deg"] = self.theta_deg
        return d


@one_blas_thread
def measure_trial(platform, cop, fs, *, name: str = "", cop_band=DEFAULT_COP_BAND_HZ,
                  platform_band=DEFAULT_PLATFORM_BAND_HZ, lock: LockCriterion | None = None,
                  precision: float = 1e-4, platform_sinusoid: Sinusoid | None = None,
                  cop_search: bool = True) -> TrialMeasurement:
    """Measure one sinusoidal trial as in the paper's Results A.

    Parameters
    ----------
    platform : array_like, shape (P,)
        Platform displacement, mm (deg for tilt).
    cop : array_like, shape (P,)
        AP centre of pressure, mm, on the same clock.
    fs : float
        Sampling rate, Hz.
    name : str, optional
        Trial name carried into the result.
    cop_band, platform_band : (float, float), optional
        Search bands for the CoP and the platform, Hz.
    lock : LockCriterion, optional
        Lock thresholds (default: the paper's).
    precision : float, optional
        Frequency precision of the searches, Hz.
    platform_sinusoid : Sinusoid, optional
        The platform's extraction when already known (a bootstrap replicate re-uses it).
    cop_search : bool, optional
        Search the CoP band for its own frequency (default), which the lock decision needs.
        False leaves f_cop_hz and rho_max NaN and locked False, for a caller that decides
        locks itself (a bootstrap replicate keeps the data's) and saves about three
        quarters of the CoP's measurement.

    Returns
    -------
    TrialMeasurement
    """
    fs = check_fs(fs)
    platform = as_signal(platform, "platform", min_length=4)
    cop = as_signal(cop, "cop", min_length=4)
    if platform.size != cop.size:
        raise PllswayInputError(
            f"platform ({platform.size} samples) and cop ({cop.size}) differ in length")
    lock = lock or LockCriterion()
    plat: Sinusoid = platform_sinusoid or extract_sinusoid(platform, fs, band=platform_band,
                                                           precision=precision)
    f_cop = rho_max = float("nan")
    locked = False
    if cop_search:
        search: Sinusoid = extract_sinusoid(cop, fs, band=cop_band, precision=precision)
        f_cop, rho_max = search.freq, search.rho
        locked = lock.is_locked(plat.freq, f_cop, rho_max, fs, cop.size)
    at = extract_sinusoid(cop, fs, at=plat.freq)
    return TrialMeasurement(
        name=name, fs=fs, n=int(cop.size), f_platform_hz=plat.freq,
        A_platform=plat.amplitude, phi_platform_rad=plat.phase, rho_platform=plat.rho,
        f_cop_hz=f_cop, rho_max=rho_max, locked=locked, psi_cop_rad=at.phase,
        B_mm=at.amplitude, theta_rad=phase_shift(at.phase, plat.phase),
        theta_ls_rad=ls_phase_shift(cop, platform, fs, plat.freq),
    )
