"""Predicted precision against simulation: does `pllsway.predict_precision` tell the truth?

    python -m benchmarks.design [--draws 30] [--jobs 2]
    python -m benchmarks.design --adaptive 10      (the simulated adaptive experiment)
    python -m benchmarks.design --robust 30        (designs for a wrong guess of the subject)

The generator is written here, apart from the package's own (`pllsway.study.synth`) and
from the predictor's: the full model (`PLLModel.simulate`: ripple, the 0.1 Hz filters, the
start-up transient) driven by a platform with a 2 s linear ramp, plus CoP noise that
drifts as quiet standing does, an AR(2) with real poles at 0.995 (a 2 s drift at 100 Hz)
and 0.9, 2 mm standard deviation, made with scipy.signal.lfilter. The model handed to the
predictor carries the same AR coefficients (what a Burg fit of a long quiet record gives).

For each design (the paper's four trials near F_q, the spread rule, and the protocol
`pllsway.optimize_protocol` gives at the paper's platform time) it prints the predicted sd
of tau_d, F_q and A_f, the sd of the estimates of `--draws` simulated subjects fitted with
method "nls" (and a robust sd beside it, 1.4826 x the median absolute deviation, which a
few fits far out do not decide), their ratio, how many fits gave a value, and the predicted
bias (where the fit converges on noise-free data, minus the truth) against the realised one
(mean estimate minus the truth). The target is a ratio within 1/1.33..1.33 wherever the
design determines the parameter. docs/design.md has the table.
"""

from __future__ import annotations

import argparse
import time
from multiprocessing import get_context

import numpy as np
from scipy.signal import lfilter

from benchmarks import process_pool
from pllsway import PLLModel
from pllsway.fit.data import SubjectData, TrialData
from pllsway.fit.subject import FitOptions, estimate_subject
from pllsway.study.optimal import optimize
from pllsway.study.precision import Protocol, predict

FS = 100.0
KEYS = ("tau_d_s", "f_q_hz", "A_f")
POLES = (0.995, 0.9)
NOISE_SD_MM = 2.0
QUIET_S = 60.0
TRIAL_S = 60.0


def noise_coeffs() -> tuple:
    """AR coefficients (eq. 4's sign: x_k + a_1 x_{k-1} + ... = e_k) and the innovation
    variance giving `NOISE_SD_MM`."""
    den = np.poly(POLES)
    impulse = lfilter([1.0], den, np.r_[1.0, np.zeros(20000)])
    return tuple(float(a) for a in den[1:]), NOISE_SD_MM ** 2 / float(np.sum(impulse ** 2))


def truth() -> PLLModel:
    """The subject every draw is simulated from."""
    a, s2 = noise_coeffs()
    return PLLModel(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.6, phi_q_rad=0.4, tau_f_s=0.8,
                    A_f=8.0, g=(1.5, 0.0, 0.25), ar_coeffs=a, ar_sigma2_mm2=s2)


def _noise(n, rng):
    a, s2 = noise_coeffs()
    e = rng.normal(0.0, np.sqrt(s2), n + 5000)
    return lfilter([1.0], np.r_[1.0, a], e)[5000:]


def _platform(f, A, n):
    t = np.arange(n) / FS
    return A * np.minimum(t / 2.0, 1.0) * np.sin(2 * np.pi * f * t)


def subject(protocol: Protocol, model: PLLModel, seed: int) -> SubjectData:
    """One simulated subject of `protocol`: quiet record and trials, fresh noise in each."""
    rng = np.random.default_rng([seed, 3030])
    nq = int(QUIET_S * FS)
    t = np.arange(nq) / FS
    quiet = model.A_q_mm * np.cos(2 * np.pi * model.f_q_hz * t + model.phi_q_rad) + _noise(nq,
                                                                                          rng)
    trials = []
    k = 0
    for row in protocol.rows():
        for _ in range(row["repeats"]):
            n = int(row["duration_s"] * FS)
            u = _platform(row["f_hz"], row["amplitude"], n)
            cop = model.simulate(u, FS).cop + _noise(n, rng)
            k += 1
            trials.append(TrialData(name=str(k), platform=u, cop=cop))
    return SubjectData(subject=f"S{seed}", fs=FS, quiet=quiet, trials=tuple(trials))


