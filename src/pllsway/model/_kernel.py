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

Two layouts of the same arithmetic, in the same order (no fastmath, and no operation that
a vector instruction rounds differently), so their results are bit-identical:

* one case (`_run_one`): a plain loop over samples, the state in registers (latency-bound
  on the phase recursion);
* many cases (`_run_block`): samples outer, cases inner, over blocks of up to `BLOCK` cases
  per thread. The block's state is a structure of arrays, a row per quantity, so that each
  stage of a sample is a loop over the cases that the compiler turns into vector
  instructions (SIMD over the batch axis). The phase step's usual case (a step within
  0.25 rad, one or two Newton steps) is computed without a branch for every case; the few
  cases that need another path are then redone one by one with the general code. The
  cosines of libm (the start, and every 256th sample) are taken case by case in loops the
  compiler does not vectorise, so that no vector math library rounds them otherwise.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .._jit import CACHE

__all__ = ["run_batch", "BLOCK", "SIGNALS", "CACHE"]

#: Most cases integrated together by one thread: enough for the vector loops (8 doubles a
#: vector), a work array (33 x BLOCK doubles, 17 kB) that stays in the L1 cache, and blocks
#: long enough that two threads do not share cache lines of the outputs (measured on 2000
#: cases, AVX-512: 64 and 128 ran alike, 256 was 15 % slower, 32 3 % slower).
BLOCK = 64

#: Names of the signals the kernel writes, in the order of its output array.
SIGNALS = ("u_delayed", "x_d", "x_f", "omega", "phase", "x_p", "x_F", "x_A", "a", "cop")

#: Parameters per case, in the order of the parameter array's columns.
PARAMS = ("shift", "w_q", "phi_q", "tau_f", "A_f", "A_q", "g1", "g2", "g3")



_RESYNC = 255  # (k & _RESYNC) == 0: cos/sin of the phase recomputed with libm
_NEWTON_TOL = 2e-12  # |beta| dn^2: twice the error (rad) left by the last Newton step
_NEWTON_MAX = 6
_SERIES_MAX = 0.25  # |d| (rad) up to which `_rotate` uses its series
_NUDGE_MAX = 1e-3  # |d| (rad) up to which `_nudge` uses its short series

