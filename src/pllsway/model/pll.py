"""The phase-locked-loop model of sway (paper Fig. 2 and Fig. 4).

Signal flow, all at the sampling rate fs (T = 1/fs):

* delay: the platform u(t) reaches the loop as u_d(t) = u(t - tau_d) (linear interpolation
  between samples; before the record the platform holds its first value);
* phase detector: multiplier, x_d = u_d * x_p (eq. 13);
* loop filter: A_f / (tau_f s + 1), discretised by backward Euler,
  x_f(k) = (tau_f x_f(k-1) + T A_f x_d(k)) / (tau_f + T);
* QS oscillator: unit amplitude, frequency omega = omega_q + x_f, phase integrated by the
  trapezoid rule, x_p = cos(phase). Backward Euler and the trapezoid rule are both implicit,
  so x_d(k) depends on x_p(k): the scalar equation for the phase is solved at each sample
  by Newton steps from the explicit predictor, to an error below 1e-12 rad. The whole
  model runs in one loop compiled with numba (`pllsway.model._kernel`) on first use;
* smoothed frequency x_F: omega through a 4th-order Butterworth low-pass at 0.1 Hz (second
  order sections), started in its quiet-standing steady state x_F = omega_q;
* envelope detector: x_A = H_L{(pi/2)|u_d|} with the same low-pass, started at 0 (eq. 20);
* amplitude a = G(x_A, x_F) of eq. 23 and output y = a x_p (+ AR noise when asked).

With u = 0 the oscillator runs at omega_q: x_p(k) = cos(omega_q k T + phi_q), the QS
oscillator of eq. 3.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, field, fields

import numpy as np

from .._checks import as_signal, check_fs
from ..errors import PllswayInputError
from ..parameters import model_keys
from ..signal.noise import ARNoise

__all__ = ["PLLModel", "SimulationResult", "BatchResult", "simulate_batch", "smoothing_filter",
           "amplitude_gain", "SMOOTHING_CUTOFF_HZ", "MODEL_LIMITS", "within_limits",
           "limits_text"]

#: Cut-off of the low-pass H_L used for x_F and x_A, Hz (paper: "for example ... 0.1 Hz").
SMOOTHING_CUTOFF_HZ = 0.1
#: Order of the Butterworth low-pass H_L (paper: fourth order).
SMOOTHING_ORDER = 4



def amplitude_gain(A_q_mm, g, x_A, dw):
    """Amplitude gain G = A_q + g1 x_A + g2 dw + g3 x_A dw of eq. 23, mm.

    Parameters
    ----------
    A_q_mm : float
        QS oscillator amplitude, mm.
    g : (float, float, float)
        g1 (mm/mm), g2 (mm per rad/s), g3 (per rad/s).
    x_A : float or array_like
        Platform amplitude (the envelope detector's output), mm.
    dw : float or array_like
        Frequency offset omega - omega_q, rad/s.

    Examples
    --------
    >>> round(float(amplitude_gain(0.5, (1.0, 2.0, 0.5), 2.0, 0.1)), 12)  # 0.5 + 2 + 0.2 + 0.1
    2.8
    """
    g1, g2, g3 = g
    x_A = np.asarray(x_A)
    return A_q_mm + g1 * x_A + g2 * dw + g3 * x_A * dw


#: Physical ranges of the model's scalars: (low, high, low excluded). Wide on purpose: they
#: refuse what no body does (a delay of minutes, a 1e308 gain that would overflow the
#: simulation to inf), not what is implausible, which the fit flags (`pllsway.parameters`).
MODEL_LIMITS = {"tau_d_s": (0.0, 10.0, False), "f_q_hz": (0.0, 10.0, True),
                "tau_f_s": (0.0, 1000.0, True), "A_f": (0.0, 1e4, True),
                "A_q_mm": (0.0, 1e3, False), "ar_sigma2_mm2": (0.0, 1e6, False)}


def within_limits(name: str, value: float) -> bool:
    """Whether `value` lies in `MODEL_LIMITS[name]` (a name without limits: any finite)."""
    lo, hi, open_lo = MODEL_LIMITS.get(name, (-np.inf, np.inf, False))
    return bool(np.isfinite(value) and (value > lo if open_lo else value >= lo)
                and value <= hi)


def limits_text(name: str) -> str:
    """`MODEL_LIMITS[name]` in words: ">= 0 and <= 10"."""
    lo, hi, open_lo = MODEL_LIMITS[name]
    return f"{'>' if open_lo else '>='} {lo:g} and <= {hi:g}"


#: Largest |g_i| of eq. 23 (mm/mm, mm per rad/s, per rad/s).
G_LIMIT = 1e6
#: Highest AR order of a noise model (the fits choose 1-30; a long filter only costs).
AR_ORDER_LIMIT = 1000


def _as_float(value, key, source):
    """A number of a model file as float(s): a whole number too large for a float (10**400
    in JSON) is refused by name instead of failing later."""
    try:
        return [float(x) for x in value] if isinstance(value, list) else float(value)
    except OverflowError:
        raise PllswayInputError("is too large for a number", source=source,
                                field=key) from None


def _stable_ar(coeffs) -> tuple:
    """AR coefficients as floats when finite, at most `AR_ORDER_LIMIT` of them, and stable
    (every root of z^n + a_1 z^(n-1) + ... + a_n inside the unit circle: else the noise
    grows without bound)."""
    a = tuple(float(x) for x in coeffs)
    if len(a) > AR_ORDER_LIMIT or not all(np.isfinite(a)):
        raise PllswayInputError(f"ar_coeffs must be at most {AR_ORDER_LIMIT} finite numbers",
                                field="ar_coeffs")
    if a and not _is_stable(a):
        raise PllswayInputError("ar_coeffs describe an unstable AR model (a root on or "
                                "outside the unit circle): its noise would grow without "
                                "bound", field="ar_coeffs")
    return a


@functools.lru_cache(maxsize=256)  # models are copied often (fits, replicates): same noise
def _is_stable(a: tuple) -> bool:
    return bool(np.max(np.abs(np.roots(np.r_[1.0, a]))) < 1.0)


@functools.lru_cache(maxsize=16)
def _smoothing_sos(fs: float, cutoff_hz: float, order: int) -> np.ndarray:
    from scipy.signal import butter  # scipy.signal is slow to import: only when used

    return butter(order, cutoff_hz, btype="low", fs=fs, output="sos")


def smoothing_filter(fs: float, cutoff_hz: float = SMOOTHING_CUTOFF_HZ,
                     order: int = SMOOTHING_ORDER) -> np.ndarray:
    """Second-order sections of the Butterworth low-pass H_L at `cutoff_hz` (Hz).

    The design is cached per sampling rate (it costs more than filtering a trial).
    """
    return _smoothing_sos(float(fs), float(cutoff_hz), int(order)).copy()


@dataclass(frozen=True)
class SimulationResult:
    """Every internal signal of one simulation, sampled at `fs`.

    Attributes
    ----------
    fs : float
        Sampling rate, Hz.
    time : ndarray
        Sample times, s (k / fs).
    u : ndarray
        Platform input, mm (or deg for tilt).
    u_delayed : ndarray
        Input after the propagation delay tau_d.
    x_d : ndarray
        Phase-detector (multiplier) output.
    x_f : ndarray
        Loop-filter output, rad/s.
    omega : ndarray
        Instantaneous oscillator frequency omega_q + x_f, rad/s.
    phase : ndarray
        Oscillator phase, rad (unwrapped).
    x_p : ndarray
        Oscillator output cos(phase), unit amplitude.
    x_F : ndarray
        Smoothed frequency, rad/s (x_F / 2 pi is the F(t) of Fig. 3, Hz).
    x_A : ndarray
        Envelope-detector output, estimate of the platform amplitude, mm.
    a : ndarray
        Oscillator amplitude G(x_A, x_F), mm (NaN when the model's g is undetermined).
    cop : ndarray
        Model CoP a * x_p (+ noise), mm.
    noise : ndarray or None
        The AR noise added to `cop`, mm, when asked for.
    """

    fs: float
    time: np.ndarray
    u: np.ndarray
    u_delayed: np.ndarray
    x_d: np.ndarray
    x_f: np.ndarray
    omega: np.ndarray
    phase: np.ndarray
    x_p: np.ndarray
    x_F: np.ndarray
    x_A: np.ndarray
    a: np.ndarray
    cop: np.ndarray
    noise: np.ndarray | None = None

    @property
    def F(self) -> np.ndarray:
        """Smoothed PLL frequency F(t) = x_F / (2 pi), Hz (Fig. 3)."""
        return self.x_F / (2 * np.pi)

    def to_dict(self) -> dict:
        """Signals as lists, keyed by field name."""
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                for k, v in ((f.name, getattr(self, f.name)) for f in fields(self))}

    def to_dataframe(self):
        """Every signal as a pandas DataFrame indexed by ``time_s``: columns named with their
        units (``u``, ``u_delayed`` and ``x_A`` in the platform's unit, mm or deg).

        pandas is imported here, on use: the model layer does not depend on it.
        """
        import pandas as pd  # presentation hook: see docs/architecture.md

        cols = {"u": self.u, "u_delayed": self.u_delayed, "x_d": self.x_d,
                "x_f_rad_s": self.x_f, "omega_rad_s": self.omega, "phase_rad": self.phase,
                "x_p": self.x_p, "F_hz": self.F, "x_A": self.x_A, "a_mm": self.a,
                "cop_mm": self.cop}
        if self.noise is not None:
            cols["noise_mm"] = self.noise
        return pd.DataFrame(cols, index=pd.Index(self.time, name="time_s"))

    def plot(self, ax=None):
        """The simulation at a glance: platform, model CoP and F(t); returns the Figure
        (`pllsway.app.plotting.plot_simulation`)."""
        from ..app.plotting import plot_simulation  # presentation hook

        return plot_simulation(self, ax=ax)


@functools.lru_cache(maxsize=16)
def _smoothing_zi(fs: float) -> np.ndarray:
    from scipy.signal import sosfilt_zi

    return sosfilt_zi(_smoothing_sos(fs, SMOOTHING_CUTOFF_HZ, SMOOTHING_ORDER))


def _run(U: np.ndarray, fs: float, par: np.ndarray, signals) -> dict:
    """The whole model sample by sample (compiled kernel): the signals asked for, (B, N)."""
    from ._kernel import run_batch  # numba: imported on first simulation only

    sos = _smoothing_sos(float(fs), SMOOTHING_CUTOFF_HZ, SMOOTHING_ORDER)
    return run_batch(U, fs, par, sos, _smoothing_zi(float(fs)), signals)


@dataclass(frozen=True)
class BatchResult:
    """Signals of many simulations, each of shape (B, N) (see `SimulationResult`); a signal
    not asked for (``simulate_batch(..., signals=...)``) is None."""

    fs: float
    u_delayed: np.ndarray | None = None
    omega: np.ndarray | None = None
    phase: np.ndarray | None = None
    x_p: np.ndarray | None = None
    x_F: np.ndarray | None = None
    x_A: np.ndarray | None = None
    a: np.ndarray | None = None
    cop: np.ndarray | None = None
    x_d: np.ndarray | None = None
    x_f: np.ndarray | None = None

    def kept(self, name: str) -> np.ndarray:
        """The signal `name`, shape (B, N); ValueError when it was not kept (``signals``)."""
        value = getattr(self, name)
        if value is None:
            raise ValueError(f"signal {name!r} was not kept: simulate_batch(signals=...) "
                             f"must name it")
        return value

    @property
    def F(self) -> np.ndarray:
        """Smoothed frequency x_F / 2 pi, Hz."""
        return self.kept("x_F") / (2 * np.pi)


def _parameters(models, fs: float) -> np.ndarray:
    """Per-case parameter rows in the kernel's order (`pllsway.model._kernel.PARAMS`)."""
    rows = []
    for m in models:
        g = m.g if m.g is not None else (np.nan,) * 3  # undetermined g: NaN amplitude
        rows.append((m.tau_d_s * fs, m.omega_q, m.phi_q_rad, m.tau_f_s, m.A_f, m.A_q_mm, *g))
    return np.array(rows, dtype=float)


def simulate_batch(models, U, fs, *, signals=None) -> BatchResult:
    """Simulate B cases at once: one model or B models, B platform signals of equal length.

    Parameters
    ----------
    models : PLLModel or sequence of PLLModel
        One model for every row, or one per row.
    U : array_like, shape (B, N)
        Platform signals, mm (deg for tilt).
    fs : float
        Sampling rate, Hz.
    signals : sequence of str, optional
        Names of the `BatchResult` signals to keep (for example ``("phase", "x_p")`` for a
        capture map); the others are not stored and come back as None. Default: all. Large
        batches are bound by memory traffic, so keeping fewer is faster.

    Returns
    -------
    BatchResult
        Noise-free signals, row b for case b; row b equals ``models[b].simulate(U[b], fs)``.
    """
    fs = check_fs(fs)
    U = np.asarray(U, dtype=float)
    if U.ndim != 2 or U.shape[1] < 2 or not np.all(np.isfinite(U)):
        raise PllswayInputError(f"U must be a finite (B, N) array with N >= 2, got {U.shape}")
    B = U.shape[0]
    models = [models] * B if isinstance(models, PLLModel) else list(models)
    if len(models) != B:
        raise PllswayInputError(f"{len(models)} models for {B} platform signals")
    from ._kernel import SIGNALS

    signals = SIGNALS if signals is None else tuple(signals)
    unknown = sorted(set(signals) - set(SIGNALS))
    if unknown:
        raise PllswayInputError(f"signals={unknown!r} unknown; choose from {SIGNALS}")
    sig = _run(U, fs, _parameters(models, fs), signals)
    return BatchResult(fs=fs, **sig)


@dataclass(frozen=True)
class PLLModel:
    """PLL model of one subject's sway (Fig. 4), parameters as in model.json.

    Attributes
    ----------
    tau_d_s : float
        Propagation delay tau_d, s (>= 0).
    f_q_hz : float
        QS oscillator (PLL centre) frequency F_q = omega_q / 2 pi, Hz.
    A_q_mm : float
        QS oscillator amplitude A_q, mm.
    phi_q_rad : float
        QS oscillator phase phi_q, rad.
    tau_f_s : float
        Loop-filter time constant tau_f, s (> 0).
    A_f : float
        Loop-filter gain A_f, rad/s per mm (> 0).
    g : tuple of 3 float, or None
        Amplitude-gain coefficients (g1 mm/mm, g2 mm per rad/s, g3 per rad/s) of eq. 23;
        None when they were not determined (the amplitude is then NaN).
    ar_coeffs : tuple of float
        AR noise coefficients a_1..a_n (eq. 4), empty for no noise model.
    ar_sigma2_mm2 : float
        Driving white-noise variance of the AR model, mm^2.
    """

    tau_d_s: float
    f_q_hz: float
    A_q_mm: float
    phi_q_rad: float
    tau_f_s: float
    A_f: float
    g: tuple | None = (0.0, 0.0, 0.0)
    ar_coeffs: tuple = field(default_factory=tuple)
    ar_sigma2_mm2: float = 0.0

    def __post_init__(self):
        for name in MODEL_LIMITS:
            value = getattr(self, name)
            if not within_limits(name, value):
                raise PllswayInputError(f"{name}={value!r} is not physical (must be "
                                        f"{limits_text(name)})", field=name)
        if self.g is not None:
            g = tuple(float(x) for x in self.g)
            if len(g) != 3 or not all(np.isfinite(g)) or max(map(abs, g)) > G_LIMIT:
                raise PllswayInputError(f"g={self.g!r} must be 3 finite numbers within "
                                        f"+-{G_LIMIT:g}", field="g")
            object.__setattr__(self, "g", g)
        object.__setattr__(self, "ar_coeffs", _stable_ar(self.ar_coeffs))

    @property
    def omega_q(self) -> float:
        """QS oscillator angular frequency, rad/s."""
        return 2 * np.pi * self.f_q_hz

    @property
    def noise(self) -> ARNoise | None:
        """The AR noise model, or None when the model has none."""
        if not self.ar_coeffs and self.ar_sigma2_mm2 == 0:
            return None
        return ARNoise(coeffs=self.ar_coeffs, sigma2_mm2=self.ar_sigma2_mm2)

    def amplitude(self, x_A, x_F):
        """Amplitude gain a = G(x_A, x_F) of eq. 23, mm (x_A mm, x_F rad/s)."""
        if self.g is None:
            return np.full(np.broadcast(x_A, x_F).shape, np.nan)
        return amplitude_gain(self.A_q_mm, self.g, x_A, np.asarray(x_F) - self.omega_q)

    def simulate(self, u, fs, *, noise: bool = False, seed=None) -> SimulationResult:
        """Drive the model with platform samples.

        Parameters
        ----------
        u : array_like, shape (N,)
            Platform displacement, mm (deg for a tilting platform), on a uniform clock.
        fs : float
            Sampling rate, Hz.
        noise : bool, optional
            Add AR noise from the model's noise model (default False: noise-free).
        seed : int or numpy.random.Generator, optional
            Seed of the noise; required for reproducible noisy output.

        Returns
        -------
        SimulationResult
            All internal signals (x_p, omega, x_F, x_A, a, cop, ...).

        Examples
        --------
        >>> import numpy as np
        >>> m = PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0,
        ...              tau_f_s=1.0, A_f=8.0, g=(1.0, 0.0, 0.0))
        >>> fs = 100.0
        >>> r = m.simulate(np.zeros(1000), fs)
        >>> bool(np.allclose(r.cop, 0.5 * np.cos(2 * np.pi * 0.6 * np.arange(1000) / fs)))
        True
        """
        fs = check_fs(fs)
        u = as_signal(u, "u", min_length=2)
        n = u.size
        t = np.arange(n) / fs
        r = simulate_batch(self, u[None, :], fs)
        cop = r.kept("cop")[0]
        d = None
        if noise:
            model = self.noise
            if model is None:
                raise PllswayInputError("noise=True but the model has no AR noise model")
            rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
            d = model.synthesize(n, rng)
            cop = cop + d
        row = {k: r.kept(k)[0] for k in ("u_delayed", "x_d", "x_f", "omega", "phase", "x_p",
                                         "x_F", "x_A", "a")}
        return SimulationResult(fs=fs, time=t, u=u, cop=cop, noise=d, **row)

    def to_dict(self) -> dict:
        """The model's keys of model.json (plain floats; g a list or None)."""
        d = asdict(self)
        d["g"] = None if self.g is None else [float(x) for x in self.g]
        d["ar_coeffs"] = [float(x) for x in self.ar_coeffs]
        return {k: (float(v) if isinstance(v, (int, float, np.floating)) else v)
                for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: dict, *, source: str | None = None) -> "PLLModel":
        """Build a model from a model.json dictionary; other keys are ignored.

        Raises
        ------
        PllswayInputError
            On a missing key, a wrong type or a non-physical value (the key is named).
        """
        if not isinstance(d, dict):
            raise PllswayInputError("model must be a JSON object", source=source)
        kwargs = {}
        for key in model_keys():
            if key not in d:
                raise PllswayInputError("missing key", source=source, field=key)
            kwargs[key] = d[key]
        kwargs["ar_coeffs"] = d.get("ar_coeffs", [])
        kwargs["ar_sigma2_mm2"] = d.get("ar_sigma2_mm2", 0.0)
        missing = [k for k, v in kwargs.items() if v is None and k != "g"]
        if missing:
            raise PllswayInputError(
                f"undetermined (null): the fit did not determine {', '.join(missing)}, so "
                f"there is no model to simulate. Fix it in the fit (`fixed`), or use a model "
                f"that has it", source=source, field=missing[0])
        for key, value in kwargs.items():
            if key in ("g", "ar_coeffs"):
                if value is None and key == "g":
                    continue
                ok = isinstance(value, list) and all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
            else:
                ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not ok:
                raise PllswayInputError(f"wrong type {type(value).__name__}: {value!r}",
                                        source=source, field=key)
            kwargs[key] = _as_float(value, key, source)
        try:
            return cls(**kwargs)
        except PllswayInputError as exc:
            raise PllswayInputError(exc.problem, source=source, field=exc.field) from None

    @staticmethod
    def check_record(d: dict, *, source: str | None = None) -> None:
        """Refuse a fit's model.json whose values are not numbers where a model has them
        (a string, a bool, a g of 2 values, a number too large for a float).

        Values the fit left undetermined (null) are allowed, and so are values outside the
        physical ranges: a fit may estimate a slightly negative tau_d, and flags it; such
        a record has no `PLLModel` (`from_dict` refuses it), but it is a fit.
        """
        if not isinstance(d, dict):
            raise PllswayInputError("model must be a JSON object", source=source)
        for key in (*model_keys(), "ar_coeffs", "ar_sigma2_mm2"):
            value = d.get(key)
            if value is None:
                continue
            listed = key in ("g", "ar_coeffs")  # lists of numbers; the others numbers
            items = value if listed and isinstance(value, list) else [value]
            ok = isinstance(value, list) == listed and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in items)
            if key == "g" and ok and len(value) != 3:
                raise PllswayInputError(f"g={value!r} must be 3 numbers (g1, g2, g3)",
                                        source=source, field=key)
            if not ok:
                raise PllswayInputError(f"wrong type {type(value).__name__}: {value!r}",
                                        source=source, field=key)
            _as_float(value, key, source)
