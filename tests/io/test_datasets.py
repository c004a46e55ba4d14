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
