"""Flags: values outside their plausible range, on a bound, or of an inadequate model."""

from pllsway.fit.adequacy import Adequacy
from pllsway.fit.plausibility import flag_fit_measures, flag_values, flag_warnings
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


# -- the fit measures E_theta and E_a ------------------------------------------------------

E = {"E_theta_deg": 12.0, "E_a_mm": 0.3}
DOF = {"E_theta_deg": 2, "E_a_mm": 1}


def test_fit_measures_of_a_kept_model_with_residual_freedom_are_not_flagged():
    for verdict in ("adequate", "indistinguishable", None):
        assert flag_fit_measures(E, verdict, DOF, {}, DATA) == {}


def test_fit_measures_of_a_model_not_kept_are_flagged_for_its_adequacy():
    for verdict in ("inadequate", "undetermined"):
        flags = flag_fit_measures(E, verdict, DOF, {}, DATA)
        assert {k: f["kind"] for k, f in flags.items()} == dict.fromkeys(E, "adequacy")


def test_an_error_that_is_zero_by_construction_is_flagged():
    """As many parameters as locked trials: the fit passes through the data (demo S6 under
    method nls: 3 locked trials, 3 phase parameters, E_theta 0.0)."""
    flags = flag_fit_measures({"E_theta_deg": 0.0}, None, {"E_theta_deg": 0}, {}, DATA)
    assert flags["E_theta_deg"]["kind"] == "dof"


def test_an_error_outside_its_interval_is_flagged():
    """E_theta 116.4 deg with the interval [0.7, 17.6] of replicates simulated from the model:
    the data miss the model by far more than its noise explains."""
    flags = flag_fit_measures({"E_theta_deg": 116.4}, "adequate", DOF,
                              {"E_theta_deg": (0.7, 17.6)}, DATA)
    assert flags["E_theta_deg"]["kind"] == "interval" and "[0.7, 17.6]" in flags[
        "E_theta_deg"]["reason"]
    # below its interval: the model fits better than its noise predicts; the error stands
    assert flag_fit_measures({"E_theta_deg": 1.3}, "adequate", DOF,
                             {"E_theta_deg": (1.6, 16.0)}, DATA) == {}


def test_the_error_of_a_model_whose_parameters_all_sit_on_bounds_is_flagged():
    on_bounds = dict.fromkeys(("tau_d_s", "f_q_hz", "A_f"), "bound")
    flags = flag_fit_measures(E, "adequate", DOF, {}, on_bounds)
    assert {f["kind"] for f in flags.values()} == {"bound"}
    # one parameter fitted inside its bounds: the model is fitted, its error stands
    assert flag_fit_measures(E, "adequate", DOF, {}, {**on_bounds, "A_f": "data"}) == {}
