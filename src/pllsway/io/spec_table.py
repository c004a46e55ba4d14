"""Read a table of synthetic-subject parameters (the input of `pllsway synth`).

One row per subject, comma separated, with the columns

``subject, label, tau_d_s, f_q_hz, A_q_mm, phi_q_rad, tau_f_s, A_f, g1, g2, g3,
noise_sd_mm, noise_peaks_hz, noise_peak_radius, noise_drift_pole, trials``

``noise_peaks_hz`` is a space-separated list of resonance frequencies (Hz) of the noise
spectrum and ``noise_peak_radius`` their pole radii (one value for all, or one per
peak); ``trials`` a space-separated list of ``FREQ@AMPLITUDE`` items, FREQ in Hz or
``psd1`` / ``psd2`` (the largest / second-largest quiet-standing PSD peak in 0.3-1.1 Hz),
AMPLITUDE in mm. Lines starting with ``#`` are comments.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pandas as pd

from ..errors import PllswayInputError
from ..model.pll import PLLModel
from ..parameters import model_keys
from ..study.synth import SubjectSpec, TrialSpec
from .input_files import check_input_file
from .outputs import check_subject_id

__all__ = ["read_spec_table", "demo_spec_path", "SPEC_COLUMNS"]

#: The model's parameters as table columns (`pllsway.parameters`), g as g1, g2, g3.
_MODEL_COLUMNS = tuple(c for k in model_keys() for c in (("g1", "g2", "g3") if k == "g"
                                                           else (k,)))
SPEC_COLUMNS = (("subject", "label") + _MODEL_COLUMNS
                + ("noise_sd_mm", "noise_peaks_hz", "noise_peak_radius", "noise_drift_pole",
                   "trials"))
_NUMERIC = _MODEL_COLUMNS + ("noise_sd_mm", "noise_drift_pole")


def demo_spec_path() -> Path:
    """Path of the bundled demo table (nine subjects, the paper's Table I)."""
    return Path(str(resources.files("pllsway") / "data" / "demo_cohort.csv"))


def _trials(text: str, path, row: int) -> tuple:
    out = []
    for item in str(text).split():
        try:
            f, a = item.split("@")
            freq = f if f in ("psd1", "psd2") else float(f)
            out.append(TrialSpec(f_hz=freq, amplitude_mm=float(a)))
        except ValueError:
            raise PllswayInputError(
                f"row {row}: trial {item!r} must be FREQ@AMPLITUDE (FREQ in Hz, psd1 or psd2)",
                source=path, field="trials") from None
    if not out:
        raise PllswayInputError(f"row {row}: no trial", source=path, field="trials")
    return tuple(out)


def read_spec_table(path) -> list[SubjectSpec]:
    """Parse a parameter table into subject specifications."""
    path = Path(path)
    check_input_file(path)
    try:
        df = pd.read_csv(path, comment="#", dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise PllswayInputError("file is empty", source=path) from None
    df.columns = [c.strip() for c in df.columns]
    for col in SPEC_COLUMNS:
        if col not in df.columns:
            raise PllswayInputError("missing column", source=path, field=col)
    specs = []
    for i, r in enumerate(df.to_dict("records"), start=2):
        try:
            num = {c: float(r[c]) for c in _NUMERIC}
        except ValueError:
            bad = next(c for c in _NUMERIC if not _is_float(r[c]))
            raise PllswayInputError(f"row {i}: non-numeric value {r[bad]!r}", source=path,
                                    field=bad) from None
        try:
            values: dict = {k: num[k] for k in model_keys() if k != "g"}
            model = PLLModel(**values, g=(num["g1"], num["g2"], num["g3"]))
        except PllswayInputError as exc:
            raise PllswayInputError(f"row {i}: {exc.problem}", source=path,
                                    field=exc.field) from None
        try:
            peaks = tuple(float(x) for x in str(r["noise_peaks_hz"]).split())
            radii = tuple(float(x) for x in str(r["noise_peak_radius"]).split())
        except ValueError:
            raise PllswayInputError(f"row {i}: noise_peaks_hz and noise_peak_radius must be "
                                    f"space-separated numbers", source=path,
                                    field="noise_peaks_hz") from None
        if len(radii) not in (1, len(peaks)):
            raise PllswayInputError(f"row {i}: {len(radii)} radii for {len(peaks)} peaks",
                                    source=path, field="noise_peak_radius")
        subject = check_subject_id(str(r["subject"]).strip(), source=f"{path}: row {i}")
        specs.append(SubjectSpec(
            subject=subject, model=model, trials=_trials(r["trials"], path, i),
            noise_sd_mm=num["noise_sd_mm"], noise_peaks_hz=peaks,
            noise_peak_radius=radii if len(radii) > 1 else radii[0],
            noise_drift_pole=num["noise_drift_pole"],
            metadata={"label": str(r["label"]).strip()}))
    if not specs:
        raise PllswayInputError("no subject row", source=path)
    return specs


def _is_float(s) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False
