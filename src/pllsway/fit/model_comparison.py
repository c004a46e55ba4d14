"""PLL or linear system: a comparison of the locked trials' phases calibrated by simulation.

Two models of the phase shift theta_i of a locked trial at frequency f_i and platform
amplitude A_i:

* the PLL, eq. 15 plus the delay: theta = -asin(lambda) - omega tau_d, with
  lambda = 2 (omega - omega_q) / (A A_f) (eq. 29); its free parameters are those of the
  fit (tau_d, F_q, A_f, less the fixed ones), within the fit's bounds;
* a linear time-invariant system: theta = c - omega tau, a delay and a constant phase. Its
  phase does not depend on the amplitude; the PLL's does.

Both are fitted by weighted least squares to the wrapped residuals (weights 1 / v_i, v_i the
variance of trial i's phase, `pllsway.fit.adequacy.phase_variances`, or 1 without a noise
model). The statistic is T = ln(RSS_linear / RSS_pll): positive when the PLL fits better.

An information criterion cannot decide between them on 4-8 trials: AICc's small-sample
penalty alone, 2k + 2k(k + 1) / (n - k - 1), is 30 for the PLL's 3 parameters and 10 for the
linear model's 2 at n = 5, more than the misfit of either. The distribution of T is
simulated instead, under each fitted model in turn (a parametric bootstrap, Williams 1970
for non-nested models): `DRAWS` sets of phases theta_i = model_i + e_i with
e_i ~ N(0, phi v_i), each refitted by both models exactly as the data were. phi is the
model's own residual variance factor, RSS / (n - k), at least 1 when v_i come from a noise
model (the phases then scatter at least as the noise says, and more when the model misses
something: ripple, drift the noise model does not follow). So

* ``p_pll``: the share of the PLL's sets with T at most the data's. Small: the linear
  model fits better than a PLL's phases would let it; the PLL is rejected.
* ``p_linear``: the share of the linear model's sets with T at least the data's. Small:
  the PLL fits better than a linear system's phases would let it; the linear model is
  rejected.

Each counts the data's own set, so neither is 0. When neither is rejected the design cannot
tell the two models apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._phase import wrap
from ..model.analytic import edge_lock_phase

__all__ = ["PhaseComparison", "compare_phase_models", "DRAWS", "PHASE_KEYS"]

#: Simulated phase sets under each model: the p-values resolve 1 / 200.
DRAWS = 199

#: The PLL's phase parameters, in the order of the fit.
PHASE_KEYS = ("tau_d_s", "f_q_hz", "A_f")

_GRID = 13  # starts per free parameter of the PLL fit (refined by Gauss-Newton)
_STEPS = 25  # Levenberg-Marquardt iterations of the PLL fit (it converges in a few)
_TAUS = np.arange(-2.0, 3.0, 0.002)  # delays of the linear fit's starts, s
_LAMBDA_EDGE = 0.999  # |lambda| at which eq. 15's slope is held (it is infinite at 1)


@dataclass(frozen=True)
class PhaseComparison:
    """The calibrated comparison of the PLL with a linear system (module docstring).

    Attributes
    ----------
    statistic : float
        T = ln(RSS_linear / RSS_pll) of the data.
    p_pll, p_linear : float
        Shares of the sets simulated under the fitted PLL with T at most the data's, and
        under the fitted linear model with T at least the data's.
    rss_pll, rss_linear : float
        Weighted residual sums of squares of the data, rad^2 per unit variance.
    linear_tau_s, linear_phase_deg : float
        The linear model's delay (s) and constant phase (deg).
    draws : int
        Sets simulated under each model.
    """

    statistic: float
    p_pll: float
    p_linear: float
    rss_pll: float
    rss_linear: float
    linear_tau_s: float
    linear_phase_deg: float
    draws: int = DRAWS


class _PLLPhases:
    """Eq. 15's phases at the trials, fitted to many phase sets at once."""

    def __init__(self, f, A, bounds: dict, fixed: dict):
        self.w = 2 * np.pi * np.asarray(f, float)
        self.A = np.asarray(A, float)
        self.fixed = {k: float(v) for k, v in fixed.items() if k in PHASE_KEYS}
        self.free = [k for k in PHASE_KEYS if k not in self.fixed]
        # A_f is fitted as ln A_f (it spans decades); the others as they are
        self.lo = np.array([self._to(k, bounds[k][0]) for k in self.free])
        self.hi = np.array([self._to(k, bounds[k][1]) for k in self.free])
        self.starts = self._grid(f)

    @staticmethod
    def _to(key, v):
        return np.log(max(v, 1e-6)) if key == "A_f" else float(v)

    def _grid(self, f):
        axes = []
        for i, k in enumerate(self.free):
            lo, hi = self.lo[i], self.hi[i]
            if k == "f_q_hz":  # where the trials are: far off they cannot all lock
                lo, hi = max(lo, np.min(f) - 0.5), min(hi, np.max(f) + 0.5)
            axes.append(np.linspace(lo, hi, _GRID))
        if not axes:
            return np.zeros((1, 0))
        return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)

    def values(self, x):
        """(tau_d, f_q, A_f), each of shape x.shape[0], from free coordinates `x`."""
        out = []
        for k in PHASE_KEYS:
            if k in self.fixed:
                out.append(np.full(x.shape[0], self.fixed[k]))
                continue
            v = x[:, self.free.index(k)]
            out.append(np.exp(v) if k == "A_f" else v)
        return out

    def predict(self, x):
        """Model phases (rows of x, columns the trials), rad, and lambda."""
        tau, fq, af = (v[:, None] for v in self.values(x))
        return edge_lock_phase(self.w[None, :] / (2 * np.pi), self.A[None, :], fq, af, tau)

    def jacobian(self, x):
        """d theta / d x: rows of x, trials, free coordinates."""
        tau, fq, af = (v[:, None] for v in self.values(x))
        _, lam = self.predict(x)
        inside = np.abs(lam) <= 1
        slope = np.where(inside, 1 / np.sqrt(1 - np.clip(lam, -_LAMBDA_EDGE,
                                                          _LAMBDA_EDGE) ** 2), 0.0)
        cols = {"tau_d_s": -np.broadcast_to(self.w, lam.shape),
                "f_q_hz": slope * 4 * np.pi / (self.A[None, :] * af),
                "A_f": slope * lam}  # d(-asin lam)/d ln A_f = lam / sqrt(1 - lam^2)
        return np.stack([cols[k] for k in self.free], axis=2)

    def fit(self, theta, weights):
        """Weighted least-squares fit to each row of `theta`: (coordinates, RSS)."""
        sw = np.sqrt(weights)[None, :]
        if not self.free:
            x = np.zeros((theta.shape[0], 0))
            return x, _rss(theta, self.predict(x)[0], weights)
        start_phases = self.predict(self.starts)[0]
        x = self.starts[_closest(theta, start_phases, weights)]
        cost = _rss(theta, self.predict(x)[0], weights)
        damping = np.full(theta.shape[0], 1e-3)
        for _ in range(_STEPS):
            r = sw * wrap(theta - self.predict(x)[0])
            J = sw[:, :, None] * self.jacobian(x)
            H = np.einsum("bni,bnj->bij", J, J)
            g = np.einsum("bni,bn->bi", J, r)
            diag = np.einsum("bii->bi", H)
            H = H + (damping[:, None] * (diag + 1e-9))[:, :, None] * np.eye(len(self.free))
            step = np.linalg.solve(H, g[:, :, None])[:, :, 0]
            trial = np.clip(x + step, self.lo, self.hi)
            new = _rss(theta, self.predict(trial)[0], weights)
            better = new < cost
            x = np.where(better[:, None], trial, x)
            cost = np.where(better, new, cost)
            damping = np.where(better, damping / 3, damping * 4)
        return x, cost


