"""Library calls run with one BLAS thread.

Much of pllsway's arithmetic is dot products of one record (eq. 9's least-squares
amplitude, Burg's recursion, phasors): microseconds of work each. OpenBLAS splits a dot
product of more than 10,000 values over its threads, and a thread that must be woken on a
busy core waits for the scheduler: on the 2-core development machine with two other
processes running, a product of 12,000 values took 2.6 us on average with one thread and
288 us with two (up to 8 ms once). Results also depend on the thread count (a split sum
rounds differently). So every public entry point that computes limits BLAS to one thread
for its own work (`one_blas_thread`), whatever the caller set, and gives the setting back
when it returns: a cohort run, a notebook and a script get the same bytes, and the same
speed under load.
"""

from __future__ import annotations

import functools
import sys
import threading

__all__ = ["one_blas_thread"]

_STATE = threading.local()
#: (number of imported modules when it was made, the controller)
_CONTROLLER: list = []


def _controller():
    """threadpoolctl's view of the loaded BLAS libraries (~1 ms to make; a limit through it
    then costs ~10 us). Made again when modules were imported since: scipy brings its own
    OpenBLAS, loaded only when scipy.linalg or scipy.signal is first imported, which may
    come after the first limited call."""
    if not _CONTROLLER or _CONTROLLER[0][0] != len(sys.modules):
        from threadpoolctl import ThreadpoolController

        _CONTROLLER[:] = [(len(sys.modules), ThreadpoolController())]
    return _CONTROLLER[0][1]


def one_blas_thread(func):
    """Decorator: `func` runs with BLAS limited to one thread (nested calls pay nothing).

    The limit is the process's (BLAS libraries have no per-thread setting): a caller that
    runs BLAS in another thread meanwhile gets one thread too, until `func` returns.
    """
    @functools.wraps(func)
    def limited(*args, **kwargs):
        if getattr(_STATE, "inside", False):
            return func(*args, **kwargs)
        _STATE.inside = True
        try:
            with _controller().limit(limits=1, user_api="blas"):
                return func(*args, **kwargs)
        finally:
            _STATE.inside = False
    return limited
