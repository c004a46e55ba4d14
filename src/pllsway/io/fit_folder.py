"""The output folder of a fit: which files in it pllsway wrote, and clearing them.

A fit folder holds the run marker, table.csv, errors.csv, report.html, figures/ and one
folder per subject with model.json and trials.csv. A fresh fit clears these first, so that
no subject of an earlier fit is left beside the new ones (the report would show it); any
other file is someone else's, and a fit refuses such a folder unless told to write there
anyway (``force``), and then leaves those files alone.
"""

from __future__ import annotations

import contextlib
import csv
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import PllswayInputError
from ..study.table import SUMMARY_ROWS, check_table_subjects
from .atomic import atomic_write_bytes
from .fit_files import MODEL_FILE, TABLE_FILE, TRIALS_FILE, parse_table
from .input_files import read_input_text, read_json
from .outputs import RUN_MARKER
from .swap import (
    STAGE_DIR,
    SWAP_NAMES,
    recover_swap,
    remove_leftovers,
    stage_in,
    swap_pending,
)
from .swap import swap_in as swap_in_stage

__all__ = ["ERRORS_FILE", "REPORT_FILE", "POPULATION_FILE", "FIGURES_DIR", "FIGURES_PDF",
           "RESERVED_NAMES",
           "foreign_entries", "clear_fit_outputs", "check_fit_output", "check_subject_names",
           "figures_folder", "LOCK_FILE", "output_lock", "has_fit_outputs", "stage_folder",
           "swap_in", "replace_figures", "write_files_swapped", "FitFolder",
           "read_fit_folder", "cohort_fields", "recorded_cohort", "unquoted"]

#: Subjects that could not be fitted, with the reason.
ERRORS_FILE = "errors.csv"
#: The report of `pllsway report`.
REPORT_FILE = "report.html"
#: Folder of the report's figure files.
FIGURES_DIR = "figures"
#: Every figure of a report, a page each.
FIGURES_PDF = "figures.pdf"

#: Population estimates of a pooled fit (``pllsway fit --pool``).
POPULATION_FILE = "population.csv"

_TOP_FILES = (RUN_MARKER, TABLE_FILE, ERRORS_FILE, REPORT_FILE, POPULATION_FILE)

#: The lock a run holds on its output folder while it writes there (pid and host inside).
LOCK_FILE = ".pllsway.lock"

#: Names a subject may not have: its folder would be one of the fit's own files.
RESERVED_NAMES = _TOP_FILES + (FIGURES_DIR,)
_SUBJECT_FILES = (MODEL_FILE, TRIALS_FILE)
_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _tmp(p: Path) -> bool:
    """A temporary file or staging folder of a write (`pllsway.io.swap`), or the run's
    lock."""
    return (p.name.startswith(".") and p.name.endswith((".tmp", ".pllsway-new"))
            or p.name == LOCK_FILE or p.name in SWAP_NAMES)


def _own_subject(p: Path) -> bool:
    """A subject folder a fit wrote: model.json and trials.csv, or what an interrupted
    write left (temporary files, nothing)."""
    return (p.is_dir() and not p.is_symlink() and p.name not in RESERVED_NAMES
            and all(c.name in _SUBJECT_FILES and c.is_file() and not c.is_symlink() or _tmp(c)
                    for c in p.iterdir()))


def _own_figures(p: Path) -> bool:
    return (p.is_dir() and not p.is_symlink()
            and all(c.is_file() and not c.is_symlink() and c.suffix in _FIGURE_SUFFIXES
                    or _tmp(c) for c in p.iterdir()))


def foreign_entries(out) -> list:
    """Entries of `out` that a fit did not write (a folder without the run marker is
    someone else's altogether), sorted."""
    out = Path(out)
    if not out.is_dir():
        return []
    entries = sorted(out.iterdir())
    if [p for p in entries if not _tmp(p)] and not (out / RUN_MARKER).is_file():
        return entries
    return [p for p in entries if not _own(p)]


def _own(p: Path) -> bool:
    return (p.name in _TOP_FILES and p.is_file() and not p.is_symlink() or _tmp(p)
            or _own_subject(p) or p.name == FIGURES_DIR and _own_figures(p))


def clear_fit_outputs(out) -> None:
    """Remove what an earlier fit wrote in `out`: nothing in a folder without the run
    marker, nothing `foreign_entries` names, not the run marker itself."""
    out = Path(out)
    if not out.is_dir() or not (out / RUN_MARKER).is_file():
        return
    for p in out.iterdir():
        if p.name in (RUN_MARKER, LOCK_FILE) or not _own(p):
            continue
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink()


