"""`pllsway import`: lab files of one subject -> one subject folder of a cohort.

Each file is read by its reader (C3D, MATLAB, delimited text), cut into its parts
(`pllsway.signal.segment`), and written as quiet.csv and trial_<name>.csv, with subject.toml
recording where each part came from. Rules, documented in docs/import.md:

* a recording whose platform does not move (or that has no platform) is quiet standing;
* otherwise `--segment auto` cuts it into the still part before motion (a quiet candidate)
  and the steady moving part (the trial); `none` takes the whole file as the trial;
  `START:END` takes that span (s) as the trial and what lies before it as quiet standing;
* the subject's quiet.csv is the first quiet candidate: whole quiet files first, in the
  order given, then pre-motion parts in the order given;
* the stimulus frequency is measured on the platform; a file name that claims another
  frequency is reported (stderr and subject.toml), never believed.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..defaults import DEFAULT_NAME_HZ, TILT_CONVENTIONS
from ..errors import PllswayInputError
from ..fit.data import IDENTITY_KEYS, SubjectData, TrialData
from ..io.c3d import C3DOptions, read_c3d
from ..io.cohort_folder import RATE_TOLERANCE, write_subject
from ..io.delimited import DelimitedOptions, read_delimited
from ..io.fit_folder import output_lock
from ..io.input_files import check_input_file
from ..io.matlab import MatOptions, read_mat
from ..io.outputs import check_subject_id
from ..io.recording import Recording, interpolate_gaps
from ..io.swap import stage_in, swap_in
from ..signal.segment import DEFAULT_MIN_QUIET_S, segment_recording

__all__ = ["ImportOptions", "ImportReport", "import_subject", "import_recording",
           "detect_format", "read_recordings"]

_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class ImportOptions:
    """Options of `import_subject` (see the CLI for each)."""

    fmt: str = "auto"
    segment: object = "auto"
    name_hz: str | None = DEFAULT_NAME_HZ
    name_hz_scale: float = 1.0
    max_gap_s: float = 0.0
    condition: str | None = None
    participant: str | None = None
    group: str | None = None
    tilt_convention: str | None = None
    delimited: DelimitedOptions = field(default_factory=DelimitedOptions)
    mat: MatOptions = field(default_factory=MatOptions)
    c3d: C3DOptions = field(default_factory=C3DOptions)


@dataclass
class ImportReport:
    """What an import wrote and noticed."""

    subject: str
    folder: Path
    trials: list = field(default_factory=list)
    quiet_from: str | None = None
    warnings: list = field(default_factory=list)


def detect_format(path: Path) -> str:
    """"c3d", "mat" or "csv" from the file's extension and first bytes."""
    suffix = path.suffix.lower()
    if suffix == ".c3d":
        return "c3d"
    if suffix == ".mat":
        return "mat"
    with open(check_input_file(path), "rb") as fh:  # a pipe or a 5 GB file: refused first
        head = fh.read(128)
    if head.startswith(b"MATLAB") or head[:8] == b"\x89HDF\r\n\x1a\n":
        return "mat"
    if len(head) > 1 and head[1:2] == b"\x50":  # C3D: byte 2 of the header is 0x50
        return "c3d"
    return "csv"


def read_recordings(path: Path, opt: ImportOptions) -> list[Recording]:
    """The recordings in one lab file, by its format (`opt.fmt`, or detected)."""
    fmt = detect_format(path) if opt.fmt == "auto" else opt.fmt
    if fmt == "c3d":
        return [read_c3d(path, opt.c3d)]
    if fmt == "mat":
        return read_mat(path, opt.mat)
    if fmt == "csv":
        return [read_delimited(path, opt.delimited)]
    raise PllswayInputError(f"fmt={fmt!r} must be auto, c3d, mat or csv", parameter="fmt")


def _name_frequency(name: str, pattern: str | None, scale: float = 1.0):
    """The frequency a file name claims (Hz), by `pattern`'s first group times `scale`."""
    if not pattern:
        return None
    try:
        m = re.search(pattern, name, re.IGNORECASE)
    except re.error as exc:
        raise PllswayInputError(f"name_hz {pattern!r} is not a regular expression ({exc})",
                                parameter="name_hz") from None
    if not m:
        return None
    try:
        return float(m.group(1).replace("p", ".")) * scale
    except (ValueError, IndexError):
        raise PllswayInputError(f"name_hz {pattern!r}: the pattern needs one numeric "
                                f"group", parameter="name_hz") from None


