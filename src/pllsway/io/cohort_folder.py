"""Read and write the cohort folder format (docs/conventions.md).

```
<cohort>/<subject_id>/subject.toml      optional metadata
<cohort>/<subject_id>/quiet.csv         time_s, cop_mm
<cohort>/<subject_id>/trial_<name>.csv  time_s, platform_mm, cop_mm
```
One header line, comma separated, uniform sampling; fs is read from time_s. Every problem
is reported as a `PllswayInputError` naming the file and the field.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .._checks import check_positive
from ..defaults import TILT_CONVENTIONS
from ..errors import PllswayInputError, first_line
from ..fit.data import SubjectData, TrialData, cop_digest
from ..signal.artifacts import find_artifacts, remove_spikes
from ..signal.sinusoids import MIN_CYCLES, lowest_resolvable_hz
from .atomic import atomic_write_text
from .input_files import (
    check_folder,
    check_input_file,
    check_name_is_text,
    check_stays_inside,
    read_toml,
)
from .outputs import SIGNAL_FLOAT_FORMAT, array_csv_text
from .participants import participants_file, read_participants, subject_identity
from .recording import UNIFORM_TOLERANCE, fs_from_time, interpolate_gaps

__all__ = ["subject_folders", "read_subject", "read_signal_csv", "read_platform_csv",
           "write_subject", "UNIFORM_TOLERANCE", "RATE_TOLERANCE"]

def _check_header(header, columns, path):
    if len(header) == 1 and len(columns) > 1:
        for sep, name in ((";", "semicolons"), ("\t", "tabs"), ("|", "bars"), (" ", "spaces")):
            if sep in header[0]:
                raise PllswayInputError(
                    f"the header is separated by {name}; the cohort format is comma separated "
                    f"(convert it, or import it naming its separator: `sep`)", source=path)
    for col in columns:
        if col not in header:
            close = difflib.get_close_matches(col, header, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise PllswayInputError(
                f"missing column ({hint}the header has {', '.join(header) or 'nothing'}; "
                f"expected {', '.join(columns)})", source=path, field=col)


def _column_values(df, col, path, fs_hint, max_gap_s):
    raw = df[col].astype(str).str.strip()
    values = pd.to_numeric(raw, errors="coerce").to_numpy(float)
    text = raw.to_numpy()
    blank = text == ""
    bad = np.isnan(values) & ~np.isin(np.char.lower(text.astype(str)), ["nan", "inf", "-inf"])
    bad &= ~blank
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise PllswayInputError(f"non-numeric value {text[k]!r} at line {k + 2}", source=path,
                                field=col)
    undefined = ~np.isfinite(values)
    if undefined.any():
        k = int(np.flatnonzero(undefined)[0])
        if max_gap_s <= 0 or fs_hint is None:
            raise PllswayInputError(
                f"{int(undefined.sum())} empty, NaN or Inf value(s), the first at line {k + 2} "
                f"(`max_gap_s` interpolates gaps up to that many seconds)", source=path,
                field=col)
        values, _ = interpolate_gaps(values, fs_hint, max_gap_s, source=path, field_name=col)
    return values


def _read_numeric(path: Path, columns):
    """Fast path: a well-formed numeric file parsed straight to floats, else None.

    Anything unusual (a missing column, text, an empty cell, NaN/Inf, a parse error) falls
    back to the careful reader, which says exactly what and where.
    """
    try:
        df = pd.read_csv(path, sep=",", dtype=float, engine="c", na_filter=False)
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        return None
    df.columns = [str(c).strip() for c in df.columns]
    if len(df) == 0 or any(c not in df.columns for c in columns):
        return None
    out = {c: df[c].to_numpy(float) for c in columns}
    if not all(np.all(np.isfinite(v)) for v in out.values()):
        return None
    return out


def _validated(cols: dict, columns, path, max_gap_s):
    """Sampling and constancy checks shared by both readers."""
    fs = fs_from_time(cols[columns[0]], source=path, field=columns[0])
    for col in columns[1:]:
        if np.ptp(cols[col]) == 0:
            kind = "all zero" if not cols[col].any() else "constant"
            raise PllswayInputError(f"signal is {kind}", source=path, field=col)
    return cols, fs


def _check_unique_columns(path: Path) -> None:
    """Refuse a header that names a column twice: which one holds the signal would be a
    guess (pandas renames the second to NAME.1 and the first would be used silently)."""
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        header = fh.readline(1 << 16)
    names = [c.strip() for c in header.rstrip("\r\n").split(",")]
    twice = sorted({n for n in names if n and names.count(n) > 1})
    if twice:
        raise PllswayInputError(f"column(s) named twice in the header: {', '.join(twice)}",
                                source=path, field=twice[0])


def read_signal_csv(path, columns, *, max_gap_s: float = 0.0) -> tuple[dict, float]:
    """Read a comma-separated record and return ({column: array}, fs in Hz).

    Parameters
    ----------
    path : path-like
        The CSV file (one header line).
    columns : sequence of str
        Required columns, ``time_s`` first.
    max_gap_s : float, optional
        Interpolate runs of empty/NaN/Inf samples up to this length, s (default 0: refuse).
    """
    path = Path(path)
    check_input_file(path)
    if path.stat().st_size == 0:
        raise PllswayInputError("file is empty", source=path)
    _check_unique_columns(path)
    fast = _read_numeric(path, columns)
    if fast is not None:
        return _validated(fast, columns, path, max_gap_s)
    try:
        df = pd.read_csv(path, sep=",", dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise PllswayInputError("file is empty", source=path) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        first = first_line(exc)
        raise PllswayInputError(f"cannot parse as CSV ({first})", source=path) from None
    header = [str(c).strip() for c in df.columns]
    df.columns = header
    _check_header(header, columns, path)
    if len(df) == 0:
        raise PllswayInputError("no data rows", source=path)
    t = _column_values(df, columns[0], path, None, 0.0)
    fs = fs_from_time(t, source=path, field=columns[0])
    out = {columns[0]: t}
    for col in columns[1:]:
        out[col] = _column_values(df, col, path, fs, max_gap_s)
    return _validated(out, columns, path, max_gap_s)


#: Plausible peak-to-peak ranges (CoP and platform in mm, platform in deg). Outside them the
#: unit is probably wrong: metres read as mm give a CoP spanning a fraction of a mm.
MAGNITUDE_RANGES = {"cop_mm": (0.2, 1000.0), "platform_mm": (0.0, 1000.0),
                    "platform_deg": (0.0, 90.0)}
#: Fewer samples than this are no trial (not even a period at any usable rate).
MIN_RECORD_SAMPLES = 16
#: A platform spanning less than this (mm or deg) does not move.
STILL_PTP = 0.1


def check_magnitudes(cols: dict, path) -> None:
    """Refuse magnitudes that suggest a wrong unit, and a platform that does not move."""
    for col, (lo, hi) in MAGNITUDE_RANGES.items():
        if col not in cols:
            continue
        span = float(np.ptp(cols[col]))
        if col.startswith("platform") and span < STILL_PTP:
            raise PllswayInputError(
                f"the platform does not move (peak-to-peak {span:.3g}); a trial needs a "
                f"moving platform (quiet standing goes in quiet.csv)", source=path, field=col)
        if not lo <= span <= hi:
            unit = col.rsplit("_", 1)[1]
            raise PllswayInputError(
                f"peak-to-peak {span:.3g} {unit} is implausible (expected {lo:g}-{hi:g} {unit}): "
                f"is the unit wrong (metres or cm written as mm)?", source=path, field=col)


def _platform_unit(path: Path) -> str:
    """ "deg" when the header has platform_deg (a tilting platform), else "mm"."""
    try:
        check_input_file(path)
        with open(path, encoding="utf-8", errors="replace") as fh:
            header = [c.strip() for c in fh.readline().split(",")]
    except OSError:
        return "mm"
    if "platform_deg" in header and "platform_mm" in header:
        raise PllswayInputError("both platform_mm and platform_deg: keep one", source=path,
                                field="platform_deg")
    return "deg" if "platform_deg" in header else "mm"


def read_platform_csv(path) -> tuple[np.ndarray, float, str]:
    """Read a platform record (time_s, platform_mm or platform_deg) for `pllsway simulate`,
    with the checks of a trial's platform (`check_magnitudes`).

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
    check_magnitudes(cols, path)  # a unit mistake, or a platform that does not move
    return cols[f"platform_{unit}"], fs, unit


