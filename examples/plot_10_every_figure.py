"""
Every figure of the demo
========================

The figures `pllsway report` draws for the bundled demo cohort, made here from the fit in
memory (the same functions, so this page is regenerated with the documentation and never
pasted). What the marks mean is the same in every figure: measured values are circles,
filled where the trial locked and hollow where it did not; crosses are the model simulated
at each trial; lines without markers are closed forms (eq. 15, eq. 23) or fitted lines;
model curves are drawn where eq. 16 predicts a lock, and a bar of the curve's colour along the
bottom marks that hold-in range. Colours are Okabe & Ito's,
safe for colour-blind readers: CoP blue, platform vermillion, model black.
"""
import pllsway
from pllsway.io.spec_table import demo_spec_path, read_spec_table
from pllsway.model.capture import paper_claims
from pllsway.model.dual import dual_frequency_response

subjects = [pllsway.synthesize_subject(spec, 100.0, seed=[2010, i])
            for i, spec in enumerate(read_spec_table(demo_spec_path()))]
fit = pllsway.fit_cohort([s for s, _ in subjects], method="paper")
s1 = fit.subjects["S1"]
data = next(d for d, _ in subjects if d.subject == "S1")

# %%
# Fig. 1: a few cycles of one trial with the extracted sinusoids (rho_max in the legend),
# and the whole record below with that window shaded.
fig = s1.plot_extraction(0, data=data)

# %%
# Fig. 3: the model's smoothed frequency F(t) on each trial's platform record; dotted, each
# platform frequency, which F(t) settles on where the model locks.
fig = s1.plot_frequency(data=data)

# %%
# Fig. 5 and 6: the subject's phase shifts and CoP amplitudes against frequency, with
# eq. 15 (with the delay) and eq. 23 drawn at each trial amplitude.
fig = s1.plot_phase()

# %%
fig = s1.plot_amplitude()

# %%
# Fig. 7: every locked trial of the cohort against the normalised frequency lambda. Under
# the paper's A_f rule (eq. 18-19) each subject's lowest-frequency trial sits at
# lambda = -0.707 by construction: the dotted column.
fig = pllsway.plotting.plot_phase_vs_lambda(fit)

# %%
# Fig. 8: the amplitude gain B/A (one panel per platform unit when a cohort mixes mm and
# deg).
fig = pllsway.plotting.plot_gain(fit)

# %%
# Fig. 9: the residual phase theta + omega tau_d against the platform amplitude, one
# series per frequency that two or more trials share (taken from the data).
fig = pllsway.plotting.plot_residual_phase(fit)

# %%
# Fig. 10: the model's response to two frequencies is not the sum of its responses to
# each (S6, an adequate model).
s6 = fit.subjects["S6"]
fig = pllsway.plotting.plot_dual_frequency(dual_frequency_response(s6.model))

# %%
# The capture map of S6's model on the grid the paper's claims A-D are decided on, and
# the verdicts (the report and ``pllsway capture-map`` state the same ones).
cmap, claims = paper_claims(s6.model)
fig = pllsway.plotting.plot_capture_map(cmap, trials=s6.trials)
for c in claims:
    print(c["claim"], "pass" if c["passed"] else "fail", "-", c["detail"])

# %%
# The capture map of S8: above 1.2 mm the simulated loop slips cycles inside eq. 16's
# hold-in range (eq. 16 neglects the 2 omega ripple, large for this subject's A_f of 28),
# and the figure says how many grid points that is.
s8 = fit.subjects["S8"]
fig = pllsway.plotting.plot_capture_map(s8.capture_map(), trials=s8.trials)