def _parts(rec: Recording, mode, label: str):
    """(quiet range or None, trial range or None, segmentation dict) of one recording."""
    n = rec.cop_mm.size
    if rec.platform is None:
        return (0, n), None, {"rule": "no platform channel: quiet standing"}
    if mode == "none":
        seg = segment_recording(rec.platform, rec.fs)
        if seg.trial is None:
            return (0, n), None, seg.to_dict()
        return None, (0, n), {**seg.to_dict(), "rule": "none: the whole file is the trial"}
    if isinstance(mode, tuple):
        a, b = (int(round(x * rec.fs)) for x in mode)
        if b > n:
            raise PllswayInputError(f"`segment` end {mode[1]:g} s is past the end of the "
                                    f"record ({n / rec.fs:g} s)", source=rec.source)
        quiet = (0, a) if a >= DEFAULT_MIN_QUIET_S * rec.fs else None
        return quiet, (a, b), {"rule": f"manual {mode[0]:g}:{mode[1]:g} s"}
    seg = segment_recording(rec.platform, rec.fs)
    return seg.quiet, seg.trial, seg.to_dict()


def _trial_name(label: str, used: set) -> str:
    name = _SAFE.sub("_", label).strip("_") or "trial"
    base, k = name, 2
    while name in used:
        name, k = f"{base}_{k}", k + 1
    used.add(name)
    return name


def _platform_unit(rec: Recording, path: Path) -> str:
    """The unit of a recording's platform channel (every reader gives one with the channel;
    refused rather than guessed if not)."""
    if rec.platform_unit is None:
        raise PllswayInputError("the platform channel has no unit (pass `platform_unit`)",
                                source=path, field="platform")
    return rec.platform_unit


def _clean(x, rec, role, max_gap_s) -> tuple:
    """The signal with its short gaps interpolated, and the warnings that says so."""
    filled, count = interpolate_gaps(x, rec.fs, max_gap_s, source=rec.source, field_name=role)
    if not count:
        return filled, []
    return filled, [f"{rec.source}: {count} undefined {role} sample(s) interpolated "
                    f"(gaps <= {max_gap_s:g} s)"]


@dataclass
class _Collected:
    """Parts gathered from the files, before they are written."""

    quiet_whole: list = field(default_factory=list)
    quiet_pre: list = field(default_factory=list)
    trials: list = field(default_factory=list)
    parts: dict = field(default_factory=dict)
    units: set = field(default_factory=set)
    used: set = field(default_factory=set)


def _collect(rec: Recording, path: Path, label: str, options, report, got: _Collected):
    try:
        q, t, seg = _parts(rec, options.segment, label)
    except PllswayInputError as exc:  # the segmentation knows the signal, not its file
        raise exc.with_source(path) from None
    cop, said = _clean(rec.cop_mm, rec, "cop", options.max_gap_s)
    report.warnings.extend(said)
    info = {"file": str(path), "fs_hz": rec.fs, **rec.provenance, "segmentation": seg}
    if t is not None:
        name = _trial_name(label, got.used)
        plat, said = _clean(rec.platform, rec, "platform", options.max_gap_s)
        report.warnings.extend(said)
        unit = _platform_unit(rec, path)
        got.units.add(unit)
        got.trials.append(TrialData(name=name, platform=plat[t[0]:t[1]], cop=cop[t[0]:t[1]],
                                    platform_unit=unit))
        got.parts[f"trial_{name}"] = {**info, "samples": list(t)}
        claimed = _name_frequency(path.name, options.name_hz, options.name_hz_scale)
        measured = seg.get("f_hz")
        report.trials.append((name, measured, claimed))
        if claimed and measured and abs(measured - claimed) > 0.05 * claimed:
            report.warnings.append(
                f"{path.name}: the name says {claimed:g} Hz but the platform moves at "
                f"{measured:.3g} Hz (measured); the measured frequency is used")
    if q is not None:
        target = got.quiet_whole if t is None else got.quiet_pre
        target.append((cop[q[0]:q[1]], rec.fs, {**info, "samples": list(q)}))


def _check_collected(got: _Collected, folder: Path) -> float:
    if len(got.units) > 1:
        raise PllswayInputError(f"the files mix platform units {sorted(got.units)}: one "
                                f"subject needs one unit")
    if not got.trials:
        raise PllswayInputError("no file has a moving platform: nothing to fit as a trial "
                                "(check `platform_col` / `segment`)", source=folder)
    rates = [fs for _, fs, _ in got.quiet_whole + got.quiet_pre]
    rates += [v["fs_hz"] for v in got.parts.values()]
    fs = float(np.median(rates))
    if max(abs(r / fs - 1) for r in rates) > RATE_TOLERANCE:  # clocks a few ppm apart pass
        raise PllswayInputError(f"the files have sampling rates more than "
                                f"{RATE_TOLERANCE:.1%} apart "
                                f"{sorted({float(f'{r:.6g}') for r in rates})} Hz; resample "
                                f"them to one rate", source=folder)
    return fs


def _tilt_convention(options: ImportOptions, got: _Collected, report: ImportReport) -> str:
    """The option's convention, else the one the files state, else "unknown" (warned)."""
    stated = {v.get("tilt_convention") for v in got.parts.values()} - {None}
    if len(stated) > 1 and not options.tilt_convention:
        raise PllswayInputError(f"the files state different tilt conventions "
                                f"{sorted(stated)}; say which holds with `tilt_convention`",
                                parameter="tilt_convention")
    conv = options.tilt_convention or (stated.pop() if stated else None)
    if conv is None:
        report.warnings.append("tilting platform: the files do not state the sign of the "
                               "tilt angle (tilt_convention unknown); theta and tau_d are "
                               "defined only up to 180 deg without it")
        return "unknown"
    if conv not in TILT_CONVENTIONS:
        raise PllswayInputError(f"tilt_convention={conv!r} must be one of "
                                f"{', '.join(TILT_CONVENTIONS)}", parameter="tilt_convention")
    return conv


