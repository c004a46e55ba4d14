"""Stimulus design: trials that make a subject's parameters identifiable.

The paper's protocol takes two of the four stimulus frequencies from the quiet-standing
PSD peaks (`pllsway.signal.spectrum.psd_peaks`); `suggest_stimuli` spreads trials over a
fitted model's hold-in range instead.
"""

from __future__ import annotations

from .._checks import check_positive, check_stimulus_axis
from ..model.analytic import hold_in_halfwidth_hz
from ..signal.spectrum import STIMULUS_BAND_HZ

__all__ = ["suggest_stimuli"]


def suggest_stimuli(f_q_hz: float, A_f: float, *, amplitudes=(0.5, 1.5),
                    lambdas=(-0.75, -0.25, 0.25, 0.75), band=STIMULUS_BAND_HZ):
    """Stimuli inside the predicted hold-in range that spread lambda, at two amplitudes.

    A trial at normalised frequency lambda (eq. 29) and amplitude A sits at
    f = F_q + lambda A A_f / (4 pi). Spreading lambda over most of -1..1 at two or more
    amplitudes makes tau_d, F_q and A_f identifiable (docs/nls.md); |lambda| <= 0.75 keeps a
    margin from the hold-in edge, where lock is fragile. Frequencies outside `band` are
    left out.

    Returns
    -------
    list of dict
        ``{"f_hz", "amplitude", "lambda"}`` rows, by amplitude then frequency.
    """
    check_positive(f_q_hz, "f_q_hz")
    check_positive(A_f, "A_f")  # A_f = 0: no hold-in range, and lambda of eq. 29 is 0/0
    amplitudes = check_stimulus_axis(amplitudes, "amplitudes", kind="amplitude")
    lo, hi = band
    out = []
    for a in amplitudes:
        for lam in lambdas:
            f = f_q_hz + lam * hold_in_halfwidth_hz(a, A_f)
            if lo <= f <= hi:
                out.append({"f_hz": float(f), "amplitude": float(a), "lambda": float(lam)})
    return out
