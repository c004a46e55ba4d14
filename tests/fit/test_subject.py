"""The fit of one subject: its rows of trials.csv."""

from pllsway.fit.pipeline import estimate_with_intervals

from known_subjects import TRUTHS, subject


def test_trials_csv_carries_lock_p():
    truth, trials = TRUTHS[1]
    fit = estimate_with_intervals(subject(truth, trials, noise_sd=0.5, seed=2))
    rows = fit.trial_rows()
    assert all(0 < r["lock_p"] <= 1 for r in rows)
    assert all(r["lock_p"] < 0.05 for r in rows)  # clear responses at every trial


def test_a_toes_down_tilt_is_fitted_as_its_toes_up_mirror():
    from dataclasses import replace

    from pllsway.fit.data import SubjectData
    from pllsway.fit.subject import FitOptions, estimate_subject

    from known_subjects import TRUTHS, subject

    base = subject(*TRUTHS[1])
    tilt = [replace(t, platform_unit="deg") for t in base.trials]
    up = SubjectData(subject="T", fs=base.fs, quiet=base.quiet, trials=tuple(tilt),
                     metadata={"tilt_convention": "toes-up"})
    down = replace(up, trials=tuple(replace(t, platform=-t.platform) for t in tilt),
                   metadata={"tilt_convention": "toes-down"})
    a, b = (estimate_subject(d, FitOptions()) for d in (up, down))
    # negating the recorded angle and declaring it toes-down gives the same fit exactly
    assert [m.theta_rad for m in a.measurements] == [m.theta_rad for m in b.measurements]
    assert a.identification.tau_d_s == b.identification.tau_d_s
    assert b.to_dict()["tilt_convention"] == "toes-up"
    assert any("reversed to toes-up" in w for w in b.warnings)
