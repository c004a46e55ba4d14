"""Comparisons of conditions and groups: the model-free analysis of frequency responses
that studies publish (docs/statistics.md).

Each trial gives the response at its platform frequency: the gain G = B / A (the CoP's
amplitude at the platform frequency over the platform's amplitude: mm per mm, or mm per
deg for a tilting platform) and the least-squares phase shift theta (deg; negative: the CoP
lags). A participant's response at one frequency in one level (a condition or a group) is
the geometric mean of its trials' gains and the circular mean of their phases.

* Frequencies. Trials are grouped by their measured platform frequency, never by a file
  name: sorted, a trial joins the group whose lowest frequency is within
  `FREQUENCY_TOLERANCE` (relative) of its own; the group's frequency is their median.
* Paired (the levels share participants, as conditions do): per participant, the log gain
  ratio ln(G_b / G_a) and the phase difference theta_b - theta_a wrapped to (-180, 180].
  Estimates: the ratio exp(mean ln ratio) (the geometric mean of within-participant
  ratios), the circular mean difference (deg; negative: b lags more), and for ``response``
  |mean(ln z_b - ln z_a)|, the size of the change of the complex log response
  ln z = ln G + i theta (theta in rad: 0.1 is a 10 % gain change or 5.7 deg). p-values:
  sign flips within participants, all 2^n of them up to `EXACT_FLIPS_LIMIT` participants
  (exact under the null that the two levels are exchangeable within a participant), else
  `RANDOM_PERMUTATIONS` random ones; ``response`` is Hotelling's T^2 of the two parts, its
  null distribution from the same flips.
* Unpaired (groups): the same estimates between the groups' geometric means and circular
  means, and for ``response`` the two-sample Hotelling T^2 of (ln G, theta) with theta
  centred on the pooled circular mean; p-values from permutations of the group labels (all
  of them up to `RANDOM_PERMUTATIONS`).
* Intervals (95 %) of the gain ratio and the phase difference: the shifts that the same
  permutation test does not reject (the test inverted: `inverted_interval`), so that an
  interval excludes "no difference" exactly when p < 0.05, and holds the truth 95 % of the
  time wherever the test is exact. With too few participants for any p below 0.05 (five
  pairs or fewer: 2 / 32 at best) an end is NaN. The response's size, a magnitude, gets
  no interval: its test is its p.
* Holm's adjustment (statsmodels) over every row of one call (frequencies x quantities).
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .._checks import check_positive
from .._phase import circular_mean, wrap
from ..errors import PllswayInputError

__all__ = ["COMPARISON_COLUMNS", "EXTRA_COLUMNS", "FREQUENCY_TOLERANCE", "inverted_interval",
           "Comparison", "frequency_groups",
           "participant_responses", "compare_levels", "level_responses",
           "covariate_correlations", "holm", "choose_levels"]

#: Columns of comparisons.csv (docs/output-format.md), then `EXTRA_COLUMNS`.
COMPARISON_COLUMNS = ("f_hz", "quantity", "level_a", "level_b", "estimate", "ci_lower",
                      "ci_upper", "p", "p_adjusted", "n", "test")
#: What else a row says: the estimate's unit, the trials of each level it used, which
#: trials were eligible ("all" or "locked"), and the covariate of a correlation.
EXTRA_COLUMNS = ("unit", "n_trials_a", "n_trials_b", "trials", "covariate")

#: Relative spread of measured platform frequencies that count as one design frequency.
FREQUENCY_TOLERANCE = 0.05
#: Most participants whose 2^n sign flips are all enumerated (16384).
EXACT_FLIPS_LIMIT = 14
#: Random sign flips or label permutations when there are more than these (the identity
#: is added: p is never below 1 / 10000).
RANDOM_PERMUTATIONS = 9999
#: Bootstrap resamples of a correlation's interval.
BOOTSTRAP_RESAMPLES = 2000
#: Bisection steps to each end of an inverted interval (its reach / 2^30: below 1e-8).
INTERVAL_BISECTIONS = 30
#: Level of the intervals.
CONFIDENCE = 0.95

_UNITS = {"gain": "ratio b/a", "phase": "deg (b - a)", "response": "|d ln z|"}


def frequency_groups(f_hz, tolerance: float = FREQUENCY_TOLERANCE) -> tuple:
    """Group measured platform frequencies (module docstring).

    Parameters
    ----------
    f_hz : array_like
        Measured platform frequencies, Hz.
    tolerance : float
        Relative spread within a group.

    Returns
    -------
    labels : ndarray of int
        The group of each frequency, 0 for the lowest.
    centres : ndarray
        Each group's median frequency, Hz.

    Examples
    --------
    >>> labels, centres = frequency_groups([0.2, 0.1, 0.101, 0.199, 0.4])
    >>> labels.tolist(), centres.round(4).tolist()
    ([1, 0, 0, 1, 2], [0.1005, 0.1995, 0.4])
    """
    f = np.asarray(f_hz, float)
    check_positive(tolerance, "tolerance")
    labels = np.full(f.size, -1)
    order = np.argsort(f, kind="stable")
    start, group = -np.inf, -1
    for i in order:
        if not f[i] <= start * (1 + tolerance):
            start, group = f[i], group + 1
        labels[i] = group
    centres = np.array([np.median(f[labels == g]) for g in range(group + 1)])
    return labels, centres


def participant_responses(trials: pd.DataFrame, by: str, *, locked_only: bool = False,
                          tolerance: float = FREQUENCY_TOLERANCE) -> pd.DataFrame:
    """Each participant's response per level of `by` and frequency group.

    Parameters
    ----------
    trials : DataFrame
        One row per trial: ``participant``, `by`, ``f_platform_hz``, ``gain``,
        ``theta_deg`` and ``locked``.
    by : str
        The column whose values are the levels ("condition" or "group").
    locked_only : bool
        Use only the trials that locked (default: all, since an unlocked trial's response
        is a response too).
    tolerance : float
        `frequency_groups`'s.

    Returns
    -------
    DataFrame
        ``participant, level, f_hz, ln_gain, theta_rad, n_trials``.
    """
    need = ["participant", by, "f_platform_hz", "gain", "theta_deg", "locked"]
    missing = [c for c in need if c not in trials.columns]
    if missing:
        raise PllswayInputError(f"trials need the column(s) {', '.join(missing)}",
                                parameter="trials")
    t = trials[need].copy()
    t = t[t[by].notna() & (t[by].astype(str) != "")]
    if locked_only:
        t = t[t["locked"].astype(bool)]
    t = t[np.isfinite(t["gain"]) & (t["gain"] > 0) & np.isfinite(t["theta_deg"])
          & np.isfinite(t["f_platform_hz"])]
    if t.empty:
        return pd.DataFrame(columns=["participant", "level", "f_hz", "ln_gain", "theta_rad",
                                     "n_trials"])
    labels, centres = frequency_groups(t["f_platform_hz"].to_numpy(float), tolerance)
    t = t.assign(f_hz=centres[labels], ln_gain=np.log(t["gain"].to_numpy(float)),
                 theta_rad=np.radians(t["theta_deg"].to_numpy(float)),
                 level=t[by].astype(str), participant=t["participant"].astype(str))
    rows = [{"participant": p, "level": lev, "f_hz": f, "ln_gain": g["ln_gain"].mean(),
             "theta_rad": float(circular_mean(g["theta_rad"].to_numpy())), "n_trials": len(g)}
            for (p, lev, f), g in t.groupby(["participant", "level", "f_hz"], sort=True)]
    return pd.DataFrame(rows)


# --- statistics of one frequency -------------------------------------------------------

def _hotelling_one(d):
    """One-sample Hotelling T^2 of the rows of d (..., n, 2) against 0."""
    n = d.shape[-2]
    m = d.mean(axis=-2)
    dev = d - m[..., None, :]
    c = np.einsum("...ni,...nj->...ij", dev, dev) / (n - 1)
    return n * np.einsum("...i,...ij,...j->...", m, np.linalg.pinv(c), m)


def _sign_flips(n: int, rng) -> tuple[np.ndarray, str]:
    """Sign-flip matrix (flips x n), the identity first, and how it was made."""
    if n <= EXACT_FLIPS_LIMIT:
        s = np.array(list(itertools.product((1.0, -1.0), repeat=n)))
        return s, f"all {len(s)} sign flips"
    s = rng.choice((1.0, -1.0), size=(RANDOM_PERMUTATIONS, n))
    return np.vstack([np.ones(n), s]), f"{RANDOM_PERMUTATIONS} random sign flips"


def _p_value(null, observed) -> float:
    """Two-sided permutation p-value: the share of |null| at least |observed| (the
    observed arrangement is among the null's)."""
    tol = 1e-12 * max(1.0, abs(float(observed)))
    return float(np.mean(np.abs(null) >= abs(float(observed)) - tol))


def _two_sample_t2(x: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Two-sample Hotelling T^2 of the rows of x (n x 2) split by each boolean row of
    `labels` (perms x n: True = level b)."""
    nb = labels.sum(axis=1)
    na = labels.shape[1] - nb
    lb = labels.astype(float)
    la = 1.0 - lb
    mb = lb @ x / nb[:, None]
    ma = la @ x / na[:, None]
    sxx = np.einsum("ni,nj->nij", x, x)
    ss = (np.einsum("pn,nij->pij", lb, sxx) - nb[:, None, None] * np.einsum("pi,pj->pij", mb, mb)
          + np.einsum("pn,nij->pij", la, sxx) - na[:, None, None]
          * np.einsum("pi,pj->pij", ma, ma))
    pooled = ss / (na + nb - 2)[:, None, None]
    diff = mb - ma
    scale = (na * nb / (na + nb))
    return scale * np.einsum("pi,pij,pj->p", diff, np.linalg.pinv(pooled), diff)


def _label_permutations(na: int, nb: int, rng) -> tuple[np.ndarray, str]:
    """Boolean label matrix (perms x n; True = b), the observed labels first."""
    n = na + nb
    observed = np.r_[np.zeros(na, bool), np.ones(nb, bool)]
    if math.comb(n, nb) <= RANDOM_PERMUTATIONS + 1:
        rows = []
        for idx in itertools.combinations(range(n), nb):
            r = np.zeros(n, bool)
            r[list(idx)] = True
            rows.append(r)
        perms = np.array(rows)
        first = np.flatnonzero((perms == observed).all(axis=1))[0]
        perms[[0, first]] = perms[[first, 0]]
        return perms, f"all {len(perms)} label permutations"
    perms = np.array([rng.permutation(observed) for _ in range(RANDOM_PERMUTATIONS)])
    return np.vstack([observed, perms]), f"{RANDOM_PERMUTATIONS} random label permutations"


class _Flips:
    """The sign flips of one frequency's paired differences, and the p-value of a
    statistic of the last axis (its value under every flip, the observed first)."""

    def __init__(self, n: int, rng):
        self.s, self.how = _sign_flips(n, rng)

    def p(self, x: np.ndarray, statistic) -> float:
        null = statistic(self.s * x)
        return _p_value(null, null[0])


class _Labels:
    """The label permutations of one frequency's two groups (a first, then b), and the
    p-value of a difference between the groups under every permutation."""

    def __init__(self, na: int, nb: int, rng):
        self.labels, self.how = _label_permutations(na, nb, rng)
        self.lb = self.labels.astype(float)
        self.la = 1.0 - self.lb

    def mean_difference(self, x):
        return self.lb @ x / self.lb.sum(1) - self.la @ x / self.la.sum(1)

    def circular_difference(self, x):
        s, c = np.sin(x), np.cos(x)
        return wrap(np.arctan2(self.lb @ s, self.lb @ c) - np.arctan2(self.la @ s, self.la @ c))

    def p(self, x: np.ndarray, difference) -> float:
        null = difference(x)
        return _p_value(null, null[0])


def _mean(x):
    return x.mean(axis=-1)


def _circular(x):
    return circular_mean(x, axis=-1)


def inverted_interval(p_at, estimate: float, reach: float) -> tuple[float, float]:
    """The 95 % interval of a shift: every shift delta whose test `p_at(delta)` does not
    reject at 1 - `CONFIDENCE`, its ends found by bisection between `estimate` (where the
    test cannot reject) and `estimate` -/+ `reach`. An end is NaN where no shift within
    `reach` is rejected (too few participants for any permutation p to fall below 0.05).

    Examples
    --------
    >>> d = np.array([0.8, 1.1, 0.9, 1.3, 1.0, 1.2, 0.7])  # seven paired differences
    >>> flips = _Flips(len(d), None)
    >>> lo, hi = inverted_interval(lambda x: flips.p(d - x, _mean), d.mean(), 2.0)
    >>> bool(lo < d.mean() < hi), flips.p(d, _mean) < 0.05 and not lo <= 0 <= hi
    (True, True)
    """
    alpha = 1 - CONFIDENCE
    ends = []
    for sign in (-1.0, 1.0):
        inside, outside = estimate, estimate + sign * reach
        if p_at(outside) > alpha:
            ends.append(float("nan"))
            continue
        for _ in range(INTERVAL_BISECTIONS):
            mid = 0.5 * (inside + outside)
            if p_at(mid) > alpha:
                inside = mid
            else:
                outside = mid
        ends.append(0.5 * (inside + outside))
    return ends[0], ends[1]


def _reach(x: np.ndarray, *, spread: bool = False) -> float:
    """How far from the estimate an inverted interval's search goes: just past the largest
    |x| (or the spread of x), where the test's statistic is at its extreme."""
    return 1.01 * float(np.ptp(x) if spread else np.max(np.abs(x))) + 1e-9


def _paired(d: np.ndarray, rng) -> tuple[dict, str]:
    """{quantity: (estimate, lo, hi, p)} of paired differences d (n x 2: ln ratio, phase
    difference rad), and how p was made."""
    flips = _Flips(len(d), rng)
    ln, ph = d[:, 0], d[:, 1]
    g, th = float(ln.mean()), float(circular_mean(ph))
    # past the farthest difference every shifted one has one sign: the least p there is
    glo, ghi = inverted_interval(lambda x: flips.p(ln - x, _mean), g, _reach(ln - g))
    plo, phi = inverted_interval(lambda x: flips.p(wrap(ph - x), _circular), th,
                                 min(_reach(wrap(ph - th)), np.pi))
    out = {"gain": (float(np.exp(g)), np.exp(glo), np.exp(ghi), flips.p(ln, _mean)),
           "phase": (float(np.degrees(th)), np.degrees(plo), np.degrees(phi),
                     flips.p(ph, _circular))}
    p = np.nan
    if len(d) > 2:
        t2 = _hotelling_one(flips.s[:, :, None] * d[None])
        p = _p_value(t2, t2[0])
    out["response"] = (float(abs((ln + 1j * ph).mean())), np.nan, np.nan, p)
    return out, flips.how


def _unpaired(a: np.ndarray, b: np.ndarray, rng) -> tuple[dict, str]:
    """As `_paired`, between groups a and b (rows: ln G, theta rad)."""
    perm = _Labels(len(a), len(b), rng)
    g = float(b[:, 0].mean() - a[:, 0].mean())
    th = float(wrap(circular_mean(b[:, 1]) - circular_mean(a[:, 1])))
    # shifted by the spread of both groups twice, b lies wholly on one side of a
    glo, ghi = inverted_interval(
        lambda x: perm.p(np.r_[a[:, 0], b[:, 0] - x], perm.mean_difference), g,
        2 * _reach(np.r_[a[:, 0], b[:, 0]] - g, spread=True))
    centre = float(circular_mean(np.r_[a[:, 1], b[:, 1]]))
    plo, phi = inverted_interval(
        lambda x: perm.p(np.r_[a[:, 1], wrap(b[:, 1] - x)], perm.circular_difference), th,
        min(2 * _reach(wrap(np.r_[a[:, 1], b[:, 1]] - centre), spread=True), np.pi))
    out = {"gain": (float(np.exp(g)), np.exp(glo), np.exp(ghi),
                    perm.p(np.r_[a[:, 0], b[:, 0]], perm.mean_difference)),
           "phase": (float(np.degrees(th)), np.degrees(plo), np.degrees(phi),
                     perm.p(np.r_[a[:, 1], b[:, 1]], perm.circular_difference))}
    x = np.vstack([a, b])
    centred = np.column_stack([x[:, 0], wrap(x[:, 1] - circular_mean(x[:, 1]))])
    p = np.nan
    if len(a) > 1 and len(b) > 1 and len(x) > 3:
        t2 = _two_sample_t2(centred, perm.labels)
        p = _p_value(t2, t2[0])
    z = centred[:, 0] + 1j * centred[:, 1]
    out["response"] = (float(abs(z[len(a):].mean() - z[:len(a)].mean())), np.nan, np.nan, p)
    return out, perm.how


def _t_half_width(x: np.ndarray) -> float:
    """Half-width of Student's 95 % interval of the mean of `x` (NaN below two values)."""
    from scipy.stats import t

    if len(x) < 2:
        return float("nan")
    return float(t.ppf((1 + CONFIDENCE) / 2, len(x) - 1) * np.std(x, ddof=1) / np.sqrt(len(x)))


def holm(p) -> np.ndarray:
    """Holm's step-down adjustment of the p-values `p` (NaN kept, left out of the count)."""
    from statsmodels.stats.multitest import multipletests

    p = np.asarray(p, float)
    out = np.full(p.size, np.nan)
    ok = np.isfinite(p)
    if ok.any():
        out[ok] = multipletests(p[ok], method="holm")[1]
    return out


@dataclass(frozen=True)
class Comparison:
    """A comparison of two levels (`compare_levels`).

    Attributes
    ----------
    table : DataFrame
        One row per frequency and quantity: `COMPARISON_COLUMNS`, then `EXTRA_COLUMNS`.
    by : str
        "condition" or "group".
    levels : tuple of str
        (a, b): estimates are b against a.
    paired : bool
    trials : str
        "all" or "locked".
    notes : list of str
        What was left out, and why.
    """

    table: pd.DataFrame
    by: str
    levels: tuple
    paired: bool
    trials: str
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """Plain values (the table as a list of rows)."""
        rows = self.table.astype(object).where(self.table.notna(), None).to_dict("records")
        return {"by": self.by, "levels": list(self.levels), "paired": self.paired,
                "trials": self.trials, "notes": list(self.notes), "rows": rows}

    def summary(self) -> str:
        """The table as aligned text, then the notes."""
        a, b = self.levels
        head = (f"{self.by} {b} against {a} ({'paired' if self.paired else 'unpaired'}, "
                f"{self.trials} trials); gain: ratio b/a, phase: b - a deg (negative: {b} "
                f"lags more); p_adjusted: Holm over the rows")
        t = self.table
        lines = [head, f"{'f_hz':>6} {'quantity':>8} {'estimate':>9} {'95% interval':>19} "
                       f"{'p':>7} {'p_adj':>7} {'n':>3}"]
        for r in t.itertuples():
            lines.append(f"{r.f_hz:6.3g} {r.quantity:>8} {r.estimate:9.3g} "
                         f"[{r.ci_lower:8.3g}, {r.ci_upper:8.3g}] {r.p:7.3g} "
                         f"{r.p_adjusted:7.3g} {r.n:3d}")
        return "\n".join(lines + [f"note: {n}" for n in self.notes])

    def __str__(self) -> str:
        return self.summary()

    def _repr_html_(self) -> str:
        return self.table.to_html(index=False, float_format=lambda v: f"{v:.3g}")


def choose_levels(resp: pd.DataFrame, by: str, levels=None) -> tuple:
    """The two levels (a, b) to compare: `levels` checked against those of `resp`
    (`participant_responses`), or, when None, the two there are (sorted)."""
    found = sorted(resp["level"].unique())
    if levels is None:
        if len(found) != 2:
            raise PllswayInputError(
                f"{by} has {len(found)} level(s) ({', '.join(found) or 'none'}); give the two "
                f"to compare", parameter="levels")
        return tuple(found)
    levels = tuple(str(v) for v in levels)
    if len(levels) != 2 or levels[0] == levels[1]:
        raise PllswayInputError(f"levels={levels} must be two different levels of {by}",
                                parameter="levels")
    absent = [v for v in levels if v not in found]
    if absent:
        raise PllswayInputError(f"{by} has no level {', '.join(absent)} (found "
                                f"{', '.join(found) or 'none'})", parameter="levels")
    return levels


def _row(f, q, levels, est, lo, hi, p, n, test, unit, na, nb, trials):
    return {"f_hz": float(f), "quantity": q, "level_a": levels[0], "level_b": levels[1],
            "estimate": est, "ci_lower": lo, "ci_upper": hi, "p": p, "n": int(n),
            "test": test, "unit": unit, "n_trials_a": int(na), "n_trials_b": int(nb),
            "trials": trials, "covariate": ""}


def _paired_frequency(g: pd.DataFrame, levels, rng, notes) -> tuple:
    """(rows dict, test, n, trials a, trials b) of one frequency, paired."""
    wide = g.pivot(index="participant", columns="level",
                   values=["ln_gain", "theta_rad", "n_trials"])
    both = wide.dropna()
    alone = len(wide) - len(both)
    f = g["f_hz"].iloc[0]
    if alone:
        notes.append(f"{f:.3g} Hz: {alone} participant(s) with one level only left out")
    d = np.column_stack([both[("ln_gain", levels[1])] - both[("ln_gain", levels[0])],
                         wrap(both[("theta_rad", levels[1])] - both[("theta_rad", levels[0])])])
    counts = (both[("n_trials", levels[0])].sum(), both[("n_trials", levels[1])].sum())
    if len(d) < 2:
        return None, "too few participants with both levels", len(d), *counts
    values, how = _paired(d, rng)
    return values, f"paired, {how}", len(d), *counts


def _unpaired_frequency(g: pd.DataFrame, levels, rng, notes) -> tuple:
    """As `_paired_frequency`, unpaired."""
    parts = [g[g["level"] == v] for v in levels]
    a, b = (np.column_stack([x["ln_gain"], x["theta_rad"]]) for x in parts)
    counts = (parts[0]["n_trials"].sum(), parts[1]["n_trials"].sum())
    n = len(a) + len(b)
    if min(len(a), len(b)) < 2:
        return None, "too few participants in a level", n, *counts
    values, how = _unpaired(a, b, rng)
    return values, f"unpaired, {how}", n, *counts


def compare_levels(responses: pd.DataFrame, *, by: str, levels=None, paired=None,
                   trials: str = "all", seed: int = 0) -> Comparison:
    """Compare two levels of `by` at every frequency (module docstring).

    Parameters
    ----------
    responses : DataFrame
        `participant_responses`.
    by : str
        "condition" or "group" (named in the result and in messages).
    levels : (str, str), optional
        (a, b): b is compared against a (default: the two levels there are, sorted).
    paired : bool, optional
        Default: paired when some participant has both levels (conditions), else unpaired
        (groups).
    trials : str
        Which trials the responses came from ("all" or "locked"), recorded.
    seed : int
        Seed of the bootstrap and of random permutations (results repeat exactly).

    Returns
    -------
    Comparison
    """
    if responses.empty:
        raise PllswayInputError(f"no trial has a {by} and a measured response",
                                parameter="by")
    levels = choose_levels(responses, by, levels)
    resp = responses[responses["level"].isin(levels)]
    shared = set(resp.loc[resp["level"] == levels[0], "participant"]) & set(
        resp.loc[resp["level"] == levels[1], "participant"])
    if paired is None:
        paired = len(shared) >= 2
    elif paired and len(shared) < 2:
        raise PllswayInputError(f"paired: fewer than two participants have both {levels[0]} "
                                f"and {levels[1]}", parameter="paired")
    rng = np.random.default_rng(seed)
    notes: list = []
    if not paired and shared:
        notes.append(f"{len(shared)} participant(s) are in both levels: an unpaired "
                     f"comparison treats their responses as independent")
    rows, pvals = [], []
    one = _paired_frequency if paired else _unpaired_frequency
    for f, g in resp.groupby("f_hz", sort=True):
        values, test, n, na, nb = one(g, levels, rng, notes)
        for q in ("gain", "phase", "response"):
            est, lo, hi, pq = values[q] if values else (np.nan,) * 4
            rows.append(_row(f, q, levels, est, lo, hi, pq, n,
                             test if q != "response" or np.isfinite(pq) else
                             test + "; too few participants for T^2", _UNITS[q], na, nb,
                             trials))
            pvals.append(pq)
    table = pd.DataFrame(rows)
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted", holm(pvals))
    return Comparison(table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)], by, levels,
                      bool(paired), trials, notes)


