"""Identification by nonlinear least squares, method "nls": a consistent fit of eq. 15.

The paper's chain (eq. 17-26) is a set of heuristics: A_f from a design rule (eq. 19),
omega_q from a straight line through residual phases that really follow an arcsine which
depends on the platform amplitude too, A_q read off the quiet trial. Here:

* tau_d, F_q and A_f are fitted jointly to the locked trials' phase shifts with the full
  eq. 15, theta_i = -asin(2 (omega_i - omega_q) / (A_i A_f)) - tau_d omega_i, on wrapped
  residuals, within bounds, from many starting points (the cost is multi-modal: starts
  from the geometry of eq. 15 and a blind grid, all descended together, `_fit_phases`). The
  phases are the continuous least-squares ones (`theta_ls_rad`): the lag phase of eq. 8
  moves in steps of 2 pi f / fs, which an optimiser sees as a staircase. A trial outside
  the model's hold-in range (|lambda| >= 1) adds a penalty, so the fit stays where every
  locked trial can lock.
* With four or more locked trials, A_q and g come from the trials' amplitudes B_i (eq. 23
  with A_q as the intercept); otherwise A_q from the quiet trial at F_q (eq. 8-9) and g from
  eq. 23 with that A_q, both kept physical (`pllsway.fit.amplitude`). phi_q and the AR noise
  (Burg's) come from the quiet trial.
* Identifiability is reported: locked trials against free parameters, the rank and the
  condition number of the Jacobian at the optimum, and which parameters trade off. A
  parameter the data do not determine is None, with a plain-language warning.

Any parameter can be fixed (`fixed`) or bounded (`bounds`) by the user.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from .._phase import wrap
from .._threads import one_blas_thread
from ..defaults import DEFAULT_MAX_AR_ORDER
from ..errors import PllswayInputError
from ..model.analytic import edge_lock_phase, normalized_frequency
from ..model.pll import limits_text, within_limits
from ..options import check_part
from .amplitude import check_gain_domain, fit_amplitude_model
from .paper import Identification, undetermined
from .provenance import nls_basis
from .quiet import oscillator_near, qs_oscillator, residual_noise
from .refine import refine_by_simulation

__all__ = ["NLSOptions", "identify_nls", "PHASE_PARAMETERS", "DEFAULT_BOUNDS",
           "phase_residuals", "HOLD_IN_PENALTY", "SENSITIVITY_LIMITS"]

PHASE_PARAMETERS = ("tau_d_s", "f_q_hz", "A_f")

#: Default bounds: delays up to 1 s, centre frequencies 0.05-3 Hz, loop gains 0.01-1000.
DEFAULT_BOUNDS = {"tau_d_s": (0.0, 1.0), "f_q_hz": (0.05, 3.0), "A_f": (0.01, 1000.0)}

_PENALTY = 10.0  # rad of residual per unit of |lambda| beyond 1
HOLD_IN_PENALTY = _PENALTY
#: Largest move of a parameter per degree of phase error before the design is said not to
#: determine it: 10 ms, 0.01 Hz, 10 % (twice the recovery targets of docs/trust.md)
_SENSITIVITY_LIMITS = {"tau_d_s": 0.010, "f_q_hz": 0.010, "A_f": 0.10}
SENSITIVITY_LIMITS = _SENSITIVITY_LIMITS
_REFINE_ROUNDS = 2  # amplitude model, then phases by simulation; twice
#: Delay grid step of the geometric starts, s: a phase moves by omega times it, 4 deg at
#: 1.2 Hz, well inside the basin of a minimum of eq. 15 (which spans tens of degrees)
_TAU_STEP_S = 0.01
#: Local minima of the delay profile started from, best first (the cost along the delay
#: has about one minimum per 2 pi / omega of wrap): alone, the three best reached the blind
#: grid's minimum on 583 of 587 random designs; with the grid, on 586 (tests/fit/test_nls.py)
_GEOMETRIC_KEEP = 3
#: A start's loop gain is at least this times the smallest that holds every trial in range
_START_MARGIN = 1.1
#: Levenberg-Marquardt steps taken from every start together (`_descend`), and how many of
#: the best distinct end points scipy's least_squares then finishes
_DESCENT_STEPS = 30
_POLISHED = 2
_COND_LIMIT = 1e6  # Jacobian condition number above which parameters are called traded off
# |correlation| of two estimates above which one is undetermined when the other is: 0.9
# means 81 % of one's variance moves with the other
_PARTNER_CORRELATION = 0.9


def _number(x) -> bool:
    """A real number (not a bool, not text); NaN and inf are `_check_physical`'s to refuse."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


