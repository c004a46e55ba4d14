"""pllsway's benchmarks (`python -m benchmarks`, and the statistical ones run by name)."""


def process_pool(jobs: int, **kwargs):
    """A `concurrent.futures.ProcessPoolExecutor` of `jobs` workers whose compiled loops
    run on one thread each (one process a core, as pllsway's own pools:
    `pllsway._threads.kernel_threads_for_worker`)."""
    from concurrent.futures import ProcessPoolExecutor

    from pllsway._threads import kernel_threads_for_worker

    return ProcessPoolExecutor(jobs, initializer=kernel_threads_for_worker, **kwargs)
