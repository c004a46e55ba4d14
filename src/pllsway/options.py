"""The options of a fit, described once: from this table derive the Python keywords of
`pllsway.fit_cohort` and `pllsway.fit_subject` (`OPTION_NAMES`), the keys under which
model.json records them (``options``, `pllsway.fit.subject.FitOptions.to_dict`) and the
flags of ``pllsway fit`` that set them (`pllsway.cli.options.FLAGS`). The fields of
`FitOptions` and of its parts are declared there, with their defaults and checks; a test
holds them and this table to the same names.

One option, one name: ``rho_threshold`` is the keyword, the field of
`pllsway.fit.lock.LockCriterion`, the flag ``--rho-threshold`` and model.json's
``lock_rho_threshold`` (the published key; docs/data-dictionary.md). The table is at the
bottom of the package, beside `pllsway.defaults`, so that the command line reads it without
importing the numerical code.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

__all__ = ["Option", "FIT_OPTIONS", "OPTION_NAMES", "option", "options_of", "check_option",
           "check_part"]


@dataclass(frozen=True)
class Option:
    """One option of a fit.

    Attributes
    ----------
    name : str
        The keyword (``fit_cohort(..., rho_threshold=0.3)``) and the field that holds it.
    part : str
        Where the field is: "" (`FitOptions` itself), "lock" (`LockCriterion`), "paper"
        (`PaperOptions`) or "nls" (`NLSOptions`).
    key : str
        Its key in model.json's ``options``; the options of "nls" are recorded in
        ``options.nls`` under their own names.
    flag : str or None
        The flag of ``pllsway fit`` that sets it (None: the Python API alone sets it).
    doc : str
        What it is, with its unit.
    kind : str
        What its value is, checked by `check_option` whichever way it comes in (keyword,
        flag, `FitOptions` itself), and how model.json writes it: "float" (finite), "int"
        (whole), "bool", "str" (or null), "band" (a list of two floats, Hz) or "value" (as
        it is; its part checks it).
    """

    name: str
    part: str
    key: str
    flag: str | None
    doc: str
    kind: str = "value"


#: Every option of a fit, in the order model.json records them.
FIT_OPTIONS = (
    Option("method", "", "method", "--method", "'paper' (eq. 17-26) or 'nls'", "str"),
    Option("cop_band", "", "cop_band_hz", "--cop-band", "CoP search band, Hz (lo, hi)",
           "band"),
    Option("platform_band", "", "platform_band_hz", None,
           "platform search band, Hz (lo, hi)", "band"),
    Option("rho_threshold", "lock", "lock_rho_threshold", "--rho-threshold",
           "lock: rho_max threshold", "float"),
    Option("freq_tolerance_factor", "lock", "lock_freq_tolerance_factor", None,
           "lock: frequency tolerance, in fs / P", "float"),
    Option("theta_m_rad", "paper", "theta_m_rad", None, "paper: theta_m of eq. 19, rad",
           "float"),
    Option("min_amplitude_mm", "paper", "min_amplitude_mm", None,
           "paper: smallest A in eq. 17-18, mm", "float"),
    Option("ar_order", "", "ar_order", "--ar-order", "AR order or 'aic'"),
    Option("max_ar_order", "", "max_ar_order", None, "bound of the AIC search", "int"),
    Option("ar_method", "", "ar_method", "--ar-method", "'yule-walker' or 'burg'", "str"),
    Option("precision", "", "precision_hz", None, "frequency precision, Hz", "float"),
    Option("steady_state_fraction", "", "steady_state_fraction", None,
           "final fraction of a trial for the model amplitude", "float"),
    Option("lock_test", "", "lock_test", "--lock-test", "'paper' or 'pvalue'", "str"),
    Option("lock_alpha", "", "lock_alpha", "--lock-alpha", "lock p-value threshold",
           "float"),
    Option("lock_surrogates", "", "lock_surrogates", "--lock-surrogates",
           "surrogate records per trial (0: exact null)", "int"),
    Option("seed", "", "seed", "--seed", "seed of surrogates and bootstrap", "int"),
    Option("fixed", "nls", "fixed", "--fix", "nls: {key: value} held fixed"),
    Option("bounds", "nls", "bounds", "--bound", "nls: {key: (lo, hi)}"),
    Option("f_q_starts", "nls", "f_q_starts", None, "nls: starting values of F_q", "int"),
    Option("refine", "nls", "refine", "--refine",
           "nls: refit on simulations of the full model", "bool"),
    Option("replicates", "", "bootstrap_replicates", "--replicates",
           "bootstrap replicates (0: no intervals)", "int"),
    Option("level", "", "ci_level", "--level", "interval coverage", "float"),
    Option("ci_method", "", "ci_method", "--ci-method", "'percentile' or 'bc'", "str"),
)

#: The keywords of `pllsway.fit_cohort` and `pllsway.fit_subject` that set an option (the
#: method is their own argument), with what each is.
OPTION_NAMES = {o.name: o.doc for o in FIT_OPTIONS if o.name != "method"}

_BY_NAME = {o.name: o for o in FIT_OPTIONS}


def option(name: str) -> Option:
    """The option called `name` (KeyError for a name that is none)."""
    return _BY_NAME[name]


def options_of(part: str) -> tuple:
    """The options whose fields are in `part` ("", "lock", "paper" or "nls"), in order."""
    return tuple(o for o in FIT_OPTIONS if o.part == part)


def _real(value) -> bool:
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and not _is_bool(value) and math.isfinite(value))


def _is_bool(value) -> bool:
    """True or False, numpy's included (which are not Python bools)."""
    return isinstance(value, bool) or getattr(getattr(value, "dtype", None), "kind", "") == "b"


def check_option(o: Option, value):
    """`value` of option `o`, checked against its kind and returned as its plain Python
    type; PllswayInputError naming the option otherwise (a string "no" is not False, 2.7
    processes are not 2)."""
    from .errors import PllswayInputError

    def bad(what: str):
        return PllswayInputError(f"{o.name}={value!r} must be {what}", parameter=o.name)

    if o.kind == "bool":
        if not _is_bool(value):
            raise bad("True or False")
        return bool(value)
    if o.kind == "int":
        if not isinstance(value, numbers.Integral) or _is_bool(value):
            raise bad("a whole number")
        return int(value)
    if o.kind == "float":
        if not _real(value):
            raise bad("a finite number")
        return float(value)
    if o.kind == "str":
        if value is not None and not isinstance(value, str):
            raise bad("text")
        return value
    if o.kind == "band":
        if (isinstance(value, (str, bytes)) or not hasattr(value, "__len__")
                or len(value) != 2 or not all(_real(v) for v in value)):
            raise bad("two finite numbers (lo, hi), Hz")
        return tuple(float(v) for v in value)
    return value


def check_part(obj, part: str) -> None:
    """Check (`check_option`) and normalise, in place, the option fields of `obj`, a frozen
    dataclass holding the options of `part`: the one check of every option, which the
    keywords of the API and the flags of the command line both reach."""
    for o in options_of(part):
        object.__setattr__(obj, o.name, check_option(o, getattr(obj, o.name)))
