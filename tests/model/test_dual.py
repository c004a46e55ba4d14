"""The dual-frequency response (`pllsway.model.dual`, paper Fig. 10): a PLL driven by two
sinusoids does not respond with the sum of its responses to each."""

import numpy as np

from pllsway.model.dual import dual_frequency_response
from pllsway.model.pll import PLLModel


def test_the_pll_does_not_superpose_but_each_input_alone_shows_at_its_frequency():
    """Each single input locks the model (both lie in its hold-in range: A A_f / 4 pi =
    0.8 Hz either side of F_q), so each single PSD peaks at its own frequency. A linear
    system's PSD of the sum would be about the sum of the two single PSDs at those two
    frequencies (cross terms average out over the record); the PLL, which follows one
    input at a time, falls far short of that at one of them (the paper's Fig. 10)."""
    model = PLLModel(tau_d_s=0.2, f_q_hz=0.7, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=1.0,
                     A_f=5.0, g=(1.0, 0.0, 0.0))
    r = dual_frequency_response(model, f1=0.5, f2=0.9, amplitude=2.0, duration_s=163.84)
    f = r.freqs_hz
    at = {h: int(np.argmin(np.abs(f - h))) for h in (0.5, 0.9)}
    single = {0.5: r.psd["0.5 Hz"], 0.9: r.psd["0.9 Hz"]}
    for h, p in single.items():
        band = (f > 0.2) & (f < 1.2)
        assert abs(f[band][np.argmax(p[band])] - h) < 0.02  # each alone: its own frequency
    linear = {h: single[0.5][at[h]] + single[0.9][at[h]] for h in at}
    shortfall = min(r.psd["dual"][at[h]] / linear[h] for h in at)
    assert shortfall < 0.5  # one of them is less than half of what superposition gives
