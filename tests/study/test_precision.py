"""Predicted precision of a protocol (`pllsway.study.precision`, `pllsway.predict_precision`)."""

import numpy as np
import pytest

import pllsway
from pllsway import PLLModel
from pllsway._phase import ls_phase_shift
from pllsway.study.precision import Protocol, predict, trial_responses

FS = 100.0
# drift-like AR(2), real poles 0.995 and 0.9 at 100 Hz, 2 mm standard deviation
NOISE = {"ar_coeffs": [-1.895, 0.8955], "ar_sigma2_mm2": 0.000418}
MODEL = dict(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.6, phi_q_rad=0.4, tau_f_s=0.8, A_f=8.0,
             g=[1.5, 0.0, 0.25], **NOISE)


def test_the_phase_sd_is_what_noisy_simulations_of_the_trial_give():
    # the observation model's phase variance against the sd of the least-squares phase of
    # 400 noisy copies of the same trial (noise from scipy's lfilter, not ARNoise)
    from scipy.signal import lfilter

    m = PLLModel.from_dict(MODEL)
    proto = Protocol.from_trials([0.5, 0.9], [0.8, 1.6], 60)
    pred = predict(proto, m, fs=FS, lock_draws=0, power_sets=0)
    rng = np.random.default_rng(1)
    for row, resp in zip(pred.trials, trial_responses(proto, m, fs=FS)):
        n = resp.cop.size
        e = rng.normal(0, np.sqrt(NOISE["ar_sigma2_mm2"]), (400, n + 5000))
        d = lfilter([1.0], np.r_[1.0, NOISE["ar_coeffs"]], e, axis=1)[:, 5000:]
        theta = [ls_phase_shift(resp.cop + x, resp.platform, FS, row["f_hz"]) for x in d]
        sd = np.degrees(np.std(np.angle(np.exp(1j * (np.array(theta) - resp.theta)))))
        # an sd from 400 draws is within 7 % (2 standard errors, 1/sqrt(2 x 399)) of its value
        assert sd == pytest.approx(row["phase_sd_deg"], rel=0.07)


def test_three_trials_at_one_amplitude_determine_no_phase_parameter():
    # the tilt study's protocol (0.1/0.2/0.4 Hz at one amplitude), its CoP band widened to
    # 0.05 Hz so that every trial can lock: eq. 15 is then nearly a straight line in f
    p = pllsway.predict_precision({"f_hz": [0.1, 0.2, 0.4], "amplitude": [1.0] * 3}, MODEL,
                                  cop_band=(0.05, 1.2), lock_draws=0)
    t = p.table
    assert not t.loc[["tau_d_s", "f_q_hz", "A_f", "g1", "g2", "g3"], "determined"].any()
    assert p.adequacy_power is None  # three trials, three phase parameters


def test_the_spread_rule_determines_what_the_paper_kind_of_design_does_not():
    paper = {"f_hz": [0.56, 0.6, 0.65, 0.7], "amplitude": [1.0, 1.2, 0.8, 1.0]}
    spread = {"f_hz": [0.49, 0.75, 1.0, 0.37, 0.87], "amplitude": [0.8] * 3 + [1.6] * 2}
    a = pllsway.predict_precision(paper, MODEL, lock_draws=0, power_sets=0).table
    b = pllsway.predict_precision(spread, MODEL, lock_draws=0, power_sets=0).table
    assert not a.loc["tau_d_s", "determined"] and b.loc["tau_d_s", "determined"]
    assert b.loc["tau_d_s", "sd"] < a.loc["tau_d_s", "sd"]


