"""Cut one recording into quiet standing and a sinusoidal trial, from the platform signal.

A lab recording often holds a still part, a moving part and a still-again part. The rule,
all from the platform signal itself:

1. the stimulus frequency f and amplitude are measured by extraction over the platform band
   (never taken from a file name);
2. the local amplitude of that component is found by complex demodulation,
   env(t) = |mean over one period P centred on t of 2 u(t) exp(-i 2 pi f t)|; a constant
   offset of the platform averages out over the period;
3. the motion plateau is the median of env where env exceeds half its maximum; the platform
   moves where env > 0.5 plateau (the longest such run: onset .. offset);
4. the trial is the moving part without its start-up and stop transients: from the first
   time env reaches 0.9 plateau plus half a period (so the whole averaging window lies in
   steady motion) to the last time env is above 0.9 plateau minus half a period;
5. quiet standing is the still part before the onset, ending one period plus 1 s before it
   (the averaging window and a margin), if it lasts at least `min_quiet_s`.

A platform that never moves (envelope below `still_amplitude`) gives a quiet recording.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import as_signal, check_fs
from ..defaults import DEFAULT_PLATFORM_BAND_HZ
from ..errors import PllswayInputError
from .sinusoids import extract_sinusoid

__all__ = ["Segmentation", "segment_recording", "DEFAULT_STILL_AMPLITUDE"]

#: Platform amplitude below which a platform counts as still (mm or deg).
DEFAULT_STILL_AMPLITUDE = 0.05
#: Shortest still part accepted as quiet standing, s.
DEFAULT_MIN_QUIET_S = 10.0


@dataclass(frozen=True)
class Segmentation:
    """Where the parts of a recording lie (sample indices, end exclusive).

    Attributes
    ----------
    quiet : (int, int) or None
        Quiet-standing part, or None.
    trial : (int, int) or None
        Sinusoidal part without transients, or None when the platform does not move.
    f_hz : float or None
        Stimulus frequency measured on the platform, Hz.
    amplitude : float or None
        Plateau amplitude of the platform, its unit.
    onset_s, offset_s : float or None
        Start and end of motion, s.
    rule : str
        How the parts were found ("auto", "none" or "manual").
    """

    quiet: tuple | None
    trial: tuple | None
    f_hz: float | None
    amplitude: float | None
    onset_s: float | None
    offset_s: float | None
    rule: str

    def to_dict(self) -> dict:
        """Plain dictionary for subject.toml."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()
                if v is not None}


def _envelope(u: np.ndarray, fs: float, f: float) -> np.ndarray:
    period = max(1, int(round(fs / f)))
    z = 2 * u * np.exp(-2j * np.pi * f * np.arange(u.size) / fs)
    kernel = np.ones(period) / period
    return np.abs(np.convolve(z, kernel, mode="same"))


def _longest_run(mask: np.ndarray):
    edges = np.diff(np.r_[0, mask.astype(int), 0])
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    if starts.size == 0:
        return None
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])


def segment_recording(platform, fs, *, band=DEFAULT_PLATFORM_BAND_HZ,
                      still_amplitude: float = DEFAULT_STILL_AMPLITUDE,
                      min_quiet_s: float = DEFAULT_MIN_QUIET_S) -> Segmentation:
    """Find the quiet-standing and the steady sinusoidal parts of a recording.

    Parameters
    ----------
    platform : array_like
        Platform signal, mm or deg.
    fs : float
        Sampling rate, Hz.
    band : (float, float), optional
        Search band of the stimulus frequency, Hz.
    still_amplitude : float, optional
        Below this plateau amplitude the platform counts as still.
    min_quiet_s : float, optional
        Shortest still part kept as quiet standing, s.

    Returns
    -------
    Segmentation
    """
    fs = check_fs(fs)
    u = as_signal(platform, "platform", min_length=4)
    n = u.size
    if np.ptp(u) == 0:
        return Segmentation((0, n), None, None, None, None, None, "auto")
    u = u - np.median(u[: max(1, n // 20)])  # rest position: the start of the record
    s = extract_sinusoid(u, fs, band=band)
    env = _envelope(u, fs, s.freq)
    moving = env > 0.5 * env.max()
    plateau = float(np.median(env[moving]))
    if plateau < still_amplitude:
        return Segmentation((0, n), None, s.freq, plateau, None, None, "auto")
    run = _longest_run(env > 0.5 * plateau)
    onset, offset = run
    half = int(round(fs / s.freq / 2))
    steady = np.flatnonzero(env[onset:offset] >= 0.9 * plateau) + onset
    start, stop = int(steady[0]) + half, int(steady[-1]) + 1 - half
    if stop - start < 2 * (2 * half):
        raise PllswayInputError(f"the moving part ({(offset - onset) / fs:.3g} s at "
                                f"{s.freq:.3g} Hz) is too short for a trial", field="platform")
    quiet_end = onset - 2 * half - int(round(fs))
    quiet = (0, quiet_end) if quiet_end >= min_quiet_s * fs else None
    return Segmentation(quiet, (start, stop), s.freq, plateau, onset / fs, offset / fs, "auto")