def designs(model: PLLModel) -> dict:
    """The paper's design, the spread rule's, and the optimiser's at the paper's time."""
    from pllsway.study.design import suggest_stimuli

    paper = Protocol.from_trials([model.f_q_hz - 0.06, model.f_q_hz - 0.02,
                                  model.f_q_hz + 0.03, model.f_q_hz + 0.08],
                                 [1.0, 1.2, 0.8, 1.0], TRIAL_S)
    rows = suggest_stimuli(model.f_q_hz, model.A_f, amplitudes=(0.8, 1.6))
    spread = Protocol.from_trials([r["f_hz"] for r in rows], [r["amplitude"] for r in rows],
                                  TRIAL_S)
    opt = optimize(model, trials=paper.n_trials, duration_s=TRIAL_S, max_amplitude=2.0,
                   fs=FS).protocol
    return {"paper": paper, "spread": spread, "optimised": opt}


def _fit(args):
    protocol, seed = args
    # each fit its own seed: the adequacy comparison's simulated sets come from it, and with
    # one seed for all the realised power is that of those 199 sets (0.125 against 0.375
    # over seeds on the optimised design), not the comparison's
    est = estimate_subject(subject(protocol, truth(), seed),
                           FitOptions(method="nls", seed=seed))
    idn = est.identification
    p_linear = est.adequacy.p_linear if est.adequacy is not None else None
    return [np.nan if getattr(idn, k) is None else float(getattr(idn, k)) for k in KEYS] + [
        np.nan if p_linear is None else float(p_linear)]


def run(draws: int = 30, jobs: int = 1) -> list:
    """Rows of the table: design, key, predicted sd, empirical and robust sd, ratio
    (empirical / predicted), fits that gave a value, and whether the design determines it."""
    model = truth()
    rows = []
    for name, protocol in designs(model).items():
        pred = predict(protocol, model, fs=FS, quiet_s=QUIET_S)
        tasks = [(protocol, seed) for seed in range(draws)]
        if jobs > 1:
            with process_pool(jobs, mp_context=get_context("spawn")) as pool:
                est = np.array(list(pool.map(_fit, tasks)))
        else:
            est = np.array([_fit(t) for t in tasks])
        p_lin = est[:, len(KEYS)]
        judged = p_lin[np.isfinite(p_lin)]
        rows.append({"design": name, "key": "adequacy power", "predicted_power":
                     pred.adequacy_power, "realised_power": float(np.mean(judged < 0.05))
                     if judged.size else np.nan, "n": int(judged.size)})
        for j, k in enumerate(KEYS):
            x = est[:, j][np.isfinite(est[:, j])]
            robust = 1.4826 * float(np.median(np.abs(x - np.median(x)))) if x.size else np.nan
            plain = float(np.std(x, ddof=1)) if x.size > 1 else np.nan
            rows.append({"design": name, "key": k, "predicted_sd": pred.sd[k],
                         "empirical_sd": plain, "robust_sd": robust,
                         "ratio": plain / pred.sd[k], "n": int(x.size),
                         "predicted_bias": pred.bias[k],
                         "realised_bias": float(np.mean(x)) - getattr(model, k),
                         "determined": pred.determined[k],
                         "trials": protocol.n_trials, "time_s": protocol.platform_time_s})
    return rows


#: Targets of the adaptive experiment: 95 % half-widths of 20 ms, 0.02 Hz and 20 %
ADAPTIVE_TARGETS = {"tau_d_s": 0.02, "f_q_hz": 0.02, "A_f": 0.2}
ADAPTIVE_MAX_TRIALS = 12


def adaptive(subjects: int = 10) -> list:
    """Trials `pllsway.next_trial` needs to reach `ADAPTIVE_TARGETS` from three starting
    trials (0.5, 0.62 and 0.8 Hz at 1 mm), one simulated session per subject seed, against
    the fixed designs' predicted half-widths at the same number of trials."""
    import pllsway

    model = truth()
    out = []
    for seed in range(subjects):
        proto = Protocol.from_trials([0.5, 0.62, 0.8], [1.0] * 3, TRIAL_S)
        while True:
            nxt = pllsway.next_trial(subject(proto, model, 100 + seed), targets=ADAPTIVE_TARGETS,
                                     max_amplitude=2.0)
            if nxt["stop"] or proto.n_trials >= ADAPTIVE_MAX_TRIALS:
                break
            proto = Protocol(proto.f_hz + (nxt["f_hz"],), proto.amplitude + (nxt["amplitude"],),
                             proto.duration_s + (TRIAL_S,), proto.repeats + (1.0,))
        out.append({"seed": seed, "trials": proto.n_trials, "stopped": bool(nxt["stop"]),
                    "reason": nxt["reason"]})
    fixed = pllsway.optimize_protocol(model, trials=ADAPTIVE_MAX_TRIALS, max_amplitude=2.0,
                                      targets=ADAPTIVE_TARGETS)
    out.append({"seed": "optimised fixed design (predicted)", "trials": int(fixed["repeats"].sum()),
                "stopped": bool(fixed.attrs["met"]), "reason": "optimize_protocol(targets=...)"})
    return out


