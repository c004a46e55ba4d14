"""The one list of the quantities a fit reports: the model's parameters and Table I's measures.

Every place that names these quantities derives from `PARAMETERS`: the fields of model.json,
the columns of table.csv and of the printed Table I, which get bootstrap intervals, and the
report's labels. Adding a quantity is one entry here (its home in the model or the
evaluation aside).

Examples
--------
>>> [p.key for p in PARAMETERS if p.in_table]
['tau_d_s', 'f_q_hz', 'A_q_mm', 'tau_f_s', 'A_f', 'lock_pct', 'E_theta_deg', 'E_a_mm']
>>> parameter("A_f").unit
'rad/s per mm'
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Parameter", "PARAMETERS", "PLAUSIBLE_SOURCES", "parameter", "model_keys",
           "table_keys", "interval_keys", "table_interval_keys", "plausible_range"]


@dataclass(frozen=True)
class Parameter:
    """One reported quantity.

    Attributes
    ----------
    key : str
        Name in the API, model.json key and table.csv column (its unit as a suffix).
    symbol : str
        The paper's symbol.
    unit : str
        Unit, for a translating platform (A_f's "rad/s per mm" reads "rad/s per deg" for a
        tilting platform).
    description : str
        What it is, in a few words.
    header : str
        Column header of the printed Table I ("" when not in the table).
    fmt : str
        Format of its value in the printed Table I.
    kind : {"model", "evaluation"}
        A parameter of `PLLModel`, or a measure of the fit (Table I's lock %, eq. 27-28).
    in_table : bool
        A column of Table I (table.csv).
    interval : bool
        The bootstrap gives it an interval (model.json's ``ci``).
    table_interval : bool
        Its interval is a pair of table.csv columns ``KEY_lo``, ``KEY_hi``.
    plausible : (float, float) or None
        Physiologically plausible range, in `unit` (for a translating platform); None where
        no range is known. A value outside it is flagged (`PLAUSIBLE_SOURCES` says where each
        range comes from).
    """

    key: str
    symbol: str
    unit: str
    description: str
    header: str = ""
    fmt: str = "{:.3g}"
    kind: str = "model"
    in_table: bool = True
    interval: bool = True
    table_interval: bool = True
    plausible: tuple | None = None


#: Model parameters (eq. 1-4, 17-26) in model.json's order, then Table I's measures.
PARAMETERS = (
    Parameter("tau_d_s", "tau_d", "s", "propagation delay", "tau_d s", "{:.2f}",
              plausible=(0.05, 0.5)),
    Parameter("f_q_hz", "F_q", "Hz", "QS oscillator frequency", "F_q Hz", "{:.2f}",
              plausible=(0.1, 1.5)),
    Parameter("A_q_mm", "A_q", "mm", "QS oscillator amplitude", "A_q mm", "{:.1f}",
              plausible=(0.0, 10.0)),
    Parameter("phi_q_rad", "phi_q", "rad", "QS oscillator phase", in_table=False,
              interval=False, table_interval=False),
    # tau_f follows from the stimulus design (eq. 17): its interval has no width worth a column
    Parameter("tau_f_s", "T_f", "s", "loop-filter time constant", "tau_f s", "{:.2f}",
              table_interval=False, plausible=(0.05, 2.0)),
    Parameter("A_f", "A_f", "rad/s per mm", "loop-filter gain", "A_f", "{:.1f}",
              plausible=(1.0, 70.0)),
    Parameter("g", "g", "mm/mm, mm per rad/s, per rad/s", "amplitude gains of eq. 23",
              in_table=False, interval=False, table_interval=False),
    Parameter("lock_pct", "Lock", "%", "trials phase locked", "Lock %", "{:.0f}",
              kind="evaluation", interval=False, table_interval=False),
    Parameter("E_theta_deg", "E_theta", "deg", "mean phase error (eq. 27)", "E_theta deg",
              "{:.1f}", kind="evaluation"),
    Parameter("E_a_mm", "E_a", "mm", "mean amplitude error (eq. 28)", "E_a mm", "{:.1f}",
              kind="evaluation"),
)

#: Where each plausible range comes from (docs/trust.md has the table with its reasoning).
PLAUSIBLE_SOURCES = {
    "tau_d_s": "sensorimotor delays of stance: 105-191 ms mean in Peterka (2002, J Neurophysiol "
               "88:1097), 260 ms mean in Schilling & Robinson (2010); 50 ms is the shortest "
               "reflex latency, 0.5 s twice the PLL's mean",
    "f_q_hz": "Schilling & Robinson (2010): F_q 0.55-0.89 Hz in Table I, 0.54 Hz mean from the "
              "quiet trials alone; quiet-standing sway has little power above 1.5 Hz",
    "A_q_mm": "Schilling & Robinson (2010) Table I: 0.1-3.4 mm; the whole quiet-standing CoP "
              "sways a few mm RMS (Prieto et al. 1996, IEEE Trans Biomed Eng 43:956), so a "
              "sinusoidal part above 10 mm is not sway",
    "tau_f_s": "eq. 17 over platform frequencies 0.04-1.6 Hz; Table I: 0.16-0.26 s",
    "A_f": "Schilling & Robinson (2010) Table I: 2.9-35.3 rad/s per mm; beyond twice that the "
           "2 omega ripple makes the model's CoP far from a sinusoid",
}

_BY_KEY = {p.key: p for p in PARAMETERS}


def parameter(key: str) -> Parameter:
    """The entry of `key` (KeyError naming the known keys when there is none)."""
    try:
        return _BY_KEY[key]
    except KeyError:
        raise KeyError(f"{key!r} is not a pllsway parameter; known: {', '.join(_BY_KEY)}") \
            from None


def model_keys() -> tuple:
    """Keys of the `PLLModel` parameters, in model.json's order."""
    return tuple(p.key for p in PARAMETERS if p.kind == "model")


def table_keys() -> tuple:
    """Table I's value columns (table.csv after ``subject``)."""
    return tuple(p.key for p in PARAMETERS if p.in_table)


def interval_keys() -> tuple:
    """Quantities the bootstrap gives an interval, in model.json's ``ci`` order."""
    return tuple(p.key for p in PARAMETERS if p.interval)


def table_interval_keys() -> tuple:
    """Quantities whose interval table.csv shows as ``KEY_lo``, ``KEY_hi``."""
    return tuple(p.key for p in PARAMETERS if p.table_interval)


def plausible_range(key: str, platform_unit: str = "mm"):
    """The plausible (lo, hi) of `key`, or None: none is known, or the range is per mm of a
    translating platform and the platform tilts (`platform_unit` "deg").

    Examples
    --------
    >>> plausible_range("tau_d_s"), plausible_range("A_f", "deg")
    ((0.05, 0.5), None)
    """
    p = parameter(key)
    if p.plausible is None or (platform_unit != "mm" and "per mm" in p.unit):
        return None
    return p.plausible