@dataclass(frozen=True)
class NLSOptions:
    """Options of the "nls" fit.

    Attributes
    ----------
    fixed : dict
        Parameters held at a value, e.g. ``{"tau_d_s": 0.25}`` (keys of PHASE_PARAMETERS,
        and tau_f_s, which the steady-state phases do not determine: eq. 17 otherwise).
    bounds : dict
        ``{key: (lo, hi)}`` replacing `DEFAULT_BOUNDS` entries.
    f_q_starts : int
        Starting values of F_q spread over the trials' frequency range (+-0.2 Hz), each
        tried with two delays and two loop gains, besides the starts from the geometry of
        eq. 15 (`_Problem.geometric_starts`).
    refine : bool
        After the steady-state fit, refit the phase parameters on simulations of the full
        model (ripple, the 0.1 Hz filters and transients included, `pllsway.fit.refine`),
        whenever the steady-state fit determines them (none traded off or on a bound); kept
        only when it lowers the RMS phase residual measurably. On by default: eq. 15 alone is
        biased against the full model (docs/trust.md); it costs ~50 simulations of each
        locked trial (~0.3 s a subject with five 120 s trials, times the bootstrap's
        replicates).
    """

    fixed: dict = field(default_factory=dict)
    bounds: dict = field(default_factory=dict)
    f_q_starts: int = 9
    refine: bool = True

    def __post_init__(self):
        check_part(self, "nls")
        self._check_types()
        for key in list(self.fixed) + list(self.bounds):
            if key == "tau_f_s" and key in self.fixed and key not in self.bounds:
                if not float(self.fixed[key]) > 0:
                    raise PllswayInputError(f"fixed tau_f_s={self.fixed[key]!r} must be > 0",
                                            parameter="fixed")
                continue
            if key not in PHASE_PARAMETERS:
                raise PllswayInputError(f"{key!r} cannot be fixed or bounded; the phase "
                                        f"parameters are {', '.join(PHASE_PARAMETERS)}",
                                        parameter="fixed" if key in self.fixed else "bounds")
        for key, (lo, hi) in self.bounds.items():
            if not lo < hi:
                raise PllswayInputError(f"bounds {key}=({lo:g}, {hi:g}) need lo < hi",
                                        parameter="bounds")
        self._check_physical()

    def _check_types(self):
        """fixed: {key: number}; bounds: {key: (lo, hi)} of numbers; both made plain
        (the checks of `pllsway.options.check_option`, by entry)."""
        fixed, bounds = self.fixed, self.bounds
        if not isinstance(fixed, dict) or not all(
                isinstance(k, str) and _number(v) for k, v in fixed.items()):
            raise PllswayInputError(f"fixed={fixed!r} must map parameter keys to numbers",
                                    parameter="fixed")
        if not isinstance(bounds, dict) or not all(
                isinstance(k, str) and not isinstance(v, (str, bytes)) and hasattr(v, "__len__")
                and len(v) == 2 and all(_number(x) for x in v) for k, v in bounds.items()):
            raise PllswayInputError(f"bounds={bounds!r} must map parameter keys to (lo, hi) "
                                    f"pairs of numbers", parameter="bounds")
        object.__setattr__(self, "fixed", {k: float(v) for k, v in fixed.items()})
        object.__setattr__(self, "bounds", {k: (float(v[0]), float(v[1]))
                                            for k, v in bounds.items()})
        if self.f_q_starts < 1:
            raise PllswayInputError(f"f_q_starts={self.f_q_starts} must be >= 1",
                                    parameter="f_q_starts")

    def _check_physical(self):
        """Fixed values and bounds within the model's physical ranges (`MODEL_LIMITS`):
        NaN, inf or 1e300 gave a fit of nothing (A_f "held at inf") or overflow warnings."""
        for key, values, what in ([(k, (v,), "fixed") for k, v in self.fixed.items()]
                                  + [(k, tuple(v), "bounds") for k, v in self.bounds.items()]):
            for v in values:
                if not within_limits(key, float(v)):
                    raise PllswayInputError(f"{what} {key}={float(v)!r} is outside the "
                                            f"physical range ({limits_text(key)})",
                                            parameter=what)

    def bound(self, key):
        """(lo, hi) of a parameter."""
        return tuple(float(x) for x in self.bounds.get(key, DEFAULT_BOUNDS[key]))

    def to_dict(self) -> dict:
        """Plain dictionary for model.json."""
        return {"fixed": {k: float(v) for k, v in sorted(self.fixed.items())},
                "bounds": {k: list(self.bound(k)) for k in PHASE_PARAMETERS},
                "f_q_starts": int(self.f_q_starts), "refine": bool(self.refine)}


#: No parameter fixed, the default bounds (`phase_residuals`)
_FREE = NLSOptions()


def _predict(tau_d, f_q, A_f, f, A):
    """Model phase (rad) and lambda of each trial: `pllsway.model.analytic.edge_lock_phase`.

    Unlike `pllsway.model.analytic.lock_phase` (NaN outside the hold-in range), lambda is
    held at the range's edge: the optimiser needs finite residuals, and the penalty on
    |lambda| > 1 pulls it back inside.
    """
    return edge_lock_phase(f, A, f_q, A_f, tau_d)


