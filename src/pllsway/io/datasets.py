"""Public recordings on demand: fetched from their origin on first use, checked, cached.

Three public data sets serve the examples, the tutorial and the tests. None is copied into
pllsway: each file is downloaded from the repository its authors published it in (pinned to
one commit), checked against the sha256 in ``pllsway/data/datasets.csv``, and kept in a
cache folder (pooch). A file whose hash differs is refused.

Environment
-----------
PLLSWAY_DATASETS_ORIGIN
    A local folder that stands in for the origins (one sub-folder per data set, named as
    `DATASETS`): for offline machines, CI and the documentation build. Files copied from
    it are checked by hash like downloaded ones.
PLLSWAY_DATASETS_CACHE
    The cache folder (default: the user cache folder of the operating system, e.g.
    ``~/.cache/pllsway``).

Examples
--------
>>> sorted(DATASETS)
['c3d-forceplate-samples', 'mosickosci-tilt', 'santos-duarte-2016-bds']
"""

from __future__ import annotations

import contextlib
import csv
import errno
import os
import shutil
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import PllswayInputError

__all__ = ["Dataset", "DATASETS", "ORIGIN_ENV", "CACHE_ENV", "fetch", "path", "files",
           "cache_folder"]

ORIGIN_ENV = "PLLSWAY_DATASETS_ORIGIN"
CACHE_ENV = "PLLSWAY_DATASETS_CACHE"


@dataclass(frozen=True)
class Dataset:
    """One public data set.

    Attributes
    ----------
    name : str
    description : str
        What it holds, in a sentence.
    licence : str
    citation : str
        Whom to credit where results on it are shown.
    origin : str
        Where its files come from (repository and commit).
    """

    name: str
    description: str
    licence: str
    citation: str
    origin: str


DATASETS = {d.name: d for d in (
    Dataset("mosickosci-tilt",
            "CoP on a sinusoidally tilting platform (+-4 deg at 0.1, 0.2, 0.4 Hz), 3 subjects "
            "x eyes open/closed; each file 60 s still, 60 s moving, 60 s still at 100 Hz, "
            "tab-separated (time ms, angle deg, four load cells kg, CoP x, y mm)",
            "GPL-3.0-or-later",
            "R. Laboissiere, M. Dida (2021), mosickosci, "
            "github.com/Posture-Motion-Sickness/mosickosci",
            "github.com/Posture-Motion-Sickness/mosickosci, commit eabebb1"),
    Dataset("santos-duarte-2016-bds",
            "Quiet standing, 60 s at 100 Hz, 12 trials of one subject (eyes open/closed x "
            "firm/foam); COPx = AP, COPy = ML in cm; BDSinfo*.txt hold the authors' metrics",
            "CC-BY-4.0",
            "D. A. Santos, M. Duarte (2016), A public data set of human balance evaluations, "
            "PeerJ 4:e2648, doi:10.7717/peerj.2648",
            "github.com/demotu/datasets, commit 80fe488"),
    Dataset("c3d-forceplate-samples",
            "C3D files with force plates of types 1-4 (walk-overs and test files, not "
            "standing): for checking a C3D reader's centre of pressure",
            "GPL-3.0 (ezc3d test files), CC-BY-4.0 (BMC Gait.c3d)",
            "pyomeca/ezc3d-testFiles; M. Duarte, BMC (github.com/demotu/BMC)",
            "github.com/pyomeca/ezc3d-testFiles, commit e40a8f8; github.com/demotu/BMC, "
            "commit 1f1c1ab"),
)}


def _registry() -> dict:
    """{dataset: {file: (sha256, bytes, url)}} from pllsway/data/datasets.csv."""
    text = resources.files("pllsway").joinpath("data/datasets.csv").read_text(encoding="utf-8")
    out: dict = {}
    for r in csv.DictReader(text.splitlines()):
        out.setdefault(r["dataset"], {})[r["file"]] = (r["sha256"], int(r["bytes"]), r["url"])
    return out


def _check_name(name: str) -> None:
    if name not in DATASETS:
        raise PllswayInputError(f"no data set {name!r}; there are {', '.join(sorted(DATASETS))}",
                                parameter="name")


def files(name: str) -> dict:
    """The files of data set `name`: ``{file: (sha256, bytes, url)}``."""
    _check_name(name)
    return _registry()[name]