def level_responses(responses: pd.DataFrame) -> pd.DataFrame:
    """Each level's response per frequency, with Student's 95 % intervals over participants
    (of ln G, and of the phases' deviations from their circular mean): what a paper plots
    (gain and phase per frequency and condition).

    Returns
    -------
    DataFrame
        ``level, f_hz, gain, gain_lo, gain_hi, phase_deg, phase_lo_deg, phase_hi_deg,
        n`` (gain: geometric mean over participants; phase: circular mean, deg).
    """
    rows = []
    for (lev, f), g in responses.groupby(["level", "f_hz"], sort=True):
        ln, th = g["ln_gain"].to_numpy(float), g["theta_rad"].to_numpy(float)
        est = float(circular_mean(th))
        gh, ph = _t_half_width(ln), _t_half_width(wrap(th - est))
        glo, ghi = np.exp(ln.mean() - gh), np.exp(ln.mean() + gh)
        plo, phi = np.degrees(est - ph), np.degrees(est + ph)
        rows.append({"level": lev, "f_hz": float(f), "gain": float(np.exp(ln.mean())),
                     "gain_lo": glo, "gain_hi": ghi, "phase_deg": float(np.degrees(est)),
                     "phase_lo_deg": plo, "phase_hi_deg": phi, "n": len(g)})
    return pd.DataFrame(rows)


