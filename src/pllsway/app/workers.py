"""The package's one worker pool: processes that share a list of tasks with this one.

A cohort fit (`pllsway.app.run`) and a report (`pllsway.app.report`) are lists of
independent tasks (a subject; a part of the report). `share_tasks` runs them in this process
and in a pool of worker processes at once: this process takes tasks from the end of the list
from the start, and the pool takes tasks from the front, one at a time for each worker that
is free: started and warmed (it says so itself), or done with its last task. A pool that is
slow to start (each worker imports pllsway, scipy, numba) therefore never
holds up the run: work this process could have done alone is never waiting for a worker, so
the default needs no estimate of what a worker costs to start or a task to run on some
machine, and a run is about as fast as a serial one when the pool does not pay (on the
2-core machine the nine-subject demo fit took 1.1-1.25 times as long: the worker's start-up
beside this process). A worker that dies (killed, out of memory) breaks the pool: the tasks
it had, and the rest, are run here instead (a task that killed its worker by a fault of its
own would then end this process too; the C parsers run isolated for that reason,
`pllsway.io.isolation`).

The pool is the standard library's `concurrent.futures.ProcessPoolExecutor`, with spawned
workers (a forked child would inherit the caller's threads, and an OpenMP runtime aborts a
forked child). loky (joblib's executor) would add the ability to kill workers and survive a
broken pool, which this module needs in a few lines (`WorkerPool.end`); joblib's `Parallel` hides
the futures that sharing the tasks with this process needs. Every worker (`start_worker`):

* exits when its parent is gone (the parent killed, or stopped by a signal): no worker goes
  on writing into an output folder after its run has ended;
* ignores SIGINT: Ctrl-C in a terminal reaches the whole process group, and is the parent's
  to handle (it abandons the run, `WorkerPool.end` stops the workers, one line is printed);
* flushes its standard streams after each task, so that stopping an idle worker loses none
  of its output;
* runs each task in the parent's working directory at the time the tasks were given, so
  that relative paths mean the same in a pool started ahead of its work.

`share_when_it_pays` is the default of a cohort fit: it runs tasks here, one after the
other, and starts a pool only once the work left, at the cost measured of the tasks done,
is more than twice what a worker costs to start plus one task (the wait for a worker's
last task). What a worker costs to start is measured too: the time from a pool's start to
its first ready worker, once this process has started one; before that, the CPU time this
process had spent when pllsway's workers module was imported (the interpreter and the
imports a worker repeats) plus how much longer the first task took than the later ones
(the loading of compiled code and caches a worker's warm-up repeats). A pool that starts
beside this process on a machine with as many cores as processes costs this process
nothing but the tail; on 2 cores a pool started at once for the nine-subject demo fit made
it 1.26 times as long as a serial fit.

Results are the same, byte for byte, whichever process computes them: every task runs in
one BLAS thread (`pllsway._threads`). They come back as they finish, each with its task's
index, and the callers put them in task order.
"""

from __future__ import annotations

import contextlib
import functools
import os
import queue
import signal
import statistics
import sys
import threading
import time
from concurrent.futures.process import BrokenProcessPool

from .._threads import kernel_threads_for_worker, one_kernel_thread
from ..errors import PllswayInputError

__all__ = ["usable_cores", "WorkerPool", "share_tasks", "share_when_it_pays", "pool_pays",
           "start_worker", "watch_parent", "check_jobs", "PARENT_POLL_S"]

#: CPU seconds this process had spent when this module was imported: the interpreter and
#: the imports that a worker repeats before it can take a task.
_IMPORT_CPU_S = time.process_time()
#: Seconds from a pool's start to its first ready worker, as last measured in this process
#: (None until a pool has started).
_measured_start_s: float | None = None

#: How often a worker checks that its parent is alive, s.
PARENT_POLL_S = 0.5


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def watch_parent(parent_pid: int) -> None:
    """In a worker: exit at once when the parent process is no longer its parent."""
    import time

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="pllsway-parent-watch", daemon=True).start()


def start_worker(parent_pid: int, warm=None, ready=None) -> None:
    """The initializer of every worker (module docstring): watch the parent, ignore SIGINT,
    call `warm` (a module-level function, or None) to load what its tasks need, then say
    on `ready` (a queue, or None) that this worker is free to take a task."""
    watch_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    kernel_threads_for_worker()  # one process a core: the pool's, and the parent's
    if warm is not None:
        warm()
    if ready is not None:
        ready.put(os.getpid())


def _ready() -> None:
    """A task that does nothing: submitting one makes the executor spawn a worker."""


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):  # closed or missing
            pass


def _run(task, item, cwd: str):
    """In a worker: `task(item)` in the parent's working directory `cwd`, then flush."""
    if os.getcwd() != cwd:
        os.chdir(cwd)
    try:
        return task(item)
    finally:
        _flush()


def check_jobs(jobs) -> int:
    """`jobs` when it is a whole number >= 1, else PllswayInputError naming it."""
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise PllswayInputError(f"jobs={jobs!r} must be a whole number >= 1",
                                parameter="jobs")
    return jobs