def _rss(theta, model, weights):
    return (wrap(theta - model) ** 2) @ weights


def _closest(theta, grid, weights):
    """Index of the row of `grid` (model phases) closest to each row of `theta` by the
    weighted circular distance sum w (1 - cos(theta - grid)): one matrix product, as
    cos(a - b) = cos a cos b + sin a sin b. Starts for the least-squares refinement."""
    x = np.hstack([np.cos(theta), np.sin(theta)]) * np.tile(weights, 2)[None, :]
    y = np.hstack([np.cos(grid), np.sin(grid)])
    return np.argmax(x @ y.T, axis=1)


def _linear_fit(theta, w, weights):
    """theta = c - w tau fitted to each row: (c, tau, RSS). The delay of the largest weighted
    resultant |sum w exp(i (theta + w tau))| over a grid starts weighted least squares on the
    wrapped residuals (the model is linear in c and tau)."""
    z = (np.exp(1j * theta) * weights[None, :]) @ np.exp(1j * np.outer(w, _TAUS))
    tau = _TAUS[np.argmax(np.abs(z), axis=1)]
    c = np.angle(z[np.arange(theta.shape[0]), np.argmax(np.abs(z), axis=1)])
    X = np.stack([np.ones_like(w), -w], axis=1) * np.sqrt(weights)[:, None]
    pinv = np.linalg.pinv(X)
    for _ in range(3):
        r = wrap(theta - (c[:, None] - w[None, :] * tau[:, None])) * np.sqrt(weights)
        d = r @ pinv.T
        c, tau = c + d[:, 0], tau + d[:, 1]
    return wrap(c), tau, _rss(theta, c[:, None] - w[None, :] * tau[:, None], weights)