def covariate_correlations(responses: pd.DataFrame, covariate: pd.Series, *, name: str,
                           trials: str = "all", seed: int = 0) -> pd.DataFrame:
    """Pearson's r of each level's ln gain and phase with a participant-level number, per
    frequency (phase centred on its circular mean and wrapped); p by permutation of the
    pairings and a 95 % bootstrap interval (scipy.stats.pearsonr), Holm over the rows.

    Parameters
    ----------
    responses : DataFrame
        `participant_responses`.
    covariate : Series
        The number of each participant (index: participant).
    name : str
        The covariate's name (the participants table's column).

    Returns
    -------
    DataFrame
        The columns of a `Comparison` table: ``level_a`` the level, ``level_b`` empty,
        ``estimate`` r.
    """
    from scipy.stats import BootstrapMethod, PermutationMethod, pearsonr

    rng = np.random.default_rng(seed)
    x_of = pd.to_numeric(covariate, errors="coerce")
    rows, pvals = [], []
    for (lev, f), g in responses.groupby(["level", "f_hz"], sort=True):
        x = x_of.reindex(g["participant"]).to_numpy(float)
        ok = np.isfinite(x)
        ys = {"gain": g["ln_gain"].to_numpy(float),
              "phase": wrap(g["theta_rad"].to_numpy(float)
                             - circular_mean(g["theta_rad"].to_numpy(float)))}
        for q, y in ys.items():
            est = lo = hi = p = np.nan
            if ok.sum() >= 3 and np.ptp(x[ok]) > 0 and np.ptp(y[ok]) > 0:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    res = pearsonr(x[ok], y[ok], method=PermutationMethod(
                        n_resamples=RANDOM_PERMUTATIONS, rng=rng))
                    ci = res.confidence_interval(CONFIDENCE, method=BootstrapMethod(
                        n_resamples=BOOTSTRAP_RESAMPLES, rng=rng))
                est, p, lo, hi = float(res.statistic), float(res.pvalue), ci.low, ci.high
            row = _row(f, q, (lev, ""), est, lo, hi, p, ok.sum(),
                       "Pearson r, permutation p, bootstrap interval", "r", g["n_trials"].sum(),
                       0, trials)
            row["covariate"] = name
            rows.append(row)
            pvals.append(p)
    table = pd.DataFrame(rows)
    if table.empty:
        return pd.DataFrame(columns=list(COMPARISON_COLUMNS + EXTRA_COLUMNS))
    table.insert(COMPARISON_COLUMNS.index("p_adjusted"), "p_adjusted", holm(pvals))
    return table[list(COMPARISON_COLUMNS + EXTRA_COLUMNS)]
