"""Shared fixtures and helpers."""

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway.cli import main
from pllsway.io import datasets

#: Public lab recordings (C3D force plates, Santos & Duarte quiet standing, tilt recordings),
#: kept outside the repository in ../shared/data, which stands in for their public origins:
#: the tests fetch them through `pllsway.datasets` (hash-checked) into a temporary cache.
ROOT = Path(__file__).resolve().parents[1]
#: Set (to anything but "" or "0") where the data must be there: CI (.ci/run). Their tests
#: then fail instead of being skipped.
REQUIRE_DATA_ENV = "PLLSWAY_REQUIRE_DATA"


def _git_common_root(root: Path) -> Path | None:
    """The folder of the main checkout when `root` is a git worktree of it (else `root`)."""
    import subprocess

    try:
        common = subprocess.run(["git", "-C", str(root), "rev-parse", "--git-common-dir"],
                                capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return (root / common.stdout.strip()).resolve().parent


def data_origin() -> Path | None:
    """The local origin of the public data sets: `datasets.ORIGIN_ENV` when set, else
    ``shared/data`` beside the repository, or beside the main checkout of a git worktree."""
    if os.environ.get(datasets.ORIGIN_ENV):
        return Path(os.environ[datasets.ORIGIN_ENV])
    for root in (ROOT, _git_common_root(ROOT)):
        if root is not None and (root.parent / "shared" / "data").is_dir():
            return root.parent / "shared" / "data"
    return None


DATA = data_origin()
if DATA is not None:
    os.environ[datasets.ORIGIN_ENV] = str(DATA)
os.environ.setdefault(datasets.CACHE_ENV, tempfile.mkdtemp(prefix="pllsway-datasets-"))
HAVE_DATA = DATA is not None and DATA.is_dir()
if not HAVE_DATA and os.environ.get(REQUIRE_DATA_ENV, "") not in ("", "0"):
    raise pytest.UsageError(
        f"{REQUIRE_DATA_ENV} is set but the public data sets' local origin is missing "
        f"({DATA or 'no ' + datasets.ORIGIN_ENV + ' and no shared/data beside ' + str(ROOT)})")
needs_data = pytest.mark.skipif(not HAVE_DATA, reason="no local origin of the public data "
                                "sets (../shared/data or PLLSWAY_DATASETS_ORIGIN)")


def dataset(name: str) -> Path:
    """The folder of a public data set, fetched through `pllsway.datasets` (a path that
    does not exist when no origin is at hand: the tests that use it are skipped)."""
    return datasets.fetch(name) if HAVE_DATA else datasets.cache_folder() / name


@pytest.fixture(autouse=True)
def _close_figures():
    """Close the figures a test drew (pyplot keeps them, and warns past 20)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.fixture
def rng():
    """A seeded generator, so every test is reproducible."""
    return np.random.default_rng(12345)


def run_cli(*args):
    """Run a pllsway command in this process; fail the test with its output if it fails."""
    r = CliRunner().invoke(main, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    return r


@pytest.fixture(scope="session")
def demo_fit(tmp_path_factory):
    """The bundled demo cohort and its fit, made once for the whole session.

    ``root/cohort`` is ``pllsway synth`` of the demo table (seed 2010, 100 Hz, as
    ``pllsway demo`` makes it) and ``root/fit`` its ``pllsway fit`` with the default options
    (method paper), without the report. Tests must not write into these folders: copy what
    they change.
    """
    root = tmp_path_factory.mktemp("demo")
    run_cli("synth", "--out", root / "cohort", "--seed", 2010)
    run_cli("fit", root / "cohort", "--out", root / "fit")
    return root
