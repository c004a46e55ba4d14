"""The shared-parameter fit across conditions (`pllsway.fit.shared`) on phases whose truth
is known: the full model's, noise-free or with noise of a known variance.

The error rate and power of its test on the full model with drifting noise are measured by
`python -m benchmarks.shared` (docs/statistics.md), not here."""

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.fit.refine import SimulatedTrials
from pllsway.fit.shared import ConditionTrials, fit_shared, phase_variance
from pllsway.model.analytic import edge_lock_phase
from pllsway.signal.noise import ARNoise

FS = 100.0
N = 4000  # 40 s trials
# loop gains A A_f of at most 15 rad/s: beyond, with a delay of 0.25 s, the full model's
# lock rings and its phase is no smooth function of the parameters
DESIGN = ((0.4, 1.5), (0.6, 1.5), (0.8, 1.5), (0.5, 2.5), (0.9, 2.5))


def _condition(name, tau_d, f_q, a_f, rng, noise_sd=0.2, phase_sd=0.0, design=DESIGN):
    """The full model's phases at (tau_d, F_q, A_f) (simulated, tau_f of eq. 17, measured
    as the fit measures them), plus Gaussian errors of sd `phase_sd` (rad); white CoP noise
    of sd `noise_sd` (mm) gives the weights, B = 1 mm."""
    f = np.array([d[0] for d in design])
    A = np.array([d[1] for d in design])
    _, lam = edge_lock_phase(f, A, f_q, a_f, tau_d)
    assert np.all(np.abs(lam) < 0.9)  # every trial inside the hold-in range
    t = np.arange(N) / FS
    platforms = tuple(a * np.sin(2 * np.pi * fi * t) for fi, a in zip(f, A))
    theta = SimulatedTrials(platforms, f, FS).phases(
        {"tau_d_s": tau_d, "f_q_hz": f_q, "A_f": a_f}, tau_f=1 / (4 * np.pi * f.min()))
    cops = tuple(np.cos(2 * np.pi * fi * t) + rng.normal(0, noise_sd, N) for fi in f)
    return ConditionTrials(name, FS, f, A, theta + rng.normal(0, phase_sd, f.size),
                           np.ones(f.size), platforms, cops)


def test_white_noise_phase_variance_is_the_cramer_rao_bound():
    # a sinusoid of amplitude B in n samples of white noise s^2: var(phase) = 2 s^2/(n B^2)
    s2, n, B = 0.09, 6000, 0.7
    got = phase_variance(ARNoise((), s2), n, FS, 0.37, B)
    assert got == pytest.approx(2 * s2 / (n * B * B), rel=2e-3)  # the mean's removal: 1/n


def test_noise_free_phases_give_back_the_shared_and_the_own_values():
    rng = np.random.default_rng(1)
    a = _condition("a", 0.25, 0.6, 4.0, rng)
    b = _condition("b", 0.25, 0.6, 6.0, rng)
    fit = fit_shared([a, b], ("tau_d_s", "f_q_hz"), replicates=19)
    # exact phases of the model the fit fits: its optimum is the truth, to the optimiser's
    # tolerance (finite differences of step 1e-4 in the full model's fit)
    assert fit.estimates["a"]["tau_d_s"] == pytest.approx(0.25, abs=1e-5)
    assert fit.estimates["b"]["f_q_hz"] == pytest.approx(0.6, abs=1e-5)
    assert fit.estimates["a"]["A_f"] == pytest.approx(4.0, rel=1e-4)
    assert fit.estimates["b"]["A_f"] == pytest.approx(6.0, rel=1e-4)
    assert fit.dof == 10 - 4 and fit.cost == pytest.approx(0.0, abs=1e-8)
    # a statistic of zero: no replicate can fall below it, p = 1
    for test in fit.tests.values():
        assert test.statistic == pytest.approx(0.0, abs=1e-6) and test.p == 1.0
    rows = fit.rows()
    assert [(r["parameter"], r["condition"]) for r in rows] == [
        ("tau_d_s", "a+b"), ("f_q_hz", "a+b"), ("A_f", "a"), ("A_f", "b")]
    assert [r["n_locked"] for r in rows] == [10, 10, 5, 5]


