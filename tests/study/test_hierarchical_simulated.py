"""Coverage of the population fit from all trials together on cohorts of the benchmark's own
generator (`benchmarks.hierarchical`: subjects drawn from one population, the full model,
drift-like AR(2) noise, three trials a subject at one amplitude that differs between
subjects, so that no subject determines its own PLL): the smaller version of
``python -m benchmarks.hierarchical``."""

import pytest
from benchmarks import hierarchical as bench

pytestmark = pytest.mark.slow

COHORTS = 10


@pytest.fixture(scope="module")
def cohorts():
    return [bench.one((seed, 12, "varied")) for seed in range(100, 100 + COHORTS)]


@pytest.mark.parametrize("key", ["tau_d_s", "f_q_hz", "A_f"])
def test_the_population_mean_is_covered(cohorts, key):
    got = [r[key] for r in cohorts if r[key] is not None]
    hits = [lo <= bench.MEANS[key] <= hi for _, lo, hi in got]
    # 95 % nominal: 7 or more of 10 (at most 6 hits has probability 0.001); most cohorts
    # determine each mean (the benchmark: 42-50 of 50)
    assert len(got) >= 7 and sum(hits) >= len(got) - 3, (len(got), sum(hits))
