"""Read and write the cohort folder format of CONTRACT.md.

```
<cohort>/<subject_id>/subject.toml      optional metadata
<cohort>/<subject_id>/quiet.csv         time_s, cop_mm
<cohort>/<subject_id>/trial_<name>.csv  time_s, platform_mm, cop_mm
```
One header line, comma separated, uniform sampling; fs is read from time_s. Every problem
is reported as a `PllswayInputError` naming the file and the field.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from .._validation import PllswayInputError
from ..cohort import SubjectData, TrialData
from .atomic import atomic_write_text

__all__ = ["read_cohort", "read_subject", "read_signal_csv", "read_platform_csv",
           "write_subject", "UNIFORM_TOLERANCE"]

#: Largest accepted deviation of a sampling interval from the median interval, as a
#: fraction of it (time stamps written with a few decimals jitter by far less).
UNIFORM_TOLERANCE = 0.01


def _fs_from_time(t: np.ndarray, path: Path) -> float:
    if t.size < 2:
        raise PllswayInputError("fewer than 2 samples", source=path, field="time_s")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise PllswayInputError(f"time does not increase at row {k + 1}", source=path,
                                field="time_s")
    step = float(np.median(dt))
    worst = float(np.max(np.abs(dt - step)))
    if worst > UNIFORM_TOLERANCE * step:
        k = int(np.argmax(np.abs(dt - step))) + 1
        raise PllswayInputError(
            f"sampling is not uniform: interval at row {k + 1} is {dt[k - 1]:.6g} s against "
            f"the median {step:.6g} s (tolerance {UNIFORM_TOLERANCE:.0%})",
            source=path, field="time_s")
    # the span of the record is a better estimate than one interval; time stamps carry a
    # few decimals, so fs is rounded to 10 significant digits (100.00000000000213 -> 100)
    fs = (t.size - 1) / float(t[-1] - t[0])
    return float(f"{fs:.10g}")


def read_signal_csv(path, columns) -> tuple[dict, float]:
    """Read a comma-separated record and return ({column: array}, fs in Hz).

    Parameters
    ----------
    path : path-like
        The CSV file (one header line).
    columns : sequence of str
        Required columns, ``time_s`` first.
    """
    path = Path(path)
    if not path.is_file():
        raise PllswayInputError("file not found", source=path)
    try:
        df = pd.read_csv(path, sep=",", dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise PllswayInputError("file is empty", source=path) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()[0]
        raise PllswayInputError(f"cannot parse as CSV ({first})", source=path) from None
    header = [c.strip() for c in df.columns]
    df.columns = header
    for col in columns:
        if col not in header:
            raise PllswayInputError(
                f"missing column (the header has {', '.join(header) or 'nothing'}; "
                f"expected {', '.join(columns)}, comma separated)", source=path, field=col)
    if len(df) == 0:
        raise PllswayInputError("no data rows", source=path)
    out = {}
    for col in columns:
        values = pd.to_numeric(df[col].str.strip(), errors="coerce").to_numpy(float)
        raw = df[col].to_numpy()
        bad = np.isnan(values) & ~np.isin(np.char.lower(raw.astype(str)), ["nan"])
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise PllswayInputError(f"non-numeric value {raw[k]!r} at row {k + 2}",
                                    source=path, field=col)
        nonfinite = ~np.isfinite(values)
        if nonfinite.any():
            k = int(np.flatnonzero(nonfinite)[0])
            raise PllswayInputError(
                f"{int(nonfinite.sum())} NaN/Inf value(s), the first at row {k + 2}",
                source=path, field=col)
        out[col] = values
    fs = _fs_from_time(out[columns[0]], path)
    for col in columns[1:]:
        if np.ptp(out[col]) == 0:
            raise PllswayInputError("signal is constant", source=path, field=col)
    return out, fs


def _platform_unit(path: Path) -> str:
    """ "deg" when the header has platform_deg (a tilting platform), else "mm"."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            header = [c.strip() for c in fh.readline().split(",")]
    except OSError:
        return "mm"
    if "platform_deg" in header and "platform_mm" in header:
        raise PllswayInputError("both platform_mm and platform_deg: keep one", source=path,
                                field="platform_deg")
    return "deg" if "platform_deg" in header else "mm"


