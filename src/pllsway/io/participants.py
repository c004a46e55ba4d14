"""Who is who: a subject folder's participant, condition and group, and the cohort's
participants table.

A subject folder is one participant in one condition (docs/input-format.md). Its
``subject.toml`` may say ``participant`` (default: the folder name), ``condition`` and
``group``; a cohort-level ``participants.csv`` (or ``participants.tsv``, the BIDS
convention) holds one row per participant: ``participant``, optional ``group`` and any
covariates (age, a questionnaire score, ...). ``n/a`` or an empty cell is a missing value;
a cell that reads as a number is a number.
"""

from __future__ import annotations

import io as _io
import math
import os
from pathlib import Path

from ..errors import PllswayInputError
from ..fit.data import IDENTITY_KEYS
from .input_files import check_stays_inside, read_input_text

__all__ = ["PARTICIPANTS_FILES", "IDENTITY_KEYS", "read_participants", "participants_file",
           "subject_identity"]

#: Names of the cohort's participants table (one may be present).
PARTICIPANTS_FILES = ("participants.csv", "participants.tsv")

_MISSING = {"", "n/a", "na", "nan"}


def participants_file(cohort) -> Path | None:
    """The cohort folder's participants table, or None; refuses two of them."""
    cohort = Path(cohort)
    found = [cohort / n for n in PARTICIPANTS_FILES if os.path.lexists(cohort / n)]
    if len(found) > 1:
        raise PllswayInputError("both participants.csv and participants.tsv are present; "
                                "keep one", source=cohort)
    if found:
        check_stays_inside(found[0], cohort)
    return found[0] if found else None


def _cell(v):
    """A participants cell: None (missing), a float, or the text."""
    text = str(v).strip()
    if text.lower() in _MISSING:
        return None
    try:
        x = float(text)
    except ValueError:
        return text
    return x if math.isfinite(x) else None


def read_participants(path) -> dict:
    """The participants table at `path`: {participant: {column: value}} (module docstring).

    Raises
    ------
    PllswayInputError
        Naming the file, the column and the row: no ``participant`` column, a participant
        missing or listed twice.
    """
    import pandas as pd

    path = Path(path)
    text = read_input_text(path)
    sep = "\t" if path.suffix == ".tsv" else ","
    try:
        df = pd.read_csv(_io.StringIO(text), sep=sep, dtype=str, keep_default_na=False,
                         skipinitialspace=True)
    except (ValueError, pd.errors.ParserError) as exc:
        raise PllswayInputError(f"not a participants table: {exc}", source=path) from None
    df.columns = [str(c).strip() for c in df.columns]
    if "participant" not in df.columns and "participant_id" in df.columns:
        df = df.rename(columns={"participant_id": "participant"})  # BIDS's name
    if "participant" not in df.columns:
        raise PllswayInputError(f"needs a participant column (has "
                                f"{', '.join(df.columns) or 'none'})", source=path,
                                field="participant")
    if len(set(df.columns)) != len(df.columns):
        raise PllswayInputError("a column is named twice", source=path)
    out: dict = {}
    for row, rec in enumerate(df.to_dict("records"), start=2):
        who = str(rec.pop("participant")).strip()
        if not who or who.lower() in _MISSING:
            raise PllswayInputError(f"line {row}: no participant", source=path,
                                    field="participant")
        if who in out:
            raise PllswayInputError(f"line {row}: participant {who!r} is listed twice",
                                    source=path, field="participant")
        out[who] = {k: _cell(v) for k, v in rec.items()}
        if out[who].get("group") is not None:
            out[who]["group"] = str(rec["group"]).strip()  # a group named 1 stays "1"
    return out


def _text(meta: dict, key: str, source) -> str | None:
    v = meta.get(key)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (str, int)):
        raise PllswayInputError(f"must be text (got {v!r})", source=source, field=key)
    v = str(v).strip()
    return v or None


def subject_identity(subject: str, meta: dict, participants: dict | None, *,
                     source=None, table=None) -> tuple[dict, dict]:
    """(identity, covariates) of a subject folder.

    Parameters
    ----------
    subject : str
        The folder name (the participant when subject.toml names none).
    meta : dict
        subject.toml's contents.
    participants : dict or None
        `read_participants` of the cohort's table.
    source, table : path-like, optional
        subject.toml and the participants table, named in errors.

    Returns
    -------
    identity : dict
        ``participant``, ``condition`` and ``group`` (None where nothing says).
    covariates : dict
        The participant's other columns of the participants table.
    """
    identity = {k: _text(meta, k, source) for k in IDENTITY_KEYS}
    identity["participant"] = identity["participant"] or subject
    row = dict((participants or {}).get(identity["participant"], {}))
    listed = row.pop("group", None)
    if identity["group"] is None:
        identity["group"] = listed
    elif listed is not None and listed != identity["group"]:
        raise PllswayInputError(f"group {identity['group']!r} disagrees with {table} "
                                f"(group {listed!r} for participant "
                                f"{identity['participant']!r})", source=source, field="group")
    return identity, row
