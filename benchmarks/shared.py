"""Error rate, power and coverage of the shared-parameter fit across conditions
(`pllsway.fit.shared`, `pllsway compare --share`), on participants of a generator written
for the purpose.

    python -m benchmarks.shared [--participants 200] [--replicates 99] [--jobs 2]
                                [--first-seed 0]

The generator is `benchmarks.compare`'s: each participant its own PLL (tau_d 0.15-0.35 s,
F_q 0.45-0.75 Hz, A_f 5-12), simulated by the full model (ripple, filters, start-up
transient) with CoP noise that drifts as quiet standing does (AR(2) at 0.02-0.12 Hz, 1.5-4
mm std, fresh in every trial). Each participant is recorded in two conditions, five 60 s
trials each (0.3, 0.5, 0.8 Hz at 1.5 mm; 0.4, 0.65 Hz at 3 mm); each trial is measured as
the fit measures it (`measure_trial`: least-squares phase, the paper's lock criterion) and
the locked ones are fitted with tau_d and F_q shared. Between the conditions A_q varies by
5 % (sd), as from one session to the next. The cases:

* "none": the same tau_d, F_q and A_f in both conditions;
* "tau_d": tau_d longer by 0.1 s in condition b.

The table gives, per case and shared parameter, the share of participants with p < 0.05 by
the bootstrap and by the chi^2 reference, and (case "none") how often the 95 % interval of
the shared value holds the truth.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from pllsway.fit.measure import measure_trial
from pllsway.fit.shared import ConditionTrials, fit_shared

from . import process_pool
from .compare import COP_BAND, FS, drift_noise, participant_model

TRIAL_S = 60.0
DESIGN = ((0.3, 1.5), (0.5, 1.5), (0.8, 1.5), (0.4, 3.0), (0.65, 3.0))
SHARE = ("tau_d_s", "f_q_hz")
EFFECT_S = 0.1


def platform(f, amplitude, n):
    """The platform (mm) at `f` Hz with a 2 s ramp, `n` samples."""
    t = np.arange(n) / FS
    return amplitude * np.minimum(t / 2.0, 1.0) * np.sin(2 * np.pi * f * t)


def measured_trials(name: str, kept: list) -> ConditionTrials | None:
    """The ConditionTrials of `kept` ((platform, CoP, measurement) of each locked trial);
    None when there is none."""
    if not kept:
        return None
    return ConditionTrials(name, FS, [m.f_platform_hz for *_, m in kept],
                           [m.A_platform for *_, m in kept],
                           [m.theta_ls_rad for *_, m in kept], [m.B_mm for *_, m in kept],
                           tuple(u for u, *_ in kept), tuple(y for _, y, _ in kept))


def _condition(rng, model, name) -> ConditionTrials | None:
    n = int(TRIAL_S * FS)
    kept = []
    for f, amplitude in DESIGN:
        u = platform(f, amplitude, n)
        y = model.simulate(u, FS).cop + drift_noise(rng, n)
        m = measure_trial(u, y, FS, cop_band=COP_BAND)
        if m.locked:
            kept.append((u, y, m))
    return measured_trials(name, kept)


def one(args) -> dict | None:
    case, seed, replicates = args
    rng = np.random.default_rng([seed, 7])
    model = participant_model(rng)
    b = replace(model, A_q_mm=model.A_q_mm * rng.lognormal(0, 0.05),
                tau_d_s=model.tau_d_s + (EFFECT_S if case == "tau_d" else 0.0))
    conds = [_condition(rng, model, "a"), _condition(rng, b, "b")]
    if any(c is None for c in conds):
        return None
    fit = fit_shared(conds, SHARE, replicates=replicates, seed=seed)
    out = {"case": case}
    truth = {"tau_d_s": model.tau_d_s, "f_q_hz": model.f_q_hz}
    for k in SHARE:
        t = fit.tests[k]
        ci = fit.intervals["a"][k]
        out[k] = (t.p, t.p_chi2, None if ci is None else ci[0] <= truth[k] <= ci[1])
    out["tested"] = fit.tests[SHARE[0]].p is not None
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--participants", type=int, default=200)
    ap.add_argument("--replicates", type=int, default=99)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", default="none,tau_d")
    ap.add_argument("--first-seed", type=int, default=0,
                    help="participant i is drawn from the seed (first-seed + i, 7)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    tasks = [(case, s, args.replicates) for case in args.cases.split(",")
             for s in range(args.first_seed, args.first_seed + args.participants)]
    with process_pool(args.jobs) as pool:
        rows = [r for r in pool.map(one, tasks, chunksize=4) if r is not None]
    print(f"{len(rows)} participants fitted in {time.perf_counter() - t0:.0f} s "
          f"(R = {args.replicates})")
    print("| case | parameter | participants tested (of) | p < 0.05 (bootstrap) | p < 0.05 (chi^2) "
          "| 95 % CI holds the truth |")
    print("|---|---|---|---|---|---|")
    for case in args.cases.split(","):
        everyone = [r for r in rows if r["case"] == case]
        sub = [r for r in everyone if r["tested"]]
        for k in SHARE:
            p = np.array([r[k][0] for r in sub], float)
            pc = np.array([r[k][1] for r in sub], float)
            cover = [r[k][2] for r in everyone if r[k][2] is not None]
            cov = f"{np.mean(cover):.3f} ({len(cover)})" if case == "none" and cover else ""
            print(f"| {case} | {k} | {len(sub)} ({len(everyone)}) | {np.mean(p < 0.05):.3f} | "
                  f"{np.mean(pc < 0.05):.3f} | {cov} |")


if __name__ == "__main__":
    main()
