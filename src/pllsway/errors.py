"""The error pllsway raises for bad input from a user."""

from __future__ import annotations

__all__ = ["PllswayInputError"]


class PllswayInputError(ValueError):
    """Bad input from a user: the message is one line naming what is wrong.

    Parameters
    ----------
    message : str
        What is wrong and what would be accepted.
    source : str, optional
        The file (or other origin) the bad value came from, prefixed to the message.
    field : str, optional
        The column or key of `source` that holds the bad value.
    parameter : str, optional
        The argument or option the message is about (``cop_band``), named in the message
        itself as ``cop_band=...``; a front end may say it in its own words (the command
        line maps it to ``--cop-band``).
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None,
                 parameter: str | None = None):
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
