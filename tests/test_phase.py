"""Phase arithmetic (`pllsway._phase`): circular statistics."""

import pytest

from pllsway._phase import circular_mean_deg, circular_std_deg


def test_circular_statistics():
    assert circular_mean_deg([170, -170]) == pytest.approx(180.0)  # not 0, as a mean would be
    assert circular_std_deg([10, 10, 10]) == pytest.approx(0.0, abs=1e-4)  # round-off


def test_the_phase_shift_of_two_records_from_one_kernel_equals_two_phasors():
    """ls_phase_shift makes one kernel for the record and the platform: the same bits as
    phase_shift of two phasor_phase calls."""
    import numpy as np

    from pllsway._phase import ls_phase_shift, phase_shift, phasor_phase

    rng = np.random.default_rng(5)
    y, u = rng.standard_normal(12000), rng.standard_normal(12000)
    assert ls_phase_shift(y, u, 100.0, 0.63) == phase_shift(phasor_phase(y, 100.0, 0.63),
                                                            phasor_phase(u, 100.0, 0.63))


def test_a_kept_kernel_is_the_exponential_and_cannot_be_changed():
    """phasor_kernel keeps one frequency's kernel: the same bits as the exponential it
    stands for, and read-only, so no caller can change what the next one gets."""
    import numpy as np

    from pllsway._phase import phasor_kernel

    k = phasor_kernel(1000, 100.0, 0.37)
    assert k is phasor_kernel(1000, 100.0, 0.37)
    assert np.array_equal(k, np.exp(-2j * np.pi * np.asarray(0.37)[..., None]
                                    * np.arange(1000) / 100.0))
    with pytest.raises(ValueError):
        k *= 2
    long = 70000  # above _KEPT_SAMPLES: made each time, so the kept ones stay small
    assert phasor_kernel(long, 100.0, 0.37) is not phasor_kernel(long, 100.0, 0.37)
    rows = phasor_kernel(1000, 100.0, np.array([0.37, 0.5]))  # an array: made each time
    assert rows.shape == (2, 1000) and np.array_equal(rows[0], k)


def test_both_wraps_keep_half_a_turn_positive_as_the_conventions_page_says():
    """docs/conventions.md: phases are wrapped to (-pi, pi] and (-180, 180]: half a turn
    either way is +pi (+180), and an angle next to the boundary keeps its side."""
    import numpy as np

    from pllsway._phase import wrap, wrap_deg

    turns = np.array([-3.0, -1.0, 1.0, 3.0])  # odd multiples of half a turn
    assert np.all(wrap(turns * np.pi) == np.pi)
    assert np.all(wrap_deg(turns * 180.0) == 180.0)
    eps = 1e-9
    assert wrap_deg(180.0 + eps) == pytest.approx(-180.0 + eps, abs=1e-12)
    assert wrap_deg(-180.0 + eps) == pytest.approx(-180.0 + eps, abs=1e-12)
    assert wrap(np.pi + eps) == pytest.approx(-np.pi + eps, abs=1e-12)
    # about a centre: (centre - 180, centre + 180]
    assert wrap_deg(-175.0, 5.0) == 185.0 and wrap_deg(186.0, 5.0) == pytest.approx(-174.0)
    # the two agree everywhere
    x = np.linspace(-1000, 1000, 20001)
    assert np.allclose(np.degrees(wrap(np.radians(x))), wrap_deg(x), atol=1e-9)
