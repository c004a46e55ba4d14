"""Coverage of the population estimates (`CohortFit.population`, ``pllsway fit --pool``) on
synthetic cohorts of a generator written for the purpose.

    python -m benchmarks.population [--cohorts 50] [--subjects 8] [--jobs 2]

Each cohort draws its subjects from one population: tau_d ~ N(0.25 s, 0.03 s), F_q ~ N(0.62
Hz, 0.05 Hz), ln A_f ~ N(ln 8, 0.15), tau_f from eq. 17 as the fit sets it, simulated with
the full model (`PLLModel.simulate`) and the drift-like AR(2) noise of `benchmarks.design`
(poles 0.995 and 0.9, 2 mm), fresh in every trial. The designs differ from subject to
subject as real ones do: each is the spread rule (`pllsway.study.design.suggest_stimuli`)
for the lab's guess of the subject (its F_q off by N(0, 0.02 Hz), A_f by 15 %) at one of
two pairs of amplitudes, one trial lost in a third of them. Each subject is fitted with
method "nls" (no bootstrap: the standard errors come from the predicted precision of its
protocol), and each cohort's population estimate is judged against the population's own
mean (0.25 s, 0.62 Hz, 8 = exp of the mean of ln A_f). The table gives, per parameter, how
often the 95 % interval holds it (target 90-98 %), the median interval width against the
median single-subject interval (2 x 1.96 x the subject's standard error), and how many
subjects determined it.
docs/statistics.md has the numbers.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
import pandas as pd

from benchmarks import design as base
from benchmarks import process_pool
from pllsway import PLLModel
from pllsway.app.fitting import fit_subject
from pllsway.study.design import suggest_stimuli
from pllsway.study.population import population_estimates, subject_standard_error
from pllsway.study.precision import Protocol

MEANS = {"tau_d_s": 0.25, "f_q_hz": 0.62, "A_f": 8.0}
SDS = {"tau_d_s": 0.03, "f_q_hz": 0.05, "A_f": 0.15}  # A_f: of ln A_f


def subject_model(rng) -> PLLModel:
    a, s2 = base.noise_coeffs()
    return PLLModel(tau_d_s=rng.normal(MEANS["tau_d_s"], SDS["tau_d_s"]),
                    f_q_hz=rng.normal(MEANS["f_q_hz"], SDS["f_q_hz"]), A_q_mm=0.6,
                    phi_q_rad=0.4, tau_f_s=0.8,
                    A_f=float(np.exp(rng.normal(np.log(MEANS["A_f"]), SDS["A_f"]))),
                    g=(1.5, 0.0, 0.25), ar_coeffs=a, ar_sigma2_mm2=s2)


def subject_protocol(model: PLLModel, rng) -> Protocol:
    """The spread rule for the lab's guess of the subject (the truth's F_q off by N(0, 0.02)
    Hz, A_f by 15 %), at amplitudes of 0.8 and 1.6 mm or 0.6 and 1.8 mm, with one trial
    lost in a third of the subjects."""
    guess_f = model.f_q_hz + rng.normal(0, 0.02)
    guess_af = model.A_f * float(np.exp(rng.normal(0, 0.15)))
    amplitudes = (0.8, 1.6) if rng.random() < 0.5 else (0.6, 1.8)
    trials = [(r["f_hz"], r["amplitude"])
              for r in suggest_stimuli(guess_f, guess_af, amplitudes=amplitudes)]
    if rng.random() < 1 / 3:
        trials.pop(int(rng.integers(len(trials))))
    return Protocol.from_trials([f for f, _ in trials], [a for _, a in trials], base.TRIAL_S)


def one(args) -> dict:
    """One cohort: its subjects' records (model.json contents)."""
    seed, subjects = args
    rng = np.random.default_rng([seed, 4040])
    records = {}
    for i in range(subjects):
        model = subject_model(rng)
        protocol = subject_protocol(model, rng)
        # tau_f as the fit sets it (eq. 17, from the protocol's lowest frequency): the
        # model identified is then the one simulated (a tau_f of 0.8 s biased A_f by -8 %)
        model = replace(model, tau_f_s=max(1 / (4 * np.pi * f) for f in protocol.f_hz))
        data = base.subject(protocol, model, seed * 1000 + i)
        fit = fit_subject(data, "nls", seed=seed * 1000 + i)
        records[f"S{i}"] = fit.record
    return records


def summarise(cohorts: list) -> pd.DataFrame:
    """Coverage and widths per parameter over the cohorts' records."""
    rows = []
    for key in MEANS:
        hit, width, single, n, est = [], [], [], [], []
        for records in cohorts:
            r = next(x for x in population_estimates(records) if x["parameter"] == key)
            n.append(r["n_subjects"])
            if r["estimate"] is None or not np.isfinite(r["estimate"]):
                continue
            hit.append(r["ci_lower"] <= MEANS[key] <= r["ci_upper"])
            est.append(r["estimate"])
            width.append(r["ci_upper"] - r["ci_lower"])
            for rec in records.values():
                se, _ = subject_standard_error(rec, key)
                if np.isfinite(se) and rec.get(key) is not None:
                    single.append(2 * 1.96 * se * (float(rec[key]) if key == "A_f" else 1.0))
        rows.append({"parameter": key, "cohorts estimated": len(hit),
                     "coverage": float(np.mean(hit)) if hit else np.nan,
                     "median estimate": float(np.median(est)) if est else np.nan,
                     "truth": MEANS[key],
                     "median pooled width": float(np.median(width)) if width else np.nan,
                     "median single-subject width": float(np.median(single)) if single
                     else np.nan, "median subjects": float(np.median(n))})
    return pd.DataFrame(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cohorts", type=int, default=50)
    ap.add_argument("--subjects", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    with process_pool(a.jobs) as pool:
        cohorts = list(pool.map(one, [(s, a.subjects) for s in range(a.cohorts)]))
    print(summarise(cohorts).to_string(index=False))


if __name__ == "__main__":
    main()
