"""`pllsway report`: report.html escapes text from the inputs, embeds every figure, needs
nothing from the network, and opens in a real browser."""

import html
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import run_cli

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


@pytest.fixture(scope="module")
def reported(demo_fit, tmp_path_factory):
    """A copy of the demo cohort with one subject folder renamed, fitted, and its report."""
    root = tmp_path_factory.mktemp("report")
    shutil.copytree(demo_fit / "cohort", root / "cohort")
    # a hostile folder name: text from inputs must be escaped in the report
    (root / "cohort" / "S9").rename(root / "cohort" / "a<b>&c")
    run_cli("fit", root / "cohort", "--out", root / "fit")
    run_cli("report", root / "fit")
    return root


def test_report_is_escaped_offline_and_has_every_figure(reported):
    text = (reported / "fit" / "report.html").read_text()
    assert "a&lt;b&gt;&amp;c" in text and "<b>&c" not in text  # escaped
    imgs = re.findall(r'<img alt="([^"]*)" src="data:image/png;base64,', text)
    assert len(imgs) >= 5 + 2 * 9  # cohort figures and two per subject at least
    assert sum("with the measured trials" in a for a in imgs) >= 1  # per-subject maps
    assert "http" not in text.replace("https://", "")  # nothing to fetch: works offline
    for name in ("fig07_phase_vs_lambda", "fig08_gain", "fig09_residual_phase",
                 "fig10_dual_frequency", "capture_map"):
        assert (reported / "fit" / "figures" / f"{name}.png").is_file()
    assert html.escape("Table I") in text


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_report_opens_in_chromium(reported, tmp_path):
    """Headless Chromium loads the report, every figure decodes, and a screenshot is kept as
    an artefact (tests/artifacts/report.png)."""
    page = (reported / "fit" / "report.html").as_uri()
    profile = tmp_path / "profile"
    dom = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                          "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                          "--dump-dom", page], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    m = re.search(r'data-figures="([^"]+)"', dom.stdout)
    assert m and m.group(1).endswith(" ok"), m and m.group(1)
    assert int(m.group(1).split()[0]) >= 9  # cohort figures and two subjects' figures at least
    console = [ln for ln in dom.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    assert not [ln for ln in console if "rror" in ln], console
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "report.png"
    subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                    "--window-size=1200,2400", f"--screenshot={shot}", page],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 10_000
