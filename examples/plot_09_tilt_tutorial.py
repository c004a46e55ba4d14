"""
Tutorial: real tilting-platform recordings, from raw files to a report
======================================================================

Laboissiere & Dida (2021) recorded the CoP of subjects on a platform tilting sinusoidally
(+-4 deg at 0.1, 0.2 and 0.4 Hz), each file 60 s still, 60 s moving, 60 s still (GPL-3.0;
`pllsway.datasets` fetches them from github.com/Posture-Motion-Sickness/mosickosci). This
page goes from those raw files to a fitted cohort and its report, as a user would with
their own data.

1. Look at a file to choose the import options.
"""
import tempfile
from pathlib import Path

import pllsway

raw = pllsway.datasets.fetch("mosickosci-tilt", "s00[12]-yo-*.brute")
opt = pllsway.DelimitedOptions(sep="\t", skiprows=1, encoding="latin-1", time_col="0",
                               platform_col="1", cop_col="7")
print(pllsway.describe_file(raw / "s001-yo-f2.brute", delimited=opt).to_text())

# %%
# 2. Import each subject's three files. The time is in ms, the angle in degrees and the
# CoP in mm, all named in the header; the files do not say which sign of the angle raises
# the toes, so the import warns that the phase is defined only up to 180 deg.
work = Path(tempfile.mkdtemp())

for s in ("s001", "s002"):
    report = pllsway.import_subject(sorted(raw.glob(f"{s}-yo-*.brute")), f"{s}-yo",
                                    work / "cohort", pllsway.ImportOptions(delimited=opt))
    print(s, [(name, round(f, 3)) for name, f, _ in report.trials], report.warnings[:1])

# %%
# 3. Fit. The stimuli (0.1-0.4 Hz) lie below the default CoP band (0.25-1.2 Hz), so the
# band is widened.
fit = pllsway.fit_cohort(work / "cohort", cop_band=(0.05, 0.6))
print(fit)

# %%
# Most of Table I is undetermined, and the delays are flagged: three trials at 0.1, 0.2
# and 0.4 Hz on a tilting platform do not determine the PLL's parameters, and the fit says
# why rather than print numbers that look fine. The warnings of one subject:
for w in fit.subjects["s001-yo"].warnings:
    print("-", w)
fig = fit.subjects["s001-yo"].plot_extraction(0)

# %%
# 4. Save and write the report (report.html, self-contained, with every figure).
out = fit.save(work / "fit")
report_file = pllsway.build_report(out)
print(report_file.name, "written;", len(pllsway.read_fit(out).subjects), "subjects")
