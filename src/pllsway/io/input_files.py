"""Checks every input file passes before it is opened (a regular file, of a size a record
can take), and the readers of the structured text files pllsway reads (JSON, TOML).

Opening a pipe (FIFO) blocks until something writes to it, and a device or a huge sparse
file would be read without end; so a file is looked at (``os.stat``) before it is opened,
and refused with one line naming it when it is not a regular file or is larger than
`max_input_bytes`. The limit is 1 GiB by default: a 120 s trial at 1 kHz with a dozen
columns is under 20 MB, and reading 1 GiB of text takes about a minute and several GiB
of memory. ``PLLSWAY_MAX_INPUT_BYTES`` raises (or lowers) it.

JSON and TOML are read as UTF-8 (whatever the locale), and what the parsers refuse or
cannot take (text that is not UTF-8, nesting deeper than Python's recursion allows, a
whole number of more than 4300 digits) is one `PllswayInputError` naming the file.
"""

from __future__ import annotations

import errno
import json
import os
import stat
import tomllib
from pathlib import Path

from ..errors import PllswayInputError, first_line

__all__ = ["check_input_file", "max_input_bytes", "MAX_INPUT_BYTES_ENV",
           "DEFAULT_MAX_INPUT_BYTES", "check_declared_size", "read_input_text", "read_json",
           "parse_json", "read_toml", "check_name_is_text", "check_stays_inside",
           "check_folder"]

#: Environment variable that sets the largest input file, bytes.
MAX_INPUT_BYTES_ENV = "PLLSWAY_MAX_INPUT_BYTES"
#: The largest input file by default, bytes (1 GiB).
DEFAULT_MAX_INPUT_BYTES = 1 << 30


def max_input_bytes() -> int:
    """The largest input file pllsway reads, bytes (`MAX_INPUT_BYTES_ENV` or the default)."""
    raw = os.environ.get(MAX_INPUT_BYTES_ENV)
    if raw is None:
        return DEFAULT_MAX_INPUT_BYTES
    try:
        value = int(raw)
    except ValueError:
        value = 0
    if value <= 0:
        raise PllswayInputError(f"{MAX_INPUT_BYTES_ENV}={raw!r} must be a positive whole "
                                f"number of bytes")
    return value


def check_input_file(path) -> Path:
    """`path` when it is a regular file no larger than `max_input_bytes`.

    Raises
    ------
    PllswayInputError
        "file not found", "is a folder", "is not a regular file" or "is N bytes, more
        than ...", with the path.
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise PllswayInputError("file not found" if not path.is_symlink() else
                                "is a link to nothing", source=path) from None
    except OSError as exc:
        raise PllswayInputError(f"cannot be read ({exc.strerror})", source=path) from None
    if stat.S_ISDIR(st.st_mode):
        raise PllswayInputError("is a folder, not a file", source=path)
    if not stat.S_ISREG(st.st_mode):
        raise PllswayInputError("is not a regular file (a pipe, socket or device); pllsway "
                                "reads files only", source=path)
    limit = max_input_bytes()
    if st.st_size > limit:
        raise PllswayInputError(f"is {st.st_size} bytes, more than the {limit} bytes an input "
                                f"file may take (set {MAX_INPUT_BYTES_ENV} to raise the limit)",
                                source=path)
    return path


def check_name_is_text(path) -> None:
    """Refuse a file or folder whose name is not UTF-8 text (bytes written by another
    encoding, kept by Python as lone surrogates): such a name becomes a subject id or a
    trial name in model.json and table.csv, and could not be read back as the same name.
    """
    name = Path(path).name
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        shown = name.encode("utf-8", errors="backslashreplace").decode("ascii", "replace")
        raise PllswayInputError(f"the name '{shown}' is not UTF-8 text; rename it",
                                source=path) from None


def check_stays_inside(path, *folders) -> None:
    """Refuse a file that is (or passes through) a link leading out of every one of
    `folders`: a cohort's files are read only from the cohort, so a link to a file
    elsewhere on the machine (``trial_1.csv -> /etc/passwd``) is never read, and no line
    of it reaches a message or errors.csv. A subject folder that is itself a link is
    allowed: its files resolve inside it."""
    real = Path(os.path.realpath(path))
    for folder in folders:
        root = Path(os.path.realpath(folder))
        if real == root or root in real.parents:
            return
    raise PllswayInputError("is a link that leads out of its subject folder and cohort; "
                            "copy the file in instead", source=path)


def check_folder(path, what: str = "folder") -> Path:
    """`path` when it is a folder, else one error saying what it is instead (missing, a
    link to nothing, a link loop, a file)."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise PllswayInputError(f"{what} not found" if not path.is_symlink() else
                                f"{what} is a link to nothing", source=path) from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise PllswayInputError(f"{what} is a link loop (it leads back to itself)",
                                    source=path) from None
        raise PllswayInputError(f"{what} cannot be read ({exc.strerror})", source=path) from None
    if not stat.S_ISDIR(st.st_mode):
        raise PllswayInputError(f"{what} is a file, not a folder", source=path)
    return path


def check_declared_size(shape, *, source, field=None, limit: int | None = None) -> None:
    """Refuse an array whose declared shape would take more than `max_input_bytes` as
    float64, before it is read (a small compressed or HDF5 file can declare billions of
    values: a 117 kB file asked for 15 GiB).

    Parameters
    ----------
    shape : tuple of int
        The shape the file declares.
    source, field : str
        The file and the variable, named in the message.
    limit : int, optional
        Bytes (default `max_input_bytes`; a child process is given its parent's).
    """
    n = 1
    for k in shape:
        n *= int(k)
    limit = max_input_bytes() if limit is None else limit
    if 8 * n > limit:
        raise PllswayInputError(
            f"declares {n} values ({8 * n} bytes as float64), more than the {limit} bytes an "
            f"input may take (set {MAX_INPUT_BYTES_ENV} to raise the limit)",
            source=source, field=field)


def read_input_text(path) -> str:
    """The text of a UTF-8 input file (checked by `check_input_file` first).

    Raises
    ------
    PllswayInputError
        When the file fails `check_input_file` or is not UTF-8 text (the byte and its
        offset are named).
    """
    path = check_input_file(path)
    with open(path, "rb") as fh:
        raw = fh.read()
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PllswayInputError(
            f"is not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); save it "
            f"as UTF-8", source=path) from None


def _parse_error(exc: Exception, kind: str) -> str:
    """What a parser's exception means, in one line."""
    if isinstance(exc, RecursionError):
        return f"invalid {kind}: nested too deeply"
    text = first_line(exc)
    if "digits" in text and "integer" in text:
        import sys

        return (f"invalid {kind}: a whole number of more than "
                f"{sys.get_int_max_str_digits()} digits")
    return f"invalid {kind} ({text})"


def parse_json(text: str, source=None):
    """The value of JSON `text`, or one `PllswayInputError` naming `source`.

    NaN and Infinity (which Python's json accepts) are refused: pllsway writes an
    undetermined value as null.
    """
    def no_constant(name):
        raise ValueError(f"{name} is not JSON (an undetermined value is null)")

    try:
        return json.loads(text, parse_constant=no_constant)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError is a ValueError
        raise PllswayInputError(_parse_error(exc, "JSON"), source=source) from None


def read_json(path):
    """The value of a JSON input file (`read_input_text`, then `parse_json`)."""
    return parse_json(read_input_text(path), source=path)


def read_toml(path) -> dict:
    """The table of a TOML input file, or one `PllswayInputError` naming it."""
    text = read_input_text(path)
    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as exc:
        raise PllswayInputError(_parse_error(exc, "TOML"), source=path) from None