def robustness(subjects: int = 30) -> dict:
    """How many subjects each design determines when the lab's guess is wrong: subjects of
    `truth` with F_q off by N(0, 0.04 Hz) and A_f by 30 % (tau_f as the fit sets it), each
    simulated and fitted (method nls) on the protocol optimised for the guess, on the one
    optimised over a prior around it (8 draws: F_q 0.52-0.72 Hz, A_f 5-13, tau_d
    0.15-0.35 s) and on the spread rule for the guess. A subject counts when its fit
    determines tau_d, F_q and A_f from the data, none flagged."""
    from dataclasses import replace

    from pllsway.app.fitting import fit_subject
    from pllsway.study.prior import prior_around

    guess = truth()
    prior = prior_around(guess.to_dict(), ranges={"f_q_hz": (0.52, 0.72), "A_f": (5.0, 13.0),
                                                  "tau_d_s": (0.15, 0.35)}, draws=8)
    protocols = {"optimised for the guess": designs(guess)["optimised"],
                 "optimised over a prior": optimize(list(prior.models), trials=6,
                                                    duration_s=TRIAL_S, max_amplitude=2.0,
                                                    fs=FS).protocol,
                 "spread rule": designs(guess)["spread"]}
    rng = np.random.default_rng(7)
    out = dict.fromkeys(protocols, 0)
    for i in range(subjects):
        m = replace(guess, f_q_hz=guess.f_q_hz + rng.normal(0, 0.04),
                    A_f=guess.A_f * float(np.exp(rng.normal(0, 0.3))))
        for name, proto in protocols.items():
            m2 = replace(m, tau_f_s=max(1 / (4 * np.pi * f) for f in proto.f_hz))
            rec = fit_subject(subject(proto, m2, 500 + i), "nls", seed=i).record
            out[name] += all((rec["basis"] or {}).get(k) == "data" and k not in rec["flagged"]
                             for k in KEYS)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--adaptive", type=int, default=0, metavar="SUBJECTS")
    ap.add_argument("--robust", type=int, default=0, metavar="SUBJECTS")
    a = ap.parse_args(argv)
    t0 = time.time()
    if a.robust:
        for name, n in robustness(a.robust).items():
            print(f"{name}: {n} of {a.robust} subjects determined")
        return
    if a.adaptive:
        print("| session | trials | targets met | last word |")
        print("|---|---|---|---|")
        for r in adaptive(a.adaptive):
            print(f"| {r['seed']} | {r['trials']} | {'yes' if r['stopped'] else 'no'} | "
                  f"{r['reason']} |")
        print(f"\n{time.time() - t0:.0f} s")
        return
    rows = run(a.draws, a.jobs)
    print("| design | trials | key | predicted sd | realised sd | robust sd | ratio | "
          "predicted bias | realised bias | fits with a value | determined |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r["key"] == "adequacy power":
            continue
        print(f"| {r['design']} | {r['trials']} | {r['key']} | {r['predicted_sd']:.4g} | "
              f"{r['empirical_sd']:.4g} | {r['robust_sd']:.4g} | {r['ratio']:.2f} | "
              f"{r['predicted_bias']:.3g} | {r['realised_bias']:.3g} | "
              f"{r['n']}/{a.draws} | {'yes' if r['determined'] else 'no'} |")
    print("\n| design | predicted power | realised (p_linear < 0.05) | fits judged |")
    print("|---|---|---|---|")
    for r in rows:
        if r["key"] == "adequacy power":
            pp = r["predicted_power"]
            print(f"| {r['design']} | {'none' if pp is None else f'{pp:.2f}'} | "
                  f"{r['realised_power']:.2f} | {r['n']}/{a.draws} |")
    print(f"\n{time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
