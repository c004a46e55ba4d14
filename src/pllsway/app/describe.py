"""`pllsway info`: what a lab file holds, so a user can choose the import options.

For a delimited file: every column with the unit its header names, its range, and the
sampling rate and duration of a time column. For a C3D file: the rates, the analog channels
with their units, the force plates and the point unit. For a MATLAB file: every variable with
its shape and class. Nothing is converted or guessed: a unit the file does not name is shown
as "?".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.c3d import c3d_parameters
from ..io.delimited import DelimitedOptions, read_table
from ..io.input_files import check_input_file
from ..io.matlab import mat_variables
from ..io.recording import unit_from_header
from .importer import detect_format

__all__ = ["FileDescription", "describe_file"]

_TIME_UNITS = {"s": 1.0, "ms": 1e-3}


@dataclass(frozen=True)
class FileDescription:
    """What `describe_file` found.

    Attributes
    ----------
    path : str
    format : {"csv", "c3d", "mat"}
    fields : list of dict
        One per column, channel or variable: ``name``, ``unit`` ("?" where the file names
        none) and ``detail`` (range, shape or class).
    rate_hz, duration_s : float or None
        Sampling rate and length, where the file states them.
    notes : list of str
    """

    path: str
    format: str
    fields: list = field(default_factory=list)
    rate_hz: float | None = None
    duration_s: float | None = None
    notes: list = field(default_factory=list)

    def to_text(self) -> str:
        """The description as lines of text."""
        lines = [f"{self.path}: {self.format}"]
        if self.rate_hz:
            lines.append(f"  rate {self.rate_hz:g} Hz"
                         + (f", duration {self.duration_s:.2f} s" if self.duration_s else ""))
        width = max([len(f["name"]) for f in self.fields] + [4])
        lines.append(f"  {'#':>3}  {'name':<{width}}  {'unit':<6}  detail")
        for i, f in enumerate(self.fields):
            lines.append(f"  {i:>3}  {f['name']:<{width}}  {f['unit']:<6}  {f['detail']}")
        return "\n".join(lines + [f"  note: {n}" for n in self.notes])


def _column_detail(cells, v, ok) -> str:
    """What a column holds: its range of numbers, an example of its text, or nothing."""
    if ok.any():
        return f"{ok.sum()} numbers, {np.nanmin(v):.6g} to {np.nanmax(v):.6g}"
    return f"text, e.g. {cells.iloc[0]!r}" if len(cells) else "no values (a header only)"


def _delimited(path: Path, opt: DelimitedOptions) -> FileDescription:
    import pandas as pd

    df = read_table(path, opt)
    fields, rate, duration, notes = [], None, None, []
    for col in df.columns:
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        unit = unit_from_header(col) or "?"
        ok = np.isfinite(v)
        detail = _column_detail(df[col], v, ok)
        if ok.any() and (~ok).sum():
            detail += f", {(~ok).sum()} empty or not numeric"
        fields.append({"name": str(col), "unit": unit, "detail": detail})
        if rate is None and unit in _TIME_UNITS and ok.sum() > 2:
            dt = np.median(np.diff(v[ok])) * _TIME_UNITS[unit]
            if dt > 0:
                rate, duration = 1.0 / dt, float(ok.sum() / (1.0 / dt))
                notes.append(f"rate from the time column {col!r} ({unit})")
    if rate is None:
        notes.append("no column names a time unit (s or ms): pass `time_col` and "
                     "`time_unit`, or `fs`")
    return FileDescription(str(path), "csv", fields, rate, duration, notes)


def _c3d(path: Path) -> FileDescription:
    c = c3d_parameters(path)
    labels, units, rate = c["analog_labels"], c["analog_units"], c["analog_rate"]
    fields = [{"name": lab, "unit": (units[i] if i < len(units) else "") or "?",
               "detail": "analog"} for i, lab in enumerate(labels)]
    punit = c["point_units"]
    notes = [f"points: {len(c['point_labels'])} markers at "
             f"{c['point_rate'] if c['point_rate'] is not None else '?'} Hz, unit "
             f"{punit[0] if punit and punit[0] else '? (not stated)'}"]
    types = c["plate_types"]
    notes.append(f"force plates: {len(types)} (types {', '.join(map(str, types)) or '-'}); "
                 f"choose one with `plate` and its anterior axis with `ap_axis`")
    n = c["analog_frames"]
    return FileDescription(str(path), "c3d", fields, rate, n / rate if rate else None, notes)


def _mat(path: Path) -> FileDescription:
    fields = [{"name": name, "unit": "?", "detail": f"{cls} {shape}"}
              for name, shape, cls in mat_variables(path)]
    return FileDescription(str(path), "mat", fields, None, None,
                           ["MATLAB files state no units: pass `cop_unit` and `platform_unit` "
                            "(default mm), and `fs` or `fs_var`"])


def describe_file(path, *, fmt: str = "auto",
                  delimited: DelimitedOptions | None = None) -> FileDescription:
    """Describe a lab file without importing it.

    Parameters
    ----------
    path : path-like
    fmt : {"auto", "csv", "c3d", "mat"}
        File format (auto: from the extension and first bytes).
    delimited : DelimitedOptions, optional
        Separator, skipped lines and encoding of a delimited file.

    Returns
    -------
    FileDescription
    """
    path = check_input_file(path)
    fmt = detect_format(path) if fmt == "auto" else fmt
    if fmt == "c3d":
        return _c3d(path)
    if fmt == "mat":
        return _mat(path)
    return _delimited(path, delimited or DelimitedOptions())
