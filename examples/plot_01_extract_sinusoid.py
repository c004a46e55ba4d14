"""
Extract a sinusoid (eq. 5-10)
=============================

The paper finds the sinusoid in a noisy CoP record by searching the frequency that
maximises the normalised cross-correlation with a unit sinusoid over one period of lags.
Here a 0.6 Hz, 2 mm sinusoid is buried in noise of 1.5 mm standard deviation.
"""
import matplotlib.pyplot as plt
import numpy as np

import pllsway

fs = 100.0
t = np.arange(int(60 * fs)) / fs
rng = np.random.default_rng(1)
cop = 2.0 * np.sin(2 * np.pi * 0.6 * t + 0.4) + rng.normal(0, 1.5, t.size)

s = pllsway.extract_sinusoid(cop, fs=fs, band=(0.25, 1.2))
print(f"frequency {s.freq:.4f} Hz, amplitude {s.amplitude:.2f} mm, rho_max {s.rho:.2f}")

# %%
# The extracted waveform over the first ten seconds:
fig, ax = plt.subplots(figsize=(7, 3), layout="constrained")
ax.plot(t, cop, color="0.6", lw=0.6, label="CoP")
ax.plot(t, s.waveform(t.size), color="C0", lw=2, label=f"sinusoid (rho_max {s.rho:.2f})")
ax.set(xlim=(0, 10), xlabel="time (s)", ylabel="CoP (mm)")
ax.legend()
