"""The adequacy verdict's error rates, measured on subjects written for the purpose
(`calibration_subjects`: the full model with drift-like AR noise, phase-scrambled subjects
and a linear system), as docs/trust.md states them."""

from collections import Counter

import calibration_subjects as cs
import pytest

from pllsway.fit.subject import FitOptions, estimate_subject

N = 50  # subjects of each kind: a rate of 10 % has a binomial sd of 4.2 %


def _verdicts(kind):
    return Counter(estimate_subject(cs.subject(kind, s), FitOptions(method="nls"))
                   .adequacy.verdict for s in range(N))


@pytest.mark.slow
def test_model_generated_subjects_are_rarely_called_inadequate():
    """At most 10 % of PLL subjects are "inadequate" (measured 0 of 60); "undetermined" does
    not count against the verdict (a fit that cannot be assessed is not rejected)."""
    v = _verdicts("pll")
    print("pll", dict(v))
    assert v["inadequate"] <= 0.10 * N, v


@pytest.mark.slow
def test_phase_scrambled_subjects_are_rarely_called_adequate():
    """At most 20 % of subjects whose phases answer no model are "adequate" (measured 1 of 60);
    "indistinguishable" keeps the values too, so it counts with "adequate" here."""
    v = _verdicts("scrambled")
    print("scrambled", dict(v))
    assert v["adequate"] + v["indistinguishable"] <= 0.20 * N, v


@pytest.mark.slow
def test_linear_subjects_are_not_called_pll():
    """A linear system (delay plus constant phase) is not a PLL: few are "adequate" (the PLL
    preferred with the linear system rejected; measured 4 of 60), the share called inadequate
    is printed for docs/trust.md."""
    v = _verdicts("linear")
    print("linear", dict(v))
    assert v["adequate"] <= 0.20 * N, v
