"""Third-party parsers run where a crash cannot take the run down.

ezc3d (C3D), scipy.io's compiled reader (MATLAB v5) and the HDF5 library under h5py
(MATLAB v7.3) are C and C++ code; a corrupt file can crash them with a segmentation fault,
which kills the interpreter without a message, or make them loop. `run_isolated` runs
such a parse in a child process (a fork server started once, one fork per file) with a
time limit, and turns whatever happens there into a value or one `PllswayInputError`
naming the file.
"""

from __future__ import annotations

from ..errors import PllswayInputError

__all__ = ["run_isolated", "PRELOAD"]


def _child(conn, func, path, options) -> None:
    """In the child: `func(path, options)`, sent back as ("ok", value) or (kind, text)."""
    try:
        conn.send(("ok", func(path, options)))
    except PllswayInputError as exc:
        conn.send(("input", str(exc)))
    except Exception as exc:  # noqa: BLE001 - a malformed file trips the parser anywhere
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


#: Modules the fork server imports once (it starts on the first call, with these), so
#: that each child starts with every parser loaded.
PRELOAD = ("numpy", "scipy.signal", "scipy.io", "h5py", "ezc3d", "pllsway.io.c3d",
           "pllsway.io.matlab")


def run_isolated(func, path, options, *, what: str, time_limit_s: float = 60.0):
    """`func(path, options)` run in a child process: its value, or one PllswayInputError.

    Parameters
    ----------
    func : callable
        A module-level function ``func(path, options)`` (the child imports it).
    path : Path
        The file `func` parses, named in every message.
    options : object
        Passed to `func` (picklable).
    what : str
        The format, for the messages ("C3D", "MATLAB v7.3").
    time_limit_s : float, optional
        Seconds the parse may take (default 60).

    Raises
    ------
    PllswayInputError
        When `func` raised one (as it is), raised anything else, crashed (a signal) or ran
        past `time_limit_s`.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(list(PRELOAD))
    receive, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, func, path, options), daemon=True)
    proc.start()
    send.close()
    try:
        if not receive.poll(time_limit_s):
            raise PllswayInputError(f"cannot read as {what}: the parser ran past "
                                    f"{time_limit_s:g} s", source=path)
        kind, value = receive.recv()
    except EOFError:  # the child died without an answer
        proc.join(5)
        raise PllswayInputError(f"cannot read as {what}: the parser crashed on this file "
                                f"(exit {proc.exitcode})", source=path) from None
    finally:
        receive.close()
        proc.join(1)
        if proc.is_alive():
            proc.kill()
            proc.join()
    if kind == "ok":
        return value
    if kind == "input":
        raise PllswayInputError(value)
    raise PllswayInputError(f"cannot read as {what} ({value})", source=path)
