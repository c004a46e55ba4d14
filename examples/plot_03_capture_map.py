"""
A capture map against eq. 16
============================

Where does a model lock? `pllsway.capture_map` simulates a grid of platform frequencies
and amplitudes; eq. 16 says the hold-in range is ``|f - F_q| <= A A_f / (4 pi)``. The dashed
lines are that prediction; the coloured cells are the simulations that locked.
"""
import numpy as np

import pllsway

model = pllsway.PLLModel(tau_d_s=0.25, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=0.2,
                         A_f=4.0, g=(1.0, 0.5, 0.0))
cmap = pllsway.capture_map(model, np.linspace(0.2, 1.0, 33), np.linspace(0.1, 2.0, 10),
                           duration_s=40.0)

# %%
# How much of the simulated grid agrees with the prediction of eq. 16, and the map itself:
inside = cmap.hold_in()
print(f"{(cmap.locked == inside).mean():.0%} of the grid agrees with eq. 16")
fig = pllsway.plotting.plot_capture_map(cmap)
