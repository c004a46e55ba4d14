"""The report in a real browser: headless Chromium loads it, every figure decodes, and a
screenshot is kept as an artefact (tests/artifacts/report.png)."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from pllsway.cli import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_report_opens_in_chromium(tmp_path):
    spec = tmp_path / "spec.csv"
    spec.write_text(
        "subject,label,tau_d_s,f_q_hz,A_q_mm,phi_q_rad,tau_f_s,A_f,g1,g2,g3,noise_sd_mm,"
        "noise_peaks_hz,noise_peak_radius,noise_drift_pole,trials\n"
        "A1,F,0.2,0.6,0.5,0,0.5,6,2,0,0.3,0.8,0.4 0.9,0.99,0.9,0.45@1 0.55@1.2 0.7@1 0.8@1.4\n"
        "B2,M,0.3,0.7,0.8,1,0.4,8,2.5,0,0.3,1.0,0.4 0.9,0.99,0.9,0.5@1 0.6@1 0.75@1.2 0.85@1\n")
    assert CliRunner().invoke(main, ["synth", str(spec), "--out", str(tmp_path / "c")]
                              ).exit_code == 0
    assert CliRunner().invoke(main, ["fit", str(tmp_path / "c"), "--out", str(tmp_path / "f"),
                                     "--jobs", "1"]).exit_code == 0
    assert CliRunner().invoke(main, ["report", str(tmp_path / "f")]).exit_code == 0
    page = (tmp_path / "f" / "report.html").as_uri()
    profile = tmp_path / "profile"
    dom = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                          "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                          "--dump-dom", page], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    m = re.search(r'data-figures="([^"]+)"', dom.stdout)
    assert m and m.group(1).endswith(" ok"), m and m.group(1)
    assert int(m.group(1).split()[0]) >= 9  # cohort figures and two subjects' figures
    console = [ln for ln in dom.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    assert not [ln for ln in console if "rror" in ln], console
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "report.png"
    subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}",
                    "--window-size=1200,2400", f"--screenshot={shot}", page],
                   capture_output=True, timeout=120, check=True)
    assert shot.stat().st_size > 10_000
