"""
Eyes open against eyes closed: comparing conditions
===================================================

The public tilt recordings of Laboissiere & Dida (2021; GPL-3.0, fetched by
`pllsway.datasets` from github.com/Posture-Motion-Sickness/mosickosci) hold each
participant with eyes open (``yo``) and closed (``yf``), at 0.1, 0.2 and 0.4 Hz. Three
trials at one amplitude do not determine a participant's PLL, but they measure its
response at each frequency, and that is what a comparison of conditions needs
(docs/statistics.md).

1. Import each participant's two conditions as two subjects, saying who they are, and write
   the participants table from the study's questionnaire (age and motion-sickness score).
"""
import tempfile
from pathlib import Path

import pandas as pd

import pllsway

raw = pllsway.datasets.fetch("mosickosci-tilt", "*")
opt = pllsway.DelimitedOptions(sep="\t", skiprows=1, encoding="latin-1", time_col="0",
                               platform_col="1", cop_col="7")
cohort = Path(tempfile.mkdtemp()) / "cohort"
participants = sorted({p.name[:4] for p in raw.glob("s*-y?-f?.brute")})
for s in participants:
    for cond in ("yo", "yf"):
        pllsway.import_subject(sorted(raw.glob(f"{s}-{cond}-*.brute")), f"{s}-{cond}", cohort,
                               pllsway.ImportOptions(delimited=opt, participant=s,
                                                     condition=cond))

mssq = pd.read_csv(raw / "mssq.csv", sep=";", decimal=",")
table = mssq.rename(columns={"nom": "participant", "MSSQ": "mssq"})[["participant", "age",
                                                                      "mssq"]]
table[table["participant"].isin(participants)].to_csv(cohort / "participants.csv",
                                                      index=False)
print((cohort / "participants.csv").read_text())

# %%
# 2. Fit (the stimuli lie below the default CoP band, so it is widened). Table I now has
# a condition column, and its mean rows average within a condition: a mean over eyes open
# and closed would be a number of neither.
fit = pllsway.fit_cohort(cohort, cop_band=(0.05, 0.6))
print(fit.format_table().split("\n\u2020")[0])

# %%
# 3. Compare, frequency by frequency: the gain ratio yf/yo, the phase difference yf - yo
# (negative: eyes closed lags more) and the complex response, paired within participants.
# With three participants the sign-flip test has 2^3 = 8 arrangements: no p can fall below
# 0.25, and no 95 % interval can exclude anything. The numbers show what the analysis is;
# a study needs a dozen participants or more (docs/statistics.md has its power).
comparison = fit.compare("condition", levels=("yo", "yf"), covariate="mssq")
columns = ["f_hz", "quantity", "level_a", "level_b", "estimate", "ci_lower", "ci_upper", "p",
           "p_adjusted", "n", "covariate"]
print(comparison[columns].round(3).to_string(index=False))
print(comparison.attrs["notes"])

# %%
# 4. The figure a paper prints: each condition's gain and phase per frequency, with
# Student's 95 % intervals over participants.
fig = fit.plot_responses("condition")

# %%
# 5. Could a participant's two conditions, fitted together with tau_d and F_q shared,
# determine what each condition cannot alone, and say whether tau_d differs between them?
# Only if the shared model leaves a degree of freedom and determines its parameters: the
# table says, participant by participant, why not here (statistics: shared parameters).
shared = fit.share(("tau_d_s", "f_q_hz"), replicates=199)
print(shared[["participant", "parameter", "condition", "estimate", "p_differs",
              "reason"]].to_string(index=False))
print("\n".join(shared.attrs["notes"]))
