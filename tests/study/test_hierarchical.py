"""The population fit from all trials together (`pllsway.study.hierarchical`) on phases whose
truth is known: eq. 15's at each subject's parameters.

Its coverage on the full model with drifting noise, where no subject determines its own
PLL, is measured by `python -m benchmarks.hierarchical` (docs/statistics.md) and, smaller,
by tests/study/test_hierarchical_simulated.py."""

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.fit.shared import ConditionTrials
from pllsway.model.analytic import edge_lock_phase
from pllsway.study.hierarchical import fit_population

FS = 100.0
N = 3000  # 30 s trials
TRUTH = {"tau_d_s": 0.25, "f_q_hz": 0.62, "A_f": 8.0}


def _subject(name, design, rng, *, params=TRUTH, phase_sd=0.0):
    """A subject's locked trials at `design` ((f Hz, A mm), ...): eq. 15's phases at
    `params` plus Gaussian errors of sd `phase_sd` (rad); white CoP noise of 0.3 mm about
    a 1 mm sinusoid gives the weights."""
    f = np.array([d[0] for d in design])
    A = np.array([d[1] for d in design])
    theta, lam = edge_lock_phase(f, A, params["f_q_hz"], params["A_f"], params["tau_d_s"])
    assert np.all(np.abs(lam) < 0.9)
    t = np.arange(N) / FS
    platforms = tuple(a * np.sin(2 * np.pi * fi * t) for fi, a in zip(f, A))
    cops = tuple(np.cos(2 * np.pi * fi * t) + rng.normal(0, 0.3, N) for fi in f)
    return ConditionTrials(name, FS, f, A, theta + rng.normal(0, phase_sd, f.size),
                           np.ones(f.size), platforms, cops)


def _three_trials(amplitude):
    return ((0.3, amplitude), (0.5, amplitude), (0.8, amplitude))


def test_identical_subjects_at_different_amplitudes_give_the_truth():
    # Three noise-free trials at one amplitude leave each subject's (tau_d, F_q, A_f) on a
    # line; at three amplitudes the lines cross at the truth, where the likelihood of
    # identical subjects (between-subject sd at its floor) is largest.
    rng = np.random.default_rng(1)
    subjects = [_subject(f"S{i}", _three_trials(a), rng)
                for i, a in enumerate((1.0, 1.5, 2.5, 1.0, 1.5, 2.5))]
    fit = fit_population(subjects, full_model=False)
    # Nelder-Mead stops at 1e-4 in each coordinate (ln A_f for A_f)
    assert fit.estimates["tau_d_s"] == pytest.approx(0.25, abs=2e-3)
    assert fit.estimates["f_q_hz"] == pytest.approx(0.62, abs=5e-3)
    assert fit.estimates["A_f"] == pytest.approx(8.0, rel=2e-2)
    for key, (lo, hi) in fit.intervals.items():
        assert lo <= TRUTH[key] <= hi
    assert fit.sd_between["tau_d_s"] < 2e-3  # no spread to find
    assert set(fit.modes) == {f"S{i}" for i in range(6)}


@pytest.mark.slow
def test_a_population_with_spread_is_found_with_its_spread():
    # Subjects spread by 0.03 s in tau_d about the truth; phases of 1 deg error: 24
    # subjects at three amplitudes. The mean's error is about 0.03 / sqrt(24) = 6 ms.
    rng = np.random.default_rng(2)
    subjects = []
    for i in range(24):
        p = dict(TRUTH, tau_d_s=0.25 + 0.03 * rng.standard_normal())
        subjects.append(_subject(f"S{i}", _three_trials((1.0, 1.5, 2.5)[i % 3]), rng,
                                 params=p, phase_sd=np.radians(1.0)))
    fit = fit_population(subjects, full_model=False)
    assert fit.estimates["tau_d_s"] == pytest.approx(0.25, abs=0.02)  # > 3 sd of the mean
    lo, hi = fit.intervals["tau_d_s"]
    assert lo <= 0.25 <= hi
    assert 0.015 < fit.sd_between["tau_d_s"] < 0.05


def test_one_trial_a_subject_determines_nothing_and_says_why():
    # Every subject ran one trial at 0.5 Hz, 1.5 mm: one phase, three unknowns
    rng = np.random.default_rng(3)
    subjects = [_subject(f"S{i}", ((0.5, 1.5),), rng, phase_sd=0.02) for i in range(6)]
    fit = fit_population(subjects, full_model=False)
    assert all(v is None for v in fit.estimates.values()), fit.estimates
    assert all(fit.intervals[k] is None and "designs do not determine it" in fit.reasons[k]
               for k in TRUTH)


def test_bad_requests_name_the_parameter():
    rng = np.random.default_rng(4)
    two = [_subject(f"S{i}", _three_trials(1.5), rng) for i in range(2)]
    with pytest.raises(PllswayInputError, match="at least 3") as err:
        fit_population(two)
    assert err.value.parameter == "subjects"
    same = [_subject("S", _three_trials(1.5), rng) for _ in range(3)]
    with pytest.raises(PllswayInputError, match="share a name"):
        fit_population(same)
    with pytest.raises(PllswayInputError, match="level"):
        fit_population([_subject(f"S{i}", _three_trials(1.5), rng) for i in range(3)],
                       level=1.5)


def test_everyone_at_one_amplitude_is_not_determined_by_the_design():
    # Three trials at 1.5 mm for every subject: the arcsine of eq. 15 is nearly straight on
    # them, so (tau_d, F_q, A_f) trade off along the same line in every subject; a 1 deg
    # error common to the trials moves the means by ~0.3 s, 1 Hz and 170 %
    rng = np.random.default_rng(5)
    subjects = [_subject(f"S{i}", _three_trials(1.5), rng, phase_sd=0.01) for i in range(8)]
    fit = fit_population(subjects, full_model=False)
    assert all(v is None for v in fit.estimates.values()), fit.estimates
    assert all("designs do not determine it" in fit.reasons[k] for k in TRUTH), fit.reasons
    assert fit.sensitivity_per_deg["tau_d_s"] > 0.1
