"""Refinement of method "nls" by simulation of the full model."""

from pllsway import PLLModel
from pllsway.fit.nls import NLSOptions
from pllsway.fit.pipeline import estimate_with_intervals
from pllsway.fit.subject import FitOptions

from known_subjects import TRUTHS, subject


def test_refinement_by_simulation_removes_the_ripple_bias():
    # the paper's short tau_f (0.2 s): the 2 omega ripple and the start-up move the simulated
    # phase away from eq. 15, so the formula's fit is off although the data are the model's
    truth = PLLModel(**{**TRUTHS[0][0].to_dict(), "tau_f_s": 0.2})
    data = subject(truth, TRUTHS[0][1])
    fixed = {"tau_f_s": truth.tau_f_s}
    plain = estimate_with_intervals(data, FitOptions(method="nls", nls=NLSOptions(fixed=fixed,
                                                                      refine=False)))
    refined = estimate_with_intervals(data, FitOptions(method="nls",
                                           nls=NLSOptions(fixed=fixed, refine=True)))
    p, r = plain.identification, refined.identification
    rec = r.details["refine"]
    assert rec["kept"] and rec["rms_simulated_after_deg"] < 0.25 * rec["rms_simulated_before_deg"]
    # the formula misses tau_d by ~8 ms and F_q by ~0.01 Hz here (measured); simulating the
    # model that made the data must do clearly better: a quarter of those errors, and the
    # mean phase error of eq. 27 below half the formula's
    assert abs(p.tau_d_s - truth.tau_d_s) > 0.004 and abs(p.f_q_hz - truth.f_q_hz) > 0.005
    assert abs(r.tau_d_s - truth.tau_d_s) < 0.002
    assert abs(r.f_q_hz - truth.f_q_hz) < 0.0025
    assert abs(r.A_f / truth.A_f - 1) < 0.05
    assert refined.evaluation.E_theta_deg < 0.5 * plain.evaluation.E_theta_deg
