"""Error rates and power of the comparisons of conditions and groups (`pllsway compare`),
on synthetic cohorts of a generator written for the purpose.

    python -m benchmarks.compare [--cohorts 200] [--participants 12] [--jobs 2] [--only TEXT]

The generator is written here, not taken from `pllsway.study.synth`: each participant is a
PLL of its own (tau_d 0.15-0.35 s, F_q 0.45-0.75 Hz, A_f 5-12 rad/s per mm, A_q 0.4-1 mm,
the amplitude model scaled by 0.7-1.4), simulated with the full model (`PLLModel.simulate`:
ripple, filters and start-up transient) and CoP noise that drifts as quiet standing does
(an AR(2) at 0.02-0.12 Hz with poles at radius 0.985-0.997, 1.5-4 mm std, plus a little
white noise; scipy.signal.lfilter), fresh in every trial. Each participant is recorded in
two conditions, three 60 s trials each at 0.3, 0.5 and 0.8 Hz (1.5 mm), the frequencies
off by up to 1 % from one participant to the next. Between its two conditions a participant
varies as people do from one session to the next (tau_d by 10 ms, A_q by 5 %, sd), the
same in both. The condition's effect:

* "none": nothing else;
* "phase": in condition b the CoP lags 20 deg more at 0.5 Hz only (the platform recorded
  20 deg ahead of the one that drives the model);
* "gain": in condition b A_q and g are 1.4 times larger (the gain B/A x1.4 at every
  frequency).

Each trial is measured as the fit measures it (`pllsway.fit.measure.measure_trial`: B at
the platform frequency, the least-squares phase, the paper's lock criterion), every trial
used. For "groups", the two levels are different participants (unpaired); for "conditions"
the same (paired). The "mixed model" cases fit `pllsway.study.mixed` to the same responses.
The table gives, per case, the share of rows with p < 0.05 and of cohorts in which any
row's Holm-adjusted p is below 0.05 (the family-wise rate), how often the 95 % intervals of
gain and phase hold the truth (`truth`), and for an effect the share of cohorts in which it
is found at its frequency (p_adjusted < 0.05).
docs/statistics.md has the numbers.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from benchmarks import process_pool
from pllsway import PLLModel
from pllsway.app.comparison_tables import compare_levels, mixed_model, participant_responses
from pllsway.fit.measure import measure_trial

FS = 100.0
TRIAL_S = 60.0
FREQS = (0.3, 0.5, 0.8)
AMPLITUDE_MM = 1.5
EFFECT_HZ = 0.5
PHASE_LAG_DEG = 20.0
GAIN_FACTOR = 1.4
COP_BAND = (0.2, 1.2)


def drift_noise(rng, n):
    """Quiet-standing-like drift: AR(2) at 0.02-0.12 Hz, radius 0.985-0.997, 1.5-4 mm std."""
    r, f0, sd = rng.uniform(0.985, 0.997), rng.uniform(0.02, 0.12), rng.uniform(1.5, 4.0)
    den = [1.0, -2 * r * np.cos(2 * np.pi * f0 / FS), r * r]
    x = lfilter([1.0], den, rng.normal(size=n + 3000))[3000:]
    return sd * x / np.std(x) + rng.normal(0, 0.1, n)


def platform(f, n, lead_deg=0.0):
    """The platform (mm) with a 2 s ramp; `lead_deg` shifts its phase ahead."""
    t = np.arange(n) / FS
    return AMPLITUDE_MM * np.minimum(t / 2.0, 1.0) * np.sin(2 * np.pi * f * t
                                                            + np.radians(lead_deg))


def participant_model(rng) -> PLLModel:
    """One participant's PLL."""
    tau_f = max(1 / (4 * np.pi * f) for f in FREQS)  # eq. 17, as the fit sets it
    k = rng.uniform(0.7, 1.4)
    return PLLModel(tau_d_s=rng.uniform(0.15, 0.35), f_q_hz=rng.uniform(0.45, 0.75),
                    A_q_mm=rng.uniform(0.4, 1.0), phi_q_rad=rng.uniform(-np.pi, np.pi),
                    tau_f_s=tau_f, A_f=rng.uniform(5.0, 12.0), g=(k, 0.0, 0.2 * k))


def session(model: PLLModel, rng, effect: str, in_b: bool) -> PLLModel:
    """The participant in one session: day-to-day variation, and the effect in level b."""
    scale = float(np.exp(rng.normal(0, 0.05)))
    if effect == "gain" and in_b:
        scale *= GAIN_FACTOR
    d = model.to_dict()
    d.update(tau_d_s=model.tau_d_s + rng.normal(0, 0.01), A_q_mm=model.A_q_mm * scale,
             g=[x * scale for x in model.g])
    return PLLModel.from_dict(d)


