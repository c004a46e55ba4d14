"""The whole fit of one subject: the point estimate plus the intervals the options ask for."""

from pllsway.fit.pipeline import estimate_with_intervals
from pllsway.fit.subject import FitOptions, estimate_subject

from known_subjects import TRUTHS, subject


def test_replicates_in_the_options_give_intervals_and_the_record_says_so():
    truth, trials = TRUTHS[1]
    data = subject(truth, trials, noise_sd=0.5, seed=4)
    opts = FitOptions(replicates=3, seed=1)
    fit = estimate_with_intervals(data, opts)
    assert fit.ci is not None and fit.ci.replicates == 3
    d = fit.to_dict()
    assert d["ci"]["replicates"] == d["options"]["bootstrap_replicates"] == 3
    # the point estimate is the same fit, without intervals
    point = estimate_subject(data, opts)
    assert point.ci is None
    assert point.identification == fit.identification


def test_no_replicates_no_intervals():
    truth, trials = TRUTHS[1]
    fit = estimate_with_intervals(subject(truth, trials, noise_sd=0.5, seed=4))
    assert fit.ci is None and fit.to_dict()["ci"] is None
