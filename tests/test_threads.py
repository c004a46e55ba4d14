"""Library calls run with one BLAS thread, whatever the caller set, and give the setting
back (pllsway._threads)."""

import numpy as np
import pytest
from threadpoolctl import ThreadpoolController, threadpool_limits

import pllsway.signal.sinusoids as sinusoids
from pllsway import extract_sinusoid
from pllsway.fit.subject import estimate_subject
from pllsway.io.spec_table import demo_spec_path, read_spec_table
from pllsway.study.synth import synthesize_subject


def blas_threads():
    info = [lib["num_threads"] for lib in ThreadpoolController().info()
            if lib["user_api"] == "blas"]
    if not info:
        pytest.skip("no BLAS library that threadpoolctl can see")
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
