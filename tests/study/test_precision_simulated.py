"""Predicted against realised precision, on subjects of the benchmark's own generator
(`benchmarks.design`: the full model, drift-like AR(2) noise made with scipy's lfilter, fits
with method "nls"): the smaller version of ``python -m benchmarks.design``."""

import numpy as np
import pytest
from benchmarks import design as bench

from pllsway.study.precision import Protocol, predict

pytestmark = pytest.mark.slow

DRAWS = 30
#: The issue's factor 1.33, widened by the sampling error of an sd from 30 draws (two
#: standard errors, 2 / sqrt(2 x 29) = 26 %): 1.33 x 1.26 = 1.68
FACTOR = 1.33 * 1.26


def _realised(protocol):
    est = np.array([bench._fit((protocol, seed)) for seed in range(DRAWS)])[:, :len(bench.KEYS)]
    # robust sd (1.4826 x MAD): the bulk of the estimates, which a linear prediction describes
    return [1.4826 * np.median(np.abs(x - np.median(x))) for x in est.T], est


# the keys each design determines (docs/design.md): the spread rule's F_q half-width, 0.095 Hz,
# is above the 0.05 Hz limit, so its sd is not held to the factor
@pytest.mark.parametrize("design, determined", [
    ("spread", ("tau_d_s", "A_f")), ("optimised", ("tau_d_s", "f_q_hz", "A_f"))])
def test_predicted_sd_is_within_the_factor_of_the_realised(design, determined):
    model = bench.truth()
    protocol = bench.designs(model)[design]
    pred = predict(protocol, model, fs=bench.FS, quiet_s=bench.QUIET_S)
    assert tuple(k for k in bench.KEYS if pred.determined[k]) == determined
    realised, est = _realised(protocol)
    assert np.all(np.isfinite(est))
    ratios = {k: sd / pred.sd[k] for k, sd in zip(bench.KEYS, realised) if k in determined}
    assert set(ratios) == set(determined)  # every determined key is held to the factor
    outside = {k: r for k, r in ratios.items() if not 1 / FACTOR <= r <= FACTOR}
    assert outside == {}, ratios


def test_the_tilt_protocol_is_undetermined_by_prediction_and_by_simulation():
    # 0.1/0.2/0.4 Hz at one amplitude: the fit of each simulated subject gives no tau_d,
    # F_q and A_f, or values that vary across subjects by more than the determination
    # limits (50 ms, 0.05 Hz, 50 %), as predicted
    from pllsway.fit.subject import FitOptions, estimate_subject

    model = bench.truth()
    tilt = Protocol.from_trials([0.1, 0.2, 0.4], [1.0] * 3, 60)
    band = (0.05, 1.2)
    pred = predict(tilt, model, fs=bench.FS, cop_band=band, lock_draws=0)
    assert not any(pred.determined[k] for k in bench.KEYS)
    values = []
    for seed in range(10):
        idn = estimate_subject(bench.subject(tilt, model, seed),
                               FitOptions(method="nls", cop_band=band)).identification
        values.append([np.nan if getattr(idn, k) is None else getattr(idn, k)
                       for k in bench.KEYS])
    v = np.array(values, float)
    undetermined = np.isnan(v).any(axis=1)
    spread = np.nanstd(v[~undetermined], axis=0) if (~undetermined).sum() > 2 else None
    assert undetermined.mean() >= 0.5 or (
        spread[0] > 0.05 / 1.96 or spread[1] > 0.05 / 1.96 or spread[2] > 0.5 * 8 / 1.96)


def test_the_optimised_protocol_halves_the_paper_design_s_realised_sd_of_tau_d():
    model = bench.truth()
    d = bench.designs(model)
    assert d["optimised"].platform_time_s == d["paper"].platform_time_s
    (paper, *_), _ = _realised(d["paper"])
    (opt, *_), _ = _realised(d["optimised"])
    assert opt <= paper / 2


def test_the_predicted_power_of_the_adequacy_comparison_is_what_the_fits_show():
    # each fit has its own seed (bench._fit), so the realised rate is the comparison's, not
    # that of one set of its simulated draws
    model = bench.truth()
    protocol = bench.designs(model)["optimised"]
    pred = predict(protocol, model, fs=bench.FS, quiet_s=bench.QUIET_S)
    p_linear = np.array([bench._fit((protocol, seed))[len(bench.KEYS)] for seed in range(DRAWS)])
    judged = p_linear[np.isfinite(p_linear)]
    realised = float(np.mean(judged < 0.05))
    # binomial standard error of a rate near 0.35 from 30 fits: 0.087; 2.5 of them
    assert abs(realised - pred.adequacy_power) <= 0.22, (realised, pred.adequacy_power)
