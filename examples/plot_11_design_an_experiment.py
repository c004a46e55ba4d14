"""
Designing an experiment: predicted against realised precision
==============================================================

Before the first platform trial a lab has a quiet-standing record. From it and the
population's ranges, `pllsway.optimize_protocol` proposes the trials that will determine a
subject's model best, and `pllsway.predict_precision` says how precisely. Here the demo
cohort's subject S1 is designed for from its quiet record alone. Its true model is then
simulated on the paper's kind of design and on the optimised protocol, at equal platform
time, and fitted, and the realised estimates are set against the predicted intervals.
"""
from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np

import pllsway
from pllsway.io.spec_table import demo_spec_path, read_spec_table
from pllsway.study.synth import TrialSpec, synthesize_subject

FS = 100.0
spec = next(s for s in read_spec_table(demo_spec_path()) if s.subject == "S1")
data, truth = synthesize_subject(spec, FS, seed=[2010, 1])
prior = pllsway.prior_from_quiet(data.quiet, FS)
print(prior.source)

# %%
# The optimised protocol for the prior: four trials of 60 s, amplitudes 0.5-2 mm.
optimised = pllsway.optimize_protocol(prior, trials=4, duration_s=60, max_amplitude=2.0)
print(optimised)
paper = {"f_hz": [truth["f_q_hz"] + d for d in (-0.06, -0.02, 0.03, 0.08)],
         "amplitude": [1.0, 1.2, 0.8, 1.0]}

# %%
# What each protocol is predicted to give for the true subject (its model, with the noise
# model of its quiet record):
true_model = pllsway.PLLModel.from_dict(truth)
predicted = {name: pllsway.predict_precision(p, true_model, lock_draws=0)
             for name, p in (("paper", paper), ("optimised", optimised))}
print(predicted["optimised"].summary())

# %%
# Twenty simulated sessions of each protocol, fitted with method nls:
protocols = {"paper": list(zip(paper["f_hz"], paper["amplitude"])),
             "optimised": [(r.f_hz, r.amplitude) for r in optimised.itertuples()
                           for _ in range(int(r.repeats))]}
realised = {}
for name, trials in protocols.items():
    s = replace(spec, trials=tuple(TrialSpec(f, a) for f, a in trials), trial_s=60.0)
    fits = [pllsway.fit_subject(synthesize_subject(s, FS, seed=[7, k])[0], "nls")
            for k in range(20)]
    realised[name] = np.array([[np.nan if f.record[k] is None else f.record[k]
                                for k in ("tau_d_s", "f_q_hz")] for f in fits], float)

# %%
# Each estimate (dots) against the truth and the predicted 95 % interval (bar): the
# optimised protocol's intervals are many times narrower, and the estimates fall inside.
fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
for ax, (j, key, unit, scale) in zip(axes, ((0, "tau_d_s", "ms", 1e3),
                                             (1, "f_q_hz", "Hz", 1.0))):
    for i, name in enumerate(("paper", "optimised")):
        hw = predicted[name].table.loc[key, "half_width_95"] * scale
        t = truth[key] * scale
        ax.errorbar(i, t, yerr=hw, fmt="_", color="k", capsize=8, lw=1.5,
                    label="predicted 95 %" if i == 0 else None)
        x = realised[name][:, j] * scale
        ax.plot(i + np.linspace(-0.15, 0.15, x.size), x, "o", ms=3, alpha=0.6,
                color=("tab:red", "tab:blue")[i])
    ax.set(xticks=[0, 1], xticklabels=["paper's kind", "optimised"], ylabel=f"{key} ({unit})",
           title=f"{key}: 20 simulated sessions, 240 s each")
    ax.legend(loc="upper right", fontsize=8)
plt.show()
