"""Subjects simulated by known PLL models, for the identification tests (tests/fit/).

`TRUTH` driven by `TRIALS` is the noise-free subject of method "paper" and of the evaluation;
`TRUTHS` are the subjects of method "nls", the refinement and the bootstrap, made by `subject`.
"""

import numpy as np

from pllsway import PLLModel
from pllsway.fit.data import SubjectData, TrialData
from pllsway.signal.noise import ARNoise

FS = 100.0
TRUTH = PLLModel(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.8, phi_q_rad=0.4, tau_f_s=1.0, A_f=8.0,
                 g=(1.5, 0.1, 0.3))
TRIALS = [(0.45, 1.2), (0.55, 0.8), (0.7, 1.0), (0.8, 1.5)]  # |lambda| <= 0.6

# three subjects: different delays, centre frequencies and loop gains; trials spread over
# the hold-in range (|lambda| up to ~0.8) at two or more amplitudes, which makes tau_d, F_q
# and A_f identifiable (with trials close to F_q at similar amplitudes they trade off,
# docs/nls.md). tau_f near eq. 17's value keeps every trial captured.
TRUTHS = [
    (PLLModel(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.8, phi_q_rad=0.4, tau_f_s=1.0, A_f=8.0,
              g=(1.5, 0.1, 0.3)), [(0.4, 1.2), (0.5, 0.6), (0.7, 1.0), (0.85, 1.5), (0.62, 0.5)]),
    (PLLModel(tau_d_s=0.18, f_q_hz=0.75, A_q_mm=0.5, phi_q_rad=0.0, tau_f_s=0.5, A_f=6.0,
              g=(1.0, 0.0, 0.2)), [(0.5, 1.6), (0.65, 0.7), (0.9, 0.8), (1.0, 1.5)]),
    (PLLModel(tau_d_s=0.33, f_q_hz=0.55, A_q_mm=0.3, phi_q_rad=1.0, tau_f_s=1.2, A_f=6.0,
              g=(2.0, 0.0, 0.4)), [(0.35, 1.0), (0.45, 0.5), (0.6, 1.4), (0.75, 0.9)]),
]


def platform(f, A, n=12000):
    t = np.arange(n) / FS
    ramp = np.minimum(t / 2.0, 1.0)  # a 2 s start-up, as on the paper's platform
    return A * ramp * np.sin(2 * np.pi * f * t)


def subject(truth, trials, noise_sd=0.0, seed=0):
    rng = np.random.default_rng(seed)
    plats = [platform(f, A) for f, A in trials]
    if noise_sd:
        noise = ARNoise(coeffs=(-0.9,), sigma2_mm2=noise_sd ** 2 * (1 - 0.81))
        m = PLLModel(**{**truth.to_dict(), "ar_coeffs": noise.coeffs,
                        "ar_sigma2_mm2": noise.sigma2_mm2})
        cops = [m.simulate(u, FS, noise=True, seed=rng).cop for u in plats]
        quiet = m.simulate(np.zeros(6000), FS, noise=True, seed=rng).cop
    else:
        cops = [truth.simulate(u, FS).cop for u in plats]
        quiet = truth.simulate(np.zeros(6000), FS).cop + rng.normal(0, 0.05, 6000)
    trials_ = tuple(TrialData(name=str(i), platform=u, cop=y)
                    for i, (u, y) in enumerate(zip(plats, cops)))
    return SubjectData(subject="T", fs=FS, quiet=quiet, trials=trials_)
