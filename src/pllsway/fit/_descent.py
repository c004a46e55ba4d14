"""Compiled descent of the eq.-15 phase fit from many starts (numba).

`pllsway.fit.nls` descends every start of its phase fit together by Levenberg-Marquardt
steps before scipy's `least_squares` finishes from the best end points. As numpy array
operations over all the starts, a step of that descent was some twenty calls on arrays of a
few dozen elements: ~0.2 ms of call overhead a step, 6-8 ms a fit, a fifth of a bootstrap
replicate. This loop takes each start through the same steps.

It is the compiled twin of `nls._Problem.residuals_many` and `jacobian_many` (eq. 15 with
lambda of eq. 29, `model.analytic.normalized_frequency`, and the wrap of `_phase.wrap`);
a test checks the two against each other. It sums in another order than numpy and solves
the damped normal equations by its own elimination, so its end points agree with the
array form to rounding, not bit for bit: the finish by `least_squares` then converges to
the same optimum. Imported on first use.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .._jit import CACHE

__all__ = ["descend_starts", "eq15_residuals"]

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _params(x, free_at, fixed):
    """(tau_d, F_q, A_f) of the free parameters `x` (log A_f) and the fixed ones."""
    tau = fixed[0] if free_at[0] < 0 else x[free_at[0]]
    f_q = fixed[1] if free_at[1] < 0 else x[free_at[1]]
    a_f = fixed[2] if free_at[2] < 0 else math.exp(x[free_at[2]])
    return tau, f_q, a_f


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def eq15_residuals(x, theta, f, A, free_at, fixed, penalty, r, J):
    """Residuals (into `r`, length 2 M) and, when `J` has rows, their Jacobian (into `J`,
    2 M x n_free) of one point `x`, as `nls._Problem.residuals` and `jacobian` define them:
    the wrapped phase residuals theta - theta_model of eq. 15, rad, then the hold-in
    penalty `penalty` (|lambda| - 1)+ of each trial.

    Parameters
    ----------
    x : ndarray, shape (n_free,)
        The free parameters (tau_d s, F_q Hz, log A_f; in that order, those free).
    theta, f, A : ndarray, shape (M,)
        The trials' phase shifts (rad), frequencies (Hz) and amplitudes (mm).
    free_at : ndarray of int, shape (3,)
        Where tau_d, F_q and A_f are in `x` (-1: fixed).
    fixed : ndarray, shape (3,)
        Their fixed values (A_f itself, not its log; read where `free_at` is -1).
    penalty : float
        rad of residual per unit of |lambda| beyond 1.
    r : ndarray, shape (2 M,)
    J : ndarray, shape (2 M, n_free) or (0, n_free)
    """
    m = theta.size
    tau, f_q, a_f = _params(x, free_at, fixed)
    for i in range(m):
        w = _TWO_PI * f[i]
        lam = 2 * (w - _TWO_PI * f_q) / (A[i] * a_f)
        pred = -math.asin(min(max(lam, -1.0), 1.0)) - tau * w
        r[i] = math.pi - np.mod(math.pi - (theta[i] - pred), _TWO_PI)
        r[m + i] = penalty * max(abs(lam) - 1.0, 0.0)
        if J.shape[0] == 0:
            continue
        slope = 1.0 / math.sqrt(1.0 - lam * lam) if abs(lam) < 1.0 else 0.0
        over = penalty * (1.0 if lam > 0 else -1.0) if abs(lam) > 1.0 else 0.0
        for k in range(3):
            c = free_at[k]
            if c < 0:
                continue
            if k == 0:
                J[i, c], J[m + i, c] = w, 0.0
            else:
                d_lam = -4 * math.pi / (A[i] * a_f) if k == 1 else -lam
                J[i, c], J[m + i, c] = slope * d_lam, over * d_lam


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def _solve(a, b):
    """The solution of the small system a x = b (Gaussian elimination, partial pivoting;
    `a` and `b` are overwritten). A singular `a` gives inf or NaN, where numpy raises; the
    descent's damped matrices are never singular (a positive diagonal, mu >= 1e-9)."""
    n = b.size
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(a[i, c]) > abs(a[p, c]):
                p = i
        if p != c:
            for j in range(n):
                a[c, j], a[p, j] = a[p, j], a[c, j]
            b[c], b[p] = b[p], b[c]
        for i in range(c + 1, n):
            q = a[i, c] / a[c, c]
            for j in range(c, n):
                a[i, j] -= q * a[c, j]
            b[i] -= q * b[c]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]
    return b


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def descend_starts(X, theta, f, A, free_at, fixed, lo, hi, penalty, iterations):
    """Levenberg-Marquardt steps from each row of `X`, as `nls._descend` describes them
    (its own damping a start, steps clipped to [lo, hi], a step taken only where it lowers
    the cost). Returns the end points (S, n_free) and their costs."""
    S, n = X.shape
    m2 = 2 * theta.size
    X = X.copy()
    cost = np.empty(S)
    r, r_new = np.empty(m2), np.empty(m2)
    J, none = np.empty((m2, n)), np.empty((0, n))
    a, g, trial = np.empty((n, n)), np.empty(n), np.empty(n)
    for s in range(S):
        x = X[s]
        eq15_residuals(x, theta, f, A, free_at, fixed, penalty, r, none)
        c = 0.0
        for i in range(m2):
            c += r[i] * r[i]
        mu = 1e-2
        for _ in range(iterations):
            eq15_residuals(x, theta, f, A, free_at, fixed, penalty, r, J)
            for i in range(n):
                g[i] = 0.0
                for k in range(m2):
                    g[i] -= J[k, i] * r[k]
                for j in range(n):
                    t = 0.0
                    for k in range(m2):
                        t += J[k, i] * J[k, j]
                    a[i, j] = t
            for i in range(n):
                a[i, i] += mu * (a[i, i] + 1e-12)
            step = _solve(a, g)
            for i in range(n):
                trial[i] = min(max(x[i] + step[i], lo[i]), hi[i])
            eq15_residuals(trial, theta, f, A, free_at, fixed, penalty, r_new, none)
            c_new = 0.0
            for i in range(m2):
                c_new += r_new[i] * r_new[i]
            if c_new < c:
                x[:] = trial
                c = c_new
                mu = max(mu / 3, 1e-9)
            else:
                mu = min(mu * 4, 1e9)
        cost[s] = c
    return X, cost
