"""Subjects for measuring the error rates of the adequacy verdict (`pllsway.fit.adequacy`).

Written for that purpose, apart from the package's own generator (`pllsway.study.synth`):

* ``pll``: the full PLL model (delay, multiplier, loop filter, oscillator, amplitude of
  eq. 23) with a random truth per seed, on a spread design: 5 or 6 trials (`N_TRIALS`)
  whose lambda (eq. 29) spreads over -0.6..0.6 (frequencies kept within 0.25-1 Hz),
  alternately at two platform amplitudes, all within the hold-in range; drift-like AR
  noise (a slow real pole for drift plus a faster one) of standard deviation 1.5-4 mm,
  fresh in every trial and the quiet record;
* ``scrambled``: the same subject, but each trial's CoP answers a platform shifted by a
  random phase (uniform on the circle), while the platform recorded is the unshifted one:
  phases unrelated to any model, the CoP otherwise the PLL's;
* ``linear``: a linear time-invariant response, B sin(omega (t - tau) + c) with B a fixed
  gain times the platform amplitude, a delay tau of 0.4-0.8 s and a constant phase c of
  60-140 deg, at the same two amplitudes, with the same noise.

Every subject is seeded: ``subject(kind, seed)``.
"""

import numpy as np
from scipy.signal import lfilter

from pllsway import PLLModel
from pllsway.fit.data import SubjectData, TrialData

FS = 50.0
TRIAL_S = 100.0
QUIET_S = 100.0
N_TRIALS = (5, 6)  # by the seed's parity
LAMBDA_MAX = 0.6
BAND_HZ = (0.25, 1.0)  # the platform frequencies of a lab's protocol
AMPLITUDES_MM = (0.8, 1.6)
KINDS = ("pll", "scrambled", "linear")


def _ar_noise(n, sd, rng):
    """Drift-like AR(2) noise, poles 0.995 (a 4 s drift at 50 Hz) and 0.8, scaled to a
    stationary standard deviation `sd` (mm); a 2000-sample burn-in removes the start."""
    x = lfilter([1.0], np.poly([0.995, 0.8]), rng.normal(size=n + 2000))[2000:]
    return sd * (x - x.mean()) / x.std()


def _platform(f, A, phase=0.0):
    t = np.arange(int(TRIAL_S * FS)) / FS
    ramp = np.minimum(t / 2.0, 1.0)  # a 2 s start-up
    return A * ramp * np.sin(2 * np.pi * f * t + phase)


def truth(seed):
    """The random PLL model and trials (f Hz, A mm) of subject `seed`."""
    rng = np.random.default_rng([int(seed), 2810])
    m = PLLModel(tau_d_s=rng.uniform(0.15, 0.35), f_q_hz=rng.uniform(0.5, 0.75),
                 A_q_mm=rng.uniform(0.3, 1.0), phi_q_rad=rng.uniform(-np.pi, np.pi),
                 tau_f_s=rng.uniform(0.5, 1.2), A_f=rng.uniform(5.0, 10.0),
                 g=(rng.uniform(1.0, 2.0), 0.0, rng.uniform(0.1, 0.4)))
    n = N_TRIALS[int(seed) % 2]
    lams = np.linspace(-LAMBDA_MAX, LAMBDA_MAX, n) + rng.uniform(-0.05, 0.05, n)
    amps = [AMPLITUDES_MM[i % 2] for i in range(n)]
    trials = [(float(np.clip(m.f_q_hz + lam * A * m.A_f / (4 * np.pi), *BAND_HZ)), A)
              for lam, A in zip(lams, amps)]
    return m, trials, rng.uniform(1.5, 4.0)


def subject(kind, seed):
    """Subject `seed` of `kind` (module docstring), as SubjectData."""
    model, trials, sd = truth(seed)
    rng = np.random.default_rng([int(seed), KINDS.index(kind)])
    lin = np.random.default_rng([int(seed), 99])
    tau, c = lin.uniform(0.4, 0.8), np.radians(lin.uniform(60, 140))
    out = []
    for i, (f, A) in enumerate(trials):
        u = _platform(f, A)
        if kind == "linear":
            t = np.arange(u.size) / FS
            ramp = np.minimum(np.maximum(t - tau, 0) / 2.0, 1.0)
            y = 1.5 * A * ramp * np.sin(2 * np.pi * f * (t - tau) + c)
        else:
            shift = rng.uniform(-np.pi, np.pi) if kind == "scrambled" else 0.0
            y = model.simulate(_platform(f, A, shift), FS).cop
        out.append(TrialData(name=str(i), platform=u, cop=y + _ar_noise(u.size, sd, rng)))
    n = int(QUIET_S * FS)
    quiet = model.simulate(np.zeros(n), FS).cop + _ar_noise(n, sd, rng)
    return SubjectData(subject=f"{kind}{seed}", fs=FS, quiet=quiet, trials=tuple(out))
