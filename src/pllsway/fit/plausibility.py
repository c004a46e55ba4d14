"""Which reported values are not to be taken at face value, and why.

A model parameter of Table I (`pllsway.parameters`, ``in_table`` and kind "model") is
flagged when the fit ended on a bound, when the design determines it poorly (a 1 deg phase
error moves it beyond the limits of `pllsway.fit.nls`: it trades off with another), when it
lies outside its plausible range (`pllsway.parameters.plausible_range`), or when the
subject's model is not "adequate"
(`pllsway.fit.adequacy`). A flagged value is marked wherever it is shown and is left out of
the cohort's mean and standard deviation (`pllsway.study.table`). Values whose basis is the
design are marked too, but they are what the method defines, so they stay in the mean.
"""

from __future__ import annotations

from ..parameters import PARAMETERS, parameter, plausible_range

__all__ = ["flag_values", "FLAG_KINDS", "flag_warnings"]

#: Kinds of flag, in model.json's ``flagged`` entries.
FLAG_KINDS = ("bound", "tradeoff", "range", "adequacy")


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
        elif verdict is not None and verdict != "adequate":
            out[key] = {"kind": "adequacy", "reason": (
                f"{key}: the model's adequacy is {verdict}, so its parameters are not shown "
                f"to describe this subject")}
    return out


def flag_warnings(flags: dict, adequacy=None) -> list:
    """Warnings of the flags: one per value flagged for its range or a bound, naming the
    parameter, and one for the adequacy (its verdict, its reason and the keys it flags)."""
    out = [f"{f['reason']}: flagged, left out of the cohort mean"
           for f in flags.values() if f["kind"] != "adequacy"]
    if adequacy is not None and adequacy.verdict != "adequate":
        keys = [k for k, f in flags.items() if f["kind"] == "adequacy"]
        tail = (f"; {', '.join(keys)} flagged, left out of the cohort mean" if keys else "")
        out.append(f"adequacy {adequacy.verdict}: {adequacy.reason}{tail}")
    return out
