"""Deterministic JSON and CSV text, the output folder and its run marker.

Every file pllsway writes goes through here, atomically (temporary name, then rename).
JSON has a fixed key order, two-space indentation and no NaN (undetermined values are
``null``); CSV cells use a fixed float format, ``true``/``false`` for booleans and an empty
cell for an undetermined value, so the same inputs give byte-identical files. Text cells
that a spreadsheet would run as a formula (starting with = + - @) are prefixed with a
single quote.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import PllswayInputError
from .atomic import atomic_write_text

__all__ = ["write_json", "write_csv", "prepare_output_dir", "check_output_file", "json_text",
           "check_subject_id",
           "csv_text", "array_csv_text", "write_run_marker", "RUN_MARKER",
           "SIGNAL_FLOAT_FORMAT"]

#: File that marks a folder as written by pllsway (it may then be overwritten).
RUN_MARKER = "pllsway-run.json"
#: Float format of result tables (trials.csv, table.csv): 10 significant digits.
TABLE_FLOAT_FORMAT = "{:.10g}"
#: Float format of signals (cohort CSV files): 9 significant digits.
SIGNAL_FLOAT_FORMAT = "{:.9g}"


def _clean(obj):
    """Replace NaN/Inf by None, tuples by lists, numpy scalars by Python ones."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def json_text(obj) -> str:
    """Deterministic JSON text (key order as given, no NaN)."""
    return json.dumps(_clean(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_json(path, obj) -> None:
    """Write `obj` as deterministic JSON, atomically."""
    atomic_write_text(path, json_text(obj))


def _cell(v, float_format: str) -> str:
    if type(v) is float:  # the common case first: signals and tables are mostly floats
        return float_format.format(v) if math.isfinite(v) else ""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, float) or hasattr(v, "dtype"):
        v = float(v)
        return "" if not math.isfinite(v) else float_format.format(v)
    s = str(v)
    return "'" + s if s[:1] in _FORMULA_STARTS else s


def csv_text(rows, columns, *, float_format: str = TABLE_FLOAT_FORMAT) -> str:
    """CSV text of rows (dicts, or sequences in column order) in the given column order.

    Lines end in "\n"; a cell holding a line break of either kind (CR included, which
    Python's csv module leaves unquoted with a "\n" terminator) is quoted, so no text from
    an input can split a row.
    """
    buf = io.StringIO()
    # "\r\n" as the terminator makes the writer quote any cell with a CR or LF; each row's
    # own terminator is then written as "\n"
    writer = csv.writer(buf, lineterminator="\r\n")
    out = []
    for cells in [columns] + [[r.get(c) for c in columns] if isinstance(r, dict) else r
                              for r in rows]:
        buf.seek(0)
        buf.truncate()
        writer.writerow([_cell(v, float_format) if cells is not columns else v
                         for v in cells])
        out.append(buf.getvalue()[:-2])
    return "\n".join(out) + "\n"


def array_csv_text(columns: dict, *, float_format: str = TABLE_FLOAT_FORMAT) -> str:
    """CSV text of equal-length numeric arrays, one column each, cells as in `csv_text`.

    Numbers never need CSV quoting, so the lines are joined directly (a cohort's signals are
    millions of cells).
    """
    names = list(columns)
    arr = np.column_stack([np.asarray(columns[c], float) for c in names])
    head = csv_text([], names)
    spec = _PERCENT_SPEC.fullmatch(float_format)
    if spec and arr.size and np.isfinite(arr).all():
        # one C-level %-format of every cell: the same text as str.format's spec (both
        # are Python's float formatting), about three times faster than a cell at a time
        row = ",".join(["%" + spec[1]] * arr.shape[1]) + "\n"
        return head + (row * arr.shape[0]) % tuple(arr.ravel().tolist())
    lines = [head.rstrip("\n")]
    lines += [",".join([_cell(v, float_format) for v in row]) for row in arr.tolist()]
    return "\n".join(lines) + "\n"


#: A float format such as "{:.9g}" that has the same meaning as a %-format ("%.9g").
_PERCENT_SPEC = re.compile(r"\{:(\.\d+[eEfFgG])\}")


def write_csv(path, rows, columns) -> None:
    """Write dict rows as CSV, atomically."""
    atomic_write_text(path, csv_text(rows, columns))


def write_run_marker(folder, command: str, **fields) -> None:
    """Write the run marker: pllsway's version, the command, then `fields` (provenance)."""
    write_json(Path(folder) / RUN_MARKER, {"pllsway_version": __version__, "command": command,
                                           **fields})


#: First characters that make a spreadsheet run a cell as a formula (OWASP: = + - @, tab,
#: carriage return); such text cells get a leading single quote.
_FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")

_SUBJECT_ID = re.compile(r"^[A-Za-z0-9_=+@-][A-Za-z0-9_.=+@-]*$")


def check_subject_id(subject: str, *, source=None, field="subject",
                     parameter: str | None = None) -> str:
    """A subject id that is a plain folder name: no path separator, no '..', no leading dot.

    Formula characters (= + - @) are allowed in the name; they are neutralised in CSV.
    """
    s = str(subject)
    if not _SUBJECT_ID.match(s) or ".." in s or len(s) > 100:
        raise PllswayInputError(
            f"subject id {s!r} must be a plain name (letters, digits, _ . - = + @; no path "
            f"separators or '..'; at most 100 characters)", source=source, field=field,
            parameter=parameter)
    return s


def check_output_file(path, *, inputs=()) -> Path:
    """`path` when a result file may be written there, else one error naming it.

    A result file replaces only a regular file (or nothing): not a folder, a device
    (``/dev/null`` was renamed over) or a pipe, and never one of the command's own
    `inputs` (``simulate -o model.json`` replaced the model with its CSV).

    Parameters
    ----------
    path : path-like
        Where the result goes.
    inputs : iterable of (path-like, str)
        The command's input files and the option that names each, for the message.
    """
    path = Path(path)
    if os.path.lexists(path) and not path.is_symlink() and not path.is_file():
        raise PllswayInputError("output path exists and is not a regular file (a folder, "
                                "a device or a pipe); choose a file name", source=path)
    for other, option in inputs:
        try:
            same = os.path.exists(path) and os.path.samefile(path, other)
        except OSError:
            same = False
        if same:
            raise PllswayInputError(f"output path is the input {option}: writing it would "
                                    f"destroy the input; choose another name", source=path)
    return path


def prepare_output_dir(path, *, force: bool = False) -> Path:
    """Create the output folder, refusing a non-empty folder pllsway did not write.

    Raises
    ------
    PllswayInputError
        If `path` is a file, or a non-empty folder without pllsway's run marker and
        `force` is False.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise PllswayInputError("output path exists and is not a folder", source=path)
    if path.is_dir() and any(path.iterdir()) and not (path / RUN_MARKER).exists() and not force:
        raise PllswayInputError(
            "output folder exists and holds other files; choose another `out` or pass `force`",
            source=path)
    path.mkdir(parents=True, exist_ok=True)
    return path
