"""
Dual-frequency non-superposition (Fig. 10)
==========================================

A linear system driven by the sum of two sinusoids responds with the sum of its two
responses. The PLL does not: locked to one input it suppresses the other, and its spectrum
under the sum is not the sum of the spectra. The inputs are 0.5 and 0.9 Hz, each of
2 mm amplitude.
"""
import pllsway

model = pllsway.PLLModel(tau_d_s=0.25, f_q_hz=0.6, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=0.2,
                         A_f=4.0, g=(1.0, 0.5, 0.0))

# %%
# The model driven at 0.5 Hz, at 0.9 Hz and at both; the power spectra of its CoP:
resp = pllsway.dual_frequency_response(model, f1=0.5, f2=0.9, amplitude=2.0)
print(list(resp.psd))
fig = pllsway.plotting.plot_dual_frequency(resp)
