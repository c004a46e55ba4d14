"""The parametric bootstrap: seeded intervals, their coverage, the bias-corrected method."""

import os

import numpy as np
import pytest

from pllsway import PllswayInputError
from pllsway.fit.nls import NLSOptions
from pllsway.fit.pipeline import estimate_with_intervals
from pllsway.fit.subject import FitOptions

from known_subjects import TRUTHS, subject


def test_bootstrap_intervals_are_seeded_and_bracket_the_estimate():
    truth, trials = TRUTHS[0]
    data = subject(truth, trials, noise_sd=1.0, seed=3)
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": 1.0}), replicates=24,
                      seed=5)
    a, b = (estimate_with_intervals(data, opts) for _ in range(2))
    assert a.ci.intervals == b.ci.intervals
    for key in ("tau_d_s", "f_q_hz", "A_f"):
        lo, hi = a.ci.intervals[key]
        est = getattr(a.identification, key)
        assert lo <= hi and lo <= est * 1.05 + 1e-9 and est * 0.95 - 1e-9 <= hi, key
    d = a.to_dict()["ci"]
    assert d["replicates"] == 24 and set(d["tau_d_s"]) == {"lower", "upper"}


#: Subjects and replicates of the coverage check in `make test-all` (~15 s a subject on the
#: 2-core machine); PLLSWAY_COVERAGE_SUBJECTS and _REPLICATES set more (docs/nls.md's table:
#: 50 subjects, R = 200)
COVERAGE_SUBJECTS, COVERAGE_REPLICATES = 30, 100
#: Significance of the coverage check: exact binomial test of the hits against the nominal
#: 95 %, two-sided, so a correct interval fails it in at most 1 % of seeds (0.3 % with 30
#: subjects: 24 hits or fewer). With 30 subjects it fails an interval of 80 % coverage 57 %
#: of the time and one of 70 % 92 %; it cannot fail over-coverage (30 of 30 has p = 0.21)
COVERAGE_ALPHA = 0.01


@pytest.mark.slow
def test_bootstrap_coverage():
    """Over noisy subjects simulated from the full model with AR noise (a generator of the
    tests, `known_subjects.subject`), the 95 % intervals of tau_d and F_q hold the truth as
    often as a 95 % interval does: the hits are not significantly fewer or more than 95 %
    (`COVERAGE_ALPHA`)."""
    from scipy.stats import binomtest

    n_subjects = int(os.environ.get("PLLSWAY_COVERAGE_SUBJECTS", COVERAGE_SUBJECTS))
    replicates = int(os.environ.get("PLLSWAY_COVERAGE_REPLICATES", COVERAGE_REPLICATES))
    truth, trials = TRUTHS[0]
    hits = {"tau_d_s": [], "f_q_hz": []}
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": 1.0}),
                      replicates=replicates, seed=11)
    done = 0
    for s in range(n_subjects):
        data = subject(truth, trials, noise_sd=1.0, seed=100 + s)
        fit = estimate_with_intervals(data, opts)
        if fit.ci is None:
            continue
        done += 1
        for key in hits:
            iv = fit.ci.intervals[key]
            hits[key].append(bool(iv and iv[0] <= getattr(truth, key) <= iv[1]))
    assert done >= 0.9 * n_subjects
    p = {key: binomtest(sum(h), done, 0.95).pvalue for key, h in hits.items()}
    print({key: f"{sum(h)}/{done}" for key, h in hits.items()}, p)
    assert all(v > COVERAGE_ALPHA for v in p.values()), (hits, p)


def test_bias_corrected_interval_undoes_a_shifted_bootstrap():
    from pllsway.fit.bootstrap import _levels

    rng = np.random.default_rng(8)
    est, b, sd = 8.0, 0.25, 0.5  # z0 = -0.5: both corrected levels well inside (0, 1)
    reps = rng.normal(est + b, sd, 200_000)  # replicates biased by +b around the estimate
    lo, hi = _levels(reps, est, 0.025, "bc")
    # for a normal bootstrap distribution shifted by b, z0 = -b / sd and the bias-corrected
    # interval is est - b +- 1.96 sd (Efron 1981). The lower level is Phi(-2.96) = 0.0015,
    # where the sample quantile's standard error is ~0.009: 0.04 is four of them
    np.testing.assert_allclose(np.quantile(reps, [lo, hi]),
                               [est - b - 1.96 * sd, est - b + 1.96 * sd], atol=0.04)
    # centred replicates (z0 = 0): the percentile interval
    assert _levels(reps, float(np.median(reps)), 0.025, "bc") == pytest.approx((0.025, 0.975),
                                                                                abs=1e-3)
    assert _levels(reps, est, 0.025, "percentile") == (0.025, 0.975)


def test_ci_method_is_recorded_and_checked():
    truth, trials = TRUTHS[0]
    data = subject(truth, trials, noise_sd=1.0, seed=3)
    opts = FitOptions(method="nls", nls=NLSOptions(fixed={"tau_f_s": 1.0}), replicates=12,
                      seed=5, ci_method="bc")
    fit = estimate_with_intervals(data, opts)
    assert fit.to_dict()["ci"]["method"] == "bc"
    assert fit.to_dict()["options"]["ci_method"] == "bc"
    with pytest.raises(PllswayInputError, match="ci_method=.bca. must be one of percentile, bc"):
        FitOptions(ci_method="bca")


def test_degenerate_intervals_are_flagged_with_their_reason():
    from pllsway.fit.bootstrap import interval_defect

    assert "zero width" in interval_defect((0.3529, 0.3529), 0.3529, noisy=True)
    assert interval_defect((0.3529, 0.3529), 0.3529, noisy=False) is None  # no noise: exact
    assert "excludes the estimate 6.16" in interval_defect((6.489, 6.490), 6.16, noisy=True)
    assert interval_defect((0.2, 0.3), 0.25, noisy=True) is None


def test_a_model_without_amplitude_still_gets_intervals_for_its_phase_parameters():
    """With g of eq. 23 undetermined (often so with 4-5 locked trials) the replicates are
    simulated at the trials' measured amplitudes: tau_d, F_q and A_f get intervals around
    their estimates; E_a, undetermined in the data, gets none."""
    from dataclasses import replace

    from pllsway.fit.bootstrap import bootstrap_fit
    from pllsway.fit.subject import estimate_subject

    truth, trials = TRUTHS[0]
    data = subject(truth, trials, noise_sd=1.0, seed=3)
    fit = estimate_subject(data, FitOptions(method="nls", replicates=24, seed=5))
    # as the fit of a subject whose eq. 23 is undetermined: no g, so no model amplitude
    fit = replace(fit, identification=replace(fit.identification, g=None),
                  evaluation=replace(fit.evaluation, E_a_mm=None))
    out = bootstrap_fit(data, fit)
    assert out.ci is not None, out.notes
    for key in ("tau_d_s", "f_q_hz", "A_f"):
        lo, hi = out.ci.intervals[key]
        est = getattr(fit.identification, key)
        # the interval brackets the estimate (a few % of slack: percentile intervals of 24
        # replicates need not hold it exactly) and has a width
        assert lo < hi and lo <= est * 1.05 and est * 0.95 <= hi, key
    assert out.ci.intervals["E_a_mm"] is None
