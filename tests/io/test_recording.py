"""What every reader shares: units read from column headers, short gaps interpolated."""

import numpy as np
import pytest

from pllsway import PllswayInputError
from pllsway.io.recording import interpolate_gaps, unit_from_header


@pytest.mark.parametrize("header, expected", [
    ("COPx[cm]", "cm"), ("temps (en ms)", "ms"), ("Angle(degre)", "deg"),
    ("Barycentre y (mm)", "mm"), ("Time[s]", "s"), ("Fz[N]", None), ("cop", None),
    ("time_s", "s"), ("platform_deg", "deg"), ("cop_mm", "mm"), ("axis_x", None)])
def test_units_read_from_headers(header, expected):
    assert unit_from_header(header) == expected


def test_interpolate_gaps_fills_short_and_refuses_long():
    x = np.arange(100.0)
    x[10:13] = np.nan
    filled, k = interpolate_gaps(x, 100.0, 0.05, source="f", field_name="cop")
    assert k == 3 and np.allclose(filled, np.arange(100.0))
    x[40:60] = np.nan
    with pytest.raises(PllswayInputError, match="the longest gap is 0.2 s"):
        interpolate_gaps(x, 100.0, 0.05, source="f", field_name="cop")