def trial_rows(model: PLLModel, rng, effect: str, in_b: bool, jitter) -> list:
    """The measured trials of one session."""
    rows = []
    n = int(TRIAL_S * FS)
    for f0, j in zip(FREQS, jitter):
        f = f0 * j
        drive = platform(f, n)
        lead = PHASE_LAG_DEG if (effect == "phase" and in_b and f0 == EFFECT_HZ) else 0.0
        cop = model.simulate(drive, FS).cop + drift_noise(rng, n)
        m = measure_trial(platform(f, n, lead), cop, FS, name=str(f0), cop_band=COP_BAND)
        rows.append({"f_platform_hz": m.f_platform_hz, "gain": m.B_mm / m.A_platform,
                     "theta_deg": float(np.degrees(m.theta_ls_rad)), "locked": m.locked})
    return rows


def cohort(seed: int, participants: int, effect: str, paired: bool) -> pd.DataFrame:
    """The measured trials of one synthetic two-level cohort."""
    rng = np.random.default_rng([seed, 31])
    rows = []
    for p in range(participants * (1 if paired else 2)):
        model = participant_model(rng)
        jitter = 1 + rng.uniform(-0.01, 0.01, len(FREQS))
        levels = ("a", "b") if paired else (("a",) if p < participants else ("b",))
        for level in levels:
            s = session(model, rng, effect, level == "b")
            for r in trial_rows(s, rng, effect, level == "b", jitter):
                rows.append({"participant": f"P{p}", "condition": level, **r})
    return pd.DataFrame(rows)


def one(args) -> pd.DataFrame:
    """The comparison table of one cohort (``mixed``: of the mixed model)."""
    seed, participants, effect, paired, *mixed = args
    t = cohort(seed, participants, effect, paired)
    resp = participant_responses(t, "condition")
    if mixed and mixed[0]:
        return mixed_model(resp, by="condition", levels=("a", "b"))[0].assign(cohort=seed)
    return compare_levels(resp, by="condition", levels=("a", "b"), paired=paired,
                          seed=seed).table.assign(cohort=seed)


CASES = (("conditions, no effect", "none", True, False),
         ("groups, no effect", "none", False, False),
         ("conditions, phase lag 20 deg at 0.5 Hz", "phase", True, False),
         ("conditions, gain x1.4", "gain", True, False),
         ("mixed model: conditions, no effect", "none", True, True),
         ("mixed model: groups, no effect", "none", False, True),
         ("mixed model: conditions, phase lag 20 deg at 0.5 Hz", "phase", True, True),
         ("mixed model: conditions, gain x1.4", "gain", True, True))


def truth(rows: pd.DataFrame, effect: str) -> np.ndarray:
    """The true gain ratio and phase difference (deg) of gain and phase rows: 1 and 0, but
    20 deg lag at 0.5 Hz ("phase") and x1.4 ("gain"; nominal: noise at the platform
    frequency adds to B in both levels, which pulls the measured ratio towards 1)."""
    at = abs(rows["f_hz"] - EFFECT_HZ) < 0.02
    gain = np.where(effect == "gain", GAIN_FACTOR, 1.0)
    phase = np.where((effect == "phase") & at, -PHASE_LAG_DEG, 0.0)
    return np.where(rows["quantity"] == "gain", gain, phase)


def rates(tables: pd.DataFrame, effect: str) -> dict:
    """The case's error rates, its intervals' coverage of the truth, and its power."""
    out = {"rows p<0.05": float(np.mean(tables["p"].dropna() < 0.05)),
           "family-wise": float(tables.groupby("cohort")["p_adjusted"].min().lt(0.05).mean())}
    rows = tables[tables["quantity"].isin(["gain", "phase"])]
    true = truth(rows, effect)
    out["coverage"] = float(np.mean((rows["ci_lower"] <= true) & (true <= rows["ci_upper"])))
    if effect == "phase":
        hit = tables[(tables["quantity"] == "phase") & (abs(tables["f_hz"] - EFFECT_HZ) < 0.02)]
        out["power"] = float(np.mean(hit["p_adjusted"] < 0.05))
        out["estimate"] = float(hit["estimate"].median())
    if effect == "gain":
        hit = tables[tables["quantity"] == "gain"]
        out["power"] = float(np.mean(hit["p_adjusted"] < 0.05))
        out["estimate"] = float(hit["estimate"].median())
    return out


def run(cohorts: int, participants: int, jobs: int, cases=CASES):
    """One row per case, each as soon as it is done."""
    with process_pool(jobs) as pool:
        for name, effect, paired, mixed in cases:
            t0 = time.perf_counter()
            tables = pd.concat(pool.map(one, [(s, participants, effect, paired, mixed)
                                              for s in range(cohorts)]), ignore_index=True)
            yield {"case": name, "cohorts": cohorts, **rates(tables, effect),
                   "seconds": round(time.perf_counter() - t0, 1)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cohorts", type=int, default=200)
    ap.add_argument("--participants", type=int, default=12)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default="", help="run the cases whose name holds this text")
    a = ap.parse_args(argv)
    for row in run(a.cohorts, a.participants, a.jobs,
                   [c for c in CASES if a.only in c[0]]):
        print("  ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                        for k, v in row.items()), flush=True)


if __name__ == "__main__":
    main()
