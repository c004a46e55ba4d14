"""What a subject's recordings hold, as arrays: the input of a fit.

The readers of `pllsway.io` and the synthetic cohorts of `pllsway.study` fill these; the
fit never sees a file.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

import numpy as np

from ..defaults import TILT_CONVENTIONS
from ..errors import PllswayInputError

__all__ = ["TrialData", "SubjectData", "IDENTITY_KEYS", "identity_of", "PLATFORM_UNITS",
           "phase_reference", "toes_up", "cop_digest", "check_distinct_recordings"]

#: Platform units: translation in mm, tilt in deg (docs/conventions.md).
PLATFORM_UNITS = ("mm", "deg")


@dataclass(frozen=True)
class TrialData:
    """One sinusoidal trial: platform and CoP samples on one clock.

    Attributes
    ----------
    name : str
        Trial name (``trial_<name>.csv``).
    platform : ndarray
        Platform displacement, mm.
    cop : ndarray
        AP CoP, mm.
    platform_unit : str
        "mm" (translation) or "deg" (tilt); a tilt model's A_f is in rad/s per deg.
    """

    name: str
    platform: np.ndarray
    cop: np.ndarray
    platform_unit: str = "mm"



def phase_reference(platform_unit: str, tilt_convention: str | None = None) -> str:
    """What theta is measured against, in one sentence (model.json ``phase_reference``).

    Examples
    --------
    >>> phase_reference("mm")[:45]
    'platform displacement, positive anterior as d'
    """
    if platform_unit != "deg":
        return ("platform displacement, positive anterior as docs/conventions.md asks of the "
                "files (the paper's translating platform)")
    known = tilt_convention in ("toes-up", "toes-down")
    sign = ("positive raises the toes (a toes-down record is negated to match, so subjects "
            "compare)" if known else "sign convention unknown")
    return (f"platform tilt angle, {sign}: the phase reference, and so theta and tau_d, "
            f"depend on the convention (the opposite sign shifts every phase by 180 deg); "
            f"the paper's model and phase reference are for a translating platform")


#: The keys that say who a subject folder is: one participant in one condition, of a
#: group (subject.toml, model.json, table.csv, trials.csv).
IDENTITY_KEYS = ("participant", "condition", "group")


def identity_of(subject: str, given: dict, *, text: bool = False) -> dict:
    """Who a subject is: ``participant`` (default: `subject`), ``condition`` and ``group``
    from `given` (subject.toml's, or a model.json's, where a fit written before they were
    recorded has none), None where nothing says; `text`: as the CSV cells, "" for None."""
    ident = {k: subject if k == "participant" else None for k in IDENTITY_KEYS}
    ident.update({k: given[k] for k in IDENTITY_KEYS if given.get(k) is not None})
    return {k: "" if v is None else str(v) for k, v in ident.items()} if text else ident


@dataclass(frozen=True)
class SubjectData:
    """Everything recorded for one subject.

    Attributes
    ----------
    subject : str
        Subject id (folder name).
    fs : float
        Sampling rate shared by all records, Hz.
    quiet : ndarray or None
        Quiet-standing CoP, mm (None when the subject has no quiet.csv).
    trials : tuple of TrialData
    metadata : dict
        Contents of subject.toml.
    notes : tuple of str
        What the reader noticed (dropped trials, interpolated gaps), carried into the
        fit's warnings.
    identity : dict
        ``participant`` (default: `subject`), ``condition`` and ``group`` (None where
        nothing says), from subject.toml and the cohort's participants table
        (`pllsway.io.participants`).
    covariates : dict
        The participant's other columns of the participants table (age, a score, ...).
    """

    subject: str
    fs: float
    quiet: np.ndarray | None
    trials: tuple
    metadata: dict = field(default_factory=dict)
    notes: tuple = ()
    identity: dict = field(default_factory=dict)
    covariates: dict = field(default_factory=dict)

    def __post_init__(self):
        # who is who, complete: the participant is the subject unless something says
        object.__setattr__(self, "identity", identity_of(self.subject, self.identity))

    @property
    def tilt_convention(self) -> str | None:
        """Sign of a tilting platform's angle (subject.toml ``tilt_convention``, one of
        `TILT_CONVENTIONS`; "unknown" when not stated), or None for a translating one."""
        if self.platform_unit != "deg":
            return None
        conv = self.metadata.get("tilt_convention", "unknown")
        return conv if conv in TILT_CONVENTIONS else "unknown"

    @property
    def platform_unit(self) -> str:
        """The platform unit shared by all trials ("mm" or "deg")."""
        units = sorted({t.platform_unit for t in self.trials}) or ["mm"]
        if len(units) > 1 or units[0] not in PLATFORM_UNITS:
            raise PllswayInputError(f"subject {self.subject!r}: trials mix platform units "
                                    f"{units}; one subject needs one unit (mm or deg)")
        return units[0]


def toes_up(data: SubjectData) -> SubjectData:
    """`data` with a "toes-down" tilt negated to the canonical "toes-up" (else unchanged).

    Every fit works in one tilt convention, so that the phases of subjects recorded with
    either sign compare; the metadata then say ``tilt_convention = "toes-up"`` and
    ``tilt_negated = true``.
    """
    if data.tilt_convention != "toes-down":
        return data
    trials = tuple(replace(t, platform=-np.asarray(t.platform, float)) for t in data.trials)
    meta = {**data.metadata, "tilt_convention": "toes-up", "tilt_negated": True}
    return replace(data, trials=trials, metadata=meta,
                   notes=tuple(data.notes) + ("the tilt was recorded toes-down positive; its "
                                              "sign is reversed to toes-up positive",))


def cop_digest(cop) -> bytes:
    """A digest of a record's CoP samples: equal for the same recording, whatever its name."""
    return hashlib.sha256(np.ascontiguousarray(cop, float).tobytes()).digest()


def check_distinct_recordings(data: "SubjectData") -> None:
    """Refuse a subject two of whose trials are one recording (identical CoP samples): a
    trial counted twice weighs twice in the fit and narrows its intervals (the same
    recording as four trials moved F_q from 0.698 to 0.624 Hz, unsaid)."""
    seen: dict = {}
    for t in data.trials:
        first = seen.setdefault(cop_digest(t.cop), t.name)
        if first != t.name:
            raise PllswayInputError(
                f"subject {data.subject!r}: trial {t.name!r} is the same recording as trial "
                f"{first!r} (identical CoP samples); remove the copy", parameter="cohort")
