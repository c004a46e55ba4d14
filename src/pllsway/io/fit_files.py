"""The files of a fit: each subject's model.json and trials.csv, and the cohort's table.csv.

Written deterministically and atomically through `pllsway.io.outputs`; the columns are the
results' own (`pllsway.fit.subject.SubjectEstimate`, `pllsway.study.table`), documented in
docs/conventions.md.
"""

from __future__ import annotations

import json
from pathlib import Path

from .._checks import check_fs
from ..errors import PllswayInputError
from ..fit.data import IDENTITY_KEYS
from ..model.pll import PLLModel
from ..study.table import MARK_COLUMNS, table_columns
from .atomic import atomic_write_text
from .input_files import parse_json, read_input_text, read_json
from .outputs import csv_text, json_text

__all__ = ["write_subject_fit", "write_table", "read_table", "read_model_json", "TABLE_FILE",
           "MODEL_FILE", "TRIALS_FILE", "subject_fit_texts", "table_text", "write_fit_texts",
           "parse_trials", "parse_table", "read_subject_fit_texts"]

#: Table I of a cohort fit.
TABLE_FILE = "table.csv"
#: A subject's model, measures and warnings.
MODEL_FILE = "model.json"
#: A subject's trials, one row each.
TRIALS_FILE = "trials.csv"


def subject_fit_texts(fit, inputs: dict | None = None, extra: dict | None = None) -> dict:
    """The text of ``model.json`` and ``trials.csv`` of one `SubjectEstimate`, by file name.

    These are the bytes a fit writes (`write_subject_fit`); the results of the Python API
    (`pllsway.app.results`) are read from the same text, so what a script sees is what the
    files hold.
    """
    model = fit.to_dict()
    model.update(extra or {})  # what the application adds (``design_precision``)
    if inputs is not None:
        model["inputs"] = inputs
    return {MODEL_FILE: json_text(model),
            TRIALS_FILE: csv_text(fit.trial_rows(), fit.trial_columns)}


def write_fit_texts(folder, texts: dict) -> None:
    """Write file texts (`subject_fit_texts`, `table_text`) into `folder`, atomically."""
    for name, text in texts.items():
        atomic_write_text(Path(folder) / name, text)


def write_subject_fit(out, fit, inputs: dict | None = None, extra: dict | None = None) -> dict:
    """Write ``out/<subject>/model.json`` and ``trials.csv`` of one `SubjectEstimate`.

    Parameters
    ----------
    out : path
        The fit's output folder.
    fit : SubjectEstimate
    inputs : dict, optional
        sha256 of the input files by name, recorded in model.json as ``inputs`` (what a
        resumed run compares).

    Returns
    -------
    dict
        The contents of the model.json written.
    """
    texts = subject_fit_texts(fit, inputs, extra)
    write_fit_texts(Path(out) / fit.subject, texts)
    return json.loads(texts[MODEL_FILE])


def table_text(rows) -> str:
    """The text of table.csv: Table I rows (subjects, then mean, std and n)."""
    return csv_text(rows, table_columns(rows))


def write_table(out, rows) -> None:
    """Write ``out/table.csv``: Table I rows (subjects, then mean, std and n)."""
    atomic_write_text(Path(out) / TABLE_FILE, table_text(rows))


def _frame(source, text_columns):
    """A DataFrame of a CSV file or text: every cell read as text, then numbers parsed.

    Text columns stay text (an empty cell is ""); "true"/"false" columns become bool; every
    other column becomes float (an empty cell, an undetermined value, is NaN).
    """
    import io

    import pandas as pd

    buf = io.StringIO(source) if isinstance(source, str) else source
    df = pd.read_csv(buf, dtype=str, keep_default_na=False)
    for col in df.columns:
        if col in text_columns:
            continue
        cells = df[col]
        if len(cells) and cells.isin(["true", "false"]).all():
            df[col] = cells == "true"
        else:
            df[col] = [float(c) if c != "" else float("nan") for c in cells]
    return df


def parse_trials(source):
    """trials.csv (a path, or its text) as a DataFrame: one row per trial, units in the
    column names (docs/data-dictionary.md)."""
    if not isinstance(source, str):
        source = Path(source).read_text(encoding="utf-8")
    return _frame(source, ("trial", *IDENTITY_KEYS))


def parse_table(source):
    """table.csv (a path, or its text) as a DataFrame: subjects, then mean, std and n."""
    if not isinstance(source, str):
        source = Path(source).read_text(encoding="utf-8")
    return _frame(source, ("subject",) + MARK_COLUMNS)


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
    d = read_json(path)
    if not isinstance(d, dict):
        raise PllswayInputError("is not a model (a JSON object)", source=path)
    return d, PLLModel.from_dict(d, source=str(path))


def read_subject_fit_texts(folder) -> dict:
    """The text of a subject's model.json and trials.csv, by file name, checked.

    Parameters
    ----------
    folder : path-like
        A subject's folder in the output of a fit.

    Raises
    ------
    PllswayInputError
        Naming the file, when one is missing, unreadable, not a JSON object, not a model
        (`PLLModel.check_record`) or a table that cannot be parsed.
    """
    folder = Path(folder)
    texts = {name: read_input_text(folder / name) for name in (MODEL_FILE, TRIALS_FILE)}
    record = parse_json(texts[MODEL_FILE], source=folder / MODEL_FILE)
    if not isinstance(record, dict):
        raise PllswayInputError("not a pllsway fit (not a JSON object)",
                                source=folder / MODEL_FILE)
    PLLModel.check_record(record, source=str(folder / MODEL_FILE))
    if record.get("fs_hz") is not None:  # the figures simulate at this rate
        check_fs(record["fs_hz"], source=folder / MODEL_FILE, field="fs_hz")
    try:
        trials = parse_trials(texts[TRIALS_FILE])
    except ValueError as exc:
        raise PllswayInputError(f"not a pllsway fit ({exc})",
                                source=folder / TRIALS_FILE) from None
    _check_trials_frame(trials, folder / TRIALS_FILE)
    return texts


#: Columns of trials.csv that the figures and the report read (docs/data-dictionary.md).
_NEEDED_TRIAL_COLUMNS = ("trial", "f_platform_hz", "locked", "theta_deg", "B_mm")


def _check_trials_frame(trials, path: Path) -> None:
    """A trials.csv as a fit writes it: the columns read later, `locked` true or false, a
    platform amplitude in mm or deg (a hand-edited file gave a KeyError in the report)."""
    missing = [c for c in _NEEDED_TRIAL_COLUMNS if c not in trials.columns]
    if missing:
        raise PllswayInputError(f"not a pllsway fit: no column {', '.join(missing)}",
                                source=path, field=missing[0])
    if len(trials) and trials["locked"].dtype != bool:
        raise PllswayInputError("must be true or false in every row", source=path,
                                field="locked")
    if not {"A_platform_mm", "A_platform_deg"} & set(trials.columns):
        raise PllswayInputError("not a pllsway fit: no column A_platform_mm or "
                                "A_platform_deg", source=path, field="A_platform_mm")
