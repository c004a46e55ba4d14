"""Compiled per-sample loop of the whole PLL (numba), batched over independent cases.

The loop is the one place where a per-sample recursion is unavoidable: x_p(k) feeds back into
x_d(k) through the loop filter and the oscillator. numba compiles it on first use (cached on
disk, so later processes load it); `import pllsway` does not import numba at all. Where no
cache folder is writable (a read-only install and an unwritable HOME, with no
``NUMBA_CACHE_DIR``), the kernel is compiled in each process instead of failing: `CACHE`
says which.

Everything of Fig. 4 runs in the one loop (delay, phase detector, loop filter, oscillator,
the two 0.1 Hz low-pass filters, G and the output), so a sample is read once and every
signal written once; the filters do not feed back, so the processor overlaps them with the
oscillator's recursion, which alone sets the time per sample.

Cosines. The trapezoid step of the oscillator is implicit in the phase,
``p = base + beta cos(p)``; it is solved by Newton steps from the explicit predictor
``p0 = base + beta cos(p_prev)``. Instead of evaluating cos and sin of the growing phase
with libm on the critical path (three cosines a sample before), the kernel carries
``(cos p, sin p)`` and rotates it by the phase increment, whose cos and sin come from a
short Taylor series (the increment is omega T, a few hundredths of a radian; libm is used
when it exceeds 0.25 rad). Every 256 samples the pair is recomputed from the phase with
libm, so the rounding of the rotations cannot accumulate: x_p differs from cos(phase) by
less than 1e-13.

Two layouts of the same arithmetic, in the same order (no fastmath), so their results are
bit-identical:

* one case: a plain loop over samples (latency-bound on the phase recursion);
* many cases: samples outer, cases inner, over blocks of up to `BLOCK` cases per thread.
  The cases of a block are independent, so the processor overlaps their recursions; the
  time per sample is then set by the arithmetic (~35 ns per sample-step and core with every
  signal written), not by the latency.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["run_batch", "BLOCK", "SIGNALS", "CACHE"]

#: Most cases integrated together by one thread: enough independent work to hide the
#: recursion's latency, a state (15 x BLOCK doubles) that stays in L1, and blocks long
#: enough that two threads do not share cache lines of the outputs (measured on 2000 cases:
#: 36 ns per sample-step per core with 256, 55 with 32).
BLOCK = 256

#: Names of the signals the kernel writes, in the order of its output array.
SIGNALS = ("u_delayed", "x_d", "x_f", "omega", "phase", "x_p", "x_F", "x_A", "a", "cop")

#: Parameters per case, in the order of the parameter array's columns.
PARAMS = ("shift", "w_q", "phi_q", "tau_f", "A_f", "A_q", "g1", "g2", "g3")



def _cache_probe(x):  # pragma: no cover - never called; numba locates a cache for it
    return x


def _cache_usable() -> bool:
    """Whether numba can cache this module's functions on disk: it raises at decoration
    ("cannot cache function ...: no locator available") when no folder it would use (the
    package's __pycache__, NUMBA_CACHE_DIR, the user's cache) is writable."""
    try:
        numba.njit(cache=True)(_cache_probe)
    except RuntimeError:
        return False
    return True


#: True when the compiled kernel is cached on disk (see the module docstring).
CACHE = _cache_usable()

_RESYNC = 255  # (k & _RESYNC) == 0: cos/sin of the phase recomputed with libm
_NEWTON_TOL = 2e-12  # |beta| dn^2: twice the error (rad) left by the last Newton step
_NEWTON_MAX = 6


@numba.njit(cache=CACHE, nogil=True)
def _rotate(c, s, d):
    """(cos(x + d), sin(x + d)) from (cos x, sin x).

    Taylor series of cos d and sin d for |d| <= 0.25 rad (the first omitted terms, d^14/14!
    and d^15/15!, are below 4e-20 there), evaluated by Estrin's scheme (short dependency
    chains: this sits on the critical path of the recursion); libm beyond.
    """
    if abs(d) <= 0.25:
        d2 = d * d
        d4 = d2 * d2
        d8 = d4 * d4
        cd = ((1.0 - d2 / 2.0) + (1.0 / 24.0 - d2 / 720.0) * d4) + (
            (1.0 / 40320.0 - d2 / 3628800.0) + d4 / 479001600.0) * d8
        sd = d * (((1.0 - d2 / 6.0) + (1.0 / 120.0 - d2 / 5040.0) * d4) + (
            (1.0 / 362880.0 - d2 / 39916800.0) + d4 / 6227020800.0) * d8)
    else:
        cd = math.cos(d)
        sd = math.sin(d)
    return c * cd - s * sd, s * cd + c * sd


@numba.njit(cache=CACHE, nogil=True)
def _nudge(c, s, d):
    """`_rotate` for the Newton correction, |d| ~ 1e-4: series to d^4 and d^5 when
    |d| <= 1e-3 (omitted terms below 2e-21)."""
    if abs(d) <= 1e-3:
        d2 = d * d
        cd = 1.0 - d2 / 2.0 + d2 * d2 / 24.0
        sd = d * (1.0 - d2 / 6.0 + d2 * d2 / 120.0)
        return c * cd - s * sd, s * cd + c * sd
    return _rotate(c, s, d)


@numba.njit(cache=CACHE, nogil=True)
def _phase_step(k, u, ph, c, s, xf, a, w_q, c1, c2, T):
    """One oscillator/loop-filter sample: returns (phase, cos, sin, x_f, a_next).

    ``a`` is the explicit part of the trapezoid increment, T/2 (omega(k-1) + omega_q +
    c1 x_f(k-1)); the implicit part is T/2 c2 u x_p(k), so the phase solves
    ``p = ph + a + beta cos(p)`` with beta = T c2 u / 2. Predictor p0 = ph + a + beta cos(ph),
    then Newton steps. After a step dn the error left is about |beta| dn^2 / 2 (the Newton
    constant f''/2f' of f(p) = p - base - beta cos p), and the steps stop once that is below
    1e-12 rad. One usually suffices: the predictor is within |beta| omega T (~4e-5 rad) of
    the root, |beta| = T^2 A_f |u| / (2 (tau_f + T)) ~ 1e-3; large loop gains take two or
    three.
    """
    hT = 0.5 * T
    beta = hT * c2 * u
    d = a + beta * c  # predictor: p0 - ph
    c0, s0 = _rotate(c, s, d)
    dn = ((a - d) + beta * c0) / (1.0 + beta * s0)
    cp, sp = _nudge(c0, s0, dn)
    d += dn
    n_steps = 1
    while abs(beta) * dn * dn > _NEWTON_TOL and n_steps < _NEWTON_MAX:  # large loop gains
        dn = ((a - d) + beta * cp) / (1.0 + beta * sp)
        cp, sp = _nudge(cp, sp, dn)
        d += dn
        n_steps += 1
    p = ph + d
    if (k & _RESYNC) == 0:
        cp = math.cos(p)
        sp = math.sin(p)
    # x_f(k) = c1 x_f(k-1) + c2 u x_p(k); next a = T/2 (2 omega_q + (1 + c1) x_f(k)), split so
    # that only one product waits for x_p(k)
    xf_k = c1 * xf + (c2 * u) * cp
    q = hT * (1.0 + c1)
    a_next = (2.0 * hT * w_q + q * c1 * xf) + (q * c2 * u) * cp
    return p, cp, sp, xf_k, a_next


@numba.njit(cache=CACHE, nogil=True)
def _biquad(x, z0, z1, b0, b1, b2, a1, a2):
    """One sample through one second-order section (direct form II transposed, as sosfilt):
    returns (y, z0, z1)."""
    y = b0 * x + z0
    return y, b1 * x - a1 * y + z1, b2 * x - a2 * y


@numba.njit(cache=CACHE, nogil=True)
def _delayed(u0, u1, fr):
    """Linear interpolation between the two samples around k - shift."""
    return (1.0 - fr) * u0 + fr * u1


@numba.njit(cache=CACHE, nogil=True, inline="always")
def _taps(k, shift, n):
    """Samples k0, k1 and weight of u(k - shift), the first value held before k = 0."""
    pos = min(max(k - shift, 0.0), n - 1.0)
    k0 = int(math.floor(pos))
    return k0, min(k0 + 1, n - 1), pos - k0


@numba.njit(cache=CACHE, nogil=True)
def _start(par, b, T, ziF):
    """State at k = -1 (quiet standing at omega_q) of case b, in the order of `_STATE`."""
    w_q, tau_f, A_f = par[b, 1], par[b, 3], par[b, 4]
    ph = par[b, 2] - w_q * T
    # a = T/2 (omega(-1) + omega_q + c1 x_f(-1)) = T omega_q; x_F starts in its steady
    # state at omega_q (sosfilt_zi), x_A at 0
    return (tau_f / (tau_f + T), T * A_f / (tau_f + T), ph, math.cos(ph), math.sin(ph), 0.0,
            T * w_q, ziF[0, 0] * w_q, ziF[0, 1] * w_q, ziF[1, 0] * w_q, ziF[1, 1] * w_q,
            0.0, 0.0, 0.0, 0.0)


_STATE = 15  # c1, c2, phase, cos, sin, x_f, a, x_F filter (4), x_A filter (4)


@numba.njit(cache=CACHE, nogil=True)
def _sample(k, ud, w_q, A_q, g1, g2, g3, T, co, c1, c2, ph, c, s, xf, a, f0, f1, f2, f3, e0,
            e1, e2, e3):
    """Sample k of one case: every block of Fig. 4 after the delay (scalars only, so that
    the compiler inlines it). Returns the outputs (in the order of `SIGNALS`, less
    u_delayed) and the new state (phase, cos, sin, x_f, a and the two filters' states)."""
    b0, b1, b2, a1, a2, b0_, b1_, b2_, a1_, a2_ = co
    ph, c, s, xf, a = _phase_step(k, ud, ph, c, s, xf, a, w_q, c1, c2, T)
    om = w_q + xf
    y, f0, f1 = _biquad(om, f0, f1, b0, b1, b2, a1, a2)
    xF, f2, f3 = _biquad(y, f2, f3, b0_, b1_, b2_, a1_, a2_)
    y, e0, e1 = _biquad(0.5 * math.pi * abs(ud), e0, e1, b0, b1, b2, a1, a2)
    xA, e2, e3 = _biquad(y, e2, e3, b0_, b1_, b2_, a1_, a2_)
    dw = xF - w_q
    amp = A_q + g1 * xA + g2 * dw + g3 * xA * dw
    return ((ud * c, xf, om, ph, c, xF, xA, amp, amp * c),
            (ph, c, s, xf, a, f0, f1, f2, f3, e0, e1, e2, e3))


@numba.njit(cache=CACHE, nogil=True, inline="always")
def _store(out, rows, k, b, ud, sig):
    """Write the kept signals of sample k, case b: signal i goes to row rows[i] (-1: not
    kept)."""
    if rows[0] >= 0:
        out[rows[0], k, b] = ud
    for i in range(9):
        if rows[i + 1] >= 0:
            out[rows[i + 1], k, b] = sig[i]


@numba.njit(cache=CACHE, nogil=True)
def _run_block(uT, T, par, co, ziF, out, rows, b0, b1):
    """Cases b0..b1-1: samples outer, cases inner (independent recursions overlap).

    The state is stored field-major, ``st[field, case]``.
    """
    n = uT.shape[0]
    m = b1 - b0
    cot = (co[0], co[1], co[2], co[3], co[4], co[5], co[6], co[7], co[8], co[9])
    st = np.empty((_STATE, m))
    for j in range(m):
        r = _start(par, b0 + j, T, ziF)
        for i in range(_STATE):
            st[i, j] = r[i]
    for k in range(n):
        for j in range(m):
            b = b0 + j
            k0, k1, fr = _taps(k, par[b, 0], n)
            ud = _delayed(uT[k0, b], uT[k1, b], fr)
            sig, new = _sample(k, ud, par[b, 1], par[b, 5], par[b, 6], par[b, 7], par[b, 8], T,
                               cot, st[0, j], st[1, j], st[2, j], st[3, j], st[4, j], st[5, j],
                               st[6, j], st[7, j], st[8, j], st[9, j], st[10, j], st[11, j],
                               st[12, j], st[13, j], st[14, j])
            _store(out, rows, k, b, ud, sig)
            for i in range(13):
                st[i + 2, j] = new[i]


@numba.njit(cache=CACHE, nogil=True)
def _run_one(uT, T, par, co, ziF, out, rows):
    """One case: the same arithmetic as `_run_block`, with the state in registers."""
    n = uT.shape[0]
    shift, w_q, A_q, g1, g2, g3 = par[0, 0], par[0, 1], par[0, 5], par[0, 6], par[0, 7], \
        par[0, 8]
    cot = (co[0], co[1], co[2], co[3], co[4], co[5], co[6], co[7], co[8], co[9])
    c1, c2, ph, c, s, xf, a, f0, f1, f2, f3, e0, e1, e2, e3 = _start(par, 0, T, ziF)
    for k in range(n):
        k0, k1, fr = _taps(k, shift, n)
        ud = _delayed(uT[k0, 0], uT[k1, 0], fr)
        sig, new = _sample(k, ud, w_q, A_q, g1, g2, g3, T, cot, c1, c2, ph, c, s, xf, a, f0,
                           f1, f2, f3, e0, e1, e2, e3)
        _store(out, rows, k, 0, ud, sig)
        ph, c, s, xf, a, f0, f1, f2, f3, e0, e1, e2, e3 = new


@numba.njit(cache=CACHE, parallel=True, nogil=True)
def _run_many(uT, T, par, co, ziF, out, rows, block):
    B = uT.shape[1]
    nblocks = (B + block - 1) // block
    for i in numba.prange(nblocks):
        b0 = i * block
        b1 = min(B, b0 + block)
        _run_block(uT, T, par, co, ziF, out, rows, b0, b1)


def run_batch(U: np.ndarray, fs: float, par: np.ndarray, sos: np.ndarray, zi: np.ndarray,
              signals=SIGNALS):
    """Simulate B cases; returns a dict of the requested `signals`, each a (B, N) array.

    Parameters
    ----------
    U : ndarray, shape (B, N)
        Platform inputs (mm or deg).
    fs : float
        Sampling rate, Hz.
    par : ndarray, shape (B, 9)
        Per-case parameters in the order of `PARAMS`: delay in samples, omega_q (rad/s),
        phi_q (rad), tau_f (s), A_f, A_q (mm), g1, g2, g3.
    sos : ndarray, shape (2, 6)
        The smoothing low-pass H_L (two second-order sections: the kernel is written for
        the paper's fourth-order filter).
    zi : ndarray, shape (2, 2)
        ``sosfilt_zi(sos)``: the x_F filter starts at omega_q times it.
    signals : sequence of str, optional
        Names (from `SIGNALS`) to keep; only those are written (memory traffic bounds large
        batches). Default: all.
    """
    uT = np.ascontiguousarray(np.asarray(U, dtype=np.float64).T)
    par = np.ascontiguousarray(par, dtype=np.float64)
    sos = np.asarray(sos, dtype=np.float64)
    if sos.shape != (2, 6) or np.any(sos[:, 3] != 1.0):
        raise ValueError(f"the kernel needs two normalised second-order sections, got {sos.shape}")
    co = np.ascontiguousarray(sos[:, [0, 1, 2, 4, 5]].ravel())  # b0 b1 b2 a1 a2, per section
    zi = np.ascontiguousarray(zi, dtype=np.float64)
    n, B = uT.shape
    keep = [name for name in SIGNALS if name in signals]
    rows = np.array([keep.index(name) if name in keep else -1 for name in SIGNALS])
    out = np.empty((len(keep), n, B))
    if B == 1:
        _run_one(uT, 1.0 / fs, par, co, zi, out, rows)
    else:
        block = min(BLOCK, -(-B // numba.get_num_threads()))  # every thread gets work
        _run_many(uT, 1.0 / fs, par, co, zi, out, rows, block)
    return {name: out[i].T for i, name in enumerate(keep)}
