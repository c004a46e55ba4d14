"""The output folder of a fit: which files in it pllsway wrote, and clearing them.

A fit folder holds the run marker, table.csv, errors.csv, report.html, figures/ and one
folder per subject with model.json and trials.csv. A fresh fit clears these first, so that
no subject of an earlier fit is left beside the new ones (the report would show it); any
other file is someone else's, and a fit refuses such a folder unless told to write there
anyway (``force``), and then leaves those files alone.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from ..errors import PllswayInputError
from .fit_files import MODEL_FILE, TABLE_FILE, TRIALS_FILE
from .outputs import RUN_MARKER

__all__ = ["ERRORS_FILE", "REPORT_FILE", "FIGURES_DIR", "FIGURES_PDF", "foreign_entries",
           "clear_fit_outputs", "check_fit_output"]

#: Subjects that could not be fitted, with the reason.
ERRORS_FILE = "errors.csv"
#: The report of `pllsway report`.
REPORT_FILE = "report.html"
#: Folder of the report's figure files.
FIGURES_DIR = "figures"
#: Every figure of a report, a page each.
FIGURES_PDF = "figures.pdf"

_TOP_FILES = (RUN_MARKER, TABLE_FILE, ERRORS_FILE, REPORT_FILE)
_SUBJECT_FILES = (MODEL_FILE, TRIALS_FILE)
_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _tmp(p: Path) -> bool:
    return p.name.startswith(".") and p.name.endswith(".tmp")


def _own_subject(p: Path) -> bool:
    return (p.is_dir() and not p.is_symlink() and (p / MODEL_FILE).is_file()
            and all(c.name in _SUBJECT_FILES or _tmp(c) for c in p.iterdir()))


def _own_figures(p: Path) -> bool:
    return (p.is_dir() and not p.is_symlink()
            and all(c.is_file() and c.suffix in _FIGURE_SUFFIXES or _tmp(c)
                    for c in p.iterdir()))


def foreign_entries(out) -> list:
    """Entries of `out` that a fit did not write (a folder without the run marker is
    someone else's altogether), sorted."""
    out = Path(out)
    if not out.is_dir():
        return []
    entries = sorted(out.iterdir())
    if entries and not (out / RUN_MARKER).is_file():
        return entries
    return [p for p in entries
            if not (p.name in _TOP_FILES and p.is_file() or _tmp(p) or _own_subject(p)
                    or p.name == FIGURES_DIR and _own_figures(p))]


def clear_fit_outputs(out) -> None:
    """Remove what an earlier fit wrote in `out` (not the run marker; nothing foreign)."""
    out = Path(out)
    if not out.is_dir():
        return
    for p in out.iterdir():
        if p.name in _TOP_FILES[1:] and p.is_file() or _tmp(p):
            p.unlink()
        elif _own_subject(p) or p.name == FIGURES_DIR and _own_figures(p):
            shutil.rmtree(p)


def check_fit_output(out, cohort, *, force: bool = False) -> None:
    """Refuse an output folder that is, holds or lies in the cohort folder, or that holds
    files a fit did not write (unless `force`).

    Raises
    ------
    PllswayInputError
        Naming the parameter ``out``.
    """
    out, cohort = Path(out).resolve(), Path(cohort).resolve()
    if out == cohort or cohort in out.parents or out in cohort.parents:
        raise PllswayInputError(
            f"out={out} is, holds or lies in the cohort folder {cohort}: the outputs would "
            f"mix with the inputs; choose a folder outside it (force does not allow this)",
            parameter="out")
    foreign = foreign_entries(out)
    if foreign and not force:
        names = ", ".join(p.name for p in foreign[:3]) + (" ..." if len(foreign) > 3 else "")
        raise PllswayInputError(
            f"out={out} holds files a fit did not write ({names}); choose another folder, "
            f"or pass force to write there (they are left alone)", parameter="out")