def test_the_optimised_protocol_beats_the_paper_kind_of_design_at_equal_platform_time():
    paper = {"f_hz": [0.56, 0.6, 0.65, 0.7], "amplitude": [1.0, 1.2, 0.8, 1.0]}
    opt = pllsway.optimize_protocol(MODEL, trials=4, duration_s=60, max_amplitude=2.0)
    assert (opt["duration_s"] * opt["repeats"]).sum() == 240
    a = pllsway.predict_precision(paper, MODEL, lock_draws=0, power_sets=0).table
    b = pllsway.predict_precision(opt, MODEL, lock_draws=0, power_sets=0).table
    assert b.loc["tau_d_s", "sd"] <= a.loc["tau_d_s", "sd"] / 2
    assert b.loc[["tau_d_s", "f_q_hz", "A_f"], "determined"].all()
    assert opt["amplitude"].between(0.5, 2.0).all()


def test_targets_give_the_fewest_trials_that_reach_them():
    loose = pllsway.optimize_protocol(MODEL, trials=8, max_amplitude=2.0,
                                      targets={"tau_d_s": 0.05, "f_q_hz": 0.1})
    assert loose.attrs["met"] and loose["repeats"].sum() == 3  # three phase parameters
    p = pllsway.predict_precision(loose, MODEL, lock_draws=0, power_sets=0).table
    assert p.loc["tau_d_s", "half_width_95"] <= 0.05 and p.loc["f_q_hz", "half_width_95"] <= 0.1


def test_bad_protocols_and_models_name_what_is_wrong(tmp_path):
    bad = tmp_path / "protocol.csv"
    bad.write_text("f_hz,amplitude\n0.5,1\n0.7,-1\n")
    with pytest.raises(pllsway.PllswayInputError, match=r"protocol.csv.*amplitude, row 2"):
        pllsway.predict_precision(bad, MODEL)
    with pytest.raises(pllsway.PllswayInputError, match="f_hz"):
        pllsway.predict_precision({"amplitude": [1.0]}, MODEL)
    with pytest.raises(pllsway.PllswayInputError, match="noise"):
        pllsway.predict_precision({"f_hz": [0.5], "amplitude": [1.0]},
                                  {k: v for k, v in MODEL.items() if not k.startswith("ar_")})
    with pytest.raises(pllsway.PllswayInputError, match="trials"):
        pllsway.optimize_protocol(MODEL, trials=2, max_amplitude=2.0)


@pytest.mark.slow  # two fits and a search over 99 candidates: 11 s
def test_next_trial_stops_when_the_targets_are_met_and_proposes_one_when_not():
    from benchmarks import design as bench

    model = bench.truth()
    data = bench.subject(Protocol.from_trials([0.45, 0.62, 0.8], [0.8, 1.6, 0.8], 60), model, 7)
    # three trials determine tau_d to +-43 ms, F_q to +-0.12 Hz, A_f to +-24 % (predicted)
    stop = pllsway.next_trial(data, targets={"tau_d_s": 0.1, "f_q_hz": 0.3, "A_f": 0.5})
    assert stop["stop"] and stop["reason"].startswith("stop: tau_d +-")
    go = pllsway.next_trial(data, targets={"tau_d_s": 0.01, "f_q_hz": 0.01, "A_f": 0.1},
                            max_amplitude=2.0)
    assert not go["stop"] and 0.5 <= go["amplitude"] <= 2.0 and 0.3 <= go["f_hz"] <= 1.1
    before, after = go["half_widths"], go["half_widths_after"]
    assert after["tau_d_s"] < before["tau_d_s"] or after["f_q_hz"] < before["f_q_hz"]


def test_a_fit_records_what_its_protocol_could_determine():
    from benchmarks import design as bench

    model = bench.truth()
    d = bench.designs(model)
    good = pllsway.fit_subject(bench.subject(d["optimised"], model, 3), "nls").record
    bad = pllsway.fit_subject(bench.subject(d["paper"], model, 3), "nls").record
    g, b = good["design_precision"], bad["design_precision"]
    assert g["basis"] == "fitted model" and g["advice"] is None
    assert all(g["parameters"][k]["determined"] for k in ("tau_d_s", "f_q_hz", "A_f"))
    assert not b["parameters"]["tau_d_s"]["determined"]
    assert b["advice"].startswith("4 trials at 3 amplitudes: tau_d")
