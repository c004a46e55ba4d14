"""Eq. 23 kept physical: exact where determined, undetermined where ill-conditioned, bounded."""

import numpy as np
import pytest

from pllsway.fit.amplitude import A_Q_MAX_MM, TERM_LIMIT, fit_amplitude_model
from pllsway.model.pll import amplitude_gain

A_Q, G = 0.8, (1.5, 0.1, 0.3)


def _design(A, f, f_q=0.62):
    A, f = np.array(A, float), np.array(f, float)
    dw = 2 * np.pi * (f - f_q)
    return A, dw, amplitude_gain(A_Q, G, A, dw)


def test_a_well_spread_design_gives_the_coefficients_back():
    A, dw, B = _design([1.2, 0.6, 1.0, 1.5, 0.5], [0.4, 0.5, 0.7, 0.85, 0.62])
    a_q, g, warnings = fit_amplitude_model(A, dw, B)
    assert warnings == []
    # noise-free B: least squares is exact (to the solver's tolerance, 1e-6 relative)
    assert a_q == pytest.approx(A_Q, rel=1e-6) and g == pytest.approx(G, rel=1e-6)


def test_collinear_amplitude_and_frequency_are_undetermined():
    # A rises in step with omega - omega_q: the columns A and dw are nearly parallel
    A, dw, B = _design([0.5, 0.75, 1.0, 1.25], [0.52, 0.57, 0.62, 0.67])
    a_q, g, warnings = fit_amplitude_model(A, dw, B + [0.05, -0.05, 0.05, -0.05])
    assert g is None and "condition number" in warnings[0]


@pytest.mark.parametrize("seed", range(10))
def test_noisy_amplitudes_never_give_an_unphysical_model(seed):
    rng = np.random.default_rng(seed)
    A, dw, B = _design([0.8, 1.0, 1.2, 1.1], rng.uniform(0.5, 0.75, 4))
    B = B * (1 + rng.normal(0, 0.3, 4))
    a_q, g, warnings = fit_amplitude_model(A, dw, np.abs(B))
    if g is None:
        return
    assert 0 <= a_q <= A_Q_MAX_MM
    # no term swings G by more than TERM_LIMIT x the largest B over the trials
    limit = TERM_LIMIT * np.max(np.abs(B)) * (1 + 1e-9)
    for coef, col in zip(g, (A, dw, A * dw)):
        assert abs(coef) * np.max(np.abs(col)) <= limit
