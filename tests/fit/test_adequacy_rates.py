"""The adequacy verdict's error rates, measured on subjects written for the purpose
(`calibration_subjects`: the full model with drift-like AR noise, phase-scrambled subjects
and a linear system), as docs/trust.md states them."""

from collections import Counter

import calibration_subjects as cs
import pytest

from pllsway.fit.subject import FitOptions, estimate_subject

N = 50  # subjects of each kind: a rate of 10 % has a binomial sd of 4.2 %


def _verdicts(kind, method):
    return Counter(estimate_subject(cs.subject(kind, s), FitOptions(method=method))
                   .adequacy.verdict for s in range(N))


METHODS = pytest.mark.parametrize("method", ["nls", "paper"])


@pytest.mark.slow
@METHODS
def test_model_generated_subjects_are_rarely_called_inadequate(method):
    """At most 10 % of PLL subjects are "inadequate" (measured 0 of 50 under nls, 1 of 50
    under paper); "undetermined" does not count against the verdict (a fit that cannot be
    assessed is not rejected)."""
    v = _verdicts("pll", method)
    print(method, "pll", dict(v))
    assert v["inadequate"] <= 0.10 * N, v


@pytest.mark.slow
@METHODS
def test_phase_scrambled_subjects_are_rarely_called_adequate(method):
    """At most 20 % of subjects whose phases answer no model are "adequate" (measured 2 of 50
    under nls, 5 of 50 under paper, all "indistinguishable"); "indistinguishable" keeps the
    values too, so it counts with "adequate" here."""
    v = _verdicts("scrambled", method)
    print(method, "scrambled", dict(v))
    assert v["adequate"] + v["indistinguishable"] <= 0.20 * N, v


@pytest.mark.slow
@METHODS
def test_linear_subjects_are_not_called_pll(method):
    """A linear system (delay plus constant phase) is not a PLL: few are "adequate" (the PLL
    preferred with the linear system rejected; measured 3 of 50 under nls, 0 under paper),
    the share called inadequate is printed for docs/trust.md."""
    v = _verdicts("linear", method)
    print(method, "linear", dict(v))
    assert v["adequate"] <= 0.20 * N, v
