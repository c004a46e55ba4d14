"""Spikes and steps (`pllsway.signal.artifacts`): found where they are, on sway written for
the purpose; none on real quiet standing; a spike removed by interpolation."""

import numpy as np
import pytest

from pllsway.signal.artifacts import find_artifacts, remove_spikes

from conftest import dataset, needs_data

FS = 100.0


def _sway(seed: int, n: int = 12000) -> np.ndarray:
    """Drift-like AR sway (poles 0.995 and 0.8, as the calibration subjects'), a 0.5 Hz
    response of 5 mm and white measurement noise, mm."""
    rng = np.random.default_rng(seed)
    e = rng.normal(0, 0.3, n)
    x = np.zeros(n)
    for k in range(2, n):
        x[k] = 1.795 * x[k - 1] - 0.796 * x[k - 2] + e[k]
    t = np.arange(n) / FS
    return x * 0.05 + 5 * np.sin(2 * np.pi * 0.5 * t) + rng.normal(0, 0.2, n)


def test_a_spike_is_found_at_its_sample_with_its_size():
    x = _sway(0)
    x[4321] += 300.0
    found = find_artifacts(x, FS)
    assert found.spikes.tolist() == [4321] and found.steps.size == 0
    assert found.spike_sizes[0] == pytest.approx(300.0, rel=0.05)
    assert "sample 4321 (t = 43.21 s, +3" in found.describe(FS)[0]


def test_a_step_is_found_where_the_level_jumps():
    x = _sway(1)
    x[7000:] += 50.0
    found = find_artifacts(x, FS)
    assert found.spikes.size == 0 and found.steps.tolist() == [6999]
    # the level change, within the sway's own motion over the medians' windows
    assert found.step_sizes[0] == pytest.approx(50.0, abs=10.0)


def test_sway_alone_has_none_on_fifty_records():
    # 50 records of 120 s: a false alarm would be a warning on a clean trial
    assert sum(bool(find_artifacts(_sway(seed), FS)) for seed in range(50)) == 0


@needs_data
def test_real_quiet_standing_has_none():
    # 12 quiet-standing trials of a public data set (COP in cm, both axes): no glitch in
    # them, by eye; a force plate's quantisation must not read as spikes
    records = 0
    for path in sorted(dataset("santos-duarte-2016-bds").glob("BDS000*.txt")):
        d = np.loadtxt(path, skiprows=1)
        for col in (7, 8):
            assert not find_artifacts(d[:, col] * 10, FS), (path, col)
            records += 1
    assert records == 24


def test_removing_a_spike_draws_the_line_between_its_neighbours():
    x = np.arange(10, dtype=float)
    x[[4, 5]] = [100.0, -50.0]
    np.testing.assert_allclose(remove_spikes(x, [4, 5]), np.arange(10, dtype=float))
