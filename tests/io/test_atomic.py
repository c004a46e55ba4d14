"""Atomic writes (`pllsway.io.atomic`): a file is the previous complete version or the new
one, never a part; nothing temporary is left; outputs are ordinary files (umask)."""

import os

import pytest

from pllsway.io import atomic
from pllsway.io.atomic import atomic_write_bytes, atomic_write_text


def test_a_write_replaces_the_file_whole_and_leaves_nothing_beside_it(tmp_path):
    path = tmp_path / "sub" / "table.csv"  # the folder is made
    atomic_write_text(path, "old\n")
    atomic_write_bytes(path, b"new\n")
    assert path.read_bytes() == b"new\n"
    assert [p.name for p in path.parent.iterdir()] == ["table.csv"]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600


def test_a_write_that_fails_keeps_the_previous_version(tmp_path, monkeypatch):
    path = tmp_path / "model.json"
    atomic_write_text(path, '{"a": 1}\n')

    def full_disk(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", full_disk)
    with pytest.raises(OSError, match="No space"):
        atomic_write_text(path, '{"a": 2}\n')
    assert path.read_text() == '{"a": 1}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["model.json"]  # no temporary file


def test_text_is_utf8_and_a_file_name_that_is_not_is_escaped(tmp_path):
    """A non-UTF-8 byte of a file name reaches Python as a lone surrogate; the file stays
    UTF-8 whatever the locale, with the byte escaped."""
    path = tmp_path / "a.txt"
    atomic_write_text(path, "θ = -90° \udcff")
    assert path.read_bytes() == "θ = -90° \\udcff".encode("utf-8")