def check_subject_names(names) -> None:
    """Refuse subjects whose folder in a fit would be one of the fit's own files, whose
    row in table.csv would read as one of its summary rows (mean, std, n), or whose names
    differ only in their Unicode form ("José" composed and decomposed: two folders, rows
    that look alike)."""
    import unicodedata

    names = list(map(str, names))
    forms: dict = {}
    for n in names:
        forms.setdefault(unicodedata.normalize("NFC", n), []).append(n)
    twins = [v for v in forms.values() if len(v) > 1]
    if twins:
        raise PllswayInputError(f"subject folders {' and '.join(map(ascii, twins[0]))} are one "
                                f"name written in two Unicode forms (composed and decomposed "
                                f"accents); rename one")
    names = set(names)
    bad = sorted(names & set(RESERVED_NAMES))
    if bad:
        raise PllswayInputError(f"subject folder(s) {', '.join(bad)}: these names are the "
                                f"output folder's own files; rename the subject")
    check_table_subjects(names)


def figures_folder(out) -> Path:
    """out/figures, created; refused when it is a link or holds files a report did not
    write (a report replaces its figure files)."""
    folder = Path(out) / FIGURES_DIR
    if folder.is_symlink() or folder.exists() and not _own_figures(folder):
        raise PllswayInputError("holds files a report did not write, or is a link; move "
                                "them away (the report replaces its figure files)",
                                source=folder)
    folder.mkdir(exist_ok=True)
    return folder


def write_files_swapped(out, files: dict) -> None:
    """Write `files` ({name: bytes}) into the folder `out` as one: under its lock, through a
    stage swapped in (`pllsway.io.swap`), so that a reader finds all the earlier files or
    all the new ones, never some of each (an interrupted ``capture-map`` left a new CSV
    beside an old figure)."""
    out = Path(out)
    with output_lock(out):
        stage = stage_in(out)
        try:
            for name, data in files.items():
                atomic_write_bytes(stage / name, data)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
        swap_in_stage(out, [n for n in files if (out / n).is_file()])


def replace_figures(stage, folder) -> None:
    """Put the figures of `stage` (the one of `stage_folder(folder)`) in place of a report's
    earlier figure files in `folder` (none is left of a subject gone), as `swap_in` does."""
    folder = Path(folder)
    if Path(stage) != folder / STAGE_DIR:
        raise ValueError(f"{stage} is not the stage of {folder}")
    old = [p.name for p in folder.iterdir() if not _tmp(p) and p.is_file()
           and not p.is_symlink() and p.suffix in _FIGURE_SUFFIXES]
    swap_in_stage(folder, old)


def check_fit_output(out, cohort=None, *, force: bool = False) -> None:
    """Refuse an output folder that is, holds or lies in the cohort folder (when `cohort`
    is known), or that holds files a fit did not write (unless `force`).

    Raises
    ------
    PllswayInputError
        Naming the parameter ``out``.
    """
    out = Path(out).resolve()
    cohort = None if cohort is None else Path(cohort).resolve()
    if cohort is not None and (out == cohort or cohort in out.parents
                               or out in cohort.parents):
        raise PllswayInputError(
            f"out={out} is, holds or lies in the cohort folder {cohort}: the outputs would "
            f"mix with the inputs; choose a folder outside it (force does not allow this)",
            parameter="out")
    foreign = foreign_entries(out)
    if foreign and not force:
        names = ", ".join(p.name for p in foreign[:3]) + (" ..." if len(foreign) > 3 else "")
        raise PllswayInputError(
            f"out={out} holds files a fit did not write ({names}); choose another folder, "
            f"or pass `force` to write there (they are left alone)", parameter="out")


#: The largest process id a system gives (Linux's largest pid_max); a lock naming another
#: is broken, not held.
_PID_MAX = 4194304


