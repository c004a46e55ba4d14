"""Read and write a protocol: the trials of an experiment, one row each.

Columns ``f_hz`` (platform frequency, Hz) and ``amplitude`` (mm, deg for a tilting
platform), optional ``duration_s`` (default 60 s) and ``repeats`` (default 1); other
columns are ignored. Lines starting with ``#`` are comments. This is what `pllsway design`
writes as protocol.csv and what `pllsway.predict_precision` reads.
"""

from __future__ import annotations

import io as _io

import numpy as np

from ..errors import PllswayInputError
from ..study.precision import DEFAULT_DURATION_S, Protocol
from .input_files import read_input_text

__all__ = ["read_protocol", "protocol_from_frame", "protocol_text", "PROTOCOL_COLUMNS"]

PROTOCOL_COLUMNS = ("f_hz", "amplitude", "duration_s", "repeats")


def protocol_from_frame(frame, source=None) -> Protocol:
    """A `Protocol` from a DataFrame (or anything pandas makes one of) with the protocol
    columns; errors name `source` and the column."""
    import pandas as pd

    df = pd.DataFrame(frame)
    missing = [c for c in ("f_hz", "amplitude") if c not in df.columns]
    if missing:
        raise PllswayInputError(f"protocol needs the column(s) {', '.join(missing)} (has "
                                f"{', '.join(map(str, df.columns)) or 'none'})",
                                source=source, parameter=None if source else "protocol")
    if not len(df):
        raise PllswayInputError("protocol has no trial", source=source,
                                parameter=None if source else "protocol")
    cols = {}
    for c, default in zip(PROTOCOL_COLUMNS, (None, None, DEFAULT_DURATION_S, 1)):
        values = df[c] if c in df.columns else pd.Series([default] * len(df))
        x = pd.to_numeric(values, errors="coerce").to_numpy(float)
        bad = np.flatnonzero(~np.isfinite(x) | (x <= 0))
        if bad.size:
            raise PllswayInputError(f"column {c}, row {bad[0] + 1}: {values.iloc[bad[0]]!r} "
                                    f"must be a finite positive number", source=source,
                                    parameter=None if source else "protocol")
        cols[c] = tuple(float(v) for v in x)
    return Protocol(cols["f_hz"], cols["amplitude"], cols["duration_s"], cols["repeats"])


def read_protocol(path) -> Protocol:
    """Read a protocol CSV (module docstring) into a `Protocol`."""
    import pandas as pd

    text = read_input_text(path)
    try:
        frame = pd.read_csv(_io.StringIO(text), comment="#", skipinitialspace=True)
    except (ValueError, pd.errors.ParserError) as exc:
        raise PllswayInputError(f"not a protocol table: {exc}", source=path) from None
    return protocol_from_frame(frame, source=path)


def protocol_text(protocol: Protocol) -> str:
    """protocol.csv's text: the protocol columns, one row a trial."""
    lines = [",".join(PROTOCOL_COLUMNS)]
    for r in protocol.rows():
        lines.append(f"{r['f_hz']:.6g},{r['amplitude']:.6g},{r['duration_s']:.6g},"
                     f"{r['repeats']:d}")
    return "\n".join(lines) + "\n"