# Taylor coefficients 1/n!, as constants: a division by 720.0 is not a multiplication by
# 1/720 in IEEE arithmetic, so the compiler (no fastmath) keeps divisions written as such,
# and ten divisions a sample were a third of a simulation's time
_C4, _C6, _C8, _C10, _C12 = 1 / 24, 1 / 720, 1 / 40320, 1 / 3628800, 1 / 479001600
_S3, _S5, _S7, _S9 = 1 / 6, 1 / 120, 1 / 5040, 1 / 362880
_S11, _S13 = 1 / 39916800, 1 / 6227020800


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _series(c, s, d):
    """(cos(x + d), sin(x + d)) from (cos x, sin x) by the Taylor series of cos d and sin d,
    accurate for |d| <= 0.25 rad (the first omitted terms, d^14/14! and d^15/15!, are below
    4e-20 there), evaluated by Estrin's scheme (short dependency chains: this sits on the
    critical path of the recursion)."""
    d2 = d * d
    d4 = d2 * d2
    d8 = d4 * d4
    cd = ((1.0 - 0.5 * d2) + (_C4 - _C6 * d2) * d4) + ((_C8 - _C10 * d2) + _C12 * d4) * d8
    sd = d * (((1.0 - _S3 * d2) + (_S5 - _S7 * d2) * d4) + (
        (_S9 - _S11 * d2) + _S13 * d4) * d8)
    return c * cd - s * sd, s * cd + c * sd


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _short_series(c, s, d):
    """`_series` to d^4 and d^5, for the Newton correction |d| <= 1e-3 rad (omitted terms
    below 2e-21)."""
    d2 = d * d
    cd = 1.0 - 0.5 * d2 + _C4 * (d2 * d2)
    sd = d * (1.0 - _S3 * d2 + _S5 * (d2 * d2))
    return c * cd - s * sd, s * cd + c * sd


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def _rotate(c, s, d):
    """(cos(x + d), sin(x + d)) from (cos x, sin x): `_series` for |d| <= 0.25 rad, libm
    beyond."""
    if abs(d) <= _SERIES_MAX:
        return _series(c, s, d)
    cd = math.cos(d)
    sd = math.sin(d)
    return c * cd - s * sd, s * cd + c * sd


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def _nudge(c, s, d):
    """`_rotate` for the Newton correction, |d| ~ 1e-4: `_short_series` when |d| <= 1e-3."""
    if abs(d) <= _NUDGE_MAX:
        return _short_series(c, s, d)
    return _rotate(c, s, d)


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _first_step(u, c, s, a, c2, T):
    """The predictor and one Newton step, as `_newton` takes them in the usual case (the
    series rotations, no branch): returns (beta, d, dn, cos, sin), the predictor's step
    d = p0 - ph, the correction dn and (cos, sin) of ph + d + dn."""
    beta = 0.5 * T * c2 * u
    d = a + beta * c  # predictor: p0 - ph
    c0, s0 = _series(c, s, d)
    dn = ((a - d) + beta * c0) / (1.0 + beta * s0)
    cp, sp = _short_series(c0, s0, dn)
    return beta, d, dn, cp, sp


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _newton_usual(u, c, s, a, c2, T):
    """The phase step's usual case, without a branch (so that many cases run as one vector
    operation): `_first_step`. Returns (d, cos, sin, usual): d = p - ph, and usual is False
    where the general `_newton` takes another path (a step beyond 0.25 rad, a correction
    beyond 1e-3 rad, a second Newton step, or a NaN), so that its result must be replaced
    by `_newton`'s."""
    beta, d, dn, cp, sp = _first_step(u, c, s, a, c2, T)
    usual = (abs(d) <= _SERIES_MAX) & (abs(dn) <= _NUDGE_MAX) & (
        abs(beta) * dn * dn <= _NEWTON_TOL)
    return d + dn, cp, sp, usual


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _newton_two(u, c, s, a, c2, T):
    """`_newton_usual` with a second Newton step where the first does not suffice (the
    loop gains of large A_f and small tau_f), for the loops over many cases: both steps
    are computed for every case and the result chosen, so that there is no branch. One
    case (`_run_one`) takes `_newton_usual`: the second step would lengthen its dependency
    chain."""
    beta, d, dn, cp, sp = _first_step(u, c, s, a, c2, T)
    d1 = d + dn
    one = abs(beta) * dn * dn <= _NEWTON_TOL
    dn2 = ((a - d1) + beta * cp) / (1.0 + beta * sp)  # `_newton`'s loop, once
    cp2, sp2 = _short_series(cp, sp, dn2)
    two = (abs(dn2) <= _NUDGE_MAX) & (abs(beta) * dn2 * dn2 <= _NEWTON_TOL)
    usual = (abs(d) <= _SERIES_MAX) & (abs(dn) <= _NUDGE_MAX) & (one | two)
    if one:
        return d1, cp, sp, usual
    return d1 + dn2, cp2, sp2, usual


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def _newton(u, c, s, a, c2, T):
    """The oscillator's implicit trapezoid step: returns (d, cos, sin) with d = p - ph.

    ``a`` is the explicit part of the increment, T/2 (omega(k-1) + omega_q + c1 x_f(k-1));
    the implicit part is T/2 c2 u x_p(k), so the phase solves ``p = ph + a + beta cos(p)``
    with beta = T c2 u / 2. Predictor p0 = ph + a + beta cos(ph), then Newton steps. After a
    step dn the error left is about |beta| dn^2 / 2 (the Newton constant f''/2f' of
    f(p) = p - base - beta cos p), and the steps stop once that is below 1e-12 rad. One
    usually suffices: the predictor is within |beta| omega T (~4e-5 rad) of the root,
    |beta| = T^2 A_f |u| / (2 (tau_f + T)) ~ 1e-3; large loop gains take two or three.
    In the usual case the arithmetic is `_first_step`'s.
    """
    beta = 0.5 * T * c2 * u
    d = a + beta * c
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
    return d, cp, sp


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _phase(k, u, ph, c, s, a, c2, T):
    """The oscillator's phase at sample k, one case: returns (phase, cos, sin).

    `_newton_usual` where it applies, else `_newton`; every 256 samples the (cos, sin) pair
    carried by rotation is recomputed from the phase with libm, so that the rounding of the
    rotations cannot accumulate.
    """
    d, cp, sp, usual = _newton_usual(u, c, s, a, c2, T)
    if not usual:
        d, cp, sp = _newton(u, c, s, a, c2, T)
    ph = ph + d
    if (k & _RESYNC) == 0:
        cp = math.cos(ph)
        sp = math.sin(ph)
    return ph, cp, sp


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _biquad(x, z0, z1, b0, b1, b2, a1, a2):
    """One sample through one second-order section (direct form II transposed, as sosfilt):
    returns (y, z0, z1)."""
    y = b0 * x + z0
    return y, b1 * x - a1 * y + z1, b2 * x - a2 * y


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _delayed(U, k, shift, b):
    """u(k - shift) of case b by linear interpolation between the two samples around it,
    the first value held before k = 0."""
    n = U.shape[1]
    pos = min(max(k - shift, 0.0), n - 1.0)
    k0 = int(pos)  # pos >= 0: truncation is the floor
    fr = pos - k0
    return (1.0 - fr) * U[b, k0] + fr * U[b, min(k0 + 1, n - 1)]


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _loop_filter(ud, cp, xf, w_q, c1, c2, T):
    """The loop filter at sample k, after the oscillator's phase: returns (x_f, omega, a).

    x_f(k) = c1 x_f(k-1) + c2 u x_p(k); the next explicit increment of `_newton`,
    a = T/2 (2 omega_q + (1 + c1) x_f(k)), is split so that only one product waits for
    x_p(k).
    """
    hT = 0.5 * T
    xf_k = c1 * xf + (c2 * ud) * cp
    q = hT * (1.0 + c1)
    a_next = (2.0 * hT * w_q + q * c1 * xf) + (q * c2 * ud) * cp
    return xf_k, w_q + xf_k, a_next


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _smoothing(ud, om, cp, w_q, A_q, g1, g2, g3, co, f0, f1, f2, f3, e0, e1, e2, e3):
    """The two smoothing filters, G and the output at sample k: returns (x_F, x_A, a, cop)
    and the filters' next states (x_F's two sections, then x_A's). They do not feed back
    into the phase."""
    b0, b1, b2, a1, a2, b0_, b1_, b2_, a1_, a2_ = co
    y, f0, f1 = _biquad(om, f0, f1, b0, b1, b2, a1, a2)
    xF, f2, f3 = _biquad(y, f2, f3, b0_, b1_, b2_, a1_, a2_)
    y, e0, e1 = _biquad(0.5 * math.pi * abs(ud), e0, e1, b0, b1, b2, a1, a2)
    xA, e2, e3 = _biquad(y, e2, e3, b0_, b1_, b2_, a1_, a2_)
    dw = xF - w_q
    amp = A_q + g1 * xA + g2 * dw + g3 * xA * dw
    return (xF, xA, amp, amp * cp), (f0, f1, f2, f3, e0, e1, e2, e3)


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _start(par, b, T, ziF):
    """State at k = -1 (quiet standing at omega_q) of case b: (c1, c2, phase, cos, sin,
    x_f, a) and the two filters' states (x_F, then x_A)."""
    w_q, tau_f, A_f = par[b, 1], par[b, 3], par[b, 4]
    ph = par[b, 2] - w_q * T
    # a = T/2 (omega(-1) + omega_q + c1 x_f(-1)) = T omega_q; x_F starts in its steady
    # state at omega_q (sosfilt_zi), x_A at 0
    return (tau_f / (tau_f + T), T * A_f / (tau_f + T), ph, math.cos(ph), math.sin(ph), 0.0,
            T * w_q), (ziF[0, 0] * w_q, ziF[0, 1] * w_q, ziF[1, 0] * w_q, ziF[1, 1] * w_q,
                       0.0, 0.0, 0.0, 0.0)


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def _run_one(U, T, par, co, ziF, out, rows):
    """One case: the same arithmetic as `_run_block`, in two passes over the samples.

    The first carries the phase's recursion (delay, oscillator, loop filter), its state in
    registers; the second the smoothing filters and the output, which do not feed back.
    Apart, each loop is short enough for the processor to run ahead of its dependency
    chain (together they took a quarter longer).
    """
    n = U.shape[1]
    shift, w_q, A_q, g1, g2, g3 = par[0, 0], par[0, 1], par[0, 5], par[0, 6], par[0, 7], \
        par[0, 8]
    cot = (co[0], co[1], co[2], co[3], co[4], co[5], co[6], co[7], co[8], co[9])
    (c1, c2, ph, c, s, xf, a), (f0, f1, f2, f3, e0, e1, e2, e3) = _start(par, 0, T, ziF)
    kept = np.empty((3, n))  # u_delayed, omega, x_p for the second pass
    for k in range(n):
        ud = _delayed(U, k, shift, 0)
        ph, c, s = _phase(k, ud, ph, c, s, a, c2, T)
        xf, om, a = _loop_filter(ud, c, xf, w_q, c1, c2, T)
        kept[0, k], kept[1, k], kept[2, k] = ud, om, c
        _keep(out, rows, k, 0, 0, ud)
        _keep(out, rows, k, 0, 1, ud * c)
        _keep(out, rows, k, 0, 2, xf)
        _keep(out, rows, k, 0, 3, om)
        _keep(out, rows, k, 0, 4, ph)
        _keep(out, rows, k, 0, 5, c)
    for k in range(n):
        ud, om, cp = kept[0, k], kept[1, k], kept[2, k]
        (xF, xA, amp, cop), (f0, f1, f2, f3, e0, e1, e2, e3) = _smoothing(
            ud, om, cp, w_q, A_q, g1, g2, g3, cot, f0, f1, f2, f3, e0, e1, e2, e3)
        _keep(out, rows, k, 0, 6, xF)
        _keep(out, rows, k, 0, 7, xA)
        _keep(out, rows, k, 0, 8, amp)
        _keep(out, rows, k, 0, 9, cop)


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _keep(out, rows, k, b, i, value):
    """Write signal i (in the order of `SIGNALS`) of sample k, case b, where it is kept:
    to row rows[i] (-1: not kept)."""
    if rows[i] >= 0:
        out[rows[i], b, k] = value


