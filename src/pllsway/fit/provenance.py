"""What determined each parameter: the data, the stimulus design, the quiet trial, the user.

model.json's ``basis`` gives, for every parameter of `pllsway.parameters.model_keys`, one of
`BASES`, and ``basis_reason`` one sentence each.

The paper's F_q is an identity of the design. tau_d of eq. 21 is the least-squares line
through the origin of the phases theta_i against the frequencies w_i, so the residual
d_i = theta_i + w_i tau_d is orthogonal to w: sum w_i d_i = 0. The least-squares line
d = p1 w + p2 of eq. 22 satisfies sum d_i = p1 sum w_i + n p2 and
sum w_i d_i = p1 sum w_i^2 + p2 sum w_i = 0, so it crosses zero at

    w_q = -p2 / p1 = sum(w_i^2) / sum(w_i)

over the locked trials, whatever the phases are (`design_identity_hz`); only the sign of
p1 (which decides whether F_q is given at all) depends on them. A_f (eq. 18-19) and T_f
(eq. 17) are then functions of the platform frequencies and amplitudes alone.
"""

from __future__ import annotations

import numpy as np

from ..parameters import model_keys

__all__ = ["BASES", "design_identity_hz", "paper_basis", "nls_basis"]

#: The values of model.json's ``basis`` (None: undetermined).
BASES = ("data", "design", "quiet", "fixed", "bound", None)


def design_identity_hz(f_hz) -> float:
    """The F_q that eq. 21-22 give for trials at frequencies `f_hz`, whatever their phases.

    Parameters
    ----------
    f_hz : array_like
        Platform frequencies of the locked trials, Hz.

    Returns
    -------
    float
        sum(f_i^2) / sum(f_i), Hz (the identity of the module docstring, in Hz).

    Examples
    --------
    >>> round(design_identity_hz([0.1, 0.2, 0.4]), 4)
    0.3
    """
    f = np.asarray(f_hz, float)
    return float(np.sum(f * f) / np.sum(f))


def _undetermined(values: dict, reasons: dict, basis: dict, why=None) -> None:
    """Basis None for the undetermined values, whose reason is `why`'s (the fit's own) or a
    pointer to the warnings: never the sentence of how it would have been computed."""
    why = why or {}
    for key in model_keys():
        if values.get(key) is None:
            basis[key] = None
            reasons[key] = why.get(key, "undetermined: see the warnings")


def paper_basis(values: dict, details: dict, locked_f_hz) -> tuple[dict, dict]:
    """``basis`` and ``basis_reason`` of a method "paper" identification.

    Parameters
    ----------
    values : dict
        The identification's parameters by key (None: undetermined).
    details : dict
        Its details (``A_q_source`` is not used by this method).
    locked_f_hz : array_like
        Platform frequencies of the locked trials, Hz.

    Returns
    -------
    (dict, dict)
    """
    f = np.asarray(locked_f_hz, float)
    basis = {"tau_d_s": "data", "f_q_hz": "design", "A_f": "design", "tau_f_s": "design",
             "A_q_mm": "quiet", "phi_q_rad": "quiet", "g": "data"}
    identity = design_identity_hz(f) if f.size else float("nan")
    reasons = {
        "tau_d_s": "eq. 21: the least-squares delay of the locked trials' phase shifts",
        "f_q_hz": (f"eq. 22 crosses zero at sum(f^2)/sum(f) = {identity:.4g} Hz of the locked "
                   f"trials' platform frequencies whatever the phases (only the sign of p1 "
                   f"came from them): a property of the stimulus set, not of the subject"),
        "A_f": "eq. 18-19: from the platform frequencies and amplitudes and the design F_q",
        "tau_f_s": "eq. 17: 1 / (2 omega) at the lowest locked platform frequency",
        "A_q_mm": "eq. 8-9: the quiet-standing trial's sinusoid at the design F_q",
        "phi_q_rad": "eq. 8-9: the quiet-standing trial's sinusoid at the design F_q",
        "g": "eq. 24-26: least squares on the locked trials' CoP amplitudes",
    }
    _undetermined(values, reasons, basis)
    return basis, reasons


def nls_basis(values: dict, details: dict, fixed: dict) -> tuple[dict, dict]:
    """``basis`` and ``basis_reason`` of a method "nls" identification.

    Parameters
    ----------
    values : dict
        The identification's parameters by key (None: undetermined).
    details : dict
        Its details: ``at_bounds`` ({key: "lower" | "upper"}), ``undetermined_reasons``
        ({key: sentence}), ``A_q_source``, ``refine``.
    fixed : dict
        Parameters the user held (`pllsway.fit.nls.NLSOptions.fixed`).

    Returns
    -------
    (dict, dict)
    """
    refined = bool(details.get("refine", {}).get("kept"))
    how = ("simulations of the full model fitted to" if refined else
           "eq. 15 fitted by least squares to")
    basis, reasons = {}, {}
    for key in ("tau_d_s", "f_q_hz", "A_f"):
        basis[key] = "data"
        reasons[key] = f"{how} the locked trials' phase shifts"
    basis["tau_f_s"] = "design"
    reasons["tau_f_s"] = ("eq. 17: 1 / (2 omega) at the lowest locked platform frequency "
                          "(steady-state phases do not depend on tau_f)")
    quiet_aq = details.get("A_q_source", "").startswith("quiet")
    basis["A_q_mm"] = "quiet" if quiet_aq else "data"
    reasons["A_q_mm"] = ("eq. 8-9: the quiet-standing trial's sinusoid at the fitted F_q"
                         if quiet_aq else "eq. 23's intercept fitted to the locked trials' "
                                          "CoP amplitudes")
    basis["phi_q_rad"] = "quiet"
    reasons["phi_q_rad"] = "eq. 8-9: the quiet-standing trial's sinusoid at the fitted F_q"
    basis["g"] = "data"
    reasons["g"] = "eq. 23 fitted to the locked trials' CoP amplitudes"
    for key, side in details.get("at_bounds", {}).items():
        basis[key] = "bound"
        reasons[key] = f"the fit ended on the {side} bound: the data do not determine it"
    for key in fixed:
        basis[key] = "fixed"
        reasons[key] = f"held at {float(fixed[key]):.4g} by the user"
    if basis.get("f_q_hz") == "bound":  # the quiet sinusoid at an F_q the data did not give
        for key in ("A_q_mm", "phi_q_rad"):
            if basis.get(key) == "quiet":
                basis[key] = "bound"
                reasons[key] = ("eq. 8-9: the quiet-standing trial's sinusoid at F_q, which "
                                "ended on a bound: not determined by the data")
    _undetermined(values, reasons, basis, details.get("undetermined_reasons"))
    return basis, reasons
