"""A recording as read from a lab file, before it is cut into quiet standing and trials.

Readers (`delimited`, `matlab`, `c3d`) return `Recording` objects: AP CoP in mm, the platform
signal in mm (translation) or deg (tilt) or absent, one sampling rate, and the provenance
that `pllsway import` writes to subject.toml.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from .._checks import MAX_FS_HZ, check_fs
from ..errors import PllswayInputError

__all__ = ["Recording", "LENGTH_TO_MM", "to_mm", "unit_from_header", "interpolate_gaps",
           "fs_from_time", "UNIFORM_TOLERANCE", "check_fs", "MAX_FS_HZ"]

#: Largest accepted deviation of a sampling interval from the median interval, as a
#: fraction of it (time stamps written with a few decimals jitter by far less).
UNIFORM_TOLERANCE = 0.01

#: Factors from a displacement unit to mm.
LENGTH_TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}
#: Factors from a time unit to s.
TIME_TO_S = {"s": 1.0, "ms": 1e-3}
_ANGLE_UNITS = {"deg": "deg", "degre": "deg", "degree": "deg", "degrees": "deg", "°": "deg"}
_UNIT_WORDS = {**{u: u for u in LENGTH_TO_MM}, **{u: u for u in TIME_TO_S}, **_ANGLE_UNITS}
_UNIT_PATTERN = re.compile(r"[\[(]\s*(?:en\s+)?([a-z°]+)\s*[\])]", re.IGNORECASE)
_SUFFIX_PATTERN = re.compile(r"_(mm|cm|m|ms|s|deg)$", re.IGNORECASE)  # time_s, cop_mm


@dataclass(frozen=True)
class Recording:
    """One file's signals on one clock.

    Attributes
    ----------
    source : str
        File path.
    fs : float
        Sampling rate, Hz.
    cop_mm : ndarray
        Anterior-posterior CoP, mm.
    platform : ndarray or None
        Platform signal, in `platform_unit`; None when the file has no platform channel.
    platform_unit : str or None
        "mm" (translation) or "deg" (tilt).
    provenance : dict
        Reader name and version, channel names, units found, sample offsets.
    """

    source: str
    fs: float
    cop_mm: np.ndarray
    platform: np.ndarray | None = None
    platform_unit: str | None = None
    provenance: dict = field(default_factory=dict)

    def __post_init__(self):
        check_fs(self.fs, source=self.source, field="fs")


def unit_from_header(name: str) -> str | None:
    """The unit a column header names: "COPx[cm]" -> "cm", "cop_mm" -> "mm"; else None."""
    for word in _UNIT_PATTERN.findall(str(name)):
        unit = _UNIT_WORDS.get(word.lower())
        if unit:
            return unit
    m = _SUFFIX_PATTERN.search(str(name).strip())
    return m.group(1).lower() if m else None


def resolve_unit(given: str | None, header: str, allowed, *, source, field_name) -> str:
    """The unit of a column: the one given, else the header's, never a guess."""
    found = unit_from_header(header)
    if given is not None and found is not None and given != found:
        raise PllswayInputError(
            f"unit {given!r} given but the header {header!r} says {found!r}",
            source=source, field=field_name)
    unit = given or found
    if unit is None:
        raise PllswayInputError(
            f"unit unknown: the header {header!r} names none; pass it "
            f"(one of {', '.join(allowed)})", source=source, field=field_name)
    if unit not in allowed:
        raise PllswayInputError(f"unit {unit!r} is not one of {', '.join(allowed)}",
                                source=source, field=field_name)
    return unit


def to_mm(values: np.ndarray, unit: str) -> np.ndarray:
    """Convert a displacement from `unit` (mm, cm, m) to mm."""
    return np.asarray(values, float) * LENGTH_TO_MM[unit]


def interpolate_gaps(x: np.ndarray, fs: float, max_gap_s: float, *, source, field_name):
    """Fill NaN runs of at most `max_gap_s` seconds by linear interpolation; refuse longer."""
    x = np.asarray(x, float).copy()
    bad = ~np.isfinite(x)
    if not bad.any():
        return x, 0
    edges = np.diff(np.r_[0, bad.astype(int), 0])
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    longest = int(np.max(stops - starts))
    if bad.all():
        raise PllswayInputError(f"all {x.size} samples are undefined (NaN or Inf)",
                                source=source, field=field_name)
    if longest > max_gap_s * fs:
        k = int(starts[np.argmax(stops - starts)])
        raise PllswayInputError(
            f"{int(bad.sum())} undefined sample(s); the longest gap is {longest / fs:.3g} s "
            f"from {k / fs:.3f} s (allowed: {max_gap_s:g} s; see `max_gap_s`)",
            source=source, field=field_name)
    idx = np.arange(x.size)
    x[bad] = np.interp(idx[bad], idx[~bad], x[~bad])
    return x, int(bad.sum())


def fs_from_time(t: np.ndarray, *, source, field: str, first_line: int = 2) -> float:
    """Sampling rate (Hz) of time stamps t (s), refusing time that is not uniform.

    Parameters
    ----------
    t : ndarray
        Time stamps, s.
    source, field : str
        File and column named in the error messages.
    first_line : int, optional
        File line of the first sample (2: one header line), for the messages.
    """
    if t.size < 2:
        raise PllswayInputError("fewer than 2 samples", source=source, field=field)
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise PllswayInputError(f"time does not increase at line {k + first_line}",
                                source=source, field=field)
    step = float(np.median(dt))
    if float(np.max(np.abs(dt - step))) > UNIFORM_TOLERANCE * step:
        k = int(np.argmax(np.abs(dt - step))) + 1
        raise PllswayInputError(
            f"sampling is not uniform: the interval ending at line {k + first_line} is "
            f"{dt[k - 1]:.6g} s against the median {step:.6g} s "
            f"(tolerance {UNIFORM_TOLERANCE:.0%})", source=source, field=field)
    # the span of the record is a better estimate than one interval; time stamps carry a
    # few decimals, so fs is rounded to 10 significant digits (100.00000000000213 -> 100)
    return float(f"{(t.size - 1) / float(t[-1] - t[0]):.10g}")
