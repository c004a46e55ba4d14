"""Which reported values are not to be taken at face value, and why.

A model parameter of Table I (`pllsway.parameters`, ``in_table`` and kind "model") is
flagged when the fit ended on a bound, when the design determines it poorly (a 1 deg phase
error moves it beyond the limits of `pllsway.fit.nls`: it trades off with another), when it
lies outside its plausible range (`pllsway.parameters.plausible_range`), or when the
subject's model is "inadequate" or could not be judged ("undetermined", `pllsway.fit.adequacy`;
a model the design cannot tell from a linear system, "indistinguishable", keeps its values,
with a warning). A flagged value is marked wherever it is shown and is left out of
the cohort's mean and standard deviation (`pllsway.study.table`). Values whose basis is the
design are marked too, but they are what the method defines, so they stay in the mean.
"""

from __future__ import annotations

from ..parameters import PARAMETERS, parameter, plausible_range
from .adequacy import KEPT_VERDICTS

__all__ = ["flag_values", "flag_fit_measures", "FLAG_KINDS", "flag_warnings"]

#: Kinds of flag, in model.json's ``flagged`` entries: the model parameters' (`flag_values`),
#: then those of the fit measures E_theta and E_a only (`flag_fit_measures`).
FLAG_KINDS = ("bound", "tradeoff", "range", "adequacy", "dof", "interval")

#: The fit measures of Table I, with the model parameters their error is an error of.
FIT_MEASURES = ("E_theta_deg", "E_a_mm")


def _flagged_keys():
    return [p.key for p in PARAMETERS if p.in_table and p.kind == "model"]


def flag_values(values: dict, basis: dict, verdict: str | None,
                platform_unit: str = "mm", weak=()) -> dict:
    """Flags of a subject's Table I parameters: ``{key: {"kind": ..., "reason": ...}}``.

    Parameters
    ----------
    values : dict
        Parameter values by key (None: undetermined, never flagged: it is not a number).
    basis : dict
        What determined each (`pllsway.fit.provenance`).
    verdict : str or None
        The subject's adequacy verdict (None: not assessed, no adequacy flag).
    platform_unit : str, optional
        "mm" or "deg" (ranges per mm of platform do not apply to a tilt).
    weak : sequence of str, optional
        Keys the design determines poorly (``details["weakly_determined"]`` of "nls").

    Returns
    -------
    dict
        One entry per flagged key; the first reason that applies, in `FLAG_KINDS` order.

    Examples
    --------
    >>> flag_values({"tau_d_s": 2.1}, {"tau_d_s": "data"}, "adequate")["tau_d_s"]["kind"]
    'range'
    """
    out = {}
    for key in _flagged_keys():
        v = values.get(key)
        if v is None:
            continue
        unit = parameter(key).unit.replace("per mm", f"per {platform_unit}")
        rng = plausible_range(key, platform_unit)
        if basis.get(key) == "bound":
            out[key] = {"kind": "bound", "reason": f"{key} = {v:.4g} {unit} is on a bound of "
                                                   f"the fit, not determined by the data"}
        elif key in weak:
            out[key] = {"kind": "tradeoff", "reason": (
                f"{key} = {v:.4g} {unit} trades off with another parameter on this design "
                f"(a 1 deg phase error moves it beyond the recovery limits)")}
        elif rng is not None and not rng[0] <= v <= rng[1]:
            out[key] = {"kind": "range", "reason": (
                f"{key} = {v:.4g} {unit} lies outside the plausible range "
                f"{rng[0]:g}-{rng[1]:g} {unit} (docs/trust.md)")}
        elif verdict is not None and verdict not in KEPT_VERDICTS:
            out[key] = {"kind": "adequacy", "reason": (
                f"{key}: the model's adequacy is {verdict}, so its parameters are not shown "
                f"to describe this subject")}
    return out


def flag_fit_measures(values: dict, verdict: str | None, dof: dict, intervals: dict,
                      phase_basis: dict) -> dict:
    """Flags of a subject's fit measures E_theta and E_a (eq. 27-28), as `flag_values`'.

    A fit measure is the error of a model, so it is only worth averaging where the model is:
    it is flagged (first that applies) when the model is not kept by its adequacy verdict
    ("adequacy"), when every free phase parameter of the model sits on a bound ("bound": the
    data did not fit the model whose error it is), when the fit left no residual degree of
    freedom ("dof": as many parameters as locked trials, so the model passes through the data
    and the error is 0 by construction), or when it lies above its bootstrap interval
    ("interval": the replicates, simulated from the model, miss by less than the data do, a
    lack of fit the model's noise does not explain). An error below its interval is kept: the
    model fits better than its noise model predicts, which says the noise model overstates
    the noise (`pllsway.fit.bootstrap.interval_remarks` says so), not that the error is
    wrong.

    Parameters
    ----------
    values : dict
        ``E_theta_deg``, ``E_a_mm`` (None: undetermined, never flagged).
    verdict : str or None
        The adequacy verdict (None: not assessed).
    dof : dict
        Residual degrees of freedom of each measure's fit (locked trials minus the phase
        parameters for E_theta, minus the amplitude coefficients of eq. 23 for E_a).
    intervals : dict
        Bootstrap intervals ``(lower, upper)`` by key (missing or None: none).
    phase_basis : dict
        Basis of the model's phase parameters tau_d_s, f_q_hz, A_f.

    Examples
    --------
    >>> flag_fit_measures({"E_theta_deg": 0.0}, "undetermined", {"E_theta_deg": 0}, {},
    ...                   {"tau_d_s": "data"})["E_theta_deg"]["kind"]
    'adequacy'
    """
    fitted = [b for b in phase_basis.values() if b in ("data", "bound")]
    all_bound = bool(fitted) and all(b == "bound" for b in fitted)
    out = {}
    for key in FIT_MEASURES:
        v = values.get(key)
        if v is None:
            continue
        iv = intervals.get(key)
        if verdict is not None and verdict not in KEPT_VERDICTS:
            why = (f"the model's adequacy is {verdict}: the error of a model not shown to "
                   f"describe the subject", "adequacy")
        elif all_bound:
            why = ("every fitted phase parameter of the model is on a bound: the error of a "
                   "model the data did not fit", "bound")
        elif dof.get(key) is not None and dof[key] <= 0:
            why = (f"{dof[key]} residual degrees of freedom: the model has as many parameters "
                   f"as locked trials, so it passes through them", "dof")
        elif iv is not None and v > iv[1]:
            why = (f"it lies above its bootstrap interval [{iv[0]:.4g}, {iv[1]:.4g}]: the data "
                   f"miss the model by more than the model's own noise explains", "interval")
        else:
            continue
        out[key] = {"kind": why[1], "reason": f"{key} = {v:.4g}: {why[0]}"}
    return out


def flag_warnings(flags: dict, adequacy=None) -> list:
    """Warnings of the flags: one per value flagged for its range or a bound, naming the
    parameter, and one for an adequacy other than "adequate" (its verdict, its reason and
    the keys it flags)."""
    out = [f"{f['reason']}: flagged, left out of the cohort mean"
           for f in flags.values() if f["kind"] != "adequacy"]
    if adequacy is not None and adequacy.verdict != "adequate":
        keys = [k for k, f in flags.items() if f["kind"] == "adequacy"]
        tail = (f"; {', '.join(keys)} flagged, left out of the cohort mean" if keys else "")
        out.append(f"adequacy {adequacy.verdict}: {adequacy.reason}{tail}")
    return out
