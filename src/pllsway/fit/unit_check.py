"""A unit mistake the measured responses can show: the CoP's amplitude against the
platform's.

A translating platform's amplitude A and the CoP's response B at its frequency are both in
mm. Standing subjects respond with gains B/A of about 0.5 to 15 (the paper's subjects; the
bundled demo's nine, at 0.25-1.6 mm of platform, have medians of 0.8-16). A platform written
in cm but labelled mm makes A ten times too small and the gain ten times too large; one in
mm labelled cm, or a CoP in m, ten (or a thousand) times too small. Beyond `GAIN_RANGE`,
a factor of three or more outside what standing subjects do, the fit says so: it cannot
tell a unit mistake from a subject that truly responds so, so it warns and does not refuse.
A unit mistake that keeps the gain inside the range (a subject of gain 2 with the platform
in cm: 20) cannot be seen this way.

The check uses the median over the trials (one odd trial is not a unit), and applies to a
translating platform only: a tilt's gain (mm of CoP per deg) has no such range here.
"""

from __future__ import annotations

import numpy as np

__all__ = ["GAIN_RANGE", "gain_unit_warnings"]

#: Median gains B/A (mm/mm) outside which the units are doubted.
GAIN_RANGE = (0.02, 50.0)


def gain_unit_warnings(measurements, platform_unit: str) -> list:
    """Warnings (at most one) on the median gain B/A of `measurements` (module docstring).

    Parameters
    ----------
    measurements : list of TrialMeasurement
        The subject's trials, measured (B_mm, A_platform).
    platform_unit : str
        "mm" or "deg"; a tilt ("deg") gets no check.
    """
    if platform_unit != "mm":
        return []
    gains = np.array([m.B_mm / m.A_platform for m in measurements
                      if np.isfinite(m.B_mm) and np.isfinite(m.A_platform) and m.A_platform > 0])
    if not gains.size:
        return []
    g = float(np.median(gains))
    lo, hi = GAIN_RANGE
    if g > hi:
        return [f"the CoP moves {g:.3g} times as far as the platform (median over the "
                f"trials; standing subjects move 0.5-15 times): is the platform's unit right? "
                f"A platform in cm written as mm makes the gain, and A_f, ten times too large"]
    if g < lo:
        return [f"the CoP moves {g:.3g} times as far as the platform (median over the "
                f"trials; standing subjects move 0.5-15 times): are the units right? A "
                f"platform in mm written as cm, or a CoP in m written as mm, makes the gain "
                f"ten or a thousand times too small"]
    return []
