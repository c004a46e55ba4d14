"""One version: the package's, its installed metadata's and the one the command prints."""

from importlib.metadata import version

from click.testing import CliRunner

import pllsway
from pllsway.cli import main


def test_the_version_is_the_same_everywhere():
    r = CliRunner().invoke(main, ["--version"])
    assert r.exit_code == 0
    assert r.output.strip() == f"pllsway, version {pllsway.__version__}"
    assert version("pllsway") == pllsway.__version__
