"""Shared argument checks for the numerical core.

Every public function validates its inputs here, at the top, so that a bad value is
reported once, by name, with the value echoed back (the scipy habit:
``f"{noverlap=} must be less than {nperseg=}!"``).
"""

from __future__ import annotations

import numpy as np

from .errors import PllswayInputError

__all__ = ["as_signal", "check_fs", "check_positive", "check_band", "check_stimulus_axis",
           "MAX_STIMULUS_AMPLITUDE", "MAX_STIMULUS_HZ", "MAX_AXIS_VALUES", "MAX_FS_HZ"]

#: Highest sampling rate accepted, Hz: force plates sample at up to a few kHz; a rate far
#: above this is a unit mistake (time in ms read as s gives 1000 times the rate).
MAX_FS_HZ = 100_000.0
#: Largest platform amplitude a stimulus may have (mm, or deg for a tilt): a platform
#: spanning more than 1 m (or 90 deg) is not a posture experiment (`pllsway.io` refuses
#: such records as a unit mistake).
MAX_STIMULUS_AMPLITUDE = 500.0
#: Highest stimulus frequency, Hz (sway responds below a few Hz).
MAX_STIMULUS_HZ = 50.0
#: Most values on one axis of a stimulus grid (a capture map, a design): 1e7 amplitudes
#: ran out of memory.
MAX_AXIS_VALUES = 10_000


def as_signal(x, name: str, *, min_length: int = 2) -> np.ndarray:
    """Return `x` as a finite 1-D float64 array, or raise `PllswayInputError`.

    Parameters
    ----------
    x : array_like
        The samples.
    name : str
        Argument name used in the error message.
    min_length : int
        Fewest samples accepted.
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PllswayInputError(f"{name} must be numeric ({exc})") from None
    if arr.ndim != 1:
        raise PllswayInputError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.size < min_length:
        raise PllswayInputError(f"{name} has {arr.size} samples, at least {min_length} needed")
    bad = ~np.isfinite(arr)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise PllswayInputError(
            f"{name} holds {int(bad.sum())} NaN/Inf value(s), the first at sample {first}"
        )
    return arr


def check_positive(value, name: str, *, allow_zero: bool = False) -> float:
    """Return `value` as float if it is a finite number > 0 (or >= 0), else raise (text and
    booleans, which float() would take, are no numbers)."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise PllswayInputError(f"{name}={value!r} must be a number", parameter=name)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise PllswayInputError(f"{name}={value!r} must be a number", parameter=name) from None
    ok = np.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        rel = ">= 0" if allow_zero else "> 0"
        raise PllswayInputError(f"{name}={value!r} must be finite and {rel}", parameter=name)
    return v


def check_fs(fs, *, source=None, field: str | None = None) -> float:
    """`fs` (Hz) as float when it is a finite rate in (0, `MAX_FS_HZ`], else one error.

    Parameters
    ----------
    fs : float
        Sampling rate, Hz.
    source, field : str, optional
        The file and field it came from, named in the message (a reader's check); without
        them the message is about the argument ``fs``.
    """
    named = {"source": source, "field": field} if source else {"parameter": "fs"}
    if isinstance(fs, (bool, np.bool_, str, bytes)):  # float() takes True as 1, "100" as 100
        raise PllswayInputError(f"sampling rate {fs!r} is not a number", **named)
    try:
        v = float(fs)
    except (TypeError, ValueError):
        raise PllswayInputError(f"sampling rate {fs!r} is not a number", **named) from None
    if not np.isfinite(v) or v <= 0:
        raise PllswayInputError(f"sampling rate {v:g} Hz is not a positive number", **named)
    if v > MAX_FS_HZ:
        raise PllswayInputError(f"sampling rate {v:g} Hz is implausible (at most "
                                f"{MAX_FS_HZ:g} Hz): is the unit wrong?", **named)
    return v


def check_band(band, fs: float, name: str = "band") -> tuple[float, float]:
    """Validate a frequency band ``(lo, hi)`` in Hz with ``0 <= lo < hi <= fs/2``."""
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise PllswayInputError(f"{name}={band!r} must be a pair (lo_hz, hi_hz)") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi <= fs / 2):
        raise PllswayInputError(
            f"{name}={band!r} must satisfy 0 <= lo < hi <= fs/2 = {fs / 2:g} Hz"
        )
    return lo, hi


def check_stimulus_axis(values, name: str, *, kind: str) -> np.ndarray:
    """Stimulus amplitudes or frequencies as a 1-D float array: finite, > 0, at most
    `MAX_STIMULUS_AMPLITUDE` (kind "amplitude", mm or deg) or `MAX_STIMULUS_HZ` (kind
    "frequency", Hz), and no more than `MAX_AXIS_VALUES` of them."""
    limit = MAX_STIMULUS_AMPLITUDE if kind == "amplitude" else MAX_STIMULUS_HZ
    unit = "mm or deg" if kind == "amplitude" else "Hz"
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise PllswayInputError(f"{name} must be numbers in {unit}, got {values!r}",
                                parameter=name) from None
    if arr.ndim != 1:
        raise PllswayInputError(f"{name} must be a list of values, got shape {arr.shape}",
                                parameter=name)
    if arr.size > MAX_AXIS_VALUES:
        raise PllswayInputError(f"{name} must be at most {MAX_AXIS_VALUES} values, got "
                                f"{arr.size}", parameter=name)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0) or np.any(arr > limit):
        raise PllswayInputError(f"{name} must be finite, > 0 and <= {limit:g} {unit}",
                                parameter=name)
    return arr
