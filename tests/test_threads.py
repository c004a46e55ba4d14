"""Library calls run with one BLAS thread, whatever the caller set, and give the setting
back (pllsway._threads)."""

import json

import numpy as np
from threadpoolctl import ThreadpoolController, threadpool_limits

import pllsway.signal.sinusoids as sinusoids
from pllsway import extract_sinusoid
from pllsway.fit.subject import estimate_subject
from pllsway.io.spec_table import demo_spec_path, read_spec_table
from pllsway.study.synth import synthesize_subject


def blas_threads():
    """The largest thread count of the BLAS libraries loaded (numpy's wheels ship
    OpenBLAS, scipy's its own: there is always one)."""
    info = [lib["num_threads"] for lib in ThreadpoolController().info()
            if lib["user_api"] == "blas"]
    assert info, "threadpoolctl sees no BLAS library"
    return max(info)


def test_extraction_computes_in_one_blas_thread_and_restores_the_caller_s(monkeypatch):
    """Inside extract_sinusoid BLAS has one thread, though the caller asked for two; after
    it, two again (the test can fail: it sets two threads first, on any machine)."""
    seen = []
    inner = sinusoids._amplitude_and_snr
    monkeypatch.setattr(sinusoids, "_amplitude_and_snr",
                        lambda *a, **k: seen.append(blas_threads()) or inner(*a, **k))
    y = np.cos(2 * np.pi * 0.5 * np.arange(6000) / 100.0)
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        extract_sinusoid(y, 100.0, band=(0.25, 1.2))
        after = blas_threads()
    assert seen and set(seen) == {1}
    assert after == before


def test_a_fit_gives_the_same_bytes_whatever_the_caller_s_thread_count():
    """The same subject fitted under one and under two BLAS threads: the same model.json
    values (a reduction split over two threads would round differently)."""
    spec = read_spec_table(demo_spec_path())[0]
    data, _ = synthesize_subject(spec, 100.0, seed=[3, 0])
    fits = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            fits.append(estimate_subject(data).to_dict())
    assert fits[0] == fits[1]


def test_a_blas_library_loaded_after_the_first_call_is_limited_too():
    """scipy's own OpenBLAS is loaded when scipy.linalg is first imported; a limit made
    before that left it at its full thread count. In a fresh process: a limited call, then
    scipy.linalg, then a limited call that sees every BLAS library at one thread."""
    import subprocess
    import sys

    script = """
import numpy as np
from threadpoolctl import ThreadpoolController, threadpool_limits
from pllsway._threads import one_blas_thread
threadpool_limits(limits=2)
@one_blas_thread
def inside():
    return [lib["num_threads"] for lib in ThreadpoolController().info()]
inside()
import scipy.linalg
threadpool_limits(limits=2)
import json
print(json.dumps(inside()))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout
    threads = json.loads(out)
    assert threads and set(threads) == {1}  # numpy's and scipy's (here two), all limited
