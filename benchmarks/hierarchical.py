"""Coverage of the population fit from all trials together (`pllsway.study.hierarchical`,
``pllsway fit --pool ... --pool-fit hierarchical``) on synthetic cohorts of a generator
written for the purpose, where no subject determines its own PLL.

    python -m benchmarks.hierarchical [--cohorts 50] [--subjects 12] [--jobs 2]
                                      [--design varied|same] [--first-seed 0]

Each cohort draws its subjects from one population: tau_d ~ N(0.25 s, 0.03 s), F_q ~
N(0.62 Hz, 0.05 Hz), ln A_f ~ N(ln 8, 0.15) (`benchmarks.population`'s), A_q 0.4-1 mm, tau_f
of eq. 17 as the fit sets it, simulated with the full model (ripple, filters, start-up
transient) plus CoP noise that drifts as quiet standing does (`benchmarks.compare`'s AR(2) at
0.02-0.12 Hz, 1.5-4 mm, fresh in every trial). Each subject runs three 60 s trials at 0.3,
0.5 and 0.8 Hz (each off by up to 1 %) at one platform amplitude: drawn from 1, 1.5 and 2.5
mm per subject (``--design varied``, labs that scale the stimulus to the subject), or 1.5 mm
for everyone (``--design same``). Three trials at one amplitude do not determine a subject's
tau_d, F_q and A_f (they trade off along a line); subjects at other amplitudes trade them
off along other lines. Each trial is measured as the fit measures it (`measure_trial`); the
locked ones are fitted together. The table gives, per parameter, how many cohorts get a
value, how often the 95 % interval holds the population's mean, the median estimate and
interval width, and the median width of one subject's own interval where the subject's fit
on its own (`pllsway.fit.nls`, design precision) gives one.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from pllsway import PLLModel
from pllsway.fit.measure import measure_trial
from pllsway.fit.shared import ConditionTrials
from pllsway.study.hierarchical import fit_population

from . import process_pool
from .compare import COP_BAND, FS, drift_noise
from .population import MEANS, SDS
from .shared import measured_trials, platform

TRIAL_S = 60.0
FREQS = (0.3, 0.5, 0.8)
AMPLITUDES = {"varied": (1.0, 1.5, 2.5), "same": (1.5,)}


def subject_model(rng) -> PLLModel:
    """One subject of the population."""
    return PLLModel(tau_d_s=rng.normal(MEANS["tau_d_s"], SDS["tau_d_s"]),
                    f_q_hz=rng.normal(MEANS["f_q_hz"], SDS["f_q_hz"]),
                    A_q_mm=rng.uniform(0.4, 1.0), phi_q_rad=rng.uniform(-np.pi, np.pi),
                    tau_f_s=max(1 / (4 * np.pi * f) for f in FREQS),
                    A_f=float(np.exp(rng.normal(np.log(MEANS["A_f"]), SDS["A_f"]))),
                    g=(1.0, 0.0, 0.2))


def subject_trials(rng, name: str, design: str) -> ConditionTrials | None:
    """One subject's locked trials (None: none locked)."""
    model = subject_model(rng)
    amplitude = float(rng.choice(AMPLITUDES[design]))
    n = int(TRIAL_S * FS)
    kept = []
    for f0 in FREQS:
        u = platform(f0 * rng.uniform(0.99, 1.01), amplitude, n)
        y = model.simulate(u, FS).cop + drift_noise(rng, n)
        m = measure_trial(u, y, FS, cop_band=COP_BAND)
        if m.locked:
            kept.append((u, y, m))
    return measured_trials(name, kept)


def one(args) -> dict:
    """One cohort's population fit: {parameter: (estimate, lower, upper) or None}."""
    seed, subjects, design = args
    rng = np.random.default_rng([seed, 5151])
    cohort = [s for i in range(subjects)
              if (s := subject_trials(rng, f"S{i}", design)) is not None]
    fit = fit_population(cohort)
    out = {"n": len(cohort), "sd": fit.sd_between, "seed": seed,
           "modes_tau": [m["tau_d_s"] for m in fit.modes.values()],
           "max_offset_deg": max((max(abs(v) for v in o) for o in fit.offsets_deg.values()
                                  if o), default=0.0)}
    for key in MEANS:
        v, ci = fit.estimates[key], fit.intervals[key]
        out[key] = None if v is None else (v, ci[0], ci[1])
    return out


def summarise(rows: list) -> pd.DataFrame:
    """Per parameter: cohorts with a value, coverage of the population mean, medians."""
    out = []
    for key, truth in MEANS.items():
        got = [r[key] for r in rows if r[key] is not None]
        hit = [lo <= truth <= hi for _, lo, hi in got]
        out.append({"parameter": key, "cohorts with a value": f"{len(got)} of {len(rows)}",
                    "coverage": float(np.mean(hit)) if hit else np.nan,
                    "median estimate": float(np.median([g[0] for g in got])) if got
                    else np.nan, "truth": truth,
                    "median 95 % width": float(np.median([g[2] - g[1] for g in got])) if got
                    else np.nan,
                    "median sd_between": float(np.median(
                        [r["sd"][key] for r in rows if r["sd"][key] is not None] or [np.nan])),
                    "true sd": SDS[key]})
    return pd.DataFrame(out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cohorts", type=int, default=50)
    ap.add_argument("--subjects", type=int, default=12)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--design", choices=sorted(AMPLITUDES), default="varied")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--save", default=None, help="also write each cohort's result (JSON)")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    tasks = [(s, a.subjects, a.design)
             for s in range(a.first_seed, a.first_seed + a.cohorts)]
    with process_pool(a.jobs) as pool:
        rows = list(pool.map(one, tasks))
    if a.save:
        Path(a.save).write_text(json.dumps(rows, indent=1))
    print(f"{len(rows)} cohorts of {a.subjects} subjects ({a.design} amplitudes) in "
          f"{time.perf_counter() - t0:.0f} s")
    print(summarise(rows).to_string(index=False, float_format="%.4g"))


if __name__ == "__main__":
    main()
