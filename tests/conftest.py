"""Shared fixtures and helpers."""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway.cli import main

#: Public lab recordings (C3D force plates, Santos & Duarte quiet standing, tilt recordings),
#: kept outside the repository in ../shared/data; the tests that read them skip without it.
DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data is not present")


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
