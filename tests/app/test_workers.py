"""The package's worker pool (`pllsway.app.workers`): tasks shared between this process and
workers that take them only once they have started; results in task order from either; a
pool that breaks or is abandoned leaves no task undone and no worker behind; a stopped
worker loses none of its output."""

import os
import subprocess
import sys
import time
from multiprocessing.connection import wait

import pytest

from pllsway.app import workers
from pllsway.app.workers import WorkerPool, pool_pays, share_tasks, share_when_it_pays
from pllsway.errors import PllswayInputError


def _square(x):
    time.sleep(0.02)
    return x * x, os.getpid()


def _slow_start():
    time.sleep(30)


def _second_is_slow():
    """The first worker to start is quick, the others take 6 s (a flag file says which)."""
    flag = os.environ["PLLSWAY_TEST_FLAG"]
    try:
        os.close(os.open(flag, os.O_CREAT | os.O_EXCL))
    except FileExistsError:
        time.sleep(6)


def _half_second(x):
    time.sleep(0.5)
    return os.getpid()


def _boom(x):
    raise ZeroDivisionError(f"task {x}")


def test_every_task_runs_once_and_the_results_come_in_task_order_from_either_process():
    with WorkerPool(1) as pool:
        assert pool.wait_started(120)  # started: else this process may do all the work
        got = dict(share_tasks(list(range(60)), _square, pool=pool))
        assert sorted(got) == list(range(60))
        assert [got[i][0] for i in range(60)] == [i * i for i in range(60)]
        assert {pid for _, pid in got.values()} == {os.getpid(), *pool.executor._processes}
        again = dict(share_tasks([2, 3], _square, pool=pool))  # the pool serves the next
        assert [again[i][0] for i in range(2)] == [4, 9]


def test_a_pool_that_has_not_started_never_holds_the_work_up():
    """A worker that takes 30 s to start: three quick tasks are done here at once, and the
    pool is not waited for (the default needs no estimate of what a worker costs)."""
    t0 = time.perf_counter()
    with WorkerPool(1, warm=_slow_start) as pool:
        got = dict(share_tasks([1, 2, 3], _square, pool=pool))
    assert time.perf_counter() - t0 < 10  # not 30 s: neither the tasks nor the end wait
    assert {pid for _, pid in got.values()} == {os.getpid()}
    assert [got[i][0] for i in range(3)] == [1, 4, 9]


def test_a_task_goes_only_to_a_worker_that_is_free(tmp_path, monkeypatch):
    """Three workers, one quick to start and two 6 s slow: tasks wait neither behind the
    quick one nor for the slow ones (a worker is given a task when it is free, not when some
    worker has started). Four tasks of 0.5 s: this process and the quick worker do two each
    (about 1 s), where three handed to the pool as it started queued behind the quick one
    (1.5 s, and this process idle)."""
    monkeypatch.setenv("PLLSWAY_TEST_FLAG", str(tmp_path / "flag"))
    with WorkerPool(3, warm=_second_is_slow) as pool:
        deadline = time.time() + 60
        while pool.free.empty() and time.time() < deadline:  # the quick one has started
            time.sleep(0.05)
        t0 = time.perf_counter()
        results = share_tasks(list(range(4)), _half_second, pool=pool)
        assert len(results) == 4  # a progress bar knows the total
        pids = [pid for _, pid in results]
        elapsed = time.perf_counter() - t0
    assert sorted(pids.count(p) for p in set(pids)) == [2, 2], pids
    assert os.getpid() in pids
    assert elapsed < 1.45  # 1 s of work on each side; queued, it took 1.5 s


def test_the_tasks_of_a_broken_pool_are_done_here():
    from concurrent.futures.process import BrokenProcessPool

    with WorkerPool(1) as pool:
        with pytest.raises(BrokenProcessPool):
            pool.submit(os._exit, 1).result()  # a worker dies (killed, out of memory)
        got = dict(share_tasks(list(range(5)), _square, pool=pool))
    assert [got[i][0] for i in range(5)] == [0, 1, 4, 9, 16]
    assert {pid for _, pid in got.values()} == {os.getpid()}


def _ended(process) -> bool:
    """Whether a worker process has exited: its sentinel is ready, or closed once reaped.
    (is_alive() can read a process that the executor's own thread is reaping at that very
    moment as alive: waitpid fails for the second caller.)"""
    try:
        return bool(wait([process.sentinel], timeout=0))
    except ValueError:  # closed: joined and released
        return True


