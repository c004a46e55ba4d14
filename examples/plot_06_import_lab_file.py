"""
Import a lab file
=================

A force-plate export rarely looks like pllsway's cohort format. Here a tab-separated file
of the kind many labs write (time in ms, the platform in cm, the CoP in cm, a header line
above the column names) is described with `pllsway info`'s function, then imported into
memory and fitted. Units come from the headers; a unit the file does not state is refused,
never guessed.
"""
import tempfile
from pathlib import Path

import numpy as np

import pllsway

folder = Path(tempfile.mkdtemp())
fs = 100.0
t = np.arange(int(150 * fs)) / fs
model = pllsway.PLLModel(tau_d_s=0.25, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=0.2,
                         A_f=4.0, g=(1.0, 0.5, 0.0))
rng = np.random.default_rng(0)
for f in (0.5, 0.6, 0.7):
    u = np.where(t < 30, 0.0, 1.0 * np.sin(2 * np.pi * f * (t - 30)))  # 30 s still first
    cop = model.simulate(u, fs).cop + rng.normal(0, 0.3, t.size)
    rows = "\n".join(f"{1000 * a:.0f}\t{b / 10:.5f}\t{c / 10:.5f}" for a, b, c in
                     zip(t, u, cop))
    (folder / f"trial_{f}Hz.txt").write_text(
        "exported by a lab system\ntime (ms)\tplatform [cm]\tCoP AP [cm]\n" + rows + "\n")

opt = pllsway.DelimitedOptions(sep="\t", skiprows=1, time_col="0", platform_col="1",
                               cop_col="2")
print(pllsway.describe_file(folder / "trial_0.5Hz.txt", delimited=opt).to_text())

# %%
# Import: each file is cut into its still part (a quiet-standing candidate) and its moving
# part (the trial); the frequency is measured on the platform.
data = pllsway.import_recording(sorted(folder.glob("*.txt")), "lab1",
                                pllsway.ImportOptions(delimited=opt))
print([(tr.name, tr.platform_unit, tr.cop.size) for tr in data.trials])
fit = pllsway.fit_subject(data)
print(fit.summary())
