"""Delimited text exports (CSV, TSV, ...) read with pandas.

Columns are chosen by name or by 0-based index. Units come from the options or from the
header (``COPx[cm]``, ``temps (en ms)``, ``Angle(degre)``); when neither names a unit the
reader refuses rather than guesses.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import PllswayInputError, first_line
from .input_files import check_input_file
from .recording import LENGTH_TO_MM, TIME_TO_S, Recording, fs_from_time, resolve_unit, to_mm

__all__ = ["DelimitedOptions", "read_delimited", "read_table", "header_line_hint"]


@dataclass(frozen=True)
class DelimitedOptions:
    """How to read a delimited file.

    Attributes
    ----------
    sep : str or None
        Field separator; None detects it (comma, tab, semicolon or whitespace).
    skiprows : int
        Lines to skip before the header (e.g. 1 for a file that starts with its own path).
    encoding : str
        Text encoding (latin-1 for many Windows lab exports).
    time_col, platform_col, cop_col : str or None
        Column names, or 0-based indices written as digits. No time column: give `fs`.
        No platform column: the file is quiet standing.
    time_unit : str or None
        "s" or "ms" (else read from the header).
    cop_unit : str or None
        "mm", "cm" or "m" (else read from the header).
    platform_unit : str or None
        "mm", "cm", "m" (translation) or "deg" (tilt) (else read from the header).
    fs : float or None
        Sampling rate, Hz, when there is no time column.
    """

    sep: str | None = None
    skiprows: int = 0
    encoding: str = "utf-8"
    time_col: str | None = None
    platform_col: str | None = None
    cop_col: str | None = None
    time_unit: str | None = None
    cop_unit: str | None = None
    platform_unit: str | None = None
    fs: float | None = None

    def __post_init__(self):
        import codecs

        if not (isinstance(self.skiprows, int) and self.skiprows >= 0):
            raise PllswayInputError(f"skiprows={self.skiprows!r} must be a whole number >= 0",
                                    parameter="skiprows")
        try:
            codecs.lookup(self.encoding)
        except (LookupError, TypeError):
            raise PllswayInputError(f"encoding={self.encoding!r} is not a text encoding "
                                    f"Python knows (utf-8, latin-1, cp1252, ...)",
                                    parameter="encoding") from None


def _column(df: pd.DataFrame, spec: str, path, role: str) -> str:
    cols = list(df.columns)
    if spec in cols:
        return spec
    if str(spec).isdigit() and int(spec) < len(cols):
        return cols[int(spec)]
    raise PllswayInputError(
        f"no column {spec!r} (the header has: {', '.join(map(str, cols))}); "
        f"check the separator and `skiprows`", source=path, field=role)


def _numeric(df, col, path) -> np.ndarray:
    values = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
    bad = np.isnan(values) & df[col].notna().to_numpy()
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise PllswayInputError(f"non-numeric value {df[col].iloc[k]!r} at data row {k + 1}",
                                source=path, field=str(col))
    return values


def _separator(opt: DelimitedOptions) -> dict:
    """pandas' arguments for the separator: detected by the python engine when None, a
    regular expression (python engine, said so: pandas would warn) when longer than one
    character."""
    sep = opt.sep
    if sep is None:
        return {"sep": None, "engine": "python"}
    if sep == "whitespace":
        return {"sep": r"\s+"}
    return {"sep": sep, "engine": "python"} if len(sep) > 1 else {"sep": sep}


def _fields(line: str, sep: str | None) -> list:
    if sep is None or sep == "whitespace":
        for cand in ("\t", ";", ","):
            if cand in line:
                return line.split(cand)
        return line.split()
    return line.split(sep)


def _is_number(cell: str) -> bool:
    try:
        float(cell.strip())
    except ValueError:
        return False
    return True


def header_line_hint(path: Path, opt: DelimitedOptions) -> str | None:
    """When the lines skipped by `opt.skiprows` are not enough, the line that looks like the
    header: a line of text with more fields than the one before it, followed by a line of
    numbers (a file that starts with its own path or a title, as some lab software writes),
    as a sentence naming `skiprows`; else None."""
    try:
        with open(path, encoding=opt.encoding, errors="replace", newline="") as fh:
            lines = [fh.readline().rstrip("\r\n") for _ in range(opt.skiprows + 12)]
    except OSError:
        return None
    lines = lines[opt.skiprows:]
    for k in range(1, len(lines) - 1):
        head, data = _fields(lines[k], opt.sep), _fields(lines[k + 1], opt.sep)
        if (len(head) > len(_fields(lines[0], opt.sep)) and len(head) >= 2
                and len(data) == len(head) and not any(map(_is_number, head))
                and all(map(_is_number, data))):
            line = opt.skiprows + k + 1
            return (f"line {line} looks like the header ({len(head)} names, then numbers; "
                    f"line {opt.skiprows + 1} has {len(_fields(lines[0], opt.sep))} field(s)): "
                    f"pass `skiprows` {line - 1}")
    return None


def read_table(path: Path, opt: DelimitedOptions, *, header_only: bool = False
               ) -> pd.DataFrame:
    """The whole table of a delimited file as pandas reads it (separator detected when
    `opt.sep` is None), or one clear PllswayInputError. `header_only`: the header line
    as the one row of a table without column names (names as written, duplicates kept).
    A file whose header is not the first line read is refused with the line that looks
    like it (`header_line_hint`)."""
    hint = header_line_hint(path, opt)
    if hint is not None:
        raise PllswayInputError(hint, source=path)
    kwargs = _separator(opt)
    if header_only:
        kwargs.update(header=None, nrows=1, dtype=str)
    try:
        return pd.read_csv(path, skiprows=opt.skiprows, encoding=opt.encoding, **kwargs)
    except pd.errors.EmptyDataError:
        raise PllswayInputError("file is empty", source=path) from None
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError, csv.Error) as exc:
        first = first_line(exc)
        raise PllswayInputError(f"cannot parse ({first}); check `sep`, `skiprows` and "
                                f"`encoding`", source=path) from None


def _sampling(df, opt, path):
    if opt.time_col is None:
        if opt.fs is None:
            raise PllswayInputError("no time column: pass `time_col` or `fs`", source=path)
        return float(opt.fs), {"time": None}
    col = _column(df, opt.time_col, path, "time")
    unit = resolve_unit(opt.time_unit, col, tuple(TIME_TO_S), source=path, field_name=str(col))
    t = _numeric(df, col, path) * TIME_TO_S[unit]
    fs = fs_from_time(t, source=path, field=str(col), first_line=opt.skiprows + 2)
    return fs, {"time": str(col), "time_unit": unit}


def _check_named_once(path: Path, opt: DelimitedOptions) -> None:
    """Refuse a column chosen by name that the header names twice: pandas reads the second
    as NAME.1, and the first would be used silently (a trial could flip from locked to
    unlocked)."""
    names = [str(c).strip() for c in read_table(path, opt, header_only=True).iloc[0]]
    for role, spec in (("time", opt.time_col), ("platform", opt.platform_col),
                       ("cop", opt.cop_col)):
        if spec is not None and names.count(str(spec)) > 1:
            raise PllswayInputError(f"the header names column {spec!r} {names.count(spec)} "
                                    f"times; choose one by its 0-based index", source=path,
                                    field=role)


def _cohort_format(df: pd.DataFrame, opt: DelimitedOptions) -> DelimitedOptions:
    """With no column named, a file in pllsway's own cohort format (time_s, cop_mm and
    perhaps platform_mm or platform_deg) is read by those names; else `opt` as given."""
    from dataclasses import replace

    if (opt.time_col, opt.cop_col, opt.platform_col) != (None, None, None):
        return opt
    cols = [str(c).strip() for c in df.columns]
    if not {"time_s", "cop_mm"} <= set(cols):
        return opt
    plat = next((c for c in ("platform_mm", "platform_deg") if c in cols), None)
    return replace(opt, time_col="time_s", cop_col="cop_mm", platform_col=plat)


def read_delimited(path, options: DelimitedOptions) -> Recording:
    """Read a delimited export into a `Recording` (CoP in mm, platform in mm or deg).

    With no column named, a file in the cohort format (``time_s, cop_mm`` and perhaps
    ``platform_mm`` or ``platform_deg``) is read by those columns.
    """
    path = Path(path)
    check_input_file(path)
    df = read_table(path, options)
    options = _cohort_format(df, options)
    if options.cop_col is None:
        raise PllswayInputError("the CoP column is not named: pass `cop_col` (the AP axis)",
                                source=path)
    _check_named_once(path, options)
    if len(df) < 2:
        raise PllswayInputError("fewer than 2 data rows", source=path)
    fs, prov = _sampling(df, options, path)
    cop_col = _column(df, options.cop_col, path, "cop")
    cop_unit = resolve_unit(options.cop_unit, cop_col, tuple(LENGTH_TO_MM), source=path,
                            field_name=str(cop_col))
    cop = to_mm(_numeric(df, cop_col, path), cop_unit)
    prov.update(cop=str(cop_col), cop_unit=cop_unit)
    platform = unit = None
    if options.platform_col is not None:
        pcol = _column(df, options.platform_col, path, "platform")
        unit = resolve_unit(options.platform_unit, pcol, (*LENGTH_TO_MM, "deg"), source=path,
                            field_name=str(pcol))
        platform = _numeric(df, pcol, path)
        prov.update(platform=str(pcol), platform_unit_in_file=unit)
        if unit != "deg":
            platform, unit = to_mm(platform, unit), "mm"
    prov["reader"] = f"delimited (pandas {pd.__version__})"
    return Recording(source=str(path), fs=fs, cop_mm=cop, platform=platform,
                     platform_unit=unit, provenance=prov)
