"""The compiled peak of the normalised cross-correlation over lags
(`pllsway.signal._correlation.peak_rows`), against a plain numpy evaluation of
docs/conventions.md "Sinusoid extraction" step 3 at every lag:

    rho(j) = sum_{k>=j} y(k) x(k-j) / sqrt(sum_{k>=j} y(k)^2 sum_{k<N-j} x(k)^2),

x(k) = cos(w k), and with the whole record's energies sum_k y(k)^2 and sum_k x(k)^2 in
place of the overlap's for the "full" normalisation. The inputs (DTFT, lag rotations,
energies) are built here from their definitions in the function's docstring.
"""

import numpy as np
import pytest

from pllsway.signal._correlation import peak_rows


def tables(y, w, n_lags, overlap=True):
    """peak_rows' inputs for record `y` and angular frequencies `w` (rad/sample)."""
    n, L = y.size, int(max(n_lags.max(), 1))
    k, j = np.arange(n), np.arange(L)
    Y = np.exp(-1j * np.outer(w, k)) @ y  # DTFT at each w
    rot = np.exp(-1j * np.outer(w, j))  # exp(-i w j)
    if overlap:  # cos^2 energy over the overlap, k < N - j
        ex = np.array([[np.sum(np.cos(wr * k[: n - jj]) ** 2) for jj in j] for wr in w])
    else:
        ex = np.repeat(np.sum(np.cos(np.outer(w, k)) ** 2, axis=1)[:, None], L, axis=1)
    ey_tail = np.cumsum((y ** 2)[::-1])[::-1]  # sum_{k>=j} y(k)^2
    return y, Y, rot, ex, np.asarray(n_lags, np.int64), ey_tail, overlap


def rho_numpy(y, wr, lags, overlap=True):
    """rho(j) for j < lags, straight from the formula."""
    n = y.size
    out = np.empty(lags)
    for j in range(lags):
        x = np.cos(wr * np.arange(n - j))
        num = np.dot(y[j:], x)
        if overlap:
            energy = np.sum(y[j:] ** 2) * np.sum(x ** 2)
        else:  # the whole record's energies
            energy = np.sum(y ** 2) * np.sum(np.cos(wr * np.arange(n)) ** 2)
        out[j] = num / np.sqrt(energy)
    return np.clip(out, -1, 1)


@pytest.mark.parametrize("overlap", [True, False])
def test_peak_is_the_numpy_maximum_over_lags(rng, overlap):
    fs, n = 100.0, 700
    y = rng.normal(size=n)
    y -= y.mean()
    f = rng.uniform(0.3, 2.0, 12)
    w = 2 * np.pi * f / fs
    n_lags = np.ceil(fs / f).astype(int)  # one period of each frequency
    rho, J = peak_rows(*tables(y, w, n_lags, overlap))
    for r in range(f.size):
        ref = rho_numpy(y, w[r], n_lags[r], overlap)
        top2 = np.sort(ref)[-2:]
        assert top2[1] - top2[0] > 1e-9  # no near-tie, so the argmax is unambiguous
        assert J[r] == np.argmax(ref)
        # float rounding: sums of 700 terms of order 1, recurrence vs direct dot products
        assert rho[r] == pytest.approx(ref.max(), abs=1e-12)


def test_rows_may_have_fewer_lags_than_the_table(rng):
    y = rng.normal(size=300)
    w = 2 * np.pi * np.array([0.5, 1.5, 3.0]) / 100.0
    n_lags = np.array([200, 67, 5])
    rho, J = peak_rows(*tables(y, w, n_lags))
    for r in range(3):
        ref = rho_numpy(y, w[r], n_lags[r])
        assert 0 <= J[r] < n_lags[r] and J[r] == np.argmax(ref)
        assert rho[r] == pytest.approx(ref.max(), abs=1e-12)  # as above


@pytest.mark.parametrize("shift", [0, 13, 57])
def test_a_delayed_cosine_peaks_at_its_delay_with_rho_one(shift):
    """y(k) = cos(w (k - J0)): at lag J0 the overlap is the cosine itself, rho = 1 (the
    textbook case), and no other lag of the period reaches it."""
    n, w = 800, 2 * np.pi * 0.8 / 100.0
    y = np.cos(w * (np.arange(n) - shift))
    rho, J = peak_rows(*tables(y, np.array([w]), np.array([125])))
    assert J[0] == shift
    assert rho[0] <= 1.0
    assert rho[0] == pytest.approx(1.0, abs=1e-12)  # float rounding of the ratio


def test_the_first_lag_of_equal_peaks_is_taken():
    """A constant record against the cosine of w = 0 (a constant) correlates perfectly at
    every lag, rho(j) = (N - j) / sqrt((N - j)^2) = 1: the first lag, J = 0, is returned."""
    y = np.ones(50)
    rho, J = peak_rows(*tables(y, np.array([0.0]), np.array([10])))
    assert J[0] == 0
    assert rho[0] == pytest.approx(1.0, abs=1e-12)  # as above


def test_a_row_of_no_lags_has_no_peak(rng):
    y = rng.normal(size=100)
    rho, J = peak_rows(*tables(y, np.array([0.1, 0.2]), np.array([0, 10])))
    assert rho[0] == -np.inf and J[0] == 0
    assert rho[1] == pytest.approx(rho_numpy(y, 0.2, 10).max(), abs=1e-12)  # as above


def test_zero_energy_gives_zero_not_nan():
    # an all-zero record: the denominator is 0, and rho is 0 rather than 0/0
    rho, J = peak_rows(*tables(np.zeros(40), np.array([0.3]), np.array([8])))
    assert rho[0] == 0.0 and J[0] == 0


def test_more_lags_than_the_table_holds_is_refused(rng):
    y, Y, rot, ex, _, ey_tail, overlap = tables(rng.normal(size=50), np.array([0.3]),
                                                np.array([5]))
    with pytest.raises(ValueError, match="n_lags exceeds the lags of rot"):
        peak_rows(y, Y, rot, ex, np.array([6], np.int64), ey_tail, overlap)
