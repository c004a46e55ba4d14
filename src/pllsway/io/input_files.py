"""Checks every input file passes before it is opened: a regular file, of a size a record
can take.

Opening a pipe (FIFO) blocks until something writes to it, and a device or a huge sparse
file would be read without end; so a file is looked at (``os.stat``) before it is opened,
and refused with one line naming it when it is not a regular file or is larger than
`max_input_bytes`. The limit is 1 GiB by default: a 120 s trial at 1 kHz with a dozen
columns is under 20 MB, and reading 1 GiB of text takes about a minute and several GiB
of memory. ``PLLSWAY_MAX_INPUT_BYTES`` raises (or lowers) it.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import PllswayInputError

__all__ = ["check_input_file", "max_input_bytes", "MAX_INPUT_BYTES_ENV",
           "DEFAULT_MAX_INPUT_BYTES"]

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