class _Problem:
    """Residuals in the free parameters (tau_d, F_q, log A_f minus the fixed ones)."""

    def __init__(self, theta, f, A, options: NLSOptions):
        self.theta, self.f, self.A = theta, f, A
        self.w = 2 * np.pi * f
        self.fixed = {k: float(v) for k, v in options.fixed.items() if k in PHASE_PARAMETERS}
        self.free = [k for k in PHASE_PARAMETERS if k not in self.fixed]
        lo, hi = [], []
        for k in self.free:
            a, b = options.bound(k)
            if k == "A_f":
                a, b = np.log(max(a, 1e-9)), np.log(b)
            lo.append(a)
            hi.append(b)
        self.lo, self.hi = np.array(lo), np.array(hi)

    def params(self, x):
        p = dict(self.fixed)
        for k, v in zip(self.free, x):
            p[k] = float(np.exp(v)) if k == "A_f" else float(v)
        return p

    def columns(self, X):
        """tau_d (s), F_q (Hz) and A_f of each row of free parameters `X` (S, n_free), as
        (S, 1) columns (fixed ones repeated)."""
        X = np.atleast_2d(np.asarray(X, float))
        out = []
        for k in PHASE_PARAMETERS:
            if k in self.fixed:
                out.append(np.full((len(X), 1), self.fixed[k]))
            else:
                v = X[:, self.free.index(k), None]
                out.append(np.exp(v) if k == "A_f" else v)
        return out

    def residuals(self, x):
        """Wrapped phase residuals (rad) and the hold-in penalty of one point."""
        return self.residuals_many(x)[0]

    def residuals_many(self, X):
        """`residuals` of each row of `X` (S, n_free): (S, 2 n_trials)."""
        tau_d, f_q, a_f = self.columns(X)
        pred, lam = _predict(tau_d, f_q, a_f, self.f, self.A)  # (S, n_trials) each
        over = _PENALTY * np.maximum(np.abs(lam) - 1.0, 0.0)
        return np.hstack([wrap(self.theta - pred), over])

    def jacobian(self, x):
        """d residuals / d x of one point (`jacobian_many`)."""
        return self.jacobian_many(x)[0]

    def jacobian_many(self, X):
        """d residuals / d x in closed form, (S, 2 n_trials, n_free): rows as `residuals`,
        a column per free parameter, from eq. 15 with lambda = 4 pi (f - F_q) / (A A_f):
        d/d tau_d = omega; d/d F_q = -4 pi / (A A_f sqrt(1 - lambda^2)); d/d log A_f =
        -lambda / sqrt(1 - lambda^2); zero where lambda is clipped, where the penalty's rows
        take P sign(lambda) d lambda. Finite differences cost one residual evaluation per
        parameter and were half of a fit's time."""
        _, f_q, a_f = self.columns(X)
        lam = normalized_frequency(self.f, self.A, f_q, a_f)
        inside = np.abs(lam) < 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.where(inside, 1.0 / np.sqrt(np.where(inside, 1.0 - lam * lam, 1.0)),
                             0.0)  # d arcsin(clip(lambda)) / d lambda
        d_lam = {"tau_d_s": np.zeros_like(lam), "f_q_hz": -4 * np.pi / (self.A * a_f),
                 "A_f": -lam}  # d lambda / d (tau_d, F_q, log A_f)
        over = np.where(np.abs(lam) > 1.0, _PENALTY * np.sign(lam), 0.0)
        phase = [np.broadcast_to(self.w, lam.shape) if k == "tau_d_s" else slope * d_lam[k]
                 for k in self.free]
        penalty = [over * d_lam[k] for k in self.free]
        return np.concatenate([np.stack(phase, axis=-1), np.stack(penalty, axis=-1)], axis=1)

    def starts(self, n_f):
        """A blind grid of starting points: `n_f` values of F_q over the trials' range
        (+-0.2 Hz), each with two delays and two loop gains above the smallest that holds
        every trial in range."""
        f = self.w / (2 * np.pi)
        f_lo, f_hi = self.bound_of("f_q_hz")
        grid_f = np.linspace(max(f_lo, f.min() - 0.2), min(f_hi, f.max() + 0.2), max(1, n_f))
        out = []
        for fq in grid_f:
            dw = np.abs(self.w - 2 * np.pi * fq)
            af_min = max(float(np.max(2 * dw / self.A)), 1e-2)
            for tau in (0.1, 0.3):
                for mult in (1.5, 5.0):
                    out.append(self.x_of({"tau_d_s": tau, "f_q_hz": fq,
                                          "A_f": af_min * mult}))
        return out

    def x_of(self, values: dict):
        """The free parameters of `values` (floats, or arrays of one length for many
        points) in the problem's parametrisation (log A_f), just inside the bounds:
        shape (n_free,), or (S, n_free) for arrays."""
        rows = [np.log(values[k]) if k == "A_f" else values[k] for k in self.free]
        x = (np.asarray(rows, float).T if self.free
             else np.zeros((np.size(values["tau_d_s"]), 0)))
        return np.clip(x, self.lo + 1e-9, self.hi - 1e-9)

    def geometric_starts(self, keep: int = _GEOMETRIC_KEEP):
        """Starting points from the geometry of eq. 15, or [] where it gives none.

        For a delay tau_d, eq. 15 says lambda_i = -sin(theta_i + tau_d omega_i), and by
        eq. 29 A_i lambda_i = (4 pi / A_f)(f_i - F_q): a straight line in f_i whose slope
        gives A_f and whose zero gives F_q. Over a grid of delays (`_TAU_STEP_S`) that line
        is fitted by least squares (or with the fixed F_q or A_f), the eq.-15 cost of each
        delay's parameters is computed, and the `keep` best local minima of that profile
        are returned. A grid of delays is enough because, for a given delay, the other two
        parameters follow in closed form; the delay's grid step moves a phase by at most
        omega tau_step (4 deg at 1.2 Hz), well inside the basin of its minimum."""
        taus = self._delay_grid()
        # the nearest phase eq. 15 reaches is within +-pi/2: a trial beyond it wants the
        # edge of the hold-in range, lambda = +-1
        near = np.clip(wrap(self.theta + taus[:, None] * self.w), -np.pi / 2, np.pi / 2)
        f, y = self.w / (2 * np.pi), self.A * -np.sin(near)
        f_q, slope = self._line(f, y)
        if f_q is None:
            return []
        with np.errstate(divide="ignore", invalid="ignore"):
            a_f = np.where(slope > 0, 4 * np.pi / slope, np.nan)
        lo_f, hi_f = self.bound_of("f_q_hz")
        lo_a, hi_a = (np.exp(v) for v in self.bound_of("A_f")) if "A_f" in self.free else \
            (self.fixed["A_f"],) * 2
        f_q = np.clip(f_q, lo_f, hi_f)
        # inside the hold-in range of every trial (|lambda| <= 1 / _START_MARGIN): from
        # outside, the optimiser stops at the range's edge, where eq. 15 has a kink
        holds = _START_MARGIN * np.max(4 * np.pi * np.abs(f - f_q[:, None]) / self.A, axis=1)
        a_f = np.clip(np.fmax(a_f, holds), lo_a, hi_a)
        X = self.x_of({"tau_d_s": taus, "f_q_hz": f_q, "A_f": a_f})
        with np.errstate(invalid="ignore"):
            cost = np.sum(self.residuals_many(X) ** 2, axis=1)
        i = np.flatnonzero(np.isfinite(cost))
        if not i.size:
            return []
        c = np.r_[np.inf, cost[i], np.inf]  # local minima of the profile, ends included
        minima = i[(c[1:-1] <= c[:-2]) & (c[1:-1] <= c[2:])]
        return list(X[minima[np.argsort(cost[minima], kind="stable")][:keep]])

    def _delay_grid(self):
        lo, hi = self.bound_of("tau_d_s")
        if hi <= lo:
            return np.array([lo])
        return np.linspace(lo, hi, int(np.ceil((hi - lo) / _TAU_STEP_S)) + 1)

    def _line(self, f, y):
        """F_q and the slope 4 pi / A_f of y = slope (f - F_q), a row of y per delay, with
        the parameters held fixed held; (None, None) where the trials cannot tell them
        (one frequency with F_q and A_f both free, or F_q at every trial's frequency)."""
        if "f_q_hz" not in self.free:
            d = f - self.fixed["f_q_hz"]
            if not np.any(d):
                return None, None
            slope = (y @ d) / (d @ d) if "A_f" in self.free else \
                np.full(len(y), 4 * np.pi / self.fixed["A_f"])
            return np.full(len(y), self.fixed["f_q_hz"]), slope
        if "A_f" not in self.free:
            slope = 4 * np.pi / self.fixed["A_f"]
            return np.mean(f - y / slope, axis=1), np.full(len(y), slope)
        d = f - f.mean()
        if not np.any(d):
            return None, None
        slope = (y @ d) / (d @ d)
        with np.errstate(divide="ignore", invalid="ignore"):
            f_q = f.mean() - y.mean(axis=1) / slope
        return f_q, slope

    def compiled(self) -> tuple:
        """The problem as `pllsway.fit._descent` takes it: theta (rad), f (Hz), A (mm),
        where each of tau_d, F_q, A_f is among the free parameters (-1: fixed), and the
        fixed values."""
        free_at = np.array([self.free.index(k) if k in self.free else -1
                            for k in PHASE_PARAMETERS], dtype=np.int64)
        fixed = np.array([self.fixed.get(k, np.nan) for k in PHASE_PARAMETERS])
        return (np.ascontiguousarray(self.theta, float), np.ascontiguousarray(self.f, float),
                np.ascontiguousarray(self.A, float), free_at, fixed)

    def bound_of(self, key):
        if key in self.free:
            i = self.free.index(key)
            return self.lo[i], self.hi[i]
        return self.fixed[key], self.fixed[key]