#: The files of a subject folder that an import writes, and so replaces on ``force``.
_IMPORTED = re.compile(r"^(quiet\.csv|trial_.+\.csv|subject\.toml)$")


def _write_swapped(folder: Path, data: SubjectData, meta: dict):
    """Write the subject folder so that an interrupted import leaves the old one or the new
    one whole: a new folder is written beside its place and renamed; an existing one (a
    link to a folder too) gets a stage inside it, swapped in under its lock
    (`pllsway.io.swap`), which replaces the files an import writes and leaves the user's
    own (notes, raw data) alone."""
    if not folder.exists():
        tmp = folder.with_name(f".{folder.name}.importing")
        if tmp.is_symlink() or tmp.is_file():
            tmp.unlink()
        elif tmp.exists():
            shutil.rmtree(tmp)
        write_subject(tmp, data, metadata=meta)
        tmp.rename(folder)
        return
    with output_lock(folder, parameter=None):
        stage = stage_in(folder)
        try:
            write_subject(stage, data, metadata=meta)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
        old = [p.name for p in folder.iterdir() if p.is_file() and _IMPORTED.match(p.name)]
        swap_in(folder, old)


def _gather(files, subject: str, options: ImportOptions, folder: Path):
    """(SubjectData with its subject.toml metadata, ImportReport) of `files`."""
    report = ImportReport(subject=subject, folder=folder)
    got = _Collected()
    for f in files:
        path = Path(f)
        recs = read_recordings(path, options)
        for i, rec in enumerate(recs):
            label = path.stem if len(recs) == 1 else f"{path.stem}_{i + 1}"
            _collect(rec, path, label, options, report, got)
    fs = _check_collected(got, folder)
    quiet = (got.quiet_whole + got.quiet_pre)[:1]
    if quiet:
        got.parts["quiet"] = quiet[0][2]
        report.quiet_from = quiet[0][2]["file"]
    else:
        report.warnings.append("no quiet-standing part found: A_q, phi_q, g and the noise "
                               "model will be undetermined")
    meta: dict[str, Any] = {"subject": subject, "importer": f"pllsway {__version__} import"}
    if got.units == {"deg"}:
        meta["tilt_convention"] = _tilt_convention(options, got, report)
    for key in IDENTITY_KEYS:  # who is who (pllsway.io.participants)
        if getattr(options, key):
            meta[key] = str(getattr(options, key))
    if report.warnings:
        meta["warnings"] = list(report.warnings)
    meta["parts"] = got.parts
    data = SubjectData(subject=subject, fs=fs, quiet=quiet[0][0] if quiet else None,
                       trials=tuple(got.trials), metadata=meta,
                       notes=tuple(report.warnings),
                       identity={k: meta.get(k) for k in IDENTITY_KEYS})
    return data, report


def import_recording(files, subject: str, options: ImportOptions | None = None
                     ) -> SubjectData:
    """Read one subject's lab files (C3D, MATLAB, delimited text) into memory.

    Each file is cut into quiet standing and a trial as the module docstring says; the
    result is what `pllsway.read_cohort` would read back after ``pllsway import``, ready
    for `pllsway.fit_subject`.

    Parameters
    ----------
    files : path-like or list of path-like
        The subject's recordings.
    subject : str
        Subject id (a plain folder name).
    options : ImportOptions, optional
        Readers' options (columns, units, segmentation, tilt sign).

    Returns
    -------
    SubjectData
        ``metadata`` holds where each part came from (subject.toml's contents) and
        ``notes`` what the import noticed (a file name that claims a wrong frequency).
    """
    files = [files] if isinstance(files, (str, Path)) else list(files)
    check_subject_id(subject, field="subject")
    return _gather(files, subject, options or ImportOptions(), Path(subject))[0]


def import_subject(files, subject: str, cohort, options: ImportOptions | None = None, *,
                   force: bool = False) -> ImportReport:
    """Read `files` of one subject and write `cohort/subject/` (see module docstring)."""
    options = options or ImportOptions()
    check_subject_id(subject, field=None, parameter="subject")
    folder = Path(cohort) / subject
    if folder.exists() and any(folder.iterdir()) and not force:
        raise PllswayInputError("subject folder exists; pass `force` to replace the files "
                                "an import writes there (quiet.csv, trial_*.csv, "
                                "subject.toml; other files are left alone)", source=folder)
    data, report = _gather(files, subject, options, folder)
    _write_swapped(folder, replace(data, metadata={}, notes=()), data.metadata)
    return report
