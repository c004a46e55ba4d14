"""Flags: values outside their plausible range, on a bound, or of an inadequate model."""

from pllsway.fit.adequacy import Adequacy
from pllsway.fit.plausibility import flag_values, flag_warnings
from pllsway.parameters import PARAMETERS, PLAUSIBLE_SOURCES, plausible_range

DATA = dict.fromkeys(("tau_d_s", "f_q_hz", "A_q_mm", "tau_f_s", "A_f"), "data")
GOOD = {"tau_d_s": 0.25, "f_q_hz": 0.7, "A_q_mm": 1.0, "tau_f_s": 0.2, "A_f": 10.0}


def test_every_ranged_parameter_has_a_source():
    ranged = {p.key for p in PARAMETERS if p.plausible is not None}
    assert ranged == {"tau_d_s", "f_q_hz", "A_q_mm", "tau_f_s", "A_f"}
    assert ranged == set(PLAUSIBLE_SOURCES)
    # the paper's own Table I (translation) lies inside every range
    table_i = {"tau_d_s": (0.18, 0.39), "f_q_hz": (0.55, 0.89), "A_q_mm": (0.1, 3.4),
               "tau_f_s": (0.16, 0.26), "A_f": (2.9, 35.3)}
    for key, (lo, hi) in table_i.items():
        r = plausible_range(key)
        assert r[0] <= lo and hi <= r[1], key


def test_plausible_values_of_an_adequate_model_are_not_flagged():
    assert flag_values(GOOD, DATA, "adequate") == {}


def test_out_of_range_bound_and_inadequate_are_flagged_with_the_parameter_named():
    flags = flag_values({**GOOD, "tau_d_s": 2.1}, DATA, "adequate")
    assert list(flags) == ["tau_d_s"] and flags["tau_d_s"]["kind"] == "range"
    (warning,) = flag_warnings(flags)
    assert warning.startswith("tau_d_s = 2.1 s lies outside the plausible range 0.05-0.5 s")
    flags = flag_values(GOOD, {**DATA, "f_q_hz": "bound"}, "adequate")
    assert flags["f_q_hz"]["kind"] == "bound"
    flags = flag_values(GOOD, DATA, "inadequate")
    assert set(flags) == set(GOOD) and {f["kind"] for f in flags.values()} == {"adequacy"}
    (warning,) = flag_warnings(flags, Adequacy("inadequate", reason="because"))
    assert warning.startswith("adequacy inadequate: because; tau_d_s")


def test_undetermined_values_are_not_flagged_and_tilt_has_no_per_mm_range():
    assert flag_values({**GOOD, "A_f": None}, DATA, "adequate") == {}
    # A_f in rad/s per deg of tilt: the per-mm range does not apply
    assert flag_values({**GOOD, "A_f": 500.0}, DATA, "adequate", "deg") == {}
    assert "A_f" in flag_values({**GOOD, "A_f": 500.0}, DATA, "adequate", "mm")