class WorkerPool:
    """Worker processes started now (module docstring), for `share_tasks`.

    Parameters
    ----------
    workers : int
        Processes (a run of ``jobs`` processes uses ``jobs - 1`` workers beside this one).
    warm : callable, optional
        A module-level function each worker calls when it starts, to import and compile what
        its tasks need while this process does other work.

    A worker is given a task only when it is free: once it has started and warmed (it says
    so itself), and again each time its task is done. Use the pool as a context manager
    (``with WorkerPool(1) as pool: ...``), or call `end`. A script that starts one must do
    so under ``if __name__ == "__main__":``, as for any process pool (a notebook need not).
    """

    def __init__(self, workers: int, warm=None):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = check_jobs(workers)
        ctx = multiprocessing.get_context("spawn")
        self._says_started = ctx.SimpleQueue()
        #: a token for each worker that is free (None once the pool broke or ended)
        self.free: queue.Queue = queue.Queue()
        self._started = 0
        self._all_started = threading.Event()
        self._created = time.perf_counter()
        #: seconds from the pool's start to its first ready worker (None until then)
        self.first_ready_s: float | None = None
        self.executor = ProcessPoolExecutor(workers, mp_context=ctx, initializer=start_worker,
                                            initargs=(os.getpid(), warm, self._says_started))
        threading.Thread(target=self._watch_ready, name="pllsway-ready", daemon=True).start()
        # a Ctrl-C meant for this process must not end a worker while it starts (a
        # traceback, and a broken pool): a spawned Python keeps an ignored SIGINT ignored
        # until `start_worker` ignores it itself
        with _sigint_ignored():
            for _ in range(workers):  # a no-op task each: the executor spawns a worker each
                self.executor.submit(_ready)

    def _watch_ready(self) -> None:
        """A thread of this process: a token in `free` for each worker that says it started."""
        while True:
            pid = self._says_started.get()
            if pid is None:
                return
            if self.first_ready_s is None:
                self.first_ready_s = time.perf_counter() - self._created
            self.free.put(pid)
            self._started += 1
            if self._started == self.workers:
                self._all_started.set()

    def wait_started(self, timeout: float | None = None) -> bool:
        """Wait until every worker has started and warmed; False when `timeout` (s) ran out."""
        return self._all_started.wait(timeout)

    def submit(self, fn, *args):
        """`concurrent.futures.Executor.submit` of the pool."""
        return self.executor.submit(fn, *args)

    def stop_giving(self) -> None:
        """No more tasks for this pool (it broke, or ends): wakes whoever waits for a worker."""
        self.free.put(None)

    def end(self) -> None:
        """Stop the workers now, whatever they do, and wait until they are gone.

        After `share_tasks` the workers are idle (every result is in, every output
        flushed); a run abandoned half-way stops workers in the middle of a task, so that
        none writes anything after the run has cleaned up. No teardown of the libraries
        they loaded is waited for.
        """
        self.stop_giving()
        # the standard library has no public way before Python 3.14 (terminate_workers)
        processes = list((getattr(self.executor, "_processes", None) or {}).values())
        for p in processes:
            p.terminate()
        for p in processes:
            p.join(10)
        self.executor.shutdown(wait=False)
        self._says_started.put(None)  # ends `_watch_ready`

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.end()


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while processes are spawned (from the main thread only, where Python
    can set a handler; a handler set outside Python, which could not be restored, is left
    alone)."""
    old = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or old is None:
        yield
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


class _Shared:
    """The tasks not taken yet (the pool takes them from the front, this process from the
    back), how many the pool holds, and the pool's results in the order they came."""

    def __init__(self, n: int):
        self.lock = threading.Lock()
        self.front, self.back = 0, n
        self.in_pool = 0
        self.results: queue.Queue = queue.Queue()
        self.stop = threading.Event()

    def take_front(self):
        with self.lock:
            if self.stop.is_set() or self.front >= self.back:
                return None
            self.front += 1
            self.in_pool += 1
            return self.front - 1

    def take_back(self):
        with self.lock:
            if self.front >= self.back:
                return None
            self.back -= 1
            return self.back

    def give_back(self, i: int, future) -> None:
        """The pool's result of task `i` (its future; None: the pool broke first)."""
        self.results.put((i, future))
        with self.lock:
            self.in_pool -= 1

    def pool_idle(self) -> bool:
        with self.lock:
            return self.in_pool == 0

    def received(self, block: bool) -> list:
        """The results there are (waiting for the first when `block`)."""
        out = [self.results.get()] if block else []
        while True:
            try:
                out.append(self.results.get_nowait())
            except queue.Empty:
                return out


def _feed(pool: WorkerPool, shared: _Shared, task, items, cwd: str) -> None:
    """The pool's side of `share_tasks` (a thread of this process): the next task to each
    worker that is free, until none is left or the pool cannot take more."""
    while True:
        token = pool.free.get()
        if token is None:  # broken or ended: say so to any other feeder too
            pool.stop_giving()
            return
        j = shared.take_front()
        if j is None:
            pool.free.put(token)  # the worker is still free, for the next run
            return
        try:
            f = pool.submit(_run, task, items[j], cwd)
        except (BrokenProcessPool, RuntimeError):  # broken, or ended
            pool.stop_giving()
            shared.give_back(j, None)
            return
        f.add_done_callback(functools.partial(_done, pool, shared, j, token))


