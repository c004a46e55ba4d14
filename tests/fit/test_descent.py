"""The compiled descent of the eq.-15 phase fit (`pllsway.fit._descent`), against an
independent numpy statement of eq. 15 and scipy's `least_squares` on it.

The residual, as docs/conventions.md and `fit.nls` define it: for free parameters
x = (tau_d s, F_q Hz, log A_f), theta_model = -asin(lambda) - tau_d omega with lambda =
2 (omega - omega_q) / (A A_f) (eq. 29), the phase residuals wrap(theta - theta_model), then a
penalty P (|lambda| - 1)+ per trial. `tests/fit/test_nls.py` checks the compiled loop
against its array twin in `nls`; here it is checked against the equation itself.
"""

import numpy as np
import pytest
from scipy.optimize import least_squares

from pllsway.fit._descent import descend_starts, eq15_residuals

PENALTY = 10.0  # rad of residual per unit of |lambda| beyond 1 (nls._PENALTY)
# two amplitudes, frequencies across the hold-in range of the truth below: |lambda| <= 0.63
F = np.array([0.40, 0.50, 0.60, 0.70, 0.80, 0.45, 0.55, 0.65, 0.75])
A = np.array([0.5, 0.5, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0])
TRUTH = np.array([0.25, 0.6, np.log(8.0)])  # tau_d 0.25 s, F_q 0.6 Hz, A_f 8 rad/s per mm
ALL_FREE, NONE_FIXED = np.array([0, 1, 2]), np.full(3, np.nan)
# nls.DEFAULT_BOUNDS in the descent's parametrisation (log A_f)
LO = np.array([0.0, 0.05, np.log(0.01)])
HI = np.array([1.0, 3.0, np.log(1000.0)])


def params(x, free_at=ALL_FREE, fixed=NONE_FIXED):
    """(tau_d, F_q, A_f) of the free parameters `x` and the fixed values."""
    v = [fixed[k] if free_at[k] < 0 else x[free_at[k]] for k in range(3)]
    if free_at[2] >= 0:
        v[2] = np.exp(v[2])
    return v


def lam_of(f_q, a_f, f=F, amp=A):
    """Lambda of eq. 29."""
    return 2 * (2 * np.pi * f - 2 * np.pi * f_q) / (amp * a_f)


def model_phase(tau, f_q, a_f, f=F, amp=A):
    """Eq. 15 plus the delay, lambda held at the hold-in edge outside it, rad."""
    return -np.arcsin(np.clip(lam_of(f_q, a_f, f, amp), -1, 1)) - tau * 2 * np.pi * f


def residuals(x, theta, free_at=ALL_FREE, fixed=NONE_FIXED, f=F, amp=A):
    """The residual vector, written from the equations (np.angle wraps to (-pi, pi])."""
    tau, f_q, a_f = params(x, free_at, fixed)
    phase = np.angle(np.exp(1j * (theta - model_phase(tau, f_q, a_f, f, amp))))
    return np.r_[phase, PENALTY * np.maximum(np.abs(lam_of(f_q, a_f, f, amp)) - 1, 0)]


def cost(x, theta, **kw):
    return float(np.sum(residuals(x, theta, **kw) ** 2))


def descend(X, theta, iterations=30, free_at=ALL_FREE, fixed=NONE_FIXED, lo=LO, hi=HI):
    return descend_starts(np.atleast_2d(np.asarray(X, float)), theta, F, A, free_at, fixed,
                          lo, hi, PENALTY, iterations)


THETA = model_phase(*params(TRUTH))  # noise-free phases of the truth


def test_residuals_are_eq15_wrapped_with_the_penalty(rng):
    theta = rng.uniform(-np.pi, np.pi, F.size)
    for _ in range(20):
        # loop gains down to 1: some trials beyond the hold-in range, the penalty rows
        x = np.array([rng.uniform(0, 1), rng.uniform(0.3, 0.9), rng.uniform(0, np.log(20))])
        r, J = np.empty(2 * F.size), np.empty((0, 3))
        eq15_residuals(x, theta, F, A, ALL_FREE, NONE_FIXED, PENALTY, r, J)
        # float rounding on values of a few rad (2 pi wraps, asin near 1)
        np.testing.assert_allclose(r, residuals(x, theta), rtol=0, atol=1e-12)


def test_jacobian_is_the_derivative_of_the_residuals(rng):
    """The closed-form Jacobian against central differences of the numpy residual, at
    points inside the hold-in range (phase rows) and beyond it (penalty rows)."""
    theta = THETA + rng.normal(0, 0.1, F.size)
    h = 1e-6
    for x in (np.array([0.3, 0.62, np.log(9.0)]), np.array([0.1, 0.55, np.log(3.0)])):
        lam = lam_of(*params(x)[1:])
        assert np.all(np.abs(np.abs(lam) - 1) > 1e-3)  # no kink of clip/max within h
        r, J = np.empty(2 * F.size), np.empty((2 * F.size, 3))
        eq15_residuals(x, theta, F, A, ALL_FREE, NONE_FIXED, PENALTY, r, J)
        fd = np.column_stack([(residuals(x + h * e, theta) - residuals(x - h * e, theta))
                              / (2 * h) for e in np.eye(3)])
        # central differences: truncation ~h^2 |r'''| (~1e-10 here) plus rounding
        # ~1e-16 / h = 1e-10, on entries of order 1-10
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-7)


