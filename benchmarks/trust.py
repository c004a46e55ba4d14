"""Recovery and coverage of method "nls" on subjects of an independent generator.

    python -m benchmarks.trust recovery                       (noise-free, ~1 min)
    python -m benchmarks.trust coverage [--subjects 50] [--replicates 100] [--jobs 2]
                                        [--amplitude model|measured]

The generator is written here, not taken from `pllsway.study.synth`: the full model
(`PLLModel.simulate`: ripple, the 0.1 Hz filters and the start-up transient) driven by a
platform with a 2 s linear ramp, and CoP noise that drifts as quiet standing does, an AR(2)
resonating at 0.02-0.12 Hz with poles at radius 0.985-0.997 (1.5-4 mm std) plus a little
white noise, made with scipy.signal.lfilter. The designs:

* "spread": seven trials whose normalised frequency lambda (eq. 29) runs over -0.75..0.75
  at two amplitudes (where tau_d, F_q and A_f are identifiable);
* "paper": four trials near F_q at similar amplitudes (the paper's protocol, where they
  trade off).

`recovery` prints, per design and method, the largest error over six noise-free subjects
(targets: tau_d within 5 ms, F_q within 0.01 Hz, A_f within 10 %). `coverage` fits noisy
"spread" subjects with bootstrap intervals and prints how often the 95 % percentile and
bias-corrected intervals hold the truth (target 90-98 %). ``--amplitude measured`` drops
each fit's amplitude model (g) before the bootstrap, so the replicates take the path of a
subject whose eq. 23 is undetermined (constant amplitudes, the trials' measured B).
docs/trust.md has the numbers.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from scipy.signal import lfilter

from benchmarks import process_pool
from pllsway import PLLModel
from pllsway.fit.bootstrap import bootstrap_fit, bootstrap_interval
from pllsway.fit.data import SubjectData, TrialData
from pllsway.fit.nls import NLSOptions
from pllsway.fit.pipeline import estimate_with_intervals
from pllsway.fit.subject import FitOptions, estimate_subject

FS = 100.0
KEYS = ("tau_d_s", "f_q_hz", "A_f")
TRUTHS = [(0.25, 0.62, 8.0), (0.15, 0.50, 5.0), (0.35, 0.80, 12.0), (0.20, 0.70, 20.0),
          (0.30, 0.55, 6.0), (0.18, 0.85, 10.0)]


def platform(f, A, n=12000):
    t = np.arange(n) / FS
    return A * np.minimum(t / 2.0, 1.0) * np.sin(2 * np.pi * f * t)


def design(kind, f_q, A_f):
    """(f Hz, A mm) of each trial: frequency offsets up to 0.25 Hz from F_q."""
    a1 = 0.5 * 0.25 * 4 * np.pi / (0.75 * A_f)  # lambda 0.75 at 2 a1 is 0.25 Hz off F_q
    if kind == "spread":
        lams = [-0.75, -0.375, 0.0, 0.375, 0.75, -0.5, 0.5]
        amps = [2 * a1, a1, a1, a1, 2 * a1, 2 * a1, 2 * a1]
    else:
        lams, amps = [-0.5, -0.2, 0.15, 0.45], [1.5 * a1 * s for s in (1.0, 0.9, 1.1, 1.0)]
    return [(f_q + lam * A * A_f / (4 * np.pi), A) for lam, A in zip(lams, amps)]


def drift_noise(rng, n):
    """Quiet-standing-like drift: AR(2) at 0.02-0.12 Hz, radius 0.985-0.997, 1.5-4 mm std."""
    r, f0, sd = rng.uniform(0.985, 0.997), rng.uniform(0.02, 0.12), rng.uniform(1.5, 4.0)
    den = [1.0, -2 * r * np.cos(2 * np.pi * f0 / FS), r * r]
    x = lfilter([1.0], den, rng.normal(size=n + 3000))[3000:]
    return sd * x / np.std(x) + rng.normal(0, 0.1, n)


def make_subject(truth: PLLModel, trials, rng=None, name="T"):
    """Noise-free (rng None) or noisy subject of `truth` with `trials` [(f, A)]."""
    plats = [platform(f, A) for f, A in trials]
    noise = (lambda n: drift_noise(rng, n)) if rng is not None else (lambda n: 0.0)
    cops = [truth.simulate(u, FS).cop + noise(u.size) for u in plats]
    quiet_rng = rng if rng is not None else np.random.default_rng(0)
    quiet = truth.simulate(np.zeros(6000), FS).cop + (
        drift_noise(quiet_rng, 6000) if rng is not None else quiet_rng.normal(0, 0.05, 6000))
    return SubjectData(subject=name, fs=FS, quiet=quiet, trials=tuple(
        TrialData(name=str(i), platform=u, cop=y) for i, (u, y) in enumerate(zip(plats, cops))))


def truth_model(tau, f_q, A_f, trials, A_q=0.5):
    tau_f = max(1 / (4 * np.pi * f) for f, _ in trials)  # eq. 17, as the fit sets it
    return PLLModel(tau_d_s=tau, f_q_hz=f_q, A_q_mm=A_q, phi_q_rad=0.3, tau_f_s=tau_f,
                    A_f=A_f, g=(1.0, 0.0, 0.2))


def recovery():
    print("| design | fit | tau_d max error ms | F_q max error Hz | A_f max error % | "
          "determined | s per subject |")
    print("|---|---|---|---|---|---|---|")
    for kind in ("spread", "paper"):
        for label, refine in (("nls (full model)", True), ("nls --no-refine (eq. 15)", False)):
            errs, determined, t0 = {k: [] for k in KEYS}, 0, time.perf_counter()
            for tau, f_q, A_f in TRUTHS:
                trials = design(kind, f_q, A_f)
                truth = truth_model(tau, f_q, A_f, trials)
                fit = estimate_with_intervals(make_subject(truth, trials),
                                  FitOptions(method="nls", nls=NLSOptions(refine=refine)))
                idn = fit.identification
                if any(getattr(idn, k) is None for k in KEYS):
                    continue
                determined += 1
                errs["tau_d_s"].append(abs(idn.tau_d_s - tau) * 1e3)
                errs["f_q_hz"].append(abs(idn.f_q_hz - f_q))
                errs["A_f"].append(abs(idn.A_f / A_f - 1) * 100)
            dt = (time.perf_counter() - t0) / len(TRUTHS)
            print(f"| {kind} | {label} | {max(errs['tau_d_s']):.1f} | "
                  f"{max(errs['f_q_hz']):.4f} | {max(errs['A_f']):.1f} | "
                  f"{determined} of {len(TRUTHS)} | {dt:.2f} |", flush=True)


def without_amplitude_model(fit):
    """`fit` as if its eq. 23 were undetermined (g None): the bootstrap's measured-amplitude
    path."""
    return replace(fit, identification=replace(fit.identification, g=None))


def _coverage_one(args):
    from threadpoolctl import threadpool_limits

    i, replicates, amplitude = args
    rng = np.random.default_rng([2026, i])
    tau, f_q, A_f = rng.uniform(0.15, 0.35), rng.uniform(0.5, 0.9), rng.uniform(4.0, 16.0)
    trials = design("spread", f_q, A_f)
    truth = truth_model(tau, f_q, A_f, trials, A_q=rng.uniform(0.3, 1.5))
    data = make_subject(truth, trials, rng, name=f"C{i}")
    options = FitOptions(method="nls", replicates=replicates, seed=i)
    with threadpool_limits(1):
        if amplitude == "model":
            fit = estimate_with_intervals(data, options)
        else:
            fit = bootstrap_fit(data, without_amplitude_model(estimate_subject(data, options)))
    if fit.ci is None:
        return None
    out = {"n_locked": fit.identification.n_locked, "flags": len(fit.ci.flags)}
    for key in KEYS:
        est, vals = getattr(fit.identification, key), fit.ci.values.get(key)
        for method in ("percentile", "bc"):
            hit = None
            if est is not None and vals is not None and vals.size >= replicates // 2:
                lo, hi = bootstrap_interval(vals, est, 0.95, method)
                hit = bool(lo <= getattr(truth, key) <= hi)
            out[f"{key}/{method}"] = hit
    return out


def coverage(subjects, replicates, jobs, amplitude="model"):
    t0 = time.perf_counter()
    with process_pool(jobs) as pool:
        rows = [r for r in pool.map(_coverage_one, [(i, replicates, amplitude)
                                                    for i in range(subjects)])
                if r is not None]
    print(f"amplitude {amplitude}: "
          f"{len(rows)} of {subjects} subjects with intervals (R = {replicates}), "
          f"locked trials {min(r['n_locked'] for r in rows)}-"
          f"{max(r['n_locked'] for r in rows)}, {sum(r['flags'] for r in rows)} flagged "
          f"intervals; {time.perf_counter() - t0:.0f} s")
    print("| interval | " + " | ".join(KEYS) + " |")
    print("|---|---|---|---|")
    for method in ("percentile", "bc"):
        cells = []
        for key in KEYS:
            hits = [r[f"{key}/{method}"] for r in rows if r[f"{key}/{method}"] is not None]
            cells.append(f"{100 * np.mean(hits):.0f} % ({sum(hits)}/{len(hits)})")
        print(f"| {method} | " + " | ".join(cells) + " |")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.trust",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("recovery", "coverage"))
    ap.add_argument("--subjects", type=int, default=50)
    ap.add_argument("--replicates", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--amplitude", choices=("model", "measured"), default="model")
    a = ap.parse_args(argv)
    if a.what == "recovery":
        recovery()
    else:
        coverage(a.subjects, a.replicates, a.jobs, a.amplitude)


if __name__ == "__main__":
    main()
