"""Identification of a subject's PLL model, method "paper" (eq. 17-26).

The chain, applied to the phase-locked trials only (the phase shift theta_i "only has
meaning when the frequencies match", Results A):

* tau_f = max 1 / (2 omega_i)                                               (eq. 17)
* tau_d = -(theta . w) / (w . w), w the platform frequencies in rad/s       (eq. 21; the
  minus sign is missing in print, docs/conventions.md: a lagging response gives tau_d > 0)
* residual phases Delta theta_i = theta_i + omega_i tau_d, the line p1 omega + p2 through
  them, omega_q = -p2 / p1                                                  (eq. 22)
* alpha_M = max |omega_i - omega_q| / max(A_i, 0.2 mm), A_f = 2 alpha_M / sin(theta_M),
  theta_M = pi / 4                                                          (eq. 18-19)
* A_q, phi_q from the quiet trial at omega_q                                (eq. 8-9)
* g by least squares on D g = b                                             (eq. 24-26)
* AR noise by Yule-Walker on the quiet residual d = y - x_q                 (eq. 3-4)

A quantity the data cannot determine (too few locked trials: tau_d needs 1, the residual
line 2 trials at distinct frequencies, g 3; no quiet trial for A_q) is left as None with a
warning; it is never replaced by a number that looks fine.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._threads import one_blas_thread
from ..defaults import DEFAULT_MAX_AR_ORDER
from ..errors import PllswayInputError
from ..model.pll import PLLModel
from ..options import check_part
from ..parameters import model_keys
from ..signal.noise import ARNoise
from .amplitude import check_gain_domain
from .measure import TrialMeasurement
from .provenance import paper_basis
from .quiet import qs_oscillator, residual_noise

__all__ = ["Identification", "identify_paper", "PaperOptions", "gain_coefficients",
           "undetermined"]


@dataclass(frozen=True)
class PaperOptions:
    """Options of the paper's identification.

    Attributes
    ----------
    theta_m_rad : float
        Design phase theta_M of eq. 19, rad (paper: pi/4, trials well inside hold-in).
    min_amplitude_mm : float
        Floor on A_i in eq. 18, mm (paper: 0.2 mm, limits the loop gain).
    """

    theta_m_rad: float = np.pi / 4
    min_amplitude_mm: float = 0.2

    def __post_init__(self):
        check_part(self, "paper")
        if not 0 < self.theta_m_rad < np.pi / 2:  # eq. 19: a phase inside the hold-in range
            raise PllswayInputError(f"theta_m_rad={self.theta_m_rad:g} must lie in (0, pi/2)",
                                    parameter="theta_m_rad")
        if not self.min_amplitude_mm > 0:
            raise PllswayInputError(f"min_amplitude_mm={self.min_amplitude_mm:g} must be > 0",
                                    parameter="min_amplitude_mm")


@dataclass(frozen=True)
class Identification:
    """Parameters identified for one subject; None where the data do not determine one.

    Attributes
    ----------
    method : str
        Identification method ("paper").
    tau_d_s, f_q_hz, A_q_mm, phi_q_rad, tau_f_s, A_f : float or None
        Model parameters (units as in `PLLModel`).
    g : tuple of 3 float or None
        Amplitude-gain coefficients of eq. 23.
    noise : ARNoise or None
        Quiet-standing noise model.
    n_trials, n_locked : int
        Trials given and trials phase locked.
    warnings : list of str
        Plain-language reasons a quantity is missing or doubtful.
    details : dict
        Intermediate values (p1, p2, alpha_M, quiet-trial rho and SNR, ...).
    basis, basis_reason : dict
        What determined each parameter (`pllsway.fit.provenance.BASES`) and why, by key.
    """

    method: str
    tau_d_s: float | None
    f_q_hz: float | None
    A_q_mm: float | None
    phi_q_rad: float | None
    tau_f_s: float | None
    A_f: float | None
    g: tuple | None
    noise: ARNoise | None
    n_trials: int
    n_locked: int
    warnings: list = field(default_factory=list)
    details: dict = field(default_factory=dict)
    basis: dict = field(default_factory=dict)
    basis_reason: dict = field(default_factory=dict)

    @property
    def model(self) -> PLLModel | None:
        """The simulatable PLL model, or None when a loop parameter is undetermined.

        g may be None (amplitude undetermined): the model's phase is still defined.
        A missing A_q (no quiet trial) is taken as 0 for simulation only when g is None.
        """
        tau_d, f_q, tau_f, a_f = self.tau_d_s, self.f_q_hz, self.tau_f_s, self.A_f
        if tau_d is None or f_q is None or tau_f is None or a_f is None:
            return None
        if tau_d < 0 or a_f <= 0 or f_q <= 0:
            return None
        noise = self.noise
        return PLLModel(
            tau_d_s=tau_d, f_q_hz=f_q,
            A_q_mm=self.A_q_mm if self.A_q_mm is not None else 0.0,
            phi_q_rad=self.phi_q_rad if self.phi_q_rad is not None else 0.0,
            tau_f_s=tau_f, A_f=a_f,
            g=self.g if self.A_q_mm is not None else None,
            ar_coeffs=noise.coeffs if noise else (),
            ar_sigma2_mm2=noise.sigma2_mm2 if noise else 0.0,
        )


def undetermined() -> dict:
    """Every parameter of an `Identification` (`pllsway.parameters`) and the noise, as None."""
    return {**dict.fromkeys(model_keys()), "noise": None}


def _delay(theta, w):
    """Least-squares delay of eq. 21, -(theta . w) / (w . w) (sign: docs/conventions.md)."""
    return float(-(theta @ w) / (w @ w))


def _residual_line(theta, w, tau_d) -> tuple[float | None, list, dict]:
    """omega_q = -p2 / p1 from the residual-phase line (eq. 22), or None: (omega_q in rad/s,
    the warnings, the details p1_s and p2_rad)."""
    if np.unique(np.round(w, 9)).size < 2:
        return None, [
            f"F_q undetermined: the residual-phase line (eq. 22) needs locked trials at two "
            f"or more frequencies, got {w.size} locked trial(s) at "
            f"{np.unique(np.round(w, 9)).size} frequency"], {}
    dtheta = theta + w * tau_d
    p1, p2 = np.polyfit(w, dtheta, 1)
    details = {"p1_s": float(p1), "p2_rad": float(p2)}
    if p1 >= 0:
        return None, [
            f"non-physical residual-phase slope p1 = {p1:.4g} s >= 0 (eq. 22): the PLL "
            f"predicts a phase that falls with frequency; F_q undetermined"], details
    w_q = -p2 / p1
    if w_q <= 0:
        return None, [f"residual-phase line crosses zero at omega = {w_q:.4g} rad/s <= 0: "
                      f"F_q undetermined"], details
    return float(w_q), [], details


def gain_coefficients(locked, A_q, w_q) -> tuple[tuple | None, list]:
    """g of eq. 24-26 by least squares, or None when under-determined.

    Parameters
    ----------
    locked : list of TrialMeasurement
        The locked trials.
    A_q : float
        QS oscillator amplitude, mm.
    w_q : float
        QS oscillator angular frequency, rad/s.

    Returns
    -------
    g : tuple of 3 float or None
    warnings : list of str
        Why g is undetermined: D (eq. 24) has rank below 3.
    """
    A = np.array([t.A_platform for t in locked])
    dw = np.array([t.omega for t in locked]) - w_q
    D = np.column_stack([A, dw, A * dw])
    b = np.array([t.B_mm for t in locked]) - A_q
    rank = int(np.linalg.matrix_rank(D)) if D.size else 0
    if rank < 3:
        return None, [
            f"g undetermined: eq. 24-26 need 3 independent locked trials, the matrix D has "
            f"rank {rank} ({len(locked)} locked trial(s)); model amplitudes are not given"]
    g, *_ = np.linalg.lstsq(D, b, rcond=None)
    return tuple(float(x) for x in g), []


def _ripple_check(locked, tau_f, A_f) -> tuple[list, dict]:
    """The warning when the 2 omega ripple modulates the oscillator phase by more than 1 rad,
    and the largest modulation (details ``max_ripple_phase_rad``)."""
    worst = 0.0
    for t in locked:
        two_w = 2 * t.omega
        worst = max(worst, (t.A_platform * A_f / 2) / abs(1 + 1j * two_w * tau_f) / two_w)
    details = {"max_ripple_phase_rad": float(worst)}
    if worst <= 1.0:
        return [], details
    return [f"large loop gain: the 2 omega ripple modulates the oscillator phase by up to "
            f"{worst:.2g} rad (A_f = {A_f:.3g}); the model's CoP is far from a sinusoid and "
            f"may not lock on its own trials"], details


def _quiet_oscillator(quiet, fs, f_q, noise_order) -> tuple[tuple, list, dict]:
    """A_q, phi_q at f_q (eq. 8-9) and the AR model of the residual (eq. 3-4), or three
    None: ((A_q, phi_q, noise), the warnings, the details)."""
    s, warnings, details = qs_oscillator(quiet, fs, f_q)
    if s is None:
        return (None, None, None), warnings, details
    return (s.amplitude, s.phase, residual_noise(quiet, s, **noise_order)), warnings, details


@one_blas_thread
def identify_paper(trials: list[TrialMeasurement], quiet=None, fs=None, *,
                   options: PaperOptions | None = None, ar_order="aic",
                   max_ar_order: int = DEFAULT_MAX_AR_ORDER,
                   ar_method: str = "yule-walker") -> Identification:
    """Identify a PLL model by the paper's chain (eq. 17-26).

    Parameters
    ----------
    trials : list of TrialMeasurement
        The subject's measured trials; only the locked ones are used.
    quiet : ndarray, optional
        Quiet-standing CoP, mm. Without it A_q, phi_q, g and the noise stay undetermined.
    fs : float, optional
        Sampling rate of `quiet`, Hz (required with `quiet`).
    options : PaperOptions, optional
    ar_order : int or "aic", optional
        AR order of the noise model, or AIC selection up to `max_ar_order`.
    max_ar_order : int, optional
        Bound of the order search.
    ar_method : {"yule-walker", "burg"}, optional
        Estimator of the noise model (the paper's Yule-Walker by default).

    Returns
    -------
    Identification
    """
    options = options or PaperOptions()
    warnings: list[str] = []
    details: dict = {"theta_m_rad": float(options.theta_m_rad),
                     "min_amplitude_mm": float(options.min_amplitude_mm)}
    locked = [t for t in trials if t.locked]
    out = undetermined()
    if quiet is not None and fs is None:
        raise PllswayInputError("fs is required with a quiet-standing record")
    if not locked:
        warnings.append(f"no trial is phase locked (0 of {len(trials)}): no parameter of "
                        f"the loop can be identified")
        basis, reasons = paper_basis(out, details, [])
        return Identification("paper", n_trials=len(trials), n_locked=0, warnings=warnings,
                              details=details, basis=basis, basis_reason=reasons, **out)
    w = np.array([t.omega for t in locked])
    theta = np.array([t.theta_rad for t in locked])
    out["tau_f_s"] = float(np.max(1 / (2 * w)))
    out["tau_d_s"] = _delay(theta, w)
    if out["tau_d_s"] < 0:
        warnings.append(f"negative delay tau_d = {out['tau_d_s']:.3g} s: the response leads "
                        f"the platform on average; not a physical propagation delay")
    w_q, said, found = _residual_line(theta, w, out["tau_d_s"])
    warnings += said
    details.update(found)
    if w_q is not None:
        out["f_q_hz"] = w_q / (2 * np.pi)
        A = np.maximum([t.A_platform for t in locked], options.min_amplitude_mm)
        alpha_m = float(np.max(np.abs(w - w_q) / A))
        details["alpha_M"] = alpha_m
        if alpha_m > 0:
            out["A_f"] = 2 * alpha_m / np.sin(options.theta_m_rad)
            said, found = _ripple_check(locked, out["tau_f_s"], out["A_f"])
            warnings += said
            details.update(found)
        if quiet is None:
            warnings.append("no quiet-standing trial: A_q, phi_q, g and the noise model are "
                            "undetermined")
        else:
            (out["A_q_mm"], out["phi_q_rad"], out["noise"]), said, found = _quiet_oscillator(
                np.asarray(quiet, float), fs, out["f_q_hz"],
                {"ar_order": ar_order, "max_ar_order": max_ar_order, "ar_method": ar_method})
            warnings += said
            details.update(found)
        if out["A_q_mm"] is not None:
            out["g"], said = gain_coefficients(locked, out["A_q_mm"], w_q)
            warnings += said
            if out["g"] is not None:
                warnings += check_gain_domain(out["g"], out["A_q_mm"], w_q, trials)
    basis, reasons = paper_basis(out, details, w / (2 * np.pi))
    return Identification("paper", n_trials=len(trials), n_locked=len(locked),
                          warnings=warnings, details=details, basis=basis,
                          basis_reason=reasons, **out)