def _done(pool: WorkerPool, shared: _Shared, j: int, token, f) -> None:
    """A worker's task `j` ended: its result goes to this process and the worker is free
    again; when the worker died (the pool broke) task `j` goes back to this process."""
    if isinstance(f.exception(), BrokenProcessPool):
        pool.stop_giving()
        shared.give_back(j, None)
        return
    shared.give_back(j, f)
    pool.free.put(token)


class _Results:
    """What `share_tasks` gives: an iterable of (index, result) with a length (a progress
    bar shows its total)."""

    def __init__(self, results, n: int):
        self._results, self._n = results, n

    def __iter__(self):
        return self._results

    def __len__(self) -> int:
        return self._n


def share_tasks(items, here, there=None, pool: WorkerPool | None = None) -> _Results:
    """Run a task for every item, in this process and in `pool` at once (module docstring).

    Parameters
    ----------
    items : sequence
        The tasks' arguments (picklable, for the pool).
    here : callable
        Runs one item in this process.
    there : callable, optional
        Runs one item in a worker (a module-level function; default `here`).
    pool : WorkerPool, optional
        None runs every item here, in order.

    Returns
    -------
    iterable of (int, object)
        Each item's index and result, in the order they finish, as the iteration goes (a
        task's exception is raised here when its result comes); its length is the number of
        items. Abandoned half-way (an exception, Ctrl-C, or the iteration closed early), the
        pool's workers are stopped (`WorkerPool.end`) before the exception goes on, so no
        task runs after. A task whose worker died is run here.
    """
    return _Results(_shared_run(items, here, there, pool), len(items))


def _shared_run(items, here, there, pool):
    """The generator of `share_tasks`."""
    if pool is None:
        for i, item in enumerate(items):
            yield i, here(item)
        return
    shared = _Shared(len(items))
    threading.Thread(target=_feed, name="pllsway-feeder", daemon=True,
                     args=(pool, shared, there or here, items, os.getcwd())).start()
    redo: list = []
    try:
        with one_kernel_thread():  # this process is one of the pool's: one core each
            yield from _take_and_receive(shared, items, here, redo)
    except BaseException:
        shared.stop.set()
        pool.end()
        raise


def _take_and_receive(shared, items, here, redo):
    """`_shared_run`'s loop: the tasks this process takes back, and the pool's results."""
    while True:
        i = redo.pop() if redo else shared.take_back()
        if i is not None:
            yield i, here(items[i])
        idle = shared.pool_idle()  # before the results: none comes after it
        results = shared.received(block=False)
        if i is None and not results:
            if idle:
                return
            results = shared.received(block=True)
        for j, f in results:
            if f is None:
                redo.append(j)
            else:
                yield j, f.result()


def pool_pays(remaining: int, task_s: float, start_s: float) -> bool:
    """Whether a pool pays for the `remaining` tasks: their work here alone (at `task_s`
    seconds each) is more than twice a worker's start (`start_s`, s) plus one task, the
    wait for a worker's last task at the end."""
    return remaining * task_s > 2.0 * start_s + task_s


def _task_cost(times: list) -> float:
    """A task's cost, s: the later tasks' median (the first pays for loading code)."""
    return statistics.median(times[1:]) if len(times) > 1 else times[0]


def _start_cost(times: list) -> float:
    """What a worker costs to start, s (module docstring): measured when a pool has started
    in this process, else this process's import time plus its first task's extra cost (the
    whole first task while it is the only one)."""
    if _measured_start_s is not None:
        return _measured_start_s
    extra = max(0.0, times[0] - _task_cost(times)) if len(times) > 1 else times[0]
    return _IMPORT_CPU_S + extra


def share_when_it_pays(items, here, workers: int, there=None, warm=None) -> _Results:
    """Run a task for every item here, one after the other, until a pool of at most
    `workers` processes pays (`pool_pays`, module docstring); the rest is then shared with
    it (`share_tasks`). Same returns as `share_tasks`."""
    return _Results(_serial_then_pool(items, here, there, workers, warm), len(items))


def _serial_then_pool(items, here, there, workers, warm):
    """The generator of `share_when_it_pays`."""
    global _measured_start_s
    times: list = []
    n = len(items)
    i = 0
    while i < n:
        if times and workers >= 1 and pool_pays(n - i, _task_cost(times), _start_cost(times)):
            break
        t0 = time.perf_counter()
        result = here(items[i])
        times.append(time.perf_counter() - t0)
        yield i, result
        i += 1
    if i == n:
        return
    with WorkerPool(min(workers, n - i - 1), warm=warm) as pool:
        for j, result in share_tasks(items[i:], here, there, pool=pool):
            yield i + j, result
        if pool.first_ready_s is not None:
            _measured_start_s = pool.first_ready_s
