"""Optimised protocols: the trials that minimise the predicted interval widths.

The criterion is A-optimal in target units: the sum over tau_d, F_q and A_f (and A_q and g,
which need trials at two or more amplitudes) of (predicted 95 % half-width / target)^2,
with the predicted covariance of `pllsway.study.precision` (the default fit's observation
model, each trial weighted by its chance of locking). A-optimality on these scaled
parameters asks for every interval to be small in the unit a user judges it by; a
D-optimal design (the determinant) would accept one wide interval bought by narrow ones.
Over a prior (several plausible models) the criterion is averaged.

The search is an exchange algorithm on a grid of candidates (platform frequencies over
`band`, amplitudes from `min_amplitude` to `max_amplitude`): it starts from the spread
rule (`pllsway.study.design.suggest_stimuli`, snapped to the grid) and exchanges one trial
at a time for the candidate that lowers the criterion most, until no exchange does.
Under each model of the prior, a candidate whose |lambda| exceeds `MAX_ABS_LAMBDA` counts
as a trial that does not lock; candidates that no model expects to lock with a chance of
`MIN_LOCK_CHANCE` are left out: a trial that will not lock wastes its platform time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import DEFAULT_COP_BAND_HZ
from ..errors import PllswayInputError
from ..model.analytic import hold_in_halfwidth_hz
from ..model.pll import PLLModel
from ..signal.spectrum import STIMULUS_BAND_HZ
from .precision import (
    DETERMINED_LIMITS,
    PRECISION_KEYS,
    Protocol,
    covariance_of,
    half_widths,
    limit_of,
    lock_chances,
    model_values,
    quiet_variance,
    trial_responses,
)

__all__ = ["optimize", "DEFAULT_TARGETS", "MIN_LOCK_CHANCE", "MAX_ABS_LAMBDA", "OptimisedProtocol",
           "Addition", "best_addition", "targets_met"]

#: Targets of the criterion (95 % half-widths): 10 ms, 0.01 Hz and 10 % for the phase
#: parameters (the recovery targets of the trust benchmark), and the determination limits
#: for A_q and g (`pllsway.study.precision.DETERMINED_LIMITS`). (value, relative).
DEFAULT_TARGETS = {"tau_d_s": (0.01, False), "f_q_hz": (0.01, False), "A_f": (0.10, True),
                   **{k: DETERMINED_LIMITS[k] for k in ("A_q_mm", "g1", "g2", "g3")}}
#: Smallest chance of locking of a candidate trial under every model of the prior.
MIN_LOCK_CHANCE = 0.9
#: Largest |lambda| (eq. 29) of a candidate under every model: nearer the hold-in edge the
#: lock is fragile (noise makes the phase slip) and eq. 15's arcsine so steep that the
#: linear prediction of the phases' errors no longer holds.
MAX_ABS_LAMBDA = 0.8
_EXCHANGE_PASSES = 8
#: What a model under which the design determines nothing adds to the prior's criterion: a
#: fixed large loss, so that a design determining more of the prior's models is preferred
_UNDETERMINED = 1e6
_N_FREQS = 33  # candidate frequencies over the band (0.025 Hz apart over 0.3-1.1 Hz)
_N_AMPLITUDES = 3  # candidate amplitudes: min, their geometric mean, max


@dataclass(frozen=True)
class OptimisedProtocol:
    """An optimised protocol, the criterion it reached, and the targets it was judged by."""

    protocol: Protocol
    criterion: float
    targets: dict
    met: bool


class _Candidates:
    """The candidate trials and, per model, their responses and lock chances."""

    def __init__(self, models, f, A, duration_s, fs, cop_band, quiet_s):
        self.f, self.A = f, A
        proto = Protocol.from_trials(f, A, duration_s)
        self.models = models
        # forward differences: half the simulations of central ones, enough to rank designs
        self.responses = [trial_responses(proto, m, fs=fs, central=False) for m in models]
        self.p_lock = [lock_chances(r, m, fs, cop_band=cop_band, draws=0)
                       for r, m in zip(self.responses, models)]
        self.quiet_var = [quiet_variance(m, fs, quiet_s) for m in models]
        lam = np.array([[r.lam for r in resps] for resps in self.responses])
        # under each model a trial near its hold-in edge counts for nothing (it may not lock,
        # and the linear prediction fails there); a candidate no model can use is left out
        self.p_lock = [np.where(np.abs(la) <= MAX_ABS_LAMBDA, p, 0.0)
                       for la, p in zip(lam, self.p_lock)]
        self.usable = np.max(self.p_lock, axis=0) >= MIN_LOCK_CHANCE

    def criterion(self, chosen, targets) -> float:
        """Mean over the models of sum (half-width / target)^2 of the `chosen` candidates (at
        most `_UNDETERMINED` a model)."""
        total = 0.0
        for resps, p, m, qv in zip(self.responses, self.p_lock, self.models, self.quiet_var):
            rows = [resps[i] for i in chosen]
            cov, _ = covariance_of(rows, p[list(chosen)], m, qv)
            total += min(_scaled(cov, m, targets), _UNDETERMINED)
        return total / len(self.models)


def _scaled(cov, model: PLLModel, targets: dict) -> float:
    """Sum over `targets` of (predicted 95 % half-width / target)^2 (inf: undetermined)."""
    values, hw = model_values(model), half_widths(cov)
    out = sum((hw[k] / limit_of(targets[k], values[k])) ** 2 for k in PRECISION_KEYS
              if k in targets)
    return float(out) if np.isfinite(out) else float("inf")


def _grid(band, min_amplitude, max_amplitude):
    freqs = np.linspace(band[0], band[1], _N_FREQS)
    amps = np.unique(np.geomspace(min_amplitude, max_amplitude, _N_AMPLITUDES))
    f, A = np.meshgrid(freqs, amps)
    return f.ravel(), A.ravel()


def _spread_start(cand: _Candidates, n: int, model: PLLModel) -> list:
    """The spread rule snapped to usable candidates: lambda over -0.75..0.75, alternately at
    the smallest and largest amplitude."""
    amps = np.unique(cand.A)
    lams = np.linspace(-0.75, 0.75, n)
    out = []
    usable = np.flatnonzero(cand.usable)
    for i, lam in enumerate(lams):
        a = amps[0] if i % 2 == 0 or len(amps) == 1 else amps[-1]
        f = model.f_q_hz + lam * hold_in_halfwidth_hz(a, model.A_f)
        cost = np.abs(cand.f[usable] - f) + 10 * np.abs(np.log(cand.A[usable] / a))
        out.append(int(usable[np.argmin(cost)]))
    return out


def _exchange(cand: _Candidates, chosen: list, targets: dict) -> tuple[list, float]:
    """Exchange one trial at a time for the usable candidate that lowers the criterion most."""
    best = cand.criterion(chosen, targets)
    usable = np.flatnonzero(cand.usable)
    for _ in range(_EXCHANGE_PASSES):
        improved = False
        for pos in range(len(chosen)):
            for c in usable:
                trial = chosen[:pos] + [int(c)] + chosen[pos + 1:]
                value = cand.criterion(trial, targets)
                if value < best * (1 - 1e-9):
                    best, chosen, improved = value, trial, True
        if not improved:
            break
    return chosen, best


def _protocol(cand: _Candidates, chosen: list, duration_s: float) -> Protocol:
    """The chosen candidates as a protocol, equal trials counted as repeats, by amplitude
    then frequency."""
    counts: dict = {}
    for i in chosen:
        key = (float(cand.A[i]), float(cand.f[i]))
        counts[key] = counts.get(key, 0) + 1
    keys = sorted(counts)
    return Protocol(tuple(f for _, f in keys), tuple(a for a, _ in keys),
                    (float(duration_s),) * len(keys), tuple(float(counts[k]) for k in keys))


def _meets(cand: _Candidates, chosen: list, targets: dict) -> bool:
    """Whether the predicted half-widths reach the targets under every model."""
    for resps, p, m, qv in zip(cand.responses, cand.p_lock, cand.models, cand.quiet_var):
        cov, _ = covariance_of([resps[i] for i in chosen], p[list(chosen)], m, qv)
        for k in targets:
            if _scaled(cov, m, {k: targets[k]}) > 1.0:
                return False
    return True


def optimize(models, *, trials: int = 6, duration_s: float = 60.0, max_amplitude: float,
             min_amplitude: float | None = None, band=STIMULUS_BAND_HZ, targets=None,
             fs: float = 100.0, cop_band=DEFAULT_COP_BAND_HZ,
             quiet_s: float = 60.0) -> OptimisedProtocol:
    """The protocol of `trials` trials (or, with `targets`, the fewest up to `trials`) that
    minimises the criterion over `models` (module docstring).

    Parameters
    ----------
    models : sequence of PLLModel
        One model, or the draws of a prior.
    trials : int
        Trials in the protocol (with `targets`: the most allowed).
    duration_s : float
        Length of each trial, s.
    max_amplitude, min_amplitude : float
        The platform's amplitude limits, mm (deg for a tilt); min defaults to max / 4.
    band : (float, float)
        Platform frequencies allowed, Hz.
    targets : dict, optional
        {key: (half-width, relative)}: the fewest trials whose predicted 95 % half-widths
        reach them (default: `trials` trials judged by `DEFAULT_TARGETS`).
    fs, cop_band, quiet_s
        As `pllsway.study.precision.predict`.

    Returns
    -------
    OptimisedProtocol
    """
    models = [models] if isinstance(models, PLLModel) else list(models)
    min_amplitude = max_amplitude / 4 if min_amplitude is None else min_amplitude
    if not 0 < min_amplitude <= max_amplitude:
        raise PllswayInputError(f"min_amplitude={min_amplitude:g} must lie in (0, "
                                f"max_amplitude={max_amplitude:g}]", parameter="min_amplitude")
    f, A = _grid(band, min_amplitude, max_amplitude)
    cand = _Candidates(models, f, A, duration_s, fs, cop_band, quiet_s)
    if not np.any(cand.usable):
        raise PllswayInputError(f"no trial in {band[0]:g}-{band[1]:g} Hz at "
                                f"{min_amplitude:g}-{max_amplitude:g} is likely to lock",
                                parameter="band")
    judged = dict(DEFAULT_TARGETS if targets is None else targets)
    counts = [trials] if targets is None else range(len(judged) > 3 and 4 or 3, trials + 1)
    chosen: list = []
    best, met = float("inf"), False
    for n in counts:
        chosen, best = _exchange(cand, _spread_start(cand, n, models[0]), judged)
        met = _meets(cand, chosen, judged)
        if targets is not None and met:
            break
    return OptimisedProtocol(_protocol(cand, chosen, duration_s), best, judged, met)


@dataclass(frozen=True)
class Addition:
    """The next trial proposed (`best_addition`): its frequency (Hz) and amplitude, the
    criterion before and after it, and the predicted 95 % half-widths after it."""

    f_hz: float
    amplitude: float
    criterion_before: float
    criterion_after: float
    half_widths_after: dict


def targets_met(cov, model: PLLModel, targets: dict) -> bool:
    """Whether the half-widths of `cov` reach every target under `model`."""
    return all(_scaled(cov, model, {k: targets[k]}) <= 1.0 for k in targets)


def best_addition(model: PLLModel, done: Protocol, locked, *, duration_s: float,
                  max_amplitude: float, min_amplitude: float | None = None,
                  band=STIMULUS_BAND_HZ, targets=None, fs: float = 100.0,
                  cop_band=DEFAULT_COP_BAND_HZ, quiet_s: float = 60.0) -> Addition:
    """The candidate trial that, added to the trials `done` (whose lock is known: `locked`,
    0 or 1 each), lowers the criterion most under `model` (the fit of the trials so far)."""
    judged = dict(DEFAULT_TARGETS if targets is None else targets)
    lo = max_amplitude / 4 if min_amplitude is None else min_amplitude
    f, A = _grid(band, lo, max_amplitude)
    cand = _Candidates([model], f, A, duration_s, fs, cop_band, quiet_s)
    old = trial_responses(done, model, fs=fs, central=False)
    w_old = np.asarray(locked, float) * np.asarray(done.repeats, float)
    qv = cand.quiet_var[0]
    before = min(_scaled(covariance_of(old, w_old, model, qv)[0], model, judged), _UNDETERMINED)
    best, best_i, best_cov = float("inf"), -1, None
    for i in np.flatnonzero(cand.usable):
        rows = old + [cand.responses[0][i]]
        w = np.r_[w_old, cand.p_lock[0][i]]
        cov, _ = covariance_of(rows, w, model, qv)
        value = min(_scaled(cov, model, judged), _UNDETERMINED)
        if value < best:
            best, best_i, best_cov = value, int(i), cov
    if best_i < 0:
        raise PllswayInputError(f"no trial in {band[0]:g}-{band[1]:g} Hz at {lo:g}-"
                                f"{max_amplitude:g} is likely to lock", parameter="band")
    return Addition(float(f[best_i]), float(A[best_i]), before, best, half_widths(best_cov))