def phase_residuals(theta, f, A, params: dict) -> tuple[np.ndarray, np.ndarray]:
    """The fit's residuals of eq. 15 at one point, and their Jacobian.

    Parameters
    ----------
    theta, f, A : ndarray, shape (n,)
        Measured phase shifts (rad), platform frequencies (Hz) and amplitudes (mm, deg).
    params : dict
        tau_d_s (s), f_q_hz (Hz) and A_f (rad/s per mm).

    Returns
    -------
    (ndarray, ndarray)
        The wrapped phase residuals (rad) followed by the hold-in penalties
        (`HOLD_IN_PENALTY` per unit of |lambda| beyond 1), shape (2 n,), and their
        derivatives in (tau_d, F_q, log A_f), shape (2 n, 3).
    """
    problem = _Problem(np.asarray(theta, float), np.asarray(f, float), np.asarray(A, float),
                       _FREE)
    x = np.array([params["tau_d_s"], params["f_q_hz"], np.log(params["A_f"])])
    return problem.residuals(x), problem.jacobian(x)


def _fit_phases(problem: _Problem, n_starts: int):
    """The least-squares solution of eq. 15 of lowest cost.

    Every start (the geometric ones and the blind grid of `n_starts` values of F_q) is
    descended at once by `_descend`; scipy's `least_squares` then finishes from the
    `_POLISHED` best distinct end points, and the one of lowest cost is returned. A call of
    `least_squares` costs ~0.4 ms an iteration on this 3-parameter problem, nearly all of
    it bookkeeping, so 36 starts finished one by one took ~0.2 s a subject."""
    starts = problem.geometric_starts() + problem.starts(n_starts)
    X, cost = _descend(problem, np.array(starts))
    order = np.argsort(cost, kind="stable")
    chosen: list = []
    for i in order:
        if len(chosen) == _POLISHED:
            break
        if all(np.max(np.abs(X[i] - X[j])) > 1e-3 for j in chosen):
            chosen.append(i)
    return _best_fit(problem, [X[i] for i in chosen])