def _start_time(pid: int) -> str | None:
    """When process `pid` started (Linux: field 22 of /proc/PID/stat, clock ticks since
    boot), or None where that cannot be read: with its pid it names the process, which a
    pid alone does not once the pid is reused."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii", errors="replace")
        return stat.rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _lock_content(lock: Path):
    """(pid, host, start time or None) that a lock file names, or None when it is not what
    `output_lock` writes (empty, broken, a pid no system gives)."""
    import json

    try:
        d = json.loads(lock.read_text(encoding="utf-8"))
        pid, host, started = d["pid"], d["host"], d.get("started")
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    if (type(pid) is not int or not 1 <= pid <= _PID_MAX or not isinstance(host, str)
            or started is not None and not isinstance(started, str)):
        return None
    return pid, host, started


def _holder(lock: Path):
    """(pid, host) of a lock's holder, or None when the lock is stale: its process is gone,
    its pid now names another process (started at another time), or the lock is broken and
    was left long ago."""
    import os
    import socket
    import time

    content = _lock_content(lock)
    if content is None:
        try:  # being written this instant, or left broken by a crash
            return (None, "?") if time.time() - lock.stat().st_mtime < 10 else None
        except OSError:
            return None
    pid, host, started = content
    if host != socket.gethostname():
        return pid, host  # another machine's: it cannot be checked from here
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        pass  # alive, another user's
    now = _start_time(pid)
    if started is not None and now is not None and now != started:
        return None  # the pid was reused: its run is gone
    return pid, host


#: The locks this process holds (their real paths).
_HELD: set = set()


@contextlib.contextmanager
def output_lock(out, parameter: str | None = "out"):
    """Hold `out` for one run: a lock file created exclusively (O_EXCL) with this
    process's pid and host, removed at the end. A lock whose process is gone is stale and
    taken over; a live one refuses the run (two runs would mix their files), its message
    naming `parameter` (None: the folder itself). Taken again by the process that holds
    it, it is held once more (the inner hold does nothing)."""
    import json
    import os
    import socket

    lock = Path(out) / LOCK_FILE
    key = os.path.realpath(lock)
    if key in _HELD:  # this process holds it already (a report reading its fit): reentrant
        yield lock
        return
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            holder = _holder(lock)
            if holder is not None:
                who = f"another pllsway run (pid {holder[0]} on {holder[1]})"
                if parameter is None:  # the folder is the argument itself: name it
                    raise PllswayInputError(
                        f"{who} is writing here; wait for it, or remove {LOCK_FILE} if it "
                        f"is gone", source=Path(out)) from None
                raise PllswayInputError(
                    f"{who} is writing into {parameter}={Path(out)}; wait for it, or "
                    f"remove {lock} if it is gone", parameter=parameter) from None
            lock.unlink(missing_ok=True)  # stale: its run ended without removing it
    else:  # pragma: no cover - a stale lock re-created between unlink and open
        raise PllswayInputError(f"out={Path(out)} is being locked by another run",
                                parameter="out")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                             "started": _start_time(os.getpid())}))
    _HELD.add(key)
    try:
        # what a killed run left: a swap is finished, a stage before its swap removed
        recover_swap(out)
        remove_leftovers(out)
        yield lock
    finally:
        _HELD.discard(key)
        lock.unlink(missing_ok=True)


def has_fit_outputs(out) -> bool:
    """Whether `out` holds results of an earlier fit (a table or a subject), which a new
    run must not lose should it fail."""
    out = Path(out)
    return out.is_dir() and ((out / TABLE_FILE).is_file() or any(
        _own_subject(p) and (p / MODEL_FILE).is_file() for p in out.iterdir()))


def stage_folder(out) -> Path:
    """An empty stage inside `out` for a run to write into (`pllsway.io.swap.stage_in`);
    `swap_in` puts its contents in place of the earlier results when the run succeeded."""
    return stage_in(out)


def swap_in(stage, out) -> None:
    """Replace what an earlier fit wrote in `out` by the contents of `stage` (the one of
    `stage_folder`), leaving foreign files alone, so that `out` holds the earlier or the new
    results whole at every moment a reader looks (`pllsway.io.swap`)."""
    stage, out = Path(stage), Path(out)
    if stage != out / STAGE_DIR:
        raise ValueError(f"{stage} is not the stage of {out}")
    entries = list(out.iterdir()) if (out / RUN_MARKER).is_file() else []
    replaced = [p.name for p in entries if p.name == RUN_MARKER
                or p.name not in (LOCK_FILE, *SWAP_NAMES) and not _tmp(p) and _own(p)]
    merge = [p.name for p in entries if p.is_dir() and not p.is_symlink() and not _own(p)
             and (stage / p.name).is_dir()]
    swap_in_stage(out, replaced, last=RUN_MARKER, merge=merge)


@dataclass(frozen=True)
class FitFolder:
    """What the output folder of a fit holds at the top, read (`read_fit_folder`).

    Attributes
    ----------
    path : Path
    table_text : str
        The text of table.csv.
    subjects : list of str
        The subject ids of table.csv, in its order (each has a folder of that name).
    failures : list of dict
        errors.csv's rows: ``{"subject", "kind", "error"}``.
    run : dict
        The run marker (empty when it is missing or unreadable: provenance only).
    cohort : Path or None
        The cohort folder the run marker names, when it exists here.
    read_options : dict
        How the run read its records: `read_subject`'s ``max_gap_s`` and
        ``drop_bad_trials``, when the run marker says.
    """

    path: Path
    table_text: str
    subjects: list
    failures: list = field(default_factory=list)
    run: dict = field(default_factory=dict)
    cohort: Path | None = None
    read_options: dict = field(default_factory=dict)


def unquoted(cell: str) -> str:
    """A text cell of table.csv as it was before `pllsway.io.outputs.csv_text` prefixed it
    with a quote (a name a spreadsheet would run as a formula: "=SUM")."""
    return cell[1:] if cell.startswith("'") else cell


def _fit_of(folder: Path) -> bool:
    """Whether `folder` holds a subject's fit: a model.json naming it (a folder of the
    user's with a model.json of their own is not one)."""
    try:
        d = read_json(folder / MODEL_FILE)
    except PllswayInputError:
        return False
    return isinstance(d, dict) and d.get("subject") == folder.name


