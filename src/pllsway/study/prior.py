"""A prior for designing an experiment before any trial: the quiet record and the population.

Before the first platform trial a lab has a quiet-standing record and what is known of the
population. `Prior` holds plausible models of the subject: F_q, A_q and phi_q of the QS
oscillator and the AR noise model from the quiet record (`pllsway.fit.quiet.analyse_quiet`),
the rest drawn over population ranges (`POPULATION_RANGES`, which the user can change) by a
seeded Latin hypercube. A design is judged by its precision averaged over these models
(`pllsway.study.optimal`), each trial only where it is likely to lock under all of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PllswayInputError
from ..model.pll import PLLModel

__all__ = ["Prior", "POPULATION_RANGES", "prior_from_quiet", "prior_around"]

#: Ranges of the parameters the quiet record does not give, and where they come from:
#: tau_d, tau_f and A_f span the subjects of Schilling & Robinson's Table I (0.14-0.36 s,
#: 0.16-0.26 s, 2.9-35.3 rad/s per mm; A_f drawn on a log scale); g is not tabulated there:
#: g1 1-2 mm/mm, g2 0, g3 0.1-0.4 per rad/s are CoP gains B/A of 1-3 at 1 mm, typical of
#: translation studies, and a guess to replace where a lab knows better.
POPULATION_RANGES = {"tau_d_s": (0.14, 0.36), "tau_f_s": (0.16, 0.26), "A_f": (2.9, 35.3),
                     "g1": (1.0, 2.0), "g2": (0.0, 0.0), "g3": (0.1, 0.4)}
_LOG = ("A_f",)


@dataclass(frozen=True)
class Prior:
    """Plausible models of one subject, equally weighted.

    Attributes
    ----------
    models : tuple of PLLModel
    source : str
        Where they come from, in a sentence.
    """

    models: tuple
    source: str

    def __post_init__(self):
        if not self.models or not all(isinstance(m, PLLModel) for m in self.models):
            raise PllswayInputError("a prior needs one or more PLLModel", parameter="prior")


def _latin_hypercube(n: int, d: int, rng) -> np.ndarray:
    """n points in [0, 1)^d, one in each of n strata of every axis (a Latin hypercube: what
    scipy.stats.qmc.LatinHypercube draws, without importing scipy.stats into every fit)."""
    strata = np.stack([rng.permutation(n) for _ in range(d)], axis=1)
    return (strata + rng.uniform(size=(n, d))) / n


def _draws(ranges: dict, n: int, seed: int) -> list:
    keys = list(ranges)
    u = _latin_hypercube(n, len(keys), np.random.default_rng([int(seed), 3031]))
    out = []
    for row in u:
        d = {}
        for k, x in zip(keys, row):
            lo, hi = (float(v) for v in ranges[k])
            if not lo <= hi:
                raise PllswayInputError(f"range of {k} ({lo:g}, {hi:g}) needs lo <= hi",
                                        parameter="ranges")
            d[k] = float(np.exp(np.log(lo) + x * (np.log(hi) - np.log(lo)))) if (
                k in _LOG and lo > 0) else lo + x * (hi - lo)
        out.append(d)
    return out


def prior_around(base: dict, *, ranges: dict | None = None, draws: int = 8,
                 seed: int = 0, source: str = "") -> Prior:
    """Models with `base`'s keys (model.json's: A_q_mm, phi_q_rad, ar_coeffs, ar_sigma2_mm2
    and f_q_hz unless `ranges` has it) and the others drawn over `ranges` (default
    `POPULATION_RANGES`, updated by the ones given)."""
    ranges = {**POPULATION_RANGES, **(ranges or {})}
    models = []
    for d in _draws(ranges, int(draws), seed):
        g = (d.pop("g1"), d.pop("g2"), d.pop("g3"))
        models.append(PLLModel.from_dict({**base, **d, "g": list(g)}))
    return Prior(tuple(models), source or "population ranges")


#: How far F_q may lie from the quiet record's oscillator, Hz: the oscillator of a drifting
#: quiet record is an uncertain guess of F_q (the paper's quiet trials gave 0.54 Hz on
#: average against 0.55-0.89 Hz fitted; on the demo's subject S1, 0.28 Hz against 0.55 Hz)
QUIET_F_Q_SPREAD_HZ = 0.3
#: The plausible F_q range the spread is clipped to, Hz (`pllsway.parameters`)
_F_Q_RANGE = (0.1, 1.5)


def prior_from_quiet(quiet, fs: float, *, ranges: dict | None = None, draws: int = 8,
                     seed: int = 0) -> Prior:
    """A prior from a quiet-standing record (CoP, mm, at `fs` Hz) and population ranges:
    A_q, phi_q and the noise from the record, F_q within `QUIET_F_Q_SPREAD_HZ` of its
    oscillator, the rest over `POPULATION_RANGES`."""
    from ..fit.quiet import analyse_quiet

    q = analyse_quiet(quiet, fs)
    base = {"A_q_mm": q.A_q_mm, "phi_q_rad": q.phi_q_rad,
            "ar_coeffs": list(q.ar_coeffs), "ar_sigma2_mm2": q.ar_sigma2_mm2}
    f_range = (max(_F_Q_RANGE[0], q.f_q_hz - QUIET_F_Q_SPREAD_HZ),
               min(_F_Q_RANGE[1], q.f_q_hz + QUIET_F_Q_SPREAD_HZ))
    ranges = {"f_q_hz": f_range, **(ranges or {})}
    return prior_around(base, ranges=ranges, draws=draws, seed=seed,
                        source=f"quiet record (its oscillator at {q.f_q_hz:.3g} Hz, so F_q in "
                               f"{f_range[0]:.3g}-{f_range[1]:.3g} Hz; A_q {q.A_q_mm:.3g} mm, "
                               f"AR({q.ar_order}) noise) and population ranges")
