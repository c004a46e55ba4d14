"""The shared argument checks of `pllsway._checks`: what each accepts, what it refuses
(a `PllswayInputError` naming the argument), and the edges of each documented range."""

import math

import numpy as np
import pytest

from pllsway._checks import (
    MAX_AXIS_VALUES,
    MAX_FS_HZ,
    MAX_STIMULUS_AMPLITUDE,
    MAX_STIMULUS_HZ,
    as_signal,
    check_band,
    check_fs,
    check_positive,
    check_stimulus_axis,
)
from pllsway.errors import PllswayInputError

# -- as_signal


def test_as_signal_gives_float64_1d_of_the_values():
    out = as_signal([1, 2, 3], "y")
    assert out.dtype == np.float64 and out.shape == (3,)
    np.testing.assert_array_equal(out, [1.0, 2.0, 3.0])


def test_as_signal_accepts_exactly_min_length():
    assert as_signal([0.0, 1.0, 2.0], "y", min_length=3).size == 3


def test_as_signal_refuses_one_sample_short_of_min_length():
    with pytest.raises(PllswayInputError, match=r"^y has 2 samples, at least 3 needed$"):
        as_signal([0.0, 1.0], "y", min_length=3)


@pytest.mark.parametrize("x", [np.zeros((3, 2)), 5.0])
def test_as_signal_refuses_other_than_1d(x):
    with pytest.raises(PllswayInputError, match=r"^cop must be 1-D, got shape"):
        as_signal(x, "cop")


@pytest.mark.parametrize("x", [["a", "b"], [1 + 2j, 3.0], [[1.0], [2.0, 3.0]]])
def test_as_signal_refuses_non_numeric(x):
    with pytest.raises(PllswayInputError, match=r"^platform must be numeric"):
        as_signal(x, "platform")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_as_signal_names_the_count_and_first_non_finite_sample(bad):
    x = np.arange(10.0)
    x[[4, 7]] = bad
    with pytest.raises(PllswayInputError,
                       match=r"^d holds 2 NaN/Inf value\(s\), the first at sample 4$"):
        as_signal(x, "d")


# -- check_positive


@pytest.mark.parametrize("value", [1, 2.5, np.float32(3.0), np.int64(4), 5e-324])
def test_check_positive_accepts_finite_positive_numbers(value):
    assert check_positive(value, "precision") == float(value)


@pytest.mark.parametrize("value", [0, 0.0, -1e-300, -3, np.nan, np.inf])
def test_check_positive_refuses_zero_negative_and_non_finite(value):
    with pytest.raises(PllswayInputError, match=r"^precision=.* must be finite and > 0$"):
        check_positive(value, "precision")


@pytest.mark.parametrize("value", [None, "abc", [1.0, 2.0], "2.5", True, np.True_])
def test_check_positive_refuses_what_is_not_a_number(value):
    with pytest.raises(PllswayInputError, match=r"^at=.* must be a number$"):
        check_positive(value, "at")


@pytest.mark.parametrize("value", [0.0, -0.0, 7.0])
def test_check_positive_with_allow_zero_accepts_zero(value):
    assert check_positive(value, "max_gap_s", allow_zero=True) == value


@pytest.mark.parametrize("value", [-1e-300, np.nan, -np.inf, np.inf])
def test_check_positive_with_allow_zero_refuses_below_zero_and_non_finite(value):
    with pytest.raises(PllswayInputError, match=r"^max_gap_s=.* must be finite and >= 0$"):
        check_positive(value, "max_gap_s", allow_zero=True)


# -- check_fs


@pytest.mark.parametrize("fs", [100, 1e-3, MAX_FS_HZ, np.float32(250)])
def test_check_fs_accepts_rates_up_to_the_limit(fs):
    assert check_fs(fs) == float(fs)


@pytest.mark.parametrize("fs", ["250", True, np.True_, b"100"])
def test_check_fs_refuses_text_and_bools_that_float_would_take(fs):
    with pytest.raises(PllswayInputError, match="is not a number"):
        check_fs(fs)


@pytest.mark.parametrize("fs, words", [
    (0.0, "not a positive number"), (-100.0, "not a positive number"),
    (np.nan, "not a positive number"), (np.inf, "not a positive number"),
    (np.nextafter(MAX_FS_HZ, np.inf), "implausible"), (1e6, "is the unit wrong"),
    (None, "is not a number"), ("fast", "is not a number"),
])
def test_check_fs_refuses_naming_the_parameter_fs(fs, words):
    with pytest.raises(PllswayInputError, match=words) as info:
        check_fs(fs)
    assert info.value.parameter == "fs"
    assert info.value.source is None and info.value.field is None