def _check_table_names(out: Path, names: list) -> None:
    """table.csv as a fit writes it: each subject once, a row for each subject folder that
    holds a fit (a deleted row dropped the subject silently, a duplicated one was read)."""
    seen: set = set()
    for name in names:
        if name in seen:
            raise PllswayInputError(f"subject {name!r} has two rows (edited by hand?); "
                                    f"rerun pllsway fit, or remove the copy",
                                    source=out / TABLE_FILE, field="subject")
        seen.add(name)
    rowless = sorted(p.name for p in out.iterdir() if p.name not in seen and _own_subject(p)
                     and _fit_of(p))
    if rowless:
        raise PllswayInputError(f"no row for subject(s) {', '.join(rowless)}, whose folder "
                                f"holds a fit (edited by hand?); rerun pllsway fit, or "
                                f"restore the row", source=out / TABLE_FILE, field="subject")


def _finish_swap(out: Path) -> None:
    """Finish the swap a killed run left in `out` before it is read (the new results are
    whole in its stage), under the folder's lock."""
    if not swap_pending(out):
        return
    try:
        with output_lock(out, parameter=None):
            pass  # taking the lock finishes the swap
    except OSError as exc:
        raise PllswayInputError(
            f"an interrupted run left its new results half in place, and the folder cannot "
            f"be written to finish it ({exc.strerror or exc}); read it where it can be "
            f"written, or run the fit again", source=out) from None


def read_fit_folder(out) -> FitFolder:
    """Read the top of a fit's output folder: table.csv, errors.csv and the run marker.

    Raises
    ------
    PllswayInputError
        When there is no table.csv (not the output of a fit) or it cannot be read.
    """
    out = Path(out)
    _finish_swap(out)
    if not (out / TABLE_FILE).is_file():
        if _run_marker(out).get("status") == "running":  # a first run, killed
            raise PllswayInputError(
                "no table.csv yet: the fit that writes here was interrupted before it "
                "ended; finish it by running the same fit with `resume`, which fits only "
                "the subjects still missing", source=out)
        raise PllswayInputError("no table.csv: not the output folder of a pllsway fit",
                                source=out)
    table_txt = read_input_text(out / TABLE_FILE)
    names = [unquoted(s) for s in parse_table(table_txt)["subject"] if s not in SUMMARY_ROWS]
    _check_table_names(out, names)
    run = _run_marker(out)
    r = run.get("read_options")
    read = {k: r[k] for k in ("max_gap_s", "drop_bad_trials", "despike") if k in r} \
        if isinstance(r, dict) else {}
    failures = []
    if (out / ERRORS_FILE).is_file():
        with open(out / ERRORS_FILE, newline="", encoding="utf-8") as fh:
            failures = [dict(row) for row in csv.DictReader(fh)]
    return FitFolder(path=out, table_text=table_txt,
                     subjects=names,
                     failures=failures, run=run, cohort=recorded_cohort(out, run),
                     read_options=read)


def cohort_fields(cohort, out) -> dict:
    """The run marker's fields that name the cohort folder: ``cohort``, its absolute path,
    and ``cohort_from_fit``, the path from the fit folder `out`, so that a fit folder moved
    with its cohort (or read from another working folder) still finds it."""
    if cohort is None:
        return {"cohort": None}
    cohort = Path(cohort).absolute()
    try:
        rel = os.path.relpath(cohort, Path(out).absolute())
    except ValueError:  # another drive (Windows): no relative path
        rel = None
    return {"cohort": str(cohort), "cohort_from_fit": rel}


def recorded_cohort(out, run: dict) -> Path | None:
    """The cohort folder the run marker names, found from the fit folder `out` (its
    ``cohort_from_fit``), else at its absolute path; None when neither is a folder."""
    for key, base in (("cohort_from_fit", Path(out)), ("cohort", None)):
        c = run.get(key)
        if isinstance(c, str) and c:
            p = Path(c) if base is None else Path(os.path.normpath(base / c))
            if p.is_dir():
                return p
    return None


def _run_marker(out: Path) -> dict:
    """The run marker's contents; {} when it is missing or unreadable (provenance only)."""
    if not (out / RUN_MARKER).is_file():
        return {}
    try:
        run = read_json(out / RUN_MARKER)
    except PllswayInputError:
        return {}
    return run if isinstance(run, dict) else {}