#: Rows of a block's work array (`_run_block`), as offsets into it (row i starts at
#: i * BLOCK): the cases' parameters, their state, and the signals of the sample being
#: computed.
_W_Q, _A_Q, _G1, _G2, _G3, _C1, _C2, _SHIFT = (i * BLOCK for i in range(8))
_PH, _COS, _SIN, _XF, _A = (i * BLOCK for i in range(8, 13))
_FILT = 13 * BLOCK  # the two filters' 8 states
_UD, _D, _CP, _SP, _USUAL = (i * BLOCK for i in range(21, 26))
_OUT = 26 * BLOCK  # x_d, x_f, omega, x_F, x_A, a, cop
_ROWS = 33
#: `SIGNALS` as rows of the work array.
_SIGNAL_ROWS = (_UD, _OUT, _OUT + BLOCK, _OUT + 2 * BLOCK, _PH, _COS, _OUT + 3 * BLOCK,
                _OUT + 4 * BLOCK, _OUT + 5 * BLOCK, _OUT + 6 * BLOCK)


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _block_start(w, par, T, ziF, b0, m):
    """Fill the work array of cases b0..b0+m-1 with their parameters and state at k = -1.

    A scalar loop (the reads of the 2-D `par` keep it from vectorising), so that the start
    phase's cosine is libm's, as in `_run_one`."""
    for j in range(m):
        b = b0 + j
        w[_W_Q + j], w[_A_Q + j] = par[b, 1], par[b, 5]
        w[_G1 + j], w[_G2 + j], w[_G3 + j] = par[b, 6], par[b, 7], par[b, 8]
        w[_SHIFT + j] = par[b, 0]
        (c1, c2, ph, c, s, xf, a), filt = _start(par, b, T, ziF)
        w[_C1 + j], w[_C2 + j] = c1, c2
        w[_PH + j], w[_COS + j], w[_SIN + j], w[_XF + j], w[_A + j] = ph, c, s, xf, a
        for i in range(8):
            w[_FILT + i * BLOCK + j] = filt[i]


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _block_phase(w, U, k, T, b0, m):
    """The delayed input and the oscillator's phase of sample k, for every case of a block:
    the usual case as one loop without branches (vectorised), the others after it."""
    for j in range(m):
        w[_UD + j] = _delayed(U, k, w[_SHIFT + j], b0 + j)
    if (k & _RESYNC) == 0:
        # one sample in 256, case by case: the same code as `_run_one` (a loop with a call
        # of `_newton` in a branch is not vectorised, so libm's cos and sin are the scalar
        # ones there too, never a vector library's, which would round otherwise)
        for j in range(m):
            w[_PH + j], w[_COS + j], w[_SIN + j] = _phase(
                k, w[_UD + j], w[_PH + j], w[_COS + j], w[_SIN + j], w[_A + j], w[_C2 + j], T)
        return
    unusual = 0
    for j in range(m):
        d, cp, sp, usual = _newton_two(w[_UD + j], w[_COS + j], w[_SIN + j], w[_A + j],
                                       w[_C2 + j], T)
        w[_D + j], w[_CP + j], w[_SP + j] = d, cp, sp
        w[_USUAL + j] = usual
        unusual += not usual
    if unusual:
        for j in range(m):
            if w[_USUAL + j] == 0.0:
                w[_D + j], w[_CP + j], w[_SP + j] = _newton(
                    w[_UD + j], w[_COS + j], w[_SIN + j], w[_A + j], w[_C2 + j], T)
    for j in range(m):
        w[_PH + j] = w[_PH + j] + w[_D + j]
        w[_COS + j], w[_SIN + j] = w[_CP + j], w[_SP + j]


