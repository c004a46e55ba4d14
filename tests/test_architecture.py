"""Layering: the numerical core imports numpy and scipy only, never the edges."""

import subprocess
import sys

import pytest

CORE = ["pllsway", "pllsway.signal.sinusoids", "pllsway.signal.noise", "pllsway.model.pll", "pllsway.fit.paper",
        "pllsway.fit.subject", "pllsway.fit.measure", "pllsway.fit.evaluate", "pllsway.model.analytic",
        "pllsway.study.synth", "pllsway.study.design", "pllsway.signal.segment", "pllsway.fit.quiet", "pllsway.fit.nls",
        "pllsway.fit.lock", "pllsway.fit.bootstrap", "pllsway.model.capture", "pllsway.study.stats"]
FORBIDDEN = ["matplotlib", "click", "pandas", "tqdm", "ezc3d", "h5py", "pllsway.io",
             "pllsway.cli"]


@pytest.mark.parametrize("module", CORE)
def test_core_does_not_import_edges(module):
    code = (f"import sys, {module}; "
            f"bad = [m for m in {FORBIDDEN!r} if m in sys.modules]; print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"{module} pulls in {out}"


def test_every_command_has_help():
    from click.testing import CliRunner

    from pllsway.cli import main

    for name, cmd in main.commands.items():
        r = CliRunner().invoke(main, [name, "--help"])
        assert r.exit_code == 0 and cmd.help and len(cmd.help) > 20, name


def test_import_loads_no_heavy_module():
    # issue 5: import stays light; scipy.signal alone costs ~0.4 s and numba ~0.3 s, and
    # both load on first use (the PLL kernel, filters, Welch)
    heavy = ["numba", "scipy.signal", "matplotlib", "pandas"]
    code = (f"import sys, pllsway; print(','.join(m for m in {heavy!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"import pllsway loads {out}"