def _descend(problem: _Problem, X, iterations: int = _DESCENT_STEPS):
    """Levenberg-Marquardt steps from many starts at once, each start with its own damping,
    the steps clipped to the bounds; a step is taken only where it lowers the cost.

    A step solves (J'J + mu diag(J'J + 1e-12)) dx = -J'r; mu is divided by 3 after a step
    taken and multiplied by 4 after one refused (within 1e-9..1e9), from 1e-2. The loop is
    compiled (`pllsway.fit._descent`, the twin of `residuals_many` and `jacobian_many`).

    Parameters
    ----------
    problem : _Problem
    X : ndarray, shape (S, n_free)
        The starting points.
    iterations : int

    Returns
    -------
    (ndarray, ndarray)
        The end points (S, n_free) and their costs (sums of squared residuals).
    """
    from ._descent import descend_starts  # numba: imported on first fit only

    theta, f, A, free_at, fixed = problem.compiled()
    return descend_starts(np.ascontiguousarray(X, dtype=float), theta, f, A, free_at, fixed,
                          problem.lo, problem.hi, _PENALTY, iterations)


def _best_fit(problem: _Problem, starts):
    """The least-squares solution of lowest cost from `starts` (the first of equals)."""
    from scipy.optimize import least_squares  # slow to import: only when used

    best = None
    for x0 in starts:
        sol = least_squares(problem.residuals, x0, jac=problem.jacobian,
                            bounds=(problem.lo, problem.hi), method="trf", x_scale="jac",
                            max_nfev=400)
        if best is None or sol.cost < best.cost - 1e-12:
            best = sol
    return best


def _identifiability(problem, sol, n_locked, on_bounds=False) -> tuple[list, list, dict]:
    """Rank and condition of the Jacobian, and what the data do not determine (the
    sensitivity only at an optimum inside the bounds: on a bound it means nothing).

    Returns
    -------
    (list of str, list of str, dict)
        The parameters that trade off, the warnings, and the details for model.json.
    """
    J = sol.jac[:n_locked]  # phase residuals only (the penalty is zero at a valid optimum)
    s = np.linalg.svd(J, compute_uv=False) if J.size else np.array([])
    n_free = len(problem.free)
    rank = int(np.sum(s > s.max() * 1e-8)) if s.size else 0
    cond = float(s.max() / s.min()) if s.size and s.min() > 0 else float("inf")
    rms = float(np.degrees(np.sqrt(np.mean(sol.fun[:n_locked] ** 2))))
    details = dict(n_free=n_free, dof=n_locked - n_free, jacobian_rank=rank,
                   jacobian_cond=cond, cost=float(sol.cost), rms_phase_residual_deg=rms)
    warnings: list[str] = []
    traded: list[str] = []
    if rank < n_free or cond > _COND_LIMIT:
        _, _, vt = np.linalg.svd(J)
        weak = vt[-1]
        traded = [problem.free[i] for i in np.argsort(-np.abs(weak)) if abs(weak[i]) > 0.3]
        warnings.append(
            f"{', '.join(traded)} trade off: the Jacobian of the phase fit has rank {rank} of "
            f"{n_free} (condition {cond:.3g}); the data do not pin them down separately. "
            f"Trials that spread lambda over -1..1 at two or more amplitudes would.")
    elif not on_bounds:
        more_warnings, more_details = _sensitivity(problem, J)
        warnings += more_warnings
        details.update(more_details)
    if not traded and n_locked == n_free:
        warnings.append(
            f"{n_locked} locked trials for {n_free} phase parameters: no degree of freedom is "
            f"left to judge the fit by; its RMS phase residual is {rms:.3g} deg (a model that "
            f"explains the phases passes through them, near 0 deg), so it says nothing of the "
            f"fit's uncertainty")
    return traded, warnings, details


