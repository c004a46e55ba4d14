"""Public data sets on demand: fetched through the local stand-in for their origin, checked
by sha256, refused when a byte differs."""

import hashlib
import os
import shutil

import pytest

import pllsway
from pllsway.io import datasets

from conftest import DATA, needs_data


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@needs_data
def test_every_registered_file_is_at_the_origin_with_its_hash():
    origin = DATA
    for name in datasets.DATASETS:
        for file, (sha, size, url) in datasets.files(name).items():
            src = origin / name / file
            assert src.stat().st_size == size, src
            assert _sha256(src) == sha, src
            assert url.startswith("https://raw.githubusercontent.com/") and "/" in url[34:]


@needs_data
def test_fetch_copies_checks_and_caches(tmp_path, monkeypatch):
    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    folder = pllsway.datasets.fetch("santos-duarte-2016-bds", "BDS0000[12].txt")
    got = sorted(p.name for p in folder.iterdir())
    assert got == ["BDS00001.txt", "BDS00002.txt"]
    sha, _, _ = datasets.files("santos-duarte-2016-bds")["BDS00001.txt"]
    assert _sha256(folder / "BDS00001.txt") == sha
    # a second fetch uses the cache: it works with the origin gone
    monkeypatch.setenv(datasets.ORIGIN_ENV, str(tmp_path / "nowhere"))
    assert datasets.path("santos-duarte-2016-bds", "BDS00001.txt") == folder / "BDS00001.txt"


@needs_data
def test_a_changed_byte_is_refused_and_not_kept(tmp_path, monkeypatch):
    origin = tmp_path / "origin" / "santos-duarte-2016-bds"
    origin.mkdir(parents=True)
    src = DATA / "santos-duarte-2016-bds" / "BDS00003.txt"
    shutil.copyfile(src, origin / src.name)
    data = bytearray((origin / src.name).read_bytes())
    data[100] ^= 1
    (origin / src.name).write_bytes(bytes(data))
    monkeypatch.setenv(datasets.ORIGIN_ENV, str(tmp_path / "origin"))
    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    with pytest.raises(pllsway.PllswayInputError, match="refused.*hash"):
        datasets.path("santos-duarte-2016-bds", src.name)
    assert not (tmp_path / "cache" / "santos-duarte-2016-bds" / src.name).exists()


def test_unknown_names_and_a_missing_origin_say_what_to_do(tmp_path, monkeypatch):
    with pytest.raises(pllsway.PllswayInputError, match="no data set 'tilt'; there are"):
        datasets.fetch("tilt")
    with pytest.raises(pllsway.PllswayInputError, match="has no file 'x.txt'"):
        datasets.path("mosickosci-tilt", "x.txt")
    monkeypatch.setenv(datasets.ORIGIN_ENV, str(tmp_path))
    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    with pytest.raises(pllsway.PllswayInputError, match=datasets.ORIGIN_ENV):
        datasets.path("mosickosci-tilt", "mssq.csv")
    assert os.environ[datasets.ORIGIN_ENV] == str(tmp_path)


@needs_data
def test_a_file_of_the_wrong_size_is_refused_before_it_is_copied(tmp_path, monkeypatch):
    # a 3 GB file was copied and hashed for 49 s before a 521 kB entry refused it
    origin = tmp_path / "origin" / "santos-duarte-2016-bds"
    origin.mkdir(parents=True)
    (origin / "BDS00003.txt").write_bytes(b"x" * 10)
    copied = []
    monkeypatch.setattr(datasets.shutil, "copyfile", lambda *a: copied.append(a))
    monkeypatch.setenv(datasets.ORIGIN_ENV, str(tmp_path / "origin"))
    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    with pytest.raises(pllsway.PllswayInputError, match="has 10 bytes where the data set"):
        datasets.path("santos-duarte-2016-bds", "BDS00003.txt")
    assert copied == []


@needs_data
def test_a_cached_file_is_readable_as_any_output(tmp_path, monkeypatch):
    # cached files were created 0600 (the download's temporary file)
    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    old = os.umask(0o022)
    try:
        got = datasets.path("santos-duarte-2016-bds", "BDS00001.txt")
    finally:
        os.umask(old)
    assert got.stat().st_mode & 0o777 == 0o644


def test_a_full_disk_is_the_environment_s_error_not_a_missing_origin(tmp_path, monkeypatch):
    # a full cache exited 2 with a hint to set the origin variable, even when it was set
    import errno

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setenv(datasets.ORIGIN_ENV, str(tmp_path / "origin"))
    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(datasets, "_pooch", lambda name: type("P", (), {"fetch": full})())
    with pytest.raises(OSError) as err:
        datasets.path("santos-duarte-2016-bds", "BDS00001.txt")
    assert err.value.errno == errno.ENOSPC and not isinstance(err.value,
                                                              pllsway.PllswayInputError)


@needs_data
def test_a_fetch_holds_the_cache_folder_and_cleans_what_a_killed_one_left(tmp_path, monkeypatch):
    # issue: datasets was the one writing command outside the lock discipline
    import subprocess
    import sys

    from pllsway.io.fit_folder import LOCK_FILE

    monkeypatch.setenv(datasets.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setenv(datasets.ORIGIN_ENV, str(DATA))
    folder = tmp_path / "cache" / "santos-duarte-2016-bds"
    folder.mkdir(parents=True)
    (folder / "tmpab12cd").write_bytes(b"half a download")  # pooch's temporary, killed
    # another process holding the folder's lock refuses the fetch, naming the folder
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pllsway.io.fit_folder import output_lock\n"
         "with output_lock(sys.argv[1]):\n    print('held', flush=True); time.sleep(30)",
         str(folder)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(pllsway.PllswayInputError, match="another pllsway run"):
            datasets.fetch("santos-duarte-2016-bds", "BDS00001.txt")
        assert (folder / "tmpab12cd").exists()  # nothing touched under another's lock
    finally:
        holder.kill()  # SIGKILL: its lock stays behind, naming a process that is gone
        holder.wait()
        holder.stdout.close()
    assert (folder / LOCK_FILE).exists()
    # its process gone, the lock is stale: the fetch takes it, removes the leftover
    got = datasets.fetch("santos-duarte-2016-bds", "BDS00001.txt")
    assert sorted(p.name for p in got.iterdir()) == ["BDS00001.txt"]
