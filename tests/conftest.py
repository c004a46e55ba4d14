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
DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
if DATA.is_dir():
    os.environ.setdefault(datasets.ORIGIN_ENV, str(DATA))
os.environ.setdefault(datasets.CACHE_ENV, tempfile.mkdtemp(prefix="pllsway-datasets-"))
HAVE_DATA = Path(os.environ.get(datasets.ORIGIN_ENV, "/nonexistent")).is_dir()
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