def _sensitivity(problem, J) -> tuple[list, dict]:
    """How far a 1 deg phase error moves each free parameter, and a warning naming the ones
    that trade off when that exceeds `_SENSITIVITY_LIMITS` (the model itself is only good
    to about 1 deg: ripple, phase resolution): (warnings, details)."""
    est = _covariance(J)
    if est is None:
        return [], {}
    cov, sd = est
    per_deg = sd * np.radians(1.0)  # s, Hz, and relative for A_f (fitted as log A_f)
    moves_per_deg = {k: float(v) for k, v in zip(problem.free, per_deg)}
    details: dict = {"sensitivity_per_deg": moves_per_deg}
    weak = [k for k, v in zip(problem.free, per_deg) if v > _SENSITIVITY_LIMITS[k]]
    if not weak:
        return [], details
    details["weakly_determined"] = weak
    unit = {"tau_d_s": lambda v: f"{v * 1e3:.0f} ms", "f_q_hz": lambda v: f"{v:.3f} Hz",
            "A_f": lambda v: f"{100 * v:.0f} %"}
    moves = " and ".join(f"{k} by {unit[k](moves_per_deg[k])}" for k in weak)
    who = f"the phases determine {', '.join(weak)} poorly on this design"
    if len(sd) > 1:
        corr = cov / np.outer(sd, sd)
        pairs = [(abs(corr[i, j]), i, j) for i in range(len(sd)) for j in range(len(sd))
                 if i < j and (problem.free[i] in weak or problem.free[j] in weak)]
        r, i, j = max(pairs)
        if r > _PARTNER_CORRELATION:
            who = (f"{problem.free[i]} and {problem.free[j]} trade off on this design "
                   f"(correlation {corr[i, j]:.3f})")
    return [f"{who}: a 1 deg error in the phases moves {moves}; trials that spread "
            f"lambda over -1..1 at two or more amplitudes separate them"], details


def _at_bounds(problem, x) -> dict:
    """Parameters the optimiser pushed onto a bound, {key: "lower" | "upper"}."""
    out = {}
    for i, k in enumerate(problem.free):
        span = problem.hi[i] - problem.lo[i]
        lower = x[i] - problem.lo[i] < 1e-6 * span
        if lower or problem.hi[i] - x[i] < 1e-6 * span:
            out[k] = "lower" if lower else "upper"
    return out


def _bound_warnings(problem, x, bounds: dict) -> list:
    """One warning per parameter of `bounds` (`_at_bounds`), with its value at `x`."""
    values = problem.params(x)
    return [f"{k} ends on its {side} bound ({values[k]:.4g}): undetermined by the data "
            f"(bounds {k}=LO:HI move it if the bound is wrong)" for k, side in bounds.items()]


def _covariance(J):
    """(J^T J)^-1 of the phase residuals' Jacobian and its standard deviations (per rad of
    phase error), or None when it is singular."""
    try:
        cov = np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        return None
    sd = np.sqrt(np.abs(np.diag(cov)))
    if not np.all(sd > 0) or not np.all(np.isfinite(sd)):
        return None
    return cov, sd


def _partners(problem, sol, n_locked, lost: dict) -> dict:
    """Parameters undetermined because a partner in a trade-off is: {key: reason}.

    A_f measures the frequency offset omega - omega_q per unit amplitude (eq. 15), so it is
    undetermined with F_q; otherwise a parameter goes with an undetermined one when their
    correlation at the optimum exceeds `_PARTNER_CORRELATION` in magnitude.
    """
    out: dict = {}
    est = _covariance(sol.jac[:n_locked])
    corr = None if est is None else est[0] / np.outer(est[1], est[1])
    for key, why in lost.items():
        partners = []
        if key == "f_q_hz" and "A_f" in problem.free:
            partners.append("A_f")
        if corr is not None and key in problem.free:
            i = problem.free.index(key)
            partners += [k for j, k in enumerate(problem.free)
                         if j != i and abs(corr[i, j]) > _PARTNER_CORRELATION]
        for k in partners:
            if k not in lost and k not in out:
                out[k] = f"undetermined: it trades off with {key}, which {why}"
    return out


@dataclass(frozen=True)
class _PhaseFit:
    """The steady-state fit of eq. 15 (`_steady_state_fit`).

    ``x`` holds the free parameters in the problem's parametrisation (log A_f), ``params``
    every phase parameter by key; ``at_bounds`` {key: side}; ``undetermined`` the keys the
    data do not determine (traded off, or with a partner that is), with ``reasons``.
    """

    x: np.ndarray
    params: dict
    at_bounds: dict
    undetermined: list
    reasons: dict
    warnings: list
    details: dict


def _steady_state_fit(problem: _Problem, n_starts: int, n_locked: int) -> _PhaseFit:
    """Fit eq. 15 (`_fit_phases`) and say what it determines: rank and condition, bounds,
    partners in a trade-off (nothing to fit when every phase parameter is fixed)."""
    if not problem.free:
        return _PhaseFit(np.zeros(0), dict(problem.fixed), {}, [], {}, [], {})
    sol = _fit_phases(problem, n_starts)
    bounds = _at_bounds(problem, sol.x)
    traded, warnings, details = _identifiability(problem, sol, n_locked, bool(bounds))
    warnings += _bound_warnings(problem, sol.x, bounds)
    lost = {k: "the data do not pin down separately" for k in traded}
    lost.update({k: f"ended on its {side} bound" for k, side in bounds.items()})
    partners = _partners(problem, sol, n_locked, lost)
    warnings += [f"{k} {why}" for k, why in partners.items()]
    reasons = {**{k: "undetermined: it trades off with the other phase parameters (Jacobian "
                     "rank or condition)" for k in traded}, **partners}
    return _PhaseFit(sol.x, problem.params(sol.x), bounds, traded + list(partners), reasons,
                     warnings, details)


def _filter_time_constant(options: NLSOptions, w) -> tuple[float, str]:
    """tau_f (s) and where it came from: the user's value, or eq. 17 at the lowest locked
    platform frequency (the steady-state phases do not determine it)."""
    if "tau_f_s" in options.fixed:
        return float(options.fixed["tau_f_s"]), "fixed by the user"
    return (float(np.max(1 / (2 * w))),
            "eq. 17 (the steady-state phase does not depend on tau_f)")


