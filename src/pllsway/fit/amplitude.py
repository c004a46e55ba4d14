"""The amplitude model of eq. 23, fitted so that it stays physical over the trials' range.

G(A, omega) = A_q + g1 A + g2 (omega - omega_q) + g3 A (omega - omega_q) is the model's CoP
amplitude, mm. Fitted freely to four or five trial amplitudes B_i it can blow up: when A
and omega - omega_q are nearly collinear over the trials the normal equations are
ill-conditioned, and noisy B_i give A_q of tens of mm balanced by g in the hundreds, a model
nothing like the subject. So (`fit_amplitude_model`):

* the columns of eq. 23 are scaled to unit norm and their condition number is checked:
  above `AMPLITUDE_COND_LIMIT` the trials cannot separate the terms and the model is
  undetermined (None, with a warning);
* the fit is bounded (scipy.optimize.lsq_linear): A_q in [0, `A_Q_MAX_MM`], and no term may
  move G by more than `TERM_LIMIT` times the largest measured B over the trials' range;
  a fit that ends on such a bound is said to;
* G is checked at the corners of the trials' (A, omega) box (`check_gain_domain`): negative
  there, the model's phase flips by 180 deg.

Method "paper" keeps its own eq. 24-26 (`pllsway.fit.paper.gain_coefficients`), checked by
`check_gain_domain` too.
"""

from __future__ import annotations

import numpy as np

from ..model.pll import amplitude_gain

__all__ = ["fit_amplitude_model", "check_gain_domain", "AMPLITUDE_COND_LIMIT", "TERM_LIMIT",
           "A_Q_MAX_MM"]

#: Condition number (unit-norm columns) above which eq. 23 is undetermined: a relative error
#: of 1 % in B then moves the coefficients by up to 100 % of their scale.
AMPLITUDE_COND_LIMIT = 100.0

#: Largest swing of G, over the trials' range, that one term of eq. 23 may give, as a
#: multiple of the largest measured B.
TERM_LIMIT = 2.0

#: Upper bound of A_q, mm: the plausible range's (`pllsway.parameters`).
A_Q_MAX_MM = 10.0


def _bounds(A, dw, B, with_intercept: bool):
    scale = TERM_LIMIT * max(float(np.max(B)), 1e-9)
    spans = [np.max(np.abs(A)), np.max(np.abs(dw)), np.max(np.abs(A * dw))]
    hi = [scale / max(s, 1e-12) for s in spans]
    lo = [-h for h in hi]
    if with_intercept:
        return [0.0] + lo, [A_Q_MAX_MM] + hi
    return lo, hi


def fit_amplitude_model(A, dw, B, *, A_q=None):
    """A_q and g of eq. 23 by bounded least squares, or (A_q, None) when undetermined.

    Parameters
    ----------
    A : array_like
        Platform amplitudes of the locked trials, mm (deg for a tilt).
    dw : array_like
        omega_i - omega_q, rad/s.
    B : array_like
        Measured CoP amplitudes, mm.
    A_q : float, optional
        QS oscillator amplitude from elsewhere (the quiet trial), mm; None fits it as the
        intercept.

    Returns
    -------
    A_q : float or None
        The fitted intercept, or `A_q` as given.
    g : tuple of 3 float or None
        None when undetermined.
    warnings : list of str
        Why g is undetermined, or that a bound is active.
    """
    A, dw, B = (np.asarray(x, float) for x in (A, dw, B))
    cols = [A, dw, A * dw]
    if A_q is None:
        cols = [np.ones_like(A)] + cols
    D = np.column_stack(cols)
    target = B if A_q is None else B - A_q
    norms = np.linalg.norm(D, axis=0)
    if D.shape[0] < D.shape[1] or np.any(norms == 0):
        return A_q, None, [f"g undetermined: eq. 23 has {D.shape[1]} coefficients for "
                           f"{D.shape[0]} locked trial(s)"]
    cond = float(np.linalg.cond(D / norms))
    if not cond <= AMPLITUDE_COND_LIMIT:
        return A_q, None, [
            f"g undetermined: the trials' amplitudes and frequencies do not separate the "
            f"terms of eq. 23 (condition number {cond:.3g} > {AMPLITUDE_COND_LIMIT:g}); "
            f"model amplitudes are not given"]
    lo, hi = _bounds(A, dw, B, A_q is None)
    from scipy.optimize import lsq_linear  # slow to import: only when used

    sol = lsq_linear(D, target, bounds=(lo, hi))
    x = sol.x
    warnings = []
    if np.any(sol.active_mask != 0):
        warnings.append("the amplitude model (eq. 23) ends on a bound of its physical range "
                        "(A_q >= 0, or a term swinging G by more than "
                        f"{TERM_LIMIT:g} x the largest B): its amplitudes are uncertain")
    if A_q is None:
        return float(x[0]), tuple(float(c) for c in x[1:]), warnings
    return A_q, tuple(float(c) for c in x), warnings


def check_gain_domain(g, A_q, w_q, trials) -> list:
    """The warning when G (eq. 23) is negative at a corner of the trials' (A, omega) box.

    Parameters
    ----------
    g : tuple of 3 float
    A_q : float
        mm.
    w_q : float
        rad/s.
    trials : list of TrialMeasurement

    Returns
    -------
    list of str
        The warning, or none.
    """
    A = np.array([t.A_platform for t in trials])
    w = np.array([t.omega for t in trials])
    corners = [(a, x) for a in (A.min(), A.max()) for x in (w.min(), w.max())]
    vals = [float(amplitude_gain(A_q, g, a, x - w_q)) for a, x in corners]
    worst = int(np.argmin(vals))
    if vals[worst] >= 0:
        return []
    a, x = corners[worst]
    return [f"amplitude gain G (eq. 23) is negative ({vals[worst]:.3g} mm) inside the trials' "
            f"domain, at A = {a:.3g} mm, f = {x / (2 * np.pi):.3g} Hz: the model's phase "
            f"flips by 180 deg there"]