#: Relative difference of the files' sampling rates up to which they are one rate: crystal
#: clocks differ by tens of ppm, and time stamps written with a few decimals jitter the
#: estimated rate by far less than 0.1 %. A 0.1 % rate error moves a measured frequency by
#: 0.1 % (0.5 mHz at 0.5 Hz) and no phase shift at all (CoP and platform of a trial share
#: their clock).
RATE_TOLERANCE = 1e-3


def _same_fs(fs_values: dict, folder: Path) -> float:
    """The subject's sampling rate, Hz: the median of its files' rates, which must agree
    to `RATE_TOLERANCE` (else the files were recorded at different rates)."""
    values = np.array(list(fs_values.values()), float)
    fs = float(np.median(values))
    if np.max(np.abs(values / fs - 1)) > RATE_TOLERANCE:
        desc = ", ".join(f"{Path(p).name} {v:.6g} Hz" for p, v in fs_values.items())
        raise PllswayInputError(f"sampling rates differ between files by more than "
                                f"{RATE_TOLERANCE:.1%} ({desc}); resample them to one rate",
                                source=folder, field="time_s")
    return fs


def _check_rate(fs: float, highest_hz, path: Path) -> None:
    """Refuse a sampling rate whose Nyquist frequency is below the highest search
    frequency (no sinusoid above fs/2 can be extracted)."""
    if highest_hz and fs < 2 * highest_hz:
        raise PllswayInputError(
            f"sampled at {fs:g} Hz: the search bands reach {highest_hz:g} Hz, which needs at "
            f"least {2 * highest_hz:g} Hz (resample the record, or narrow the bands)",
            source=path, field="time_s")