@numba.njit(cache=CACHE, error_model="numpy", nogil=True, inline="always")
def _block_after(w, T, co, m):
    """`_loop_filter` and `_smoothing` for every case of a block (one loop without
    branches, vectorised)."""
    F, X = _FILT, _OUT
    for j in range(m):
        ud, cp, w_q = w[_UD + j], w[_COS + j], w[_W_Q + j]
        x_f, om, a = _loop_filter(ud, cp, w[_XF + j], w_q, w[_C1 + j], w[_C2 + j], T)
        (x_F, x_A, amp, cop), (f0, f1, f2, f3, e0, e1, e2, e3) = _smoothing(
            ud, om, cp, w_q, w[_A_Q + j], w[_G1 + j], w[_G2 + j], w[_G3 + j], co, w[F + j],
            w[F + BLOCK + j], w[F + 2 * BLOCK + j], w[F + 3 * BLOCK + j],
            w[F + 4 * BLOCK + j], w[F + 5 * BLOCK + j], w[F + 6 * BLOCK + j],
            w[F + 7 * BLOCK + j])
        # written out, not looped over: a loop inside would keep this one from vectorising
        w[X + j], w[X + BLOCK + j], w[X + 2 * BLOCK + j] = ud * cp, x_f, om
        w[X + 3 * BLOCK + j], w[X + 4 * BLOCK + j] = x_F, x_A
        w[X + 5 * BLOCK + j], w[X + 6 * BLOCK + j] = amp, cop
        w[_XF + j], w[_A + j] = x_f, a
        w[F + j], w[F + BLOCK + j], w[F + 2 * BLOCK + j], w[F + 3 * BLOCK + j] = f0, f1, f2, f3
        w[F + 4 * BLOCK + j], w[F + 5 * BLOCK + j] = e0, e1
        w[F + 6 * BLOCK + j], w[F + 7 * BLOCK + j] = e2, e3


