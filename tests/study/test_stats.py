"""Statistics of the cohort figures."""

import numpy as np
import pytest
from scipy import stats

from pllsway.study.stats import linear_fit


def test_linear_fit_matches_scipy():
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=30), rng.normal(size=30)
    y = 0.7 * x + 0.3 * y
    slope, icpt, r2 = linear_fit(x, y)
    ref = stats.linregress(x, y)
    assert slope == pytest.approx(ref.slope) and icpt == pytest.approx(ref.intercept)
    assert r2 == pytest.approx(ref.rvalue ** 2)