def _read_trial(p: Path, max_gap_s: float, lowest_hz, highest_hz=None):
    unit = _platform_unit(p)
    cols, fs = read_signal_csv(p, ("time_s", f"platform_{unit}", "cop_mm"), max_gap_s=max_gap_s)
    n = cols["cop_mm"].size
    if n < MIN_RECORD_SAMPLES:  # before the magnitudes: 3 samples read as a unit mistake
        raise PllswayInputError(f"{n} samples ({n / fs:.3g} s): too short for a trial, which "
                                f"needs several periods of its platform frequency",
                                source=p, field="time_s")
    check_magnitudes(cols, p)
    _check_rate(fs, highest_hz, p)
    if lowest_hz and lowest_hz < lowest_resolvable_hz(n, fs):
        raise PllswayInputError(
            f"the trial lasts {n / fs:.3g} s: fewer than {MIN_CYCLES} periods of the lowest "
            f"CoP search frequency {lowest_hz:g} Hz ({MIN_CYCLES / lowest_hz:g} s needed)",
            source=p, field="time_s")
    trial = TrialData(name=p.stem[len("trial_"):], platform=cols[f"platform_{unit}"],
                      cop=cols["cop_mm"], platform_unit=unit)
    return trial, fs


def _check_not_a_copy(trial: TrialData, path: Path, seen: dict) -> None:
    """Refuse a trial whose CoP samples are those of an earlier trial file: one recording
    counted twice (or 2000 times) narrows every interval and moves the fit toward it."""
    digest = cop_digest(trial.cop)
    if digest in seen:
        raise PllswayInputError(
            f"the same recording as {seen[digest]} (identical CoP samples): a trial counted "
            f"twice weighs twice in the fit and narrows its intervals; remove the copy",
            source=path, field="cop_mm")
    seen[digest] = path.name


def _artifact_notes(what: str, cop: np.ndarray, fs: float, despike: bool):
    """(the CoP, spikes removed when `despike`; the notes on its spikes and steps,
    `pllsway.signal.artifacts`)."""
    found = find_artifacts(cop, fs)
    if not found:
        return cop, []
    said = "; ".join(found.describe(fs))
    if despike and found.spikes.size:
        cop = remove_spikes(cop, found.spikes)
        return cop, [f"{what}: {said}; the spike samples were replaced by the line between "
                     f"their neighbours (`despike`)"]
    hint = ("; `despike` replaces spike samples by the line between their neighbours"
            if found.spikes.size else "")
    return cop, [f"{what}: {said}: not sway (a sensor glitch, or the subject stepping), and "
                 f"the fit takes it as sway{hint}"]