def test_a_delay_that_differs_is_found_and_measured_when_freed():
    rng = np.random.default_rng(2)
    sd = np.radians(2.0)
    a = _condition("a", 0.20, 0.6, 6.0, rng, phase_sd=sd)
    b = _condition("b", 0.35, 0.6, 6.0, rng, phase_sd=sd)
    fit = fit_shared([a, b], ("tau_d_s", "f_q_hz", "A_f"), replicates=39)
    tau = fit.tests["tau_d_s"]
    # 0.15 s at 0.4-0.9 Hz moves the phases by 22-49 deg against errors of 2 deg: every
    # replicate of the shared model falls below the data's statistic, p = 1 / (R + 1)
    assert tau.p == pytest.approx(1 / 40) and tau.p_chi2 < 1e-6
    assert tau.df == 1 and tau.replicates == 39


@pytest.mark.slow  # 30 participants fitted on full-model phases: 30-50 s
def test_phase_errors_of_the_predicted_size_give_a_chi2_statistic():
    # with phase errors of exactly the weights' variance, the statistic of a true null is
    # chi^2(1): its mean over many participants is 1 (sd of the mean 0.26 over 30)
    rng = np.random.default_rng(3)
    stats = []
    for _ in range(30):
        sd = np.sqrt(phase_variance(ARNoise((), 0.04), N, FS, 0.6, 1.0))
        a = _condition("a", 0.25, 0.6, 6.0, rng, phase_sd=sd)
        b = _condition("b", 0.25, 0.6, 6.0, rng, phase_sd=sd)
        stats.append(fit_shared([a, b], ("tau_d_s",), replicates=0).tests["tau_d_s"].statistic)
    # white noise of sd 0.2 mm everywhere: every trial's variance is this sd^2, so the
    # weights are 1 and the statistic is in units of it
    assert 0.35 < np.mean(stats) < 1.65  # chi^2(1) mean 1 +- 2.5 sd of the mean of 30


def test_too_few_trials_are_not_tested():
    rng = np.random.default_rng(4)
    two = DESIGN[:2]
    a = _condition("a", 0.25, 0.6, 8.0, rng, design=two)
    b = _condition("b", 0.25, 0.6, 8.0, rng, design=two)
    fit = fit_shared([a, b], ("tau_d_s",), replicates=19)  # 1 + 2 x 2 = 5 for 4 trials
    test = fit.tests["tau_d_s"]
    assert test.p is None and test.statistic is None
    assert "not tested: 4 locked trials" in test.reason
    assert fit.rows()[0]["reason"]  # the shared row says why it has no p


@pytest.mark.parametrize("kwargs, parameter", [
    ({"share": ("tau_d",)}, "share"),
    ({"share": ()}, "share"),
    ({"share": ("A_f", "A_f")}, "share"),
    ({"replicates": 5}, "replicates"),
    ({"level": 1.5}, "level"),
])
def test_bad_arguments_name_the_parameter(kwargs, parameter):
    rng = np.random.default_rng(5)
    conds = [_condition(c, 0.25, 0.6, 8.0, rng) for c in "ab"]
    args = {"share": ("tau_d_s",), **kwargs}
    with pytest.raises(PllswayInputError) as err:
        fit_shared(conds, **args)
    assert err.value.parameter == parameter


def test_one_condition_or_a_repeated_name_is_refused():
    rng = np.random.default_rng(6)
    a = _condition("a", 0.25, 0.6, 8.0, rng)
    for conds in ([a], [a, a]):
        with pytest.raises(PllswayInputError, match="two or more"):
            fit_shared(conds, ("tau_d_s",))


def test_a_fit_where_the_full_model_rings_gets_no_test():
    # a loop gain A A_f of 42 rad/s with a delay of 0.3 s: the full model's phase at 0.9 Hz
    # is 100 deg from eq. 15's (its lock rings); the bootstrap, drawn about eq. 15, would not
    # stand for it (on simulated participants fitted there it rejected 11 % of true nulls)
    rng = np.random.default_rng(7)
    ringing = ((0.4, 1.5), (0.6, 1.5), (0.8, 1.5), (0.5, 3.0), (0.9, 3.0))
    a = _condition("a", 0.3, 0.6, 14.0, rng, design=ringing)
    b = _condition("b", 0.3, 0.6, 14.0, rng, design=ringing)
    fit = fit_shared([a, b], ("tau_d_s", "f_q_hz", "A_f"), replicates=19)
    assert max(abs(v) for v in fit.offsets_deg["a"]) > 10
    test = fit.tests["tau_d_s"]
    assert test.p is None and "full model's lock rings in condition a" in test.reason
    assert fit.intervals["a"]["tau_d_s"] is None
    assert any("rings or slips" in w for w in fit.warnings)