def _statistic(rss_linear, rss_pll):
    return np.log(np.maximum(rss_linear, 1e-300) / np.maximum(rss_pll, 1e-300))


def _scale(rss: float, dof: int, known: bool) -> float:
    """The variance factor phi of a model's phases: RSS / dof, at least 1 with known
    variances (module docstring)."""
    phi = rss / max(dof, 1)
    return max(phi, 1.0) if known else max(phi, 1e-12)


def compare_phase_models(theta, f, A, variances=None, *, bounds: dict, fixed=None,
                         seed=0, draws: int = DRAWS) -> PhaseComparison:
    """Compare the PLL's phases (eq. 15) with a linear system's, calibrated by simulation.

    Parameters
    ----------
    theta : array_like
        The locked trials' phase shifts, rad.
    f, A : array_like
        Their platform frequencies (Hz) and amplitudes (mm or deg, as the fit's).
    variances : array_like, optional
        Variance of each phase, rad^2 (`pllsway.fit.adequacy.phase_variances`); None: equal,
        unknown variances, estimated from the residuals.
    bounds : dict
        ``{key: (low, high)}`` of tau_d_s (s), f_q_hz (Hz) and A_f.
    fixed : dict, optional
        Values of the PLL's parameters the fit held fixed.
    seed : int, optional
        Seed of the simulated phase sets.
    draws : int, optional
        Sets simulated under each model.

    Returns
    -------
    PhaseComparison
    """
    theta = np.asarray(theta, float)[None, :]
    f, A = np.asarray(f, float), np.asarray(A, float)
    n, w = theta.shape[1], 2 * np.pi * f
    known = variances is not None
    v = np.ones(n) if variances is None else np.asarray(variances, float)
    weights = 1.0 / v
    pll = _PLLPhases(f, A, bounds, fixed or {})
    x, rss_pll = pll.fit(theta, weights)
    c, tau, rss_lin = _linear_fit(theta, w, weights)
    observed = float(_statistic(rss_lin, rss_pll)[0])
    rng = np.random.default_rng([int(seed), 29])
    nulls = {"pll": (pll.predict(x)[0][0], _scale(float(rss_pll[0]), n - len(pll.free), known)),
             "linear": (c[0] - w * tau[0], _scale(float(rss_lin[0]), n - 2, known))}
    simulated = {}
    for name, (phases, phi) in nulls.items():
        sets = phases[None, :] + rng.normal(size=(draws, n)) * np.sqrt(phi * v)[None, :]
        simulated[name] = _statistic(_linear_fit(sets, w, weights)[2],
                                     pll.fit(sets, weights)[1])
    tol = 1e-9
    return PhaseComparison(
        statistic=observed,
        p_pll=float((1 + np.sum(simulated["pll"] <= observed + tol)) / (draws + 1)),
        p_linear=float((1 + np.sum(simulated["linear"] >= observed - tol)) / (draws + 1)),
        rss_pll=float(rss_pll[0]), rss_linear=float(rss_lin[0]),
        linear_tau_s=float(tau[0]), linear_phase_deg=float(np.degrees(c[0])), draws=draws)