def test_jacobian_leaves_out_the_fixed_parameter():
    free_at, fixed = np.array([0, -1, 1]), np.array([np.nan, 0.6, np.nan])  # F_q held
    x = np.array([0.3, np.log(9.0)])
    r, J = np.empty(2 * F.size), np.empty((2 * F.size, 2))
    eq15_residuals(x, THETA, F, A, free_at, fixed, PENALTY, r, J)
    np.testing.assert_allclose(r, residuals(x, THETA, free_at, fixed), rtol=0, atol=1e-12)
    h = 1e-6
    fd = np.column_stack([(residuals(x + h * e, THETA, free_at, fixed)
                           - residuals(x - h * e, THETA, free_at, fixed)) / (2 * h)
                          for e in np.eye(2)])
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-7)  # as above


def test_descent_recovers_the_truth_of_noise_free_phases():
    X, c = descend([[0.2, 0.55, np.log(12.0)], [0.3, 0.65, np.log(20.0)]], THETA)
    # a zero-residual problem: Levenberg-Marquardt converges quadratically, so 30 steps
    # reach the truth to rounding (1e-9 leaves room for ill-conditioning of J'J)
    np.testing.assert_allclose(X, np.vstack([TRUTH, TRUTH]), rtol=0, atol=1e-9)
    assert np.all(c < 1e-20)


def test_descent_with_a_fixed_parameter_recovers_the_others():
    free_at, fixed = np.array([0, -1, 1]), np.array([np.nan, 0.6, np.nan])
    X, c = descend([[0.15, np.log(5.0)]], THETA, free_at=free_at, fixed=fixed,
                   lo=LO[[0, 2]], hi=HI[[0, 2]])
    np.testing.assert_allclose(X[0], TRUTH[[0, 2]], rtol=0, atol=1e-9)  # as above
    assert c[0] < 1e-20


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_descent_ends_where_least_squares_does_on_noisy_phases(seed):
    """Phases with 2 deg of noise: the descent's end point is scipy's least-squares optimum
    of the same residual, from the same start inside every trial's hold-in range (as
    `nls` starts: from outside, either method can stop at a local minimum on the range's
    edge, where eq. 15 has a kink)."""
    theta = THETA + np.random.default_rng(seed).normal(0, np.radians(2), F.size)
    x0 = np.array([0.2, 0.55, np.log(12.0)])
    assert np.all(np.abs(lam_of(*params(x0)[1:])) < 1)
    ref = least_squares(residuals, x0, args=(theta,), bounds=(LO, HI), method="trf",
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    X, c = descend(x0, theta, iterations=60)
    # both converge to the one minimum; each stops within its own tolerance of it (the
    # descent's last steps are ~1e-9 on a well-conditioned problem with small residuals)
    np.testing.assert_allclose(X[0], ref.x, rtol=0, atol=1e-7)
    assert c[0] == pytest.approx(2 * ref.cost, rel=1e-9)  # the cost is flat at a minimum


def test_returned_cost_is_the_sum_of_squares_at_the_end_point(rng):
    theta = THETA + rng.normal(0, 0.05, F.size)
    S = np.column_stack([rng.uniform(0, 1, 40), rng.uniform(0.3, 0.9, 40),
                         rng.uniform(np.log(0.5), np.log(100), 40)])
    X, c = descend(S, theta)
    # the same sum of the same squares, in another order: rounding of ~1e-16 per term
    np.testing.assert_allclose(c, [cost(x, theta) for x in X], rtol=1e-12, atol=1e-14)
    # a step is taken only where it lowers the cost
    assert np.all(c <= [cost(s, theta) for s in S])


def test_no_iteration_returns_the_starts_and_their_costs(rng):
    S = np.column_stack([rng.uniform(0, 1, 5), rng.uniform(0.3, 0.9, 5), np.full(5, 2.0)])
    X, c = descend(S, THETA, iterations=0)
    np.testing.assert_array_equal(X, S)
    np.testing.assert_allclose(c, [cost(s, THETA) for s in S], rtol=1e-12)  # as above


def test_descent_never_leaves_the_bounds(rng):
    """Random starts with bounds that exclude the truth (tau_d <= 0.2 s, F_q >= 0.62 Hz):
    every end point is inside, and the clipped descent presses against the bounds."""
    lo, hi = np.array([0.0, 0.62, np.log(0.5)]), np.array([0.2, 3.0, np.log(50.0)])
    S = rng.uniform(lo, hi, (60, 3))
    X, c = descend(S, THETA, lo=lo, hi=hi)
    assert np.all((X >= lo) & (X <= hi))
    assert np.any(X[:, 0] == hi[0]) and np.any(X[:, 1] == lo[1])


def test_on_an_active_bound_the_cost_falls_toward_the_bounded_optimum():
    """The truth's delay (0.25 s) beyond the bound (0.2 s): the descent stays on the bound,
    its cost falls with more steps and never below the bounded optimum, which scipy's
    least_squares finds from the truth moved onto the bound (no point inside the bounds can
    beat a minimum the two methods agree on)."""
    hi = HI.copy()
    hi[0] = 0.2
    ref = least_squares(residuals, np.r_[hi[0], TRUTH[1:]], args=(THETA,), bounds=(LO, hi),
                        method="trf", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert ref.x[0] == pytest.approx(hi[0], abs=1e-12)  # trf keeps a rounding inside
    x0 = np.array([0.15, 0.55, np.log(12.0)])
    costs = []
    for iterations in (10, 30, 300):
        X, c = descend(x0, THETA, iterations=iterations, hi=hi)
        assert X[0, 0] == hi[0]
        costs.append(c[0])
    assert costs[0] >= costs[1] >= costs[2] >= 2 * ref.cost * (1 - 1e-12)  # rounding
    # a clipped step converges slowly along the bound: within 1 % after 300 steps
    # (measured 0.03 %; the finish by least_squares in `nls` does the rest)
    assert costs[2] <= 2 * ref.cost * 1.01