def read_platform_csv(path) -> tuple[np.ndarray, float, str]:
    """Read a platform record (time_s, platform_mm or platform_deg) for `pllsway simulate`.

    Returns
    -------
    platform : ndarray
    fs : float
        Hz.
    unit : str
        "mm" or "deg".
    """
    unit = _platform_unit(Path(path))
    cols, fs = read_signal_csv(path, ("time_s", f"platform_{unit}"))
    return cols[f"platform_{unit}"], fs, unit


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise PllswayInputError(f"invalid TOML ({exc})", source=path) from None


def _same_fs(fs_values: dict, folder: Path) -> float:
    rates = sorted(set(round(v, 6) for v in fs_values.values()))
    if len(rates) > 1:
        desc = ", ".join(f"{Path(p).name} {v:g} Hz" for p, v in fs_values.items())
        raise PllswayInputError(f"sampling rates differ between files ({desc})",
                                source=folder, field="time_s")
    return float(next(iter(fs_values.values())))


def read_subject(folder) -> SubjectData:
    """Read one subject folder (quiet.csv, trial_*.csv, optional subject.toml)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise PllswayInputError("subject folder not found", source=folder)
    trial_files = sorted(folder.glob("trial_*.csv"))
    if not trial_files:
        raise PllswayInputError("no trial_<name>.csv file", source=folder)
    rates = {}
    quiet = None
    qpath = folder / "quiet.csv"
    if qpath.exists():
        cols, rates[str(qpath)] = read_signal_csv(qpath, ("time_s", "cop_mm"))
        quiet = cols["cop_mm"]
    trials = []
    for p in trial_files:
        unit = _platform_unit(p)
        cols, rates[str(p)] = read_signal_csv(p, ("time_s", f"platform_{unit}", "cop_mm"))
        trials.append(TrialData(name=p.stem[len("trial_"):], platform=cols[f"platform_{unit}"],
                                cop=cols["cop_mm"], platform_unit=unit))
    meta = _read_toml(folder / "subject.toml") if (folder / "subject.toml").exists() else {}
    return SubjectData(subject=folder.name, fs=_same_fs(rates, folder), quiet=quiet,
                       trials=tuple(trials), metadata=meta)


def read_cohort(folder) -> list[Path]:
    """List the subject folders of a cohort (sorted by name)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise PllswayInputError("cohort folder not found", source=folder)
    subjects = sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not subjects:
        raise PllswayInputError("cohort folder holds no subject folder", source=folder)
    return subjects


def _csv_text(columns: dict, fmt: str = "%.9g") -> str:
    names = list(columns)
    arr = np.column_stack([np.asarray(columns[c], float) for c in names])
    lines = [",".join(names)]
    lines += [",".join(fmt % v for v in row) for row in arr]
    return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if np.isfinite(v) else ("nan" if np.isnan(v) else
                                               ("inf" if v > 0 else "-inf"))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    s = str(v).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{s}"'


def _toml_key(k) -> str:
    k = str(k)
    return k if k and all(c.isalnum() or c in "_-" for c in k) else _toml_value(k)


def toml_text(meta: dict, _prefix: str = "") -> str:
    """Render a dictionary (nested dictionaries as tables) as TOML."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in meta.items()
             if not isinstance(v, dict)]
    for k, v in meta.items():
        if isinstance(v, dict):
            name = f"{_prefix}.{_toml_key(k)}" if _prefix else _toml_key(k)
            lines.append(f"\n[{name}]")
            lines.append(toml_text(v, name).rstrip("\n"))
    return "\n".join(x for x in lines if x != "") + "\n"


def write_subject(folder, data: SubjectData, metadata: dict | None = None) -> None:
    """Write one subject in the cohort folder format (atomically, file by file)."""
    folder = Path(folder)
    t = lambda n: np.arange(n) / data.fs  # noqa: E731
    if data.quiet is not None:
        atomic_write_text(folder / "quiet.csv",
                          _csv_text({"time_s": t(data.quiet.size), "cop_mm": data.quiet}))
    for tr in data.trials:
        atomic_write_text(folder / f"trial_{tr.name}.csv", _csv_text(
            {"time_s": t(tr.cop.size), f"platform_{tr.platform_unit}": tr.platform,
             "cop_mm": tr.cop}))
    meta = dict(data.metadata)
    meta.update(metadata or {})
    if meta:
        atomic_write_text(folder / "subject.toml", toml_text(meta))
