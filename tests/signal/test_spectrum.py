"""Spectral peaks of a record (`pllsway.signal.spectrum`): the paper picks stimulus
frequencies from the two largest PSD peaks of quiet sway inside 0.3-1.1 Hz."""

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.signal.spectrum import STIMULUS_BAND_HZ, psd_peaks

FS = 100.0


def test_two_sinusoids_in_noise_give_their_frequencies_largest_first():
    """Two sinusoids of known amplitude in white noise: the peaks are their frequencies
    (within the 8x zero-padded grid, 100 / 16384 Hz, and the Hamming window's bias, far
    below 0.01 Hz at these SNRs), the larger first, and a third one outside the band is
    not among them."""
    rng = np.random.default_rng(4)
    t = np.arange(int(120 * FS)) / FS
    y = (3.0 * np.sin(2 * np.pi * 0.45 * t) + 1.5 * np.sin(2 * np.pi * 0.8 * t)
         + 5.0 * np.sin(2 * np.pi * 0.15 * t) + rng.normal(0, 0.5, t.size))
    freqs, power = psd_peaks(y, FS)
    assert STIMULUS_BAND_HZ == (0.3, 1.1)
    np.testing.assert_allclose(freqs, [0.45, 0.8], atol=0.01)
    # a sinusoid's Welch peak scales with its squared amplitude: 4x between these two,
    # within the noise's share of the bins (a factor 2 is generous)
    assert 2.0 < power[0] / power[1] < 8.0


def test_a_band_with_no_peak_says_so_naming_it():
    t = np.arange(int(60 * FS)) / FS
    with pytest.raises(PllswayInputError, match="no spectral peak inside band"):
        psd_peaks(t * 0.01, FS, band=(0.3, 0.31))  # a ramp: a PSD falling with frequency