@dataclass(frozen=True)
class _Subject:
    """What the amplitude model and the refinement read of a subject: its locked trials,
    their platform signals (None when not given), the quiet record and the sampling rate,
    and the AR noise options (`identify_nls`'s ar_order, max_ar_order, ar_method)."""

    locked: list
    platforms: list | None
    quiet: np.ndarray | None
    fs: float | None
    noise_order: dict


def _refinement(problem: _Problem, phases: _PhaseFit, subject: _Subject,
                tau_f: float) -> tuple[dict, dict, list, dict]:
    """The steady-state fit refined by simulations of the full model (`refine_by_simulation`,
    `_REFINE_ROUNDS` rounds of the amplitude model at the current phases, then the phases).

    Returns
    -------
    (dict, dict, list of str, dict)
        The phase parameters, the bounds the simulated fit ran onto (which the formula's did
        not), the warnings and the details (``refine``).
    """
    x = phases.x
    record: dict = {}
    amplitude = None
    platforms = subject.platforms or []
    for _ in range(_REFINE_ROUNDS):
        start, _, _ = _amplitudes(subject, problem.params(x)["f_q_hz"], with_noise=False)
        amplitude = None if start["g"] is None else (start["A_q_mm"], start["g"])
        x, record = refine_by_simulation(
            problem, x, tau_f=tau_f, phi_q=start["phi_q_rad"] or 0.0, platforms=platforms,
            freqs_hz=[t.f_platform_hz for t in subject.locked], fs=subject.fs,
            amplitude=amplitude)
    record["signal"] = "cop" if amplitude else "x_p"
    moved = _at_bounds(problem, x)  # the simulated fit ran onto a bound the formula's did not
    return problem.params(x), moved, _bound_warnings(problem, x, moved), {"refine": record}


def _refine_if_determined(problem, phases: _PhaseFit, subject: _Subject, tau_f: float,
                          refine: bool) -> tuple[dict, dict, list, dict]:
    """`_refinement` where the options ask for it and the steady-state fit determines every
    free parameter; else the steady-state parameters, with the reason (same returns)."""
    if not refine or not problem.free:
        return phases.params, {}, [], {}
    if phases.undetermined or phases.at_bounds:
        lost = list(dict.fromkeys(list(phases.at_bounds) + list(phases.undetermined)))
        return phases.params, {}, [f"refinement by simulation skipped: {', '.join(lost)} not "
                                   f"determined by the steady-state fit"], {}
    if subject.platforms is None or subject.fs is None:
        return phases.params, {}, [], {
            "refine_skipped": "no platform signals given (platforms, fs)"}
    return _refinement(problem, phases, subject, tau_f)


def _amplitudes(subject: _Subject, f_q, with_noise=True) -> tuple[dict, list, dict]:
    """A_q, phi_q, g and the noise model (see module docstring; the noise model only
    `with_noise`: the refinement's rounds and a bootstrap replicate do not use it), with the
    warnings and the details: (values, warnings, details)."""
    out: dict = {"A_q_mm": None, "phi_q_rad": None, "g": None, "noise": None}
    warnings: list[str] = []
    details: dict = {}
    locked, fs = subject.locked, subject.fs
    w_q = 2 * np.pi * f_q
    if subject.quiet is not None:
        q = np.asarray(subject.quiet, float)
        s, warnings, details = qs_oscillator(q, fs, f_q)
        if s is not None:
            out["A_q_mm"], out["phi_q_rad"] = s.amplitude, s.phase
        # the noise without the record's own best oscillator near F_q, not the one at F_q:
        # a residual that keeps what an error in F_q misses makes the bootstrap over-cover
        if with_noise:
            out["noise"] = residual_noise(q, oscillator_near(q, fs, f_q),
                                          **subject.noise_order)
    A = np.array([t.A_platform for t in locked])
    dw = np.array([t.omega for t in locked]) - w_q
    B = np.array([t.B_mm for t in locked])
    if len(locked) >= 4:
        a_q, g, tried = fit_amplitude_model(A, dw, B)
        warnings += tried
        if g is not None:
            details["A_q_source"] = "trial amplitudes (eq. 23 intercept)"
            out["A_q_mm"], out["g"] = a_q, g
            return out, warnings + check_gain_domain(g, a_q, w_q, locked), details
        if out["A_q_mm"] is not None:
            warnings.append("A_q is taken from the quiet trial instead")
    if out["A_q_mm"] is not None:
        details["A_q_source"] = "quiet trial at F_q (eq. 8-9)"
        _, out["g"], tried = fit_amplitude_model(A, dw, B, A_q=out["A_q_mm"])
        warnings += tried
        if out["g"] is not None:
            warnings += check_gain_domain(out["g"], out["A_q_mm"], w_q, locked)
    return out, warnings, details


