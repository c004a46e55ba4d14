"""
Fit the demo cohort and read Table I
====================================

The bundled demo cohort has nine synthetic subjects made from the model itself. Here it is
synthesised in memory, fitted with the paper's method, and Table I is read as a pandas
DataFrame. A dagger marks values that follow from the stimulus design alone, a star values
flagged as not to be taken at face value (left out of the mean).
"""
import pllsway
from pllsway.io.spec_table import demo_spec_path, read_spec_table

subjects = [pllsway.synthesize_subject(spec, 100.0, seed=[2010, i])[0]
            for i, spec in enumerate(read_spec_table(demo_spec_path()))]
fit = pllsway.fit_cohort(subjects, method="paper")
print(fit)

# %%
# The table, and one subject's summary:
fit.table[["tau_d_s", "f_q_hz", "A_f", "lock_pct", "adequate"]]

# %%
print(fit.subjects["S6"].summary())
fig = fit.subjects["S6"].plot_phase()
