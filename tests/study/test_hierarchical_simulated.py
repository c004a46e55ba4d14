"""Coverage of the population fit from all trials together on cohorts of the benchmark's own
generator (`benchmarks.hierarchical`: subjects drawn from one population, the full model,
drift-like AR(2) noise, three trials a subject at one amplitude that differs between
subjects, so that no subject determines its own PLL): the smaller version of
``python -m benchmarks.hierarchical``."""

import numpy as np
import pytest
from benchmarks import hierarchical as bench

from pllsway.study.hierarchical import fit_population

pytestmark = pytest.mark.slow

COHORTS = 10


@pytest.fixture(scope="module")
def cohorts():
    return [bench.one((seed, 12, "varied")) for seed in range(100, 100 + COHORTS)]


#: Fewest of the 10 cohorts that must get a value: the benchmark gave tau_d in 49 of 50
#: and A_f in 45, F_q in only 19 (the design rule empties it where a 1 deg error common to
#: the trials would move it by more than 0.05 Hz)
MIN_VALUES = {"tau_d_s": 7, "f_q_hz": 0, "A_f": 6}


@pytest.mark.parametrize("key", ["tau_d_s", "f_q_hz", "A_f"])
def test_the_population_mean_is_covered(cohorts, key):
    got = [r[key] for r in cohorts if r[key] is not None]
    hits = [lo <= bench.MEANS[key] <= hi for _, lo, hi in got]
    # 95 % nominal: at most 3 misses of 10 or fewer (4 or more has probability 0.001)
    assert len(got) >= MIN_VALUES[key] and len(got) - sum(hits) <= 3, (len(got), sum(hits))


def test_a_cohort_whose_lock_rings_is_warned_of():
    # Cohort 1017 of the benchmark: its fit lands at tau_d 0.38 s (the population's 0.25),
    # where the full model is 49 deg from eq. 15 in some trial: its interval misses
    rng = np.random.default_rng([1017, 5151])
    cohort = [s for i in range(12) if (s := bench.subject_trials(rng, f"S{i}", "varied"))
              is not None]
    fit = fit_population(cohort)
    assert any("the lock rings" in w for w in fit.warnings), fit.warnings
