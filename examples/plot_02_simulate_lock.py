"""
Simulate the PLL and watch it lock
==================================

A model oscillating at F_q = 0.6 Hz is driven by a 0.7 Hz platform. With enough amplitude
the oscillator changes speed and phase-locks: its smoothed frequency F(t) (Fig. 3) settles
on the platform's. Every internal signal is in the result.
"""
import numpy as np

import pllsway

model = pllsway.PLLModel(tau_d_s=0.25, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=0.2,
                         A_f=4.0, g=(1.0, 0.5, 0.0))
fs = 100.0
t = np.arange(int(60 * fs)) / fs
r = model.simulate(1.0 * np.sin(2 * np.pi * 0.7 * t), fs)
print(f"F over the last 10 s: {r.F[-1000:].mean():.4f} Hz (platform 0.7 Hz)")
print("eq. 14 steady-state phase:", round(float(np.degrees(pllsway.lock_phase(
    0.7, 1.0, model.f_q_hz, model.A_f, model.tau_d_s))), 1), "deg")
fig = r.plot()

# %%
# The signals as a table, for pandas:
r.to_dataframe().iloc[::1000, :6]
