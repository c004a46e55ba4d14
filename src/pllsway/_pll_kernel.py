"""Compiled per-sample loop of the PLL (numba), batched over independent cases.

The loop is the one place where a per-sample recursion is unavoidable: x_p(k) feeds back into
x_d(k) through the loop filter and the oscillator. numba compiles it on first use (cached on
disk, so later processes load it); `import pllsway` does not import numba at all.

Two layouts of the same arithmetic, in the same order (no fastmath), so their results are
bit-identical:

* one case: a plain loop over samples (latency-bound: each step waits for its cos);
* many cases: samples outer, cases inner, over blocks of `BLOCK` cases per thread. The cases
  of a block are independent, so the processor overlaps their cos evaluations; this is about
  2.5x faster per core than running the cases one after another.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["loop_batch", "BLOCK"]

#: Cases integrated together by one thread (enough independent work to hide latency).
BLOCK = 64


@numba.njit(cache=True, nogil=True)
def _step(u, ph, xp, xf, om, w_q, c1, c2, T):
    """One sample: returns (phase, x_p, x_d, x_f, omega).

    Implicit step p = base + beta cos(p), by fixed-point iteration from the previous phase:
    the contraction factor is |beta| = T^2 A_f |u| / (2 (tau_f + T)) ~ 1e-3 and the predictor
    is within ~omega T |beta| ~ 1e-4 rad, so two corrections leave less than 1e-9 rad.
    """
    base = ph + 0.5 * T * (om + w_q + c1 * xf)
    beta = 0.5 * T * c2 * u
    p = base + beta * xp
    p = base + beta * math.cos(p)
    p = base + beta * math.cos(p)
    c = math.cos(p)
    xd = u * c
    xf = c1 * xf + c2 * xd
    return p, c, xd, xf, w_q + xf


@numba.njit(cache=True, nogil=True)
def _loop_one(ud, T, w_q, phi_q, tau_f, A_f, omega, phase):
    c1 = tau_f / (tau_f + T)
    c2 = T * A_f / (tau_f + T)
    ph = phi_q - w_q * T  # state at k = -1: quiet standing at omega_q
    xp = math.cos(ph)
    xf = 0.0
    om = w_q
    for k in range(ud.shape[0]):
        ph, xp, xd, xf, om = _step(ud[k], ph, xp, xf, om, w_q, c1, c2, T)
        omega[k] = om
        phase[k] = ph


@numba.njit(cache=True, nogil=True)
def _loop_block(udT, T, w_q, phi_q, tau_f, A_f, b0, b1, omegaT, phaseT):
    m = b1 - b0
    c1 = np.empty(m)
    c2 = np.empty(m)
    ph = np.empty(m)
    xp = np.empty(m)
    xf = np.zeros(m)
    om = np.empty(m)
    for j in range(m):
        b = b0 + j
        c1[j] = tau_f[b] / (tau_f[b] + T)
        c2[j] = T * A_f[b] / (tau_f[b] + T)
        ph[j] = phi_q[b] - w_q[b] * T
        xp[j] = math.cos(ph[j])
        om[j] = w_q[b]
    for k in range(udT.shape[0]):
        for j in range(m):
            b = b0 + j
            p, c, xd, f, o = _step(udT[k, b], ph[j], xp[j], xf[j], om[j], w_q[b], c1[j],
                                   c2[j], T)
            ph[j] = p
            xp[j] = c
            xf[j] = f
            om[j] = o
            omegaT[k, b] = o
            phaseT[k, b] = p


@numba.njit(cache=True, parallel=True, nogil=True)
def _loop_many(udT, T, w_q, phi_q, tau_f, A_f, omegaT, phaseT, block):
    B = udT.shape[1]
    nblocks = (B + block - 1) // block
    for i in numba.prange(nblocks):
        b0 = i * block
        b1 = min(B, b0 + block)
        _loop_block(udT, T, w_q, phi_q, tau_f, A_f, b0, b1, omegaT, phaseT)


def loop_batch(ud: np.ndarray, fs: float, w_q, phi_q, tau_f, A_f):
    """Integrate B independent loops; returns (omega, phase), each (B, N).

    Only the state is stored (memory traffic bounds large batches); the caller derives
    x_p = cos(phase), x_d = u_d x_p and x_f = omega - omega_q.

    Parameters
    ----------
    ud : ndarray, shape (B, N)
        Delayed platform inputs.
    fs : float
        Sampling rate, Hz.
    w_q, phi_q, tau_f, A_f : array_like, shape (B,)
        Per-case parameters (rad/s, rad, s, rad/s per unit).
    """
    ud = np.asarray(ud, dtype=np.float64)
    B = ud.shape[0]
    par = [np.ascontiguousarray(np.broadcast_to(np.asarray(p, float), (B,))) for p in
           (w_q, phi_q, tau_f, A_f)]
    if B == 1:
        out = [np.empty_like(ud) for _ in range(2)]
        _loop_one(np.ascontiguousarray(ud[0]), 1.0 / fs, par[0][0], par[1][0], par[2][0],
                  par[3][0], out[0][0], out[1][0])
        return tuple(out)
    udT = np.ascontiguousarray(ud.T)
    outT = [np.empty_like(udT) for _ in range(2)]
    _loop_many(udT, 1.0 / fs, *par, *outT, BLOCK)
    return tuple(o.T for o in outT)
