"""
Quiet standing: the QS oscillator and the noise
===============================================

Santos & Duarte (2016, PeerJ 4:e2648) published quiet-standing recordings (CC-BY 4.0).
`pllsway.datasets` fetches them from their origin on first use and checks each file's
hash. Here one 60 s trial (eyes open, firm surface) is analysed as the paper's quiet
trial: the QS oscillator found by cross-correlation, the SNR, and the AR noise model.
"""
import matplotlib.pyplot as plt
import pandas as pd

import pllsway

path = pllsway.datasets.path("santos-duarte-2016-bds", "BDS00001.txt")
df = pd.read_csv(path, sep="\t")
cop_mm = 10.0 * df["COPx[cm]"].to_numpy()  # COPx is anterior-posterior, in cm
q = pllsway.analyse_quiet(cop_mm, fs=100.0)
print(q)

# %%
# The record and its oscillator:
fig, ax = plt.subplots(figsize=(7, 3), layout="constrained")
ax.plot(df["Time[s]"], cop_mm - cop_mm.mean(), color="0.5", lw=0.6, label="CoP AP")
ax.set(xlabel="time (s)", ylabel="CoP (mm)", title="Santos & Duarte 2016, BDS00001")
ax.legend()
