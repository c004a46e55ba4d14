"""The files of a fit: each subject's model.json and trials.csv, and the cohort's table.csv.

Written deterministically and atomically through `pllsway.io.outputs`; the columns are the
results' own (`pllsway.fit.subject.SubjectFit`, `pllsway.study.table`), documented in
docs/conventions.md.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import PllswayInputError
from ..model.pll import PLLModel
from ..study.table import MARK_COLUMNS, table_columns
from .outputs import write_csv, write_json

__all__ = ["write_subject_fit", "write_table", "read_table", "read_model_json", "TABLE_FILE"]

#: Table I of a cohort fit.
TABLE_FILE = "table.csv"


def write_subject_fit(out, fit, inputs: dict | None = None) -> dict:
    """Write ``out/<subject>/model.json`` and ``trials.csv`` of one `SubjectFit`.

    Parameters
    ----------
    out : path
        The fit's output folder.
    fit : SubjectFit
    inputs : dict, optional
        sha256 of the input files by name, recorded in model.json as ``inputs`` (what a
        resumed run compares).

    Returns
    -------
    dict
        The contents of the model.json written.
    """
    sub = Path(out) / fit.subject
    model = fit.to_dict()
    if inputs is not None:
        model["inputs"] = inputs
    write_json(sub / "model.json", model)
    write_csv(sub / "trials.csv", fit.trial_rows(), fit.trial_columns)
    return model


def write_table(out, rows) -> None:
    """Write ``out/table.csv``: Table I rows (subjects, then mean and std)."""
    write_csv(Path(out) / TABLE_FILE, rows, table_columns(rows))


def read_table(path) -> list:
    """table.csv's rows as `pllsway.study.table.table_with_summary` gives them: numbers as
    floats (empty: NaN), the subject and the marks (`MARK_COLUMNS`) as text."""
    import csv

    def cell(col, text):
        if col == "subject" or col in MARK_COLUMNS:
            return text
        return float(text) if text != "" else float("nan")

    with open(path, newline="", encoding="utf-8") as fh:
        return [{k: cell(k, v) for k, v in row.items()} for row in csv.DictReader(fh)]


def read_model_json(path) -> tuple[dict, PLLModel]:
    """Read a model.json: (its dictionary, the PLLModel), or one clear PllswayInputError."""
    path = Path(path)
    if not path.is_file():
        raise PllswayInputError("file not found", source=path)
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise PllswayInputError(f"invalid JSON ({exc})", source=path) from None
    return d, PLLModel.from_dict(d, source=str(path))