def read_subject(folder, *, max_gap_s: float = 0.0, lowest_hz: float | None = None,
                 highest_hz: float | None = None, drop_bad_trials: bool = False,
                 despike: bool = False) -> SubjectData:
    """Read one subject folder (quiet.csv, trial_*.csv, optional subject.toml), with its
    row of the cohort's participants table (the folder's parent; `pllsway.io.participants`).

    Parameters
    ----------
    folder : path-like
    max_gap_s : float, optional
        Interpolate runs of undefined samples up to this length, s (default: refuse).
    lowest_hz : float, optional
        Lowest CoP search frequency, Hz: a trial must hold
        `pllsway.signal.sinusoids.MIN_CYCLES` of its periods (the extraction's rule).
    highest_hz : float, optional
        Highest search frequency (CoP or platform), Hz: a trial must be sampled at twice
        it or more.
    drop_bad_trials : bool, optional
        Leave out a trial file that fails validation, with a note, instead of failing the
        subject (a bad trial changes the science, so this is off by default).
    despike : bool, optional
        Replace the CoP samples found to be spikes (`pllsway.signal.artifacts`) by the line
        between their neighbours, with a note (default: keep them, and say where they are;
        steps are always only said).
    """
    max_gap_s = check_positive(max_gap_s, "max_gap_s", allow_zero=True)
    folder = check_folder(folder, "subject folder")
    check_name_is_text(folder)
    trial_files = sorted(folder.glob("trial_*.csv"))
    for p in trial_files:
        check_name_is_text(p)
        check_stays_inside(p, folder, folder.parent)
        if p.name == "trial_.csv":
            raise PllswayInputError("a trial file needs a name: trial_<name>.csv", source=p)
    if not trial_files:
        raise PllswayInputError("no trial_<name>.csv file", source=folder)
    rates, notes, trials = {}, [], []
    quiet = None
    qpath = folder / "quiet.csv"
    if os.path.lexists(qpath):
        check_stays_inside(qpath, folder, folder.parent)
        cols, rates[str(qpath)] = read_signal_csv(qpath, ("time_s", "cop_mm"),
                                                  max_gap_s=max_gap_s)
        check_magnitudes(cols, qpath)
        quiet, said = _artifact_notes("quiet.csv", cols["cop_mm"], rates[str(qpath)],
                                      despike)
        notes += said
    seen: dict = {}  # the digest of each trial's CoP samples, and its file
    for p in trial_files:
        try:
            trial, fs = _read_trial(p, max_gap_s, lowest_hz, highest_hz)
            _check_not_a_copy(trial, p, seen)
            cop, said = _artifact_notes(p.name, trial.cop, fs, despike)
            notes += said
            rates[str(p)] = fs
            trials.append(dataclasses.replace(trial, cop=cop))
        except PllswayInputError as exc:
            if not drop_bad_trials:
                raise
            notes.append(f"trial file {p.name} dropped (`drop_bad_trials`): {exc.problem}")
    if not trials:
        raise PllswayInputError("every trial file was dropped", source=folder)
    toml = folder / "subject.toml"
    if os.path.lexists(toml):
        check_stays_inside(toml, folder, folder.parent)
    meta = read_toml(toml) if os.path.lexists(toml) else {}
    conv = meta.get("tilt_convention")
    if conv is not None and conv not in TILT_CONVENTIONS:  # a typo must not read as unknown
        raise PllswayInputError(f"tilt_convention {conv!r} must be one of "
                                f"{', '.join(TILT_CONVENTIONS)}", source=toml,
                                field="tilt_convention")
    said = meta.get("warnings", [])
    if not (isinstance(said, list) and all(isinstance(w, str) for w in said)):
        raise PllswayInputError("must be a list of text (what the import warned about)",
                                source=toml, field="warnings")
    # what the import warned about stays with the subject: its fit's warnings carry it
    notes = [f"import: {w}" for w in said] + notes
    table = participants_file(folder.parent)
    identity, covariates = subject_identity(
        folder.name, meta, read_participants(table) if table else None, source=toml,
        table=table)
    return SubjectData(subject=folder.name, fs=_same_fs(rates, folder), quiet=quiet,
                       trials=tuple(trials), metadata=meta, notes=tuple(notes),
                       identity=identity, covariates=covariates)


def subject_folders(folder) -> list[Path]:
    """List the subject folders of a cohort (sorted by name).

    Links among them that lead nowhere or back to themselves are listed too, so that
    reading them says so (`read_subject`) instead of skipping them silently; files beside
    the folders (a README) are not subjects.
    """
    folder = check_folder(folder, "cohort folder")
    subjects = sorted(p for p in folder.iterdir() if not p.name.startswith(".")
                      and (p.is_dir() or p.is_symlink()))
    if not subjects:
        raise PllswayInputError("cohort folder holds no subject folder", source=folder)
    return subjects


def _signals_text(columns: dict) -> str:
    """CSV text of equal-length signals, 9 significant digits (below any sensor's noise)."""
    return array_csv_text(columns, float_format=SIGNAL_FLOAT_FORMAT)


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
                          _signals_text({"time_s": t(data.quiet.size), "cop_mm": data.quiet}))
    for tr in data.trials:
        atomic_write_text(folder / f"trial_{tr.name}.csv", _signals_text(
            {"time_s": t(tr.cop.size), f"platform_{tr.platform_unit}": tr.platform,
             "cop_mm": tr.cop}))
    meta = dict(data.metadata)
    meta.update(metadata or {})
    if meta:
        atomic_write_text(folder / "subject.toml", toml_text(meta))