@numba.njit(cache=CACHE, error_model="numpy", nogil=True)
def _run_block(U, T, par, co, ziF, out, rows, b0, b1):
    """Cases b0..b1-1 (at most `BLOCK`): samples outer, cases inner.

    The cases' state lives in one work array, a row per quantity and a column per case
    (structure of arrays), so that each stage of a sample is one loop over the cases that
    the compiler turns into vector instructions; the phase's unusual cases (large steps and
    gains) are then redone one by one with the general code. Every case sees the arithmetic
    of `_run_one` in the same order.
    """
    n = U.shape[1]
    m = b1 - b0
    cot = (co[0], co[1], co[2], co[3], co[4], co[5], co[6], co[7], co[8], co[9])
    # one flat array with rows at constant offsets, allocated here: the compiler then knows
    # that no two rows overlap and turns the loops over the cases into vector instructions
    w = np.empty(_ROWS * BLOCK)
    _block_start(w, par, T, ziF, b0, m)
    for k in range(n):
        _block_phase(w, U, k, T, b0, m)
        _block_after(w, T, cot, m)
        for i in range(10):
            if rows[i] >= 0:
                src = _SIGNAL_ROWS[i]
                for j in range(m):
                    out[rows[i], b0 + j, k] = w[src + j]


@numba.njit(cache=CACHE, error_model="numpy", parallel=True, nogil=True)
def _run_many(U, T, par, co, ziF, out, rows, block):
    B = U.shape[0]
    nblocks = (B + block - 1) // block
    for i in numba.prange(nblocks):
        b0 = i * block
        b1 = min(B, b0 + block)
        _run_block(U, T, par, co, ziF, out, rows, b0, b1)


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

    Notes
    -----
    The kernel reads `U` and writes each signal in the (B, N) layout, a case's samples
    contiguous: no transposed copy of the inputs, and C-contiguous rows for the caller.
    """
    U = np.ascontiguousarray(U, dtype=np.float64)
    par = np.ascontiguousarray(par, dtype=np.float64)
    sos = np.asarray(sos, dtype=np.float64)
    if sos.shape != (2, 6) or np.any(sos[:, 3] != 1.0):
        raise ValueError(f"the kernel needs two normalised second-order sections, got {sos.shape}")
    co = np.ascontiguousarray(sos[:, [0, 1, 2, 4, 5]].ravel())  # b0 b1 b2 a1 a2, per section
    zi = np.ascontiguousarray(zi, dtype=np.float64)
    B, n = U.shape
    keep = [name for name in SIGNALS if name in signals]
    rows = np.array([keep.index(name) if name in keep else -1 for name in SIGNALS])
    out = np.empty((len(keep), B, n))  # each signal (B, N), a case's samples contiguous
    if B == 1:
        _run_one(U, 1.0 / fs, par, co, zi, out, rows)
    else:
        block = min(BLOCK, -(-B // numba.get_num_threads()))  # every thread gets work
        _run_many(U, 1.0 / fs, par, co, zi, out, rows, block)
    return {name: out[i] for i, name in enumerate(keep)}
