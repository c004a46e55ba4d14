"""Quiet standing: the QS oscillator buried in noise, and real recordings (`pllsway quiet`)."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from pllsway.cli import main
from pllsway.fit.quiet import analyse_quiet

from conftest import dataset, needs_data

FS = 100.0


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_quiet_analysis_finds_a_buried_oscillator():
    rng = np.random.default_rng(3)
    t = np.arange(6000) / FS
    y = 0.8 * np.cos(2 * np.pi * 0.62 * t) + rng.normal(0, 2.0, t.size)  # SNR -21 dB
    a = analyse_quiet(y, FS)
    assert a.f_q_hz == pytest.approx(0.62, abs=1 / 60)  # within a DFT bin of 60 s
    assert not a.at_band_edge and a.distinctness > 2
    # SNR = 10 log10((A^2 / 2) / var(noise)): -21 dB, measured within 2 dB
    assert a.snr_db == pytest.approx(10 * np.log10(0.32 / 4.0), abs=2.0)


@needs_data
def test_quiet_command_on_santos_duarte(tmp_path):
    files = [dataset("santos-duarte-2016-bds") / f"BDS{k:05d}.txt" for k in (1, 4)]
    r = run("quiet", *files, "--sep", "\\t", "--time-col", "Time[s]", "--cop-col", "COPx[cm]",
            "--json", tmp_path / "q.json")
    assert r.exit_code == 0, r.output
    res = json.loads((tmp_path / "q.json").read_text())
    for v in res.values():
        # measured on this subject's quiet standing (12 trials): the correlation peak in
        # 0.2-2 Hz sits at 0.2-0.4 Hz, at the band's edge, with SNR -7 to -16 dB
        assert 0.2 <= v["f_q_hz"] <= 0.4 and -16.5 <= v["snr_db"] <= -6.5
