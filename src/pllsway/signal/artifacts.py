"""Spikes and steps in a force-plate record: found, said where, and (spikes) removed on
request.

A spike is a short run of samples far from their neighbours (a sensor glitch, a loose
cable, one bad A/D conversion); a step is a jump of the record's level that stays (an
amplifier re-zeroing, a foot lifted and put back). Neither is sway, and either moves every
number the fit gives: one +300 mm sample in a 120 s trial took the lock from 4 of 4 trials
to 2, F_q from 0.70 to 0.83 Hz and A_f from 5.0 to 1.5 (measured on a simulated subject).

Both are measured against the record's own robust scale, so a noisy subject is not
flagged for its noise:

* spikes: the residual of a running median over `SPIKE_WINDOW_S` (which follows sway and
  steps, and not a run of a few samples), against 1.4826 times its median absolute
  deviation (the standard deviation of Gaussian residuals); a sample beyond `THRESHOLD`
  such deviations, and beyond `SIZE_FACTOR` times the record's own spread (its robust
  standard deviation: a force plate's quantisation makes the residual's deviation tiny,
  and a subject's fast responses stay within it), is a spike;
* steps: a first difference beyond `THRESHOLD` robust deviations of the first differences
  and beyond `SIZE_FACTOR` times the record's spread, where the level of the record after
  it differs from the level before by half as much or more (the medians over
  `SPIKE_WINDOW_S` on each side), and that is not a spike's. On standing records a step
  is often the subject's own (a foot lifted, a step taken), which the model does not
  describe either.

At `THRESHOLD` = 20 a Gaussian residual crosses by chance with probability about 1e-88: the
checks answer for glitches, not for the tails of the sway. Removing a spike
(`remove_spikes`) replaces its samples by the straight line between their neighbours; a
step is only said (where the record's level jumps, the trial is best cut there or
re-recorded).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

__all__ = ["Artifacts", "find_artifacts", "remove_spikes", "THRESHOLD", "SIZE_FACTOR",
           "SPIKE_WINDOW_S"]

#: Robust deviations beyond which a sample is a spike, or a jump a step.
THRESHOLD = 20.0
#: Robust standard deviations of the record itself that a spike or a step must exceed too:
#: the fast responses of standing (at a platform's start) stay within them, a glitch does
#: not.
SIZE_FACTOR = 3.0
#: Width of the running median that a spike stands out of, s (a spike is shorter than
#: half of it).
SPIKE_WINDOW_S = 0.25


@dataclass(frozen=True)
class Artifacts:
    """Spikes and steps of one record.

    Attributes
    ----------
    spikes : ndarray of int
        Indices of the samples that are spikes.
    steps : ndarray of int
        Indices of the samples after which the level jumps.
    spike_sizes : ndarray
        Each spike sample's distance from the running median, in the record's unit.
    step_sizes : ndarray
        Each step's change of level, in the record's unit.
    """

    spikes: np.ndarray
    steps: np.ndarray
    spike_sizes: np.ndarray
    step_sizes: np.ndarray

    def __bool__(self) -> bool:
        return bool(self.spikes.size or self.steps.size)

    def describe(self, fs: float, unit: str = "mm", most: int = 3) -> list:
        """One phrase for the spikes and one for the steps, each naming up to `most`
        samples with their time (s) and size."""
        out = []
        for what, idx, size in (("spike", self.spikes, self.spike_sizes),
                                ("step", self.steps, self.step_sizes)):
            if idx.size:
                where = ", ".join(f"sample {i} (t = {i / fs:.2f} s, {s:+.3g} {unit})"
                                  for i, s in zip(idx[:most], size[:most]))
                more = f" and {idx.size - most} more" if idx.size > most else ""
                out.append(f"{idx.size} {what} sample(s) at {where}{more}")
        return out


def _window(fs: float) -> int:
    """The running median's width in samples: odd, at least 3."""
    n = max(3, int(round(SPIKE_WINDOW_S * fs)))
    return n + 1 - n % 2


def _robust_scale(r: np.ndarray) -> float:
    """1.4826 times the median absolute deviation (the sd of Gaussian values), or the sd
    where more than half the values are equal (a MAD of 0)."""
    mad = 1.4826 * float(np.median(np.abs(r - np.median(r))))
    return mad if mad > 0 else float(np.std(r))


def find_artifacts(x, fs: float, *, threshold: float = THRESHOLD) -> Artifacts:
    """Spikes and steps of the record `x` sampled at `fs` Hz (module docstring).

    Parameters
    ----------
    x : array_like
        The record (CoP in mm, or a platform signal).
    fs : float
        Sampling rate, Hz.
    threshold : float, optional
        Robust deviations beyond which a sample is a spike or a jump a step.

    Returns
    -------
    Artifacts
    """
    x = np.asarray(x, float)
    empty = np.array([], int)
    if x.size < 8:
        return Artifacts(empty, empty, np.array([]), np.array([]))
    n = _window(fs)
    residual = x - median_filter(x, size=n, mode="nearest")
    spread = SIZE_FACTOR * _robust_scale(x)  # the sway's own size: an artifact is larger
    floor = max(threshold * _robust_scale(residual), spread)
    spikes = np.flatnonzero(np.abs(residual) > floor) if floor > 0 else empty
    steps = _steps(x, n, threshold, set(spikes.tolist()), spread)
    level = [float(np.median(x[i + 1:i + 1 + n]) - np.median(x[max(0, i + 1 - n):i + 1]))
             for i in steps]
    return Artifacts(spikes, steps, residual[spikes], np.array(level))


def _steps(x: np.ndarray, n: int, threshold: float, spikes: set,
           spread: float) -> np.ndarray:
    """Jumps of the first difference beyond `threshold` robust deviations, and beyond the
    record's own spread, whose level stays (module docstring), not next to a spike."""
    d = np.diff(x)
    floor = max(threshold * _robust_scale(d), spread)
    if floor <= 0:
        return np.array([], int)
    out = []
    for i in np.flatnonzero(np.abs(d) > floor):
        if i in spikes or i + 1 in spikes:
            continue
        jump = np.median(x[i + 1:i + 1 + n]) - np.median(x[max(0, i + 1 - n):i + 1])
        if abs(jump) > 0.5 * abs(d[i]):
            out.append(int(i))
    return np.array(out, int)


def remove_spikes(x, spikes) -> np.ndarray:
    """`x` with the samples `spikes` replaced by the straight line between the nearest good
    samples on each side (the first or last good value at the record's ends)."""
    x = np.array(x, float)
    bad = np.zeros(x.size, bool)
    bad[np.asarray(spikes, int)] = True
    if bad.any() and not bad.all():
        good = np.flatnonzero(~bad)
        x[bad] = np.interp(np.flatnonzero(bad), good, x[good])
    return x
