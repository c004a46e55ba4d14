"""The stimulus design rule of `pllsway.study.design.suggest_stimuli`: each suggested trial
sits at the normalised frequency lambda it is labelled with, lambda = 2 (omega - omega_q) /
(A A_f) of eq. 29, inside the hold-in range and the band; bad amplitudes are refused."""

import math

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.study.design import suggest_stimuli


def eq29(f_hz, A, f_q_hz, A_f):
    """Lambda of eq. 29, written out."""
    return 2 * (2 * math.pi * f_hz - 2 * math.pi * f_q_hz) / (A * A_f)


@pytest.mark.parametrize("f_q, A_f", [(0.7, 1.0), (0.65, 2.5), (0.5, 0.8)])
def test_each_trial_sits_at_its_lambda(f_q, A_f):
    rows = suggest_stimuli(f_q, A_f)
    assert rows
    for row in rows:
        # the row's frequency put back into eq. 29: rounding of a few operations
        assert eq29(row["f_hz"], row["amplitude"], f_q, A_f) == pytest.approx(
            row["lambda"], abs=1e-12)


def test_default_lambdas_spread_inside_the_hold_in_range():
    # F_q 0.7 Hz, A_f 1: hold-in half-widths 0.04 and 0.12 Hz keep every trial in 0.3-1.1 Hz
    rows = suggest_stimuli(0.7, 1.0)
    assert [(r["amplitude"], r["lambda"]) for r in rows] == [
        (a, lam) for a in (0.5, 1.5) for lam in (-0.75, -0.25, 0.25, 0.75)]
    for r in rows:
        assert abs(eq29(r["f_hz"], r["amplitude"], 0.7, 1.0)) <= 0.75 + 1e-12  # rounding
        # eq. 16: |omega - omega_q| <= A A_f / 2 inside the hold-in range
        assert abs(2 * math.pi * (r["f_hz"] - 0.7)) < r["amplitude"] * 1.0 / 2


def test_rows_are_by_amplitude_then_frequency():
    rows = suggest_stimuli(0.7, 1.0, amplitudes=(2.0, 0.5))
    keys = [(r["amplitude"], r["f_hz"]) for r in rows]
    # amplitudes in the order given, frequencies rising within each (lambda ascending, A_f > 0)
    assert [k[0] for k in keys] == [2.0] * 4 + [0.5] * 4
    assert all(np.diff([k[1] for k in keys[:4]]) > 0)
    assert all(np.diff([k[1] for k in keys[4:]]) > 0)


def test_frequencies_and_amplitudes_are_positive_and_in_the_band():
    for f_q, A_f in [(0.4, 6.0), (1.0, 5.0), (0.7, 0.3)]:
        for r in suggest_stimuli(f_q, A_f, amplitudes=(0.2, 1.0, 3.0)):
            assert r["f_hz"] > 0 and r["amplitude"] > 0
            assert 0.3 <= r["f_hz"] <= 1.1  # the paper's stimulus band, the default


def test_trials_outside_the_band_are_left_out():
    # F_q 0.35 Hz, A_f 4, A = 1: half-width A A_f / (4 pi) = 0.318 Hz, so lambda -0.75 and
    # -0.25 fall at 0.111 and 0.270 Hz, below 0.3 Hz; 0.25 and 0.75 at 0.430 and 0.589 Hz
    rows = suggest_stimuli(0.35, 4.0, amplitudes=(1.0,))
    assert [r["lambda"] for r in rows] == [0.25, 0.75]
    half = 1.0 * 4.0 / (4 * math.pi)
    np.testing.assert_allclose([r["f_hz"] for r in rows], [0.35 + 0.25 * half,
                                                            0.35 + 0.75 * half],
                               rtol=0, atol=1e-12)  # float rounding


def test_band_edges_are_inside():
    # lambdas that land exactly on the band's edges are kept (lo <= f <= hi)
    half = 1.0 * 2.0 / (4 * math.pi)
    lo, hi = 0.6 - 0.5 * half, 0.6 + 0.5 * half
    rows = suggest_stimuli(0.6, 2.0, amplitudes=(1.0,), lambdas=(-0.5, 0.5), band=(lo, hi))
    assert [r["lambda"] for r in rows] == [-0.5, 0.5]


def test_a_custom_band_and_lambdas():
    # A A_f / (4 pi) = 0.318 Hz: lambda -0.9 at 0.314 Hz, 0.9 at 0.886 Hz
    rows = suggest_stimuli(0.6, 4.0, amplitudes=(1.0,), lambdas=(-0.9, 0.0, 0.9),
                           band=(0.05, 5.0))
    assert [r["lambda"] for r in rows] == [-0.9, 0.0, 0.9]
    assert rows[1]["f_hz"] == pytest.approx(0.6, abs=1e-15)  # lambda 0 is F_q itself


@pytest.mark.parametrize("amplitudes", [(0.0, 1.0), (-1.0,), (math.nan,), (math.inf,),
                                        (501.0,)])
def test_bad_amplitudes_are_refused_naming_them(amplitudes):
    with pytest.raises(PllswayInputError, match="amplitudes") as info:
        suggest_stimuli(0.6, 8.0, amplitudes=amplitudes)
    assert info.value.parameter == "amplitudes"


@pytest.mark.parametrize("f_q, A_f", [(0.6, 0.0), (0.6, -8.0), (math.nan, 8.0)])
def test_a_non_physical_model_is_refused(f_q, A_f):
    with pytest.raises(PllswayInputError):
        suggest_stimuli(f_q, A_f)
