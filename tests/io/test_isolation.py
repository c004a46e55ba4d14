"""A parse run in a child process with a time limit (`pllsway.io.isolation.run_isolated`):
its value comes back; an input error comes back as it was raised; any other exception, a
child that dies without an answer, and one that runs past the limit are each one
`PllswayInputError` naming the file, and no child is left running.

(A SIGSEGV in the child and a parse that hangs for a minute are in tests/io/test_fuzz.py.)
"""

import multiprocessing
import os
import time

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.isolation import run_isolated


# module-level functions: the child imports them by name
def _parse(path, options):
    """What a reader returns: arrays and text, built from the arguments."""
    return {"name": path.name, "values": np.arange(options["n"]) * options["scale"]}


def _refuse(path, options):
    raise PllswayInputError("no force plate", source=path, field="plate")


def _bug(path, options):
    raise KeyError("FORCE_PLATFORM")


def _exit(path, options):
    os._exit(options)  # dies without an answer, as a crashed parser does


def _sleep(path, options):
    time.sleep(options)


def _no_children_left(before=frozenset()):
    """Whether no child started since `before` (the pids alive before the call) is still
    alive a moment after it; children of other tests still being reaped are not counted."""
    def new():
        return [p for p in multiprocessing.active_children() if p.pid not in before]

    deadline = time.monotonic() + 2.0
    while new() and time.monotonic() < deadline:
        time.sleep(0.02)
    return new() == []


def _alive():
    return frozenset(p.pid for p in multiprocessing.active_children())


def test_the_child_s_value_comes_back(tmp_path):
    path, before = tmp_path / "a.c3d", _alive()
    out = run_isolated(_parse, path, {"n": 4, "scale": 0.5}, what="C3D")
    assert out["name"] == "a.c3d"
    np.testing.assert_array_equal(out["values"], [0.0, 0.5, 1.0, 1.5])
    assert _no_children_left(before)


def test_an_input_error_in_the_child_comes_back_as_it_was(tmp_path):
    path = tmp_path / "a.c3d"
    with pytest.raises(PllswayInputError) as err:
        run_isolated(_refuse, path, None, what="C3D")
    assert str(err.value) == f"{path}: field 'plate': no force plate"


def test_any_other_exception_is_an_input_error_naming_the_file(tmp_path):
    path = tmp_path / "b.mat"
    with pytest.raises(PllswayInputError) as err:
        run_isolated(_bug, path, None, what="MATLAB v7.3")
    assert str(err.value) == f"{path}: cannot read as MATLAB v7.3 (KeyError: 'FORCE_PLATFORM')"


def test_a_child_that_dies_is_reported_with_its_exit_status(tmp_path):
    path, before = tmp_path / "c.c3d", _alive()
    with pytest.raises(PllswayInputError) as err:
        run_isolated(_exit, path, 7, what="C3D")
    assert str(err.value) == (f"{path}: cannot read as C3D: the parser crashed on this file "
                              f"(exit 7)")
    assert _no_children_left(before)


def test_a_child_past_the_time_limit_is_stopped_and_reported(tmp_path):
    path, before = tmp_path / "d.c3d", _alive()
    t0 = time.monotonic()
    with pytest.raises(PllswayInputError) as err:
        run_isolated(_sleep, path, 30.0, what="C3D", time_limit_s=0.3)
    assert str(err.value) == f"{path}: cannot read as C3D: the parser ran past 0.3 s"
    # the limit, then at most 1 s for the child to end before it is killed (and a margin
    # for a loaded machine): far below the 30 s the child would sleep
    assert time.monotonic() - t0 < 10.0
    assert _no_children_left(before)
