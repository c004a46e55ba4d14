"""Library calls run with one BLAS thread; a process among a pool's runs its compiled loops on one.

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

The compiled simulation (numba, `pllsway.model`) splits a batch of cases over the cores. A
process that shares a run with worker processes is one of as many processes as there are
cores, so its loops get one thread (`one_kernel_thread`, and ``NUMBA_NUM_THREADS=1`` in
each worker, `kernel_threads_for_worker`): two threads in each of two processes on 2 cores
made a pooled cohort fit slower than one process (100 demo subjects: 16.3 s against
14.8 s; the lone process used 21.8 s of CPU in its 14.8 s, its second thread gaining it
nothing there).
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading

__all__ = ["one_blas_thread", "one_kernel_thread", "kernel_threads_for_worker"]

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


@contextlib.contextmanager
def one_kernel_thread():
    """Inside, the compiled loops called from this thread use one thread (numba's
    ``set_num_threads``, a setting of the calling thread); the setting is given back on
    leaving. Imports numba (what the loops need anyway)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def kernel_threads_for_worker() -> None:
    """In a worker process (a pool's initializer): its compiled loops use one thread. A
    spawned worker has not imported numba yet (``NUMBA_NUM_THREADS``); a forked one may
    have, with its parent's setting (``set_num_threads`` of its main thread)."""
    os.environ["NUMBA_NUM_THREADS"] = "1"
    if "numba" in sys.modules:
        sys.modules["numba"].set_num_threads(1)
