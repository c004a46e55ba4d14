"""Comparisons of conditions and groups: the statistics of the model-free analysis of
frequency responses that studies publish (docs/statistics.md). The tables of a cohort's
responses are built in `pllsway.app.comparison_tables`; here, arrays of one frequency.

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

import numpy as np

from .._checks import check_positive
from .._phase import circular_mean, wrap

__all__ = ["COMPARISON_COLUMNS", "EXTRA_COLUMNS", "FREQUENCY_TOLERANCE", "CONFIDENCE",
           "UNITS", "frequency_groups", "paired_comparison", "unpaired_comparison",
           "inverted_interval", "holm", "level_summary", "covariate_correlation"]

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

#: The unit of each quantity's estimate.
UNITS = {"gain": "ratio b/a", "phase": "deg (b - a)", "response": "|d ln z|"}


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


def paired_comparison(d: np.ndarray, rng) -> tuple[dict, str]:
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


def unpaired_comparison(a: np.ndarray, b: np.ndarray, rng) -> tuple[dict, str]:
    """As `paired_comparison`, between groups a and b (rows: ln G, theta rad)."""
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


def t_half_width(x: np.ndarray) -> float:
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


def level_summary(ln_gain: np.ndarray, theta_rad: np.ndarray) -> dict:
    """One level's response at one frequency over its participants: the geometric mean gain
    and the circular mean phase (deg), with Student's 95 % intervals (of ln G, and of the
    phases' deviations from their circular mean; none, NaN, where it would go round the
    circle)."""
    ln, th = np.asarray(ln_gain, float), np.asarray(theta_rad, float)
    est = float(circular_mean(th))
    gh, ph = t_half_width(ln), t_half_width(wrap(th - est))
    if not ph < np.pi:  # an interval around the whole circle says nothing: none
        ph = float("nan")
    return {"gain": float(np.exp(ln.mean())), "gain_lo": float(np.exp(ln.mean() - gh)),
            "gain_hi": float(np.exp(ln.mean() + gh)), "phase_deg": float(np.degrees(est)),
            "phase_lo_deg": float(np.degrees(est - ph)),
            "phase_hi_deg": float(np.degrees(est + ph)), "n": int(ln.size)}


def covariate_correlation(x: np.ndarray, y: np.ndarray, rng) -> tuple:
    """(r, lo, hi, p): Pearson's r of `x` and `y`, its permutation p-value and 95 %
    bootstrap interval (scipy.stats.pearsonr); NaN below three pairs or without spread."""
    from scipy.stats import BootstrapMethod, PermutationMethod, pearsonr

    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return (float("nan"),) * 4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = pearsonr(x, y, method=PermutationMethod(n_resamples=RANDOM_PERMUTATIONS,
                                                      rng=rng))
        ci = res.confidence_interval(CONFIDENCE, method=BootstrapMethod(
            n_resamples=BOOTSTRAP_RESAMPLES, rng=rng))
    return float(res.statistic), float(ci.low), float(ci.high), float(res.pvalue)
