"""Cohort statistics: straight-line fits with r^2, and the paper's observations C and D as
tests (circular statistics of phases are in `pllsway._phase`)."""

from __future__ import annotations

import numpy as np

__all__ = ["linear_fit", "observation_tests"]


def linear_fit(x, y):
    """Least-squares line y = slope x + intercept and its r^2 (NaN pairs left out).

    Returns
    -------
    slope, intercept, r2 : float
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 2 or np.ptp(x) == 0:
        return float("nan"), float("nan"), float("nan")
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (slope * x + intercept)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    return float(slope), float(intercept), r2


def _residuals(trials, models):
    """(f Hz, A, residual phase rad, F_q Hz) of the locked trials of subjects with tau_d
    and F_q determined; residual = wrap(theta + omega tau_d) (eq. 30's left side)."""
    from .._phase import wrap

    out = []
    for t in trials:
        m = models.get(str(t["subject"])) or {}
        tau, f_q = m.get("tau_d_s"), m.get("f_q_hz")
        if not t.get("locked") or tau is None or f_q is None:
            continue
        f = float(t["f_platform_hz"])
        d = wrap(np.radians(float(t["theta_deg"])) + 2 * np.pi * f * tau)
        out.append((f, float(t["A_platform"]), float(d), float(f_q)))
    return np.array(out).reshape(-1, 4)


def observation_tests(trials, models) -> dict:
    """The paper's observations C and D as tests on a cohort's locked trials.

    C: the residual phase is positive below F_q and negative above (eq. 30): a one-sided
    binomial test that its sign agrees with sign(F_q - f) more often than half the time.
    D: its magnitude falls as the platform amplitude rises: within each group of trials at
    one frequency (0.01 Hz) with three or more trials, Kendall's tau between A and
    |residual|, one-sided (tau < 0); the groups' p-values combined by Stouffer's method
    weighted by the square roots of their sizes. Trials of different subjects at one
    frequency are pooled as independent.

    Under method "paper" both use the subject's own tau_d and the design F_q (docs/trust.md):
    tau_d is fitted to the same phases, which makes C's residuals orthogonal to the
    frequencies and the test lenient; read it as consistency, not as independent evidence.

    Parameters
    ----------
    trials : iterable of dict
        trials.csv rows with ``subject``, ``f_platform_hz``, ``A_platform`` (mm or deg),
        ``theta_deg``, ``locked``.
    models : dict
        ``{subject: model.json dict}`` (``tau_d_s``, ``f_q_hz``).

    Returns
    -------
    dict
        ``{"C": {"n", "agree", "p"}, "D": {"groups", "n", "tau", "p"}}``; p is None when
        there is nothing to test.
    """
    from scipy.stats import binomtest, combine_pvalues, kendalltau

    r = _residuals(trials, models)
    sign_ok = np.sign(r[:, 2]) == np.sign(r[:, 3] - r[:, 0])
    off = np.abs(r[:, 3] - r[:, 0]) > 1e-9
    n_c = int(np.sum(off))
    c = {"n": n_c, "agree": int(np.sum(sign_ok & off)),
         "p": float(binomtest(int(np.sum(sign_ok & off)), n_c, 0.5,
                              alternative="greater").pvalue) if n_c else None}
    taus, ps, sizes = [], [], []
    for f0 in np.unique(np.round(r[:, 0], 2)):
        g = r[np.round(r[:, 0], 2) == f0]
        if g.shape[0] < 3 or np.ptp(g[:, 1]) == 0:
            continue
        res = kendalltau(g[:, 1], np.abs(g[:, 2]), alternative="less")
        if np.isfinite(res.pvalue):
            taus.append(res.statistic)
            ps.append(res.pvalue)
            sizes.append(g.shape[0])
    d = {"groups": len(ps), "n": int(sum(sizes)),
         "tau": float(np.average(taus, weights=sizes)) if ps else None,
         "p": (float(combine_pvalues(ps, method="stouffer", weights=np.sqrt(sizes)).pvalue)
               if ps else None)}
    return {"C": c, "D": d}
