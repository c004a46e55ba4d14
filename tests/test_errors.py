"""The error taxonomy of `pllsway.errors`: the message a `PllswayInputError` builds from its
source and field, `with_source`, `first_line`, and which exceptions `environment_problem`
calls the machine's (a full disk, a quota, a file-size limit, no memory) and which not."""

import errno

import pytest

from pllsway.errors import (
    ENVIRONMENT_ERRNOS,
    PllswayEnvironmentError,
    PllswayInputError,
    PllswayInternalError,
    environment_problem,
    first_line,
)

# -- PllswayInputError


@pytest.mark.parametrize("kw, text", [
    ({}, "must be > 0"),
    ({"source": "S1/quiet.csv"}, "S1/quiet.csv: must be > 0"),
    ({"field": "cop_mm"}, "field 'cop_mm': must be > 0"),
    ({"source": "S1/quiet.csv", "field": "cop_mm"}, "S1/quiet.csv: field 'cop_mm': must be > 0"),
    ({"parameter": "cop_band"}, "must be > 0"),  # the message itself names the parameter
])
def test_input_error_message_is_source_then_field_then_problem(kw, text):
    err = PllswayInputError("must be > 0", **kw)
    assert str(err) == text
    assert err.problem == "must be > 0"
    assert (err.source, err.field, err.parameter) == (
        kw.get("source"), kw.get("field"), kw.get("parameter"))


def test_input_error_names_a_path_source_as_text():
    from pathlib import PurePosixPath

    err = PllswayInputError("empty", source=PurePosixPath("cohort/S1/trial_a.csv"))
    assert str(err) == "cohort/S1/trial_a.csv: empty"


def test_input_error_is_a_value_error():
    # callers that catch ValueError (a numeric library's habit) catch bad input too
    with pytest.raises(ValueError):
        raise PllswayInputError("bad")


def test_with_source_adds_the_file_and_keeps_the_rest():
    err = PllswayInputError("holds NaN", field="cop_mm", parameter="cop")
    said = err.with_source("S2/trial_b.csv")
    assert isinstance(said, PllswayInputError) and said is not err
    assert str(said) == "S2/trial_b.csv: field 'cop_mm': holds NaN"
    assert (said.source, said.field, said.parameter, said.problem) == (
        "S2/trial_b.csv", "cop_mm", "cop", "holds NaN")
    assert err.source is None  # the original is left as it was


def test_with_source_keeps_a_source_of_its_own():
    err = PllswayInputError("holds NaN", source="inner.csv")
    assert err.with_source("outer.csv") is err
    assert str(err) == "inner.csv: holds NaN"


# -- first_line


@pytest.mark.parametrize("exc, line", [
    (ValueError("one line"), "one line"),
    (ValueError("first\nsecond\nthird"), "first"),
    (ValueError("\n  padded first\nsecond"), "padded first"),  # the text is stripped
    (KeyError(), "KeyError"),
    (RuntimeError("   \n "), "RuntimeError"),
])
def test_first_line_is_the_first_line_or_the_type(exc, line):
    assert first_line(exc) == line


# -- environment_problem


@pytest.mark.parametrize("code, words", [
    (errno.ENOSPC, "disk is full"), (errno.EDQUOT, "quota"), (errno.EFBIG, "larger"),
    (errno.EMFILE, "too many open files"), (errno.ENOMEM, "out of memory"),
])
def test_environment_errnos_are_the_machines_problem(code, words):
    exc = OSError(code, "strerror", "/out/model.json")
    problem = environment_problem(exc)
    assert words in problem
    assert problem.endswith(" (/out/model.json)")


def test_an_environment_errno_without_a_file_names_none():
    assert environment_problem(OSError(errno.ENOSPC, "No space left on device")) == (
        "the disk is full")


def test_the_environment_errnos_are_exactly_the_documented_five():
    assert set(ENVIRONMENT_ERRNOS) == {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EMFILE,
                                       errno.ENOMEM}


@pytest.mark.parametrize("exc", [
    OSError(errno.EROFS, "Read-only file system", "/ro/out"),  # a path the user named
    PermissionError(errno.EACCES, "Permission denied", "/x"),
    FileNotFoundError(errno.ENOENT, "No such file or directory", "/missing"),
    IsADirectoryError(errno.EISDIR, "Is a directory", "/tmp"),
    OSError("no errno at all"),
])
def test_other_os_errors_are_not_the_environment(exc):
    assert environment_problem(exc) is None


@pytest.mark.parametrize("exc", [PllswayInputError("bad"), ValueError("x"),
                                 PllswayInternalError("a bug"), KeyboardInterrupt()])
def test_input_errors_and_bugs_are_not_the_environment(exc):
    assert environment_problem(exc) is None


def test_memory_error_is_out_of_memory():
    assert environment_problem(MemoryError()) == "out of memory"
    assert environment_problem(MemoryError("Unable to allocate 8 GiB")) == "out of memory"


def test_an_environment_error_says_its_own_message():
    exc = PllswayEnvironmentError("the worker pool could not start")
    assert environment_problem(exc) == "the worker pool could not start"
