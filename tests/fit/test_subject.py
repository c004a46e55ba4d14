"""The fit of one subject: its rows of trials.csv."""

from pllsway.fit.pipeline import fit_subject

from known_subjects import TRUTHS, subject


def test_trials_csv_carries_lock_p():
    truth, trials = TRUTHS[1]
    fit = fit_subject(subject(truth, trials, noise_sd=0.5, seed=2))
    rows = fit.trial_rows()
    assert all(0 < r["lock_p"] <= 1 for r in rows)
    assert all(r["lock_p"] < 0.05 for r in rows)  # clear responses at every trial