def cache_folder() -> Path:
    """Where fetched files are kept (`CACHE_ENV`, else the user cache folder)."""
    import pooch

    return Path(os.environ.get(CACHE_ENV) or pooch.os_cache("pllsway"))


def _local_copy(src: Path, size: int):
    """A pooch downloader that copies `src`, the local stand-in for a file's origin, once
    its size is the registry's `size` (bytes): a wrong file is refused before it is copied
    and hashed (a 3 GB file took 49 s to be refused for a 521 kB entry)."""
    def download(url, output_file, pooch_obj, check_only=False):
        if check_only:
            return src.is_file()
        if not src.is_file():
            raise FileNotFoundError(f"{src} is not in the folder {ORIGIN_ENV} names")
        got = src.stat().st_size
        if got != size:
            raise ValueError(f"{src} has {got} bytes where the data set's file has {size}: "
                             f"not the file the registry names")
        shutil.copyfile(src, output_file)
    return download


def _pooch(name: str):
    import pooch

    reg = files(name)
    return pooch.create(path=cache_folder() / name, base_url="",
                        registry={f: f"sha256:{h}" for f, (h, _, _) in reg.items()},
                        urls={f: u for f, (_, _, u) in reg.items()}, retry_if_failed=1)


def path(name: str, file: str) -> Path:
    """One file of a data set, fetched (and checked) if it is not in the cache yet.

    Parameters
    ----------
    name : str
        The data set (`DATASETS`).
    file : str
        One of its files (`files`).

    Returns
    -------
    Path
        The cached, hash-checked file.
    """
    reg = files(name)
    if file not in reg:
        raise PllswayInputError(f"data set {name} has no file {file!r}", parameter="file")
    import pooch

    origin = os.environ.get(ORIGIN_ENV)
    downloader = _local_copy(Path(origin) / name / file, reg[file][1]) if origin else None
    pooch.get_logger().setLevel("WARNING")  # a library does not log each download
    try:
        with _held(name):
            got = Path(_pooch(name).fetch(file, downloader=downloader))
    except ValueError as exc:  # pooch: the hash does not match (the file is not kept)
        raise PllswayInputError(f"refused: {exc}", source=f"{name}/{file}") from None
    except OSError as exc:
        if exc.errno in _ENVIRONMENT_ERRNOS:  # the disk, not the data: the environment's
            raise
        hint = (f"the folder {ORIGIN_ENV} names ({origin}) must hold {name}/{file}" if origin
                else f"on an offline machine set {ORIGIN_ENV} to a folder holding the data set")
        raise PllswayInputError(f"cannot fetch ({type(exc).__name__}: {exc}); {hint}",
                                source=f"{name}/{file}") from None
    _readable(got)
    return got


#: Errors of the machine (a full disk, a quota, a file-size limit), which the command line
#: reports as the environment's (exit 4), not as bad input.
_ENVIRONMENT_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


@contextlib.contextmanager
def _held(name: str):
    """Hold data set `name`'s cache folder as every command holds the folder it writes
    (`pllsway.io.fit_folder.output_lock`): two fetches at once wait for neither's file, and
    what a killed fetch left (pooch's temporary ``tmp*`` files, never a registered file) is
    removed by the next."""
    from .fit_folder import output_lock  # its module reads fit tables: imported when used

    folder = cache_folder() / name
    folder.mkdir(parents=True, exist_ok=True)
    with output_lock(folder, parameter=None):
        known = set(files(name))
        for left in folder.glob("tmp*"):
            if left.name not in known and left.is_file():
                left.unlink(missing_ok=True)
        yield folder


def _readable(path: Path) -> None:
    """A cached file readable as any file the user writes (the download's temporary file
    was private, 0600): the umask decides, as for every output."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def fetch(name: str, pattern: str = "*") -> Path:
    """Fetch a data set's files (those matching `pattern`) and return their folder.

    Examples
    --------
    >>> folder = fetch("santos-duarte-2016-bds", "BDS0000[1-2].txt")  # doctest: +SKIP
    >>> sorted(p.name for p in folder.glob("BDS*.txt"))              # doctest: +SKIP
    ['BDS00001.txt', 'BDS00002.txt']
    """
    from fnmatch import fnmatch

    chosen = [f for f in files(name) if fnmatch(f, pattern)]
    if not chosen:
        raise PllswayInputError(f"no file of {name} matches {pattern!r}", parameter="pattern")
    with _held(name) as folder:
        for f in chosen:
            path(name, f)
    return folder