def test_an_abandoned_run_stops_its_workers_and_says_why():
    """A task that fails here ends the run: its exception goes on, and the worker that was
    still at work is gone (nothing it was doing can write after the run cleaned up)."""
    with WorkerPool(1) as pool:
        assert pool.wait_started(120)
        processes = list(pool.executor._processes.values())
        with pytest.raises(ZeroDivisionError, match="task"):
            for _ in share_tasks(list(range(40)), _boom, there=_square, pool=pool):
                pass
        assert processes and all(_ended(p) for p in processes)


def test_jobs_must_be_a_whole_number_of_at_least_one():
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(PllswayInputError, match="jobs="):
            WorkerPool(bad)


_SCRIPT = """
import os, sys, time
from pllsway.app import workers
from pllsway.app.workers import WorkerPool, pool_pays, share_tasks, share_when_it_pays

def task(i):
    time.sleep(0.05)
    sys.stdout.write(f"from {os.getpid()} {i}\\n")  # buffered: stdout is a pipe
    return i * i

if __name__ == "__main__":
    with WorkerPool(1) as pool:
        assert pool.wait_started(120)
        print(sorted(dict(share_tasks(list(range(12)), task, pool=pool)).values()),
              os.getpid(), flush=True)
"""


def test_a_stopped_worker_loses_no_result_and_none_of_its_output(tmp_path):
    """Workers are stopped at the end without Python's teardown (nothing waits for it);
    each flushes its standard streams after every task, so every line a worker wrote to its
    buffered stdout arrives, and every result."""
    script = tmp_path / "pool.py"
    script.write_text(_SCRIPT)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=120, check=True).stdout.splitlines()
    results, parent = out[-1].rsplit(" ", 1)
    assert results == str([i * i for i in range(12)])
    lines = sorted((int(ln.split()[2]), ln.split()[1]) for ln in out[:-1])
    assert [i for i, _ in lines] == list(range(12))
    assert {pid for _, pid in lines} - {parent}, "no task ran in the worker"


def test_a_pool_pays_only_when_the_work_left_exceeds_twice_a_start_and_a_task():
    # the demo fit: 8 subjects of 0.3 s left and a worker that takes 2 s to start: 2.4 s of
    # work here against 2 x 2 + 0.3 s: serial; 99 of them (29.7 s) pay for the pool
    assert not pool_pays(8, 0.3, 2.0)
    assert pool_pays(99, 0.3, 2.0)
    # one task left never pays (the wait for the worker's last task is the whole task)
    assert not pool_pays(1, 100.0, 0.0)


def test_tasks_too_small_to_pay_for_a_pool_are_done_here_in_order(monkeypatch):
    monkeypatch.setattr(workers, "_measured_start_s", 5.0)  # 5 s: 8 tasks of 20 ms never pay
    out = list(share_when_it_pays(list(range(8)), _square, workers=3))
    assert [i for i, _ in out] == list(range(8))
    assert [r[0] for _, r in out] == [i * i for i in range(8)]
    assert {r[1] for _, r in out} == {os.getpid()}


def test_tasks_that_pay_for_a_pool_are_shared_with_it(monkeypatch):
    # a start measured at 0 s: from the second task on, the pool pays (10 x 0.5 s > 0.5 s)
    monkeypatch.setattr(workers, "_measured_start_s", 0.0)
    out = dict(share_when_it_pays(list(range(12)), _half_second, workers=1))
    assert sorted(out) == list(range(12))
    assert out[0] == os.getpid()  # the first task, whose cost the rule needs, is done here
    assert len(set(out.values())) == 2  # the rest shared with the worker


def _kernel_threads(x):
    import numba

    time.sleep(0.2)
    return numba.get_num_threads(), os.getpid()


def test_every_process_of_a_shared_run_runs_its_compiled_loops_on_one_thread():
    """One process a core: two threads in each of two processes on two cores made a pooled
    cohort fit slower than one process (pllsway._threads). After the run this process has
    its threads back."""
    import numba

    before = numba.get_num_threads()
    with WorkerPool(1) as pool:
        assert pool.wait_started(120)
        got = dict(share_tasks(list(range(6)), _kernel_threads, pool=pool))
    assert {threads for threads, _ in got.values()} == {1}
    assert len({pid for _, pid in got.values()}) == 2  # both processes took tasks
    assert numba.get_num_threads() == before
