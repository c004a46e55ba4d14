"""Fuzzing the readers with a fixed seed: byte-flipped C3D files (ezc3d, a C++ parser that
a corrupt file can crash, runs in a child process), byte-flipped MATLAB files (v5, plain and
compressed, and v7.3, whose HDF5 library is C and also runs in a child) and mutated cohort
CSV files. Every case ends in a result or one PllswayInputError: no other exception, no
crash, no hang."""

import numpy as np
import pytest

from pllsway.errors import PllswayInputError

from conftest import dataset, needs_data

#: C3D cases of `make test`, and of the slow run (`make test-all`): each is parsed in a child
#: process (~0.3 s), so the full count takes half a minute
C3D_CASES, C3D_CASES_SLOW = 20, 80
#: MAT cases per format (v5, v5 compressed, v7.3), in `make test` and in the slow run
MAT_CASES, MAT_CASES_SLOW = 12, 40
CSV_CASES = 300


def flipped(data: bytes, rng, n_bytes: int) -> bytes:
    b = bytearray(data)
    for i in rng.integers(0, len(b), n_bytes):
        b[i] = int(rng.integers(0, 256))
    return bytes(b)


@needs_data
@pytest.mark.parametrize("n_cases", [C3D_CASES, pytest.param(C3D_CASES_SLOW,
                                                             marks=pytest.mark.slow)])
def test_byte_flipped_c3d_files_never_crash_the_reader(tmp_path, n_cases):
    from pllsway.io.c3d import C3DOptions, read_c3d

    rng = np.random.default_rng(2010)
    samples = sorted(dataset("c3d-forceplate-samples").glob("*.c3d"))
    outcomes = {"read": 0, "refused": 0, "crashed": 0}
    for k in range(n_cases):
        src = samples[k % len(samples)]
        case = tmp_path / f"case{k}.c3d"
        case.write_bytes(flipped(src.read_bytes(), rng, 4))
        try:
            read_c3d(case, C3DOptions(ap_axis="x", plate=1))
            outcomes["read"] += 1
        except PllswayInputError as exc:
            assert str(case) in str(exc)  # names the file
            assert "\n" not in str(exc)
            outcomes["refused" if "crashed" not in str(exc) else "crashed"] += 1
    assert sum(outcomes.values()) == n_cases
    assert outcomes["read"] + outcomes["refused"] > 0


def _mat_samples(tmp_path) -> dict:
    import scipy.io

    from lab_files import write_mat_v73

    rng = np.random.default_rng(3)
    t = np.arange(3000) / 100.0
    U = 10 * np.sin(2 * np.pi * 0.2 * t).reshape(-1, 1)
    Y = 3 * np.sin(2 * np.pi * 0.2 * t + 1).reshape(-1, 1) + rng.normal(size=(3000, 1))
    Q = rng.normal(size=(1000, 1))
    out = {}
    for name, compress in (("v5", False), ("v5z", True)):
        out[name] = tmp_path / f"{name}.mat"
        scipy.io.savemat(out[name], {"Q": Q, "U": U, "Y": Y, "fs": 100.0},
                         do_compression=compress)
    out["v73"] = tmp_path / "v73.mat"
    write_mat_v73(out["v73"], Q.ravel(), U, Y, 100.0)
    return out


@pytest.mark.parametrize("n_cases", [MAT_CASES, pytest.param(MAT_CASES_SLOW,
                                                             marks=pytest.mark.slow)])
def test_byte_flipped_mat_files_never_crash_the_reader(tmp_path, n_cases):
    """scipy.io used to raise zlib.error, IndexError and others on a corrupt file, h5py
    RuntimeError and KeyError (exit 1); each is now one line naming the file."""
    from pllsway.io.matlab import MatOptions, mat_variables, read_mat

    rng = np.random.default_rng(2011)
    outcomes = {}
    for fmt, src in _mat_samples(tmp_path).items():
        data = src.read_bytes()
        for k in range(n_cases):
            case = tmp_path / f"case_{fmt}_{k}.mat"
            # half the cases flip bytes of the first kB: headers, variable tags, superblock
            head = data[:1024] if k % 2 else b""
            case.write_bytes(flipped(head, rng, 4) + data[len(head):] if head else
                             flipped(data, rng, 4))
            try:  # what `pllsway info` lists
                assert all(len(v) == 3 for v in mat_variables(case))
            except PllswayInputError as exc:
                assert str(case) in str(exc) and "\n" not in str(exc)
            try:
                recs = read_mat(case, MatOptions())
                assert all(np.isfinite(r.fs) and r.fs > 0 for r in recs)
                outcomes[fmt, "read"] = outcomes.get((fmt, "read"), 0) + 1
            except PllswayInputError as exc:
                assert str(case) in str(exc) and "\n" not in str(exc)
                outcomes[fmt, "refused"] = outcomes.get((fmt, "refused"), 0) + 1
    for fmt in ("v5", "v5z", "v73"):  # the flips hit both outcomes: the test sees each path
        assert outcomes.get((fmt, "refused"), 0) > 0, outcomes


def _segfault(path, options):
    import os
    import signal

    os.kill(os.getpid(), signal.SIGSEGV)


def _hang(path, options):
    import time

    time.sleep(60)


def test_a_parser_that_crashes_or_hangs_is_one_line_not_a_dead_interpreter(tmp_path):
    """What a corrupt C3D did to ezc3d (4 of 240 byte-flipped samples: SIGSEGV, exit -11,
    nothing on stderr), done on purpose in the isolated child."""
    from pllsway.io.isolation import run_isolated

    path = tmp_path / "x.c3d"
    path.write_bytes(b"\0" * 512)
    with pytest.raises(PllswayInputError, match=r"x.c3d: cannot read as C3D: the parser "
                                                r"crashed on this file \(exit -11\)"):
        run_isolated(_segfault, path, None, what="C3D")
    with pytest.raises(PllswayInputError, match="the parser ran past 1 s"):
        run_isolated(_hang, path, None, what="C3D", time_limit_s=1.0)


def test_mutated_csv_files_give_a_result_or_one_clear_error(tmp_path):
    from pllsway.io.cohort_folder import read_signal_csv

    rng = np.random.default_rng(7)
    t = np.arange(1000) / 100.0
    good = "time_s,platform_mm,cop_mm\n" + "".join(
        f"{a:.2f},{np.sin(2 * np.pi * 0.5 * a):.6f},{np.cos(a):.6f}\n" for a in t)
    mutations = [
        lambda s: flipped(s.encode(), rng, 3).decode("latin-1"),
        lambda s: s.replace(",", ";", int(rng.integers(1, 5))),
        lambda s: s[: int(rng.integers(0, len(s)))],
        lambda s: s.replace("\n", "\r", int(rng.integers(1, 50))),
        lambda s: s.replace("0", "nan", int(rng.integers(1, 20))),
        lambda s: s.replace("cop_mm", "platform_mm"),
        lambda s: "\ufeff" + s,
    ]
    for k in range(CSV_CASES):
        path = tmp_path / f"trial_{k}.csv"
        path.write_bytes(mutations[k % len(mutations)](good).encode("utf-8", "replace"))
        try:
            cols, fs = read_signal_csv(path, ("time_s", "platform_mm", "cop_mm"))
            assert fs > 0 and all(np.all(np.isfinite(v)) for v in cols.values())
        except PllswayInputError as exc:
            assert str(path) in str(exc) and "\n" not in str(exc)
