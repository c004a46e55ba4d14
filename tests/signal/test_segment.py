"""Segmentation of a recording into quiet standing and the trial (`segment_recording`)."""

import numpy as np
import pytest

from pllsway.signal.segment import segment_recording

from lab_files import FS, standing_signals


def test_segmentation_finds_still_and_moving_parts():
    n = int(110 * FS)  # 30 s still, 60 s moving (2 s ramp), 20 s still
    _, platform, _ = standing_signals(n, f_platform=0.5, A=1.5)
    platform[int(90 * FS):] += 0.8  # the platform stops off its rest position
    seg = segment_recording(platform, FS)
    assert seg.f_hz == pytest.approx(0.5, abs=1e-3)
    assert seg.amplitude == pytest.approx(1.5, rel=0.02)
    # onset and offset within one period (2 s) of the truth
    assert abs(seg.onset_s - 30.0) < 2.0 and abs(seg.offset_s - 90.0) < 2.0
    # the trial leaves out the ramp (30-32 s); quiet standing ends before the onset
    assert seg.trial[0] / FS >= 32.0 and seg.trial[1] / FS <= 90.0
    assert seg.trial[1] - seg.trial[0] > 50 * FS
    assert seg.quiet[0] == 0 and seg.quiet[1] / FS <= 30.0 - 2.0


def test_still_platform_is_quiet_standing():
    seg = segment_recording(0.001 * np.random.default_rng(0).normal(size=3000), FS)
    assert seg.trial is None and seg.quiet == (0, 3000)