def _locked_phases(locked) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Platform frequency (Hz), phase shift (the continuous least-squares one where it is
    finite, rad) and platform amplitude of each locked trial."""
    f = np.array([t.f_platform_hz for t in locked])
    theta = np.array([t.theta_ls_rad if np.isfinite(t.theta_ls_rad) else t.theta_rad
                      for t in locked])
    return f, theta, np.array([t.A_platform for t in locked])


def _too_few_trials(n_trials: int, n_locked: int, problem: _Problem,
                    options: NLSOptions) -> Identification:
    """The identification of a subject with fewer locked trials than free parameters."""
    details = {"nls": options.to_dict()}
    empty = undetermined()
    n_free = len(problem.free)
    basis, reasons = nls_basis(empty, details, options.fixed)
    return Identification(
        "nls", n_trials=n_trials, n_locked=n_locked, warnings=[
            f"{n_locked} locked trial(s) for {n_free} free phase parameters "
            f"({', '.join(problem.free)}): under-determined; fix some (`fixed`) or add trials"],
        details=details, basis=basis, basis_reason=reasons, **empty)


def _amplitude_model(subject: _Subject, f_q, f_q_on_bound: bool,
                     with_noise: bool) -> tuple[dict, list, dict, dict]:
    """`_amplitudes` at the fitted F_q (None: nothing to fit). Eq. 23 is written about F_q,
    so A_q and g are undetermined when F_q ended on a bound (phi_q and the noise stand).

    Returns
    -------
    (dict, list of str, dict, dict)
        The values, the warnings, the details and the undetermined reasons they add.
    """
    if f_q is None:
        return {}, [], {}, {}
    values, warnings, details = _amplitudes(subject, f_q, with_noise=with_noise)
    if not f_q_on_bound:
        return values, warnings, details, {}
    why = "undetermined: eq. 23 is written about F_q, which ended on a bound"
    values.update(A_q_mm=None, g=None)
    details.pop("A_q_source", None)  # no A_q, from the quiet trial or eq. 23
    return values, warnings + [f"A_q_mm and g {why}"], details, dict.fromkeys(("A_q_mm", "g"),
                                                                             why)


@one_blas_thread
def identify_nls(trials, quiet=None, fs=None, *, options: NLSOptions | None = None,
                 platforms=None, ar_order="aic", max_ar_order: int = DEFAULT_MAX_AR_ORDER,
                 ar_method: str = "burg", noise_model: bool = True) -> Identification:
    """Fit tau_d, F_q, A_f (eq. 15) and the amplitude model by least squares.

    Parameters
    ----------
    trials : list of TrialMeasurement
        The subject's trials; the locked ones are used.
    quiet : ndarray, optional
        Quiet-standing CoP, mm.
    fs : float, optional
        Sampling rate of `quiet`, Hz.
    options : NLSOptions, optional
    platforms : list of ndarray, optional
        The trials' platform signals (same order as `trials`), needed by
        ``options.refine`` (without them the steady-state fit is returned, and
        ``details["refine_skipped"]`` says why).
    ar_order, max_ar_order : optional
        Order of the AR noise model, as in `pllsway.fit.paper.identify_paper`.
    ar_method : {"burg", "yule-walker"}, optional
        Its estimator (Burg by default: right for drifting quiet standing,
        `pllsway.signal.noise`).
    noise_model : bool, optional
        Fit the AR noise model of the quiet record (default). False leaves the
        identification's noise None, which saves an AR order search: a bootstrap
        replicate has no use for it (no interval of it is computed).

    Returns
    -------
    Identification
        method "nls"; undetermined parameters are None with warnings.
    """
    options = options or NLSOptions()
    locked = [t for t in trials if t.locked]
    f, theta, A = _locked_phases(locked)
    problem = _Problem(theta, f, A, options)
    if len(locked) < max(len(problem.free), 1):
        return _too_few_trials(len(trials), len(locked), problem, options)
    phases = _steady_state_fit(problem, options.f_q_starts, len(locked))
    tau_f, tau_f_source = _filter_time_constant(options, 2 * np.pi * f)
    plats = None if platforms is None else [
        np.asarray(u, float) for u, t in zip(platforms, trials, strict=True) if t.locked]
    subject = _Subject(locked, plats, quiet, fs, {"ar_order": ar_order,
                                                  "max_ar_order": max_ar_order,
                                                  "ar_method": ar_method})
    p, moved, refine_warnings, refine_details = _refine_if_determined(
        problem, phases, subject, tau_f, options.refine)
    bounds = {**phases.at_bounds, **moved}
    _, lam = _predict(p["tau_d_s"], p["f_q_hz"], p["A_f"], f, A)
    out = dict(undetermined())
    out.update({k: (None if k in phases.undetermined else float(p[k]))
                for k in PHASE_PARAMETERS})
    out["tau_f_s"] = tau_f
    amp, amp_warnings, amp_details, amp_reasons = _amplitude_model(
        subject, out["f_q_hz"], "f_q_hz" in bounds, noise_model)
    out.update(amp)
    details = {"nls": options.to_dict(), **phases.details, "at_bounds": bounds,
               "undetermined_reasons": {**phases.reasons, **amp_reasons},
               "tau_f_source": tau_f_source, **refine_details,
               "lambda_range": [float(lam.min()), float(lam.max())], **amp_details}
    basis, reasons = nls_basis(out, details, options.fixed)
    return Identification("nls", n_trials=len(trials), n_locked=len(locked),
                          warnings=phases.warnings + refine_warnings + amp_warnings,
                          details=details, basis=basis, basis_reason=reasons, **out)
