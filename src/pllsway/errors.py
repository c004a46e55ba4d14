"""The errors of pllsway, in three kinds (mapped to exit codes in one place, the command
line's `handle_errors`):

* bad input (`PllswayInputError`, and an input or output path that cannot be read or
  written): exit 2;
* the environment (`environment_problem`: a full disk, a file-size limit, no memory):
  exit 4;
* anything else is a bug: exit 1 (`PllswayInternalError` when pllsway itself says so:
  every subject of a run failed and one failure was a bug).
"""

from __future__ import annotations

__all__ = ["PllswayInputError", "PllswayEnvironmentError", "PllswayInternalError",
           "environment_problem", "ENVIRONMENT_ERRNOS", "first_line"]

import errno
import os

#: OSError numbers that are the machine's problem, not the input's nor pllsway's: a full
#: disk or quota, a file too large for the file system or its limit, too many open files,
#: no memory. (No permission to read or write a path the user named is bad input.)
ENVIRONMENT_ERRNOS = {
    errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is used up",
    errno.EFBIG: "a file is larger than the file system or its size limit allows",
    errno.EMFILE: "too many open files", errno.ENOMEM: "out of memory"}


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (a parser's can run over many lines), or
    its type's name when it has none: what a one-line error quotes of it."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def environment_problem(exc: BaseException) -> str | None:
    """One line saying what in the environment failed, or None when `exc` is not that.

    The taxonomy of pllsway's errors is: bad input (`PllswayInputError`, exit 2), the
    environment (this function: exit 4), everything else a bug (exit 1).
    """
    if isinstance(exc, PllswayEnvironmentError):
        return str(exc)
    if isinstance(exc, MemoryError):
        return "out of memory"
    if isinstance(exc, OSError) and exc.errno in ENVIRONMENT_ERRNOS:
        where = f" ({exc.filename})" if exc.filename else ""
        return f"{ENVIRONMENT_ERRNOS[exc.errno]}{where}"
    return None


class PllswayInputError(ValueError):
    """Bad input from a user: the message is one line naming what is wrong.

    Parameters
    ----------
    message : str
        What is wrong and what would be accepted.
    source : str or path-like, optional
        The file (or other origin) the bad value came from, prefixed to the message.
    field : str, optional
        The column or key of `source` that holds the bad value.
    parameter : str, optional
        The argument or option the message is about (``cop_band``), named in the message
        itself as ``cop_band=...``; a front end may say it in its own words (the command
        line maps it to ``--cop-band``).
    """

    def __init__(self, message: str, *, source: str | os.PathLike | None = None,
                 field: str | None = None, parameter: str | None = None):
        self.source = source
        self.field = field
        self.parameter = parameter
        self.problem = message
        parts = []
        if source:
            parts.append(str(source))
        if field:
            parts.append(f"field '{field}'")
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)

    def with_source(self, source) -> "PllswayInputError":
        """This error, said of `source` when it names no file of its own (a check deep in
        the signal processing knows the values, its caller the file they came from)."""
        if self.source:
            return self
        return PllswayInputError(self.problem, source=source, field=self.field,
                                 parameter=self.parameter)


class PllswayEnvironmentError(RuntimeError):
    """The machine failed pllsway (a full disk, no memory): not the input, not a bug."""


class PllswayInternalError(RuntimeError):
    """A bug in pllsway that it has caught and described (the message says what failed)."""
