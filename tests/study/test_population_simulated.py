"""Coverage of the population estimates on cohorts of the benchmark's own generator
(`benchmarks.population`: subjects drawn from one population, the full model, drift-like
AR(2) noise, designs that differ from subject to subject, fits with method "nls"): the
smaller version of ``python -m benchmarks.population``."""

import numpy as np
import pytest
from benchmarks import population as bench

from pllsway.study.population import population_estimates

pytestmark = pytest.mark.slow

COHORTS = 20


@pytest.fixture(scope="module")
def cohorts():
    return [bench.one((seed, 8)) for seed in range(COHORTS)]


@pytest.mark.parametrize("key", ["tau_d_s", "A_f"])
def test_the_population_mean_is_covered(cohorts, key):
    hits = []
    for records in cohorts:
        row = next(r for r in population_estimates(records) if r["parameter"] == key)
        if row["estimate"] is not None:
            hits.append(row["ci_lower"] <= bench.MEANS[key] <= row["ci_upper"])
    # 95 % nominal over at least 15 cohorts: below 80 % has probability < 0.03
    assert len(hits) >= 15 and np.mean(hits) >= 0.8, (len(hits), np.mean(hits))