def test_check_fs_names_the_file_and_field_it_came_from():
    with pytest.raises(PllswayInputError) as info:
        check_fs(0.0, source="S1/trial_a.csv", field="time_s")
    err = info.value
    assert str(err).startswith("S1/trial_a.csv: field 'time_s': sampling rate 0 Hz")
    assert (err.source, err.field, err.parameter) == ("S1/trial_a.csv", "time_s", None)


# -- check_band


@pytest.mark.parametrize("band, fs", [((0.0, 50.0), 100.0), ((0.25, 1.2), 100.0),
                                      ([1, 2], 4.0), (np.array([0.1, 0.2]), 10.0)])
def test_check_band_accepts_0_le_lo_lt_hi_le_nyquist(band, fs):
    assert check_band(band, fs) == (float(band[0]), float(band[1]))


@pytest.mark.parametrize("band", [
    (1.0, 1.0), (1.2, 0.25), (-0.1, 1.0), (0.25, np.nextafter(50.0, np.inf)),
    (np.nan, 1.0), (0.25, np.inf),
])
def test_check_band_refuses_outside_the_range_naming_it(band):
    with pytest.raises(PllswayInputError, match=r"^cop_band=.* must satisfy 0 <= lo < hi "
                                                r"<= fs/2 = 50 Hz$"):
        check_band(band, 100.0, "cop_band")


@pytest.mark.parametrize("band", [0.5, (0.1,), (0.1, 0.2, 0.3), ("lo", "hi"), None])
def test_check_band_refuses_what_is_not_a_pair(band):
    with pytest.raises(PllswayInputError, match=r"^band=.* must be a pair \(lo_hz, hi_hz\)$"):
        check_band(band, 100.0)


# -- check_stimulus_axis


@pytest.mark.parametrize("kind, limit", [("amplitude", MAX_STIMULUS_AMPLITUDE),
                                         ("frequency", MAX_STIMULUS_HZ)])
def test_stimulus_axis_accepts_up_to_its_limit(kind, limit):
    out = check_stimulus_axis([1e-9, 1.0, limit], "axis", kind=kind)
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, [1e-9, 1.0, limit])


def test_stimulus_axis_makes_a_scalar_one_value():
    np.testing.assert_array_equal(check_stimulus_axis(2.0, "amplitudes", kind="amplitude"),
                                  [2.0])


def test_stimulus_axis_accepts_max_axis_values():
    n = check_stimulus_axis(np.ones(MAX_AXIS_VALUES), "freqs_hz", kind="frequency").size
    assert n == MAX_AXIS_VALUES


@pytest.mark.parametrize("kind, limit", [("amplitude", MAX_STIMULUS_AMPLITUDE),
                                         ("frequency", MAX_STIMULUS_HZ)])
@pytest.mark.parametrize("bad", ["zero", "negative", "nan", "inf", "above"])
def test_stimulus_axis_refuses_a_bad_value_naming_the_parameter(kind, limit, bad):
    value = {"zero": 0.0, "negative": -1.0, "nan": math.nan, "inf": math.inf,
             "above": np.nextafter(limit, np.inf)}[bad]
    with pytest.raises(PllswayInputError, match=rf"^amps must be finite, > 0 and <= "
                                                rf"{limit:g} ") as info:
        check_stimulus_axis([1.0, value], "amps", kind=kind)
    assert info.value.parameter == "amps"


@pytest.mark.parametrize("values", [np.ones(MAX_AXIS_VALUES + 1), np.ones((2, 2))])
def test_stimulus_axis_refuses_too_many_or_a_grid_naming_the_parameter(values):
    with pytest.raises(PllswayInputError) as info:
        check_stimulus_axis(values, "freqs_hz", kind="frequency")
    assert info.value.parameter == "freqs_hz"


@pytest.mark.parametrize("values", [["a"], [1 + 1j]])
def test_stimulus_axis_refuses_non_numeric_naming_the_parameter(values):
    with pytest.raises(PllswayInputError) as info:
        check_stimulus_axis(values, "amplitudes", kind="amplitude")
    assert info.value.parameter == "amplitudes"
