"""What a subject's recordings hold, as arrays: the input of a fit.

The readers of `pllsway.io` and the synthetic cohorts of `pllsway.study` fill these; the
fit never sees a file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import PllswayInputError

__all__ = ["TrialData", "SubjectData", "PLATFORM_UNITS"]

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
    """

    subject: str
    fs: float
    quiet: np.ndarray | None
    trials: tuple
    metadata: dict = field(default_factory=dict)
    notes: tuple = ()

    @property
    def platform_unit(self) -> str:
        """The platform unit shared by all trials ("mm" or "deg")."""
        units = sorted({t.platform_unit for t in self.trials}) or ["mm"]
        if len(units) > 1 or units[0] not in PLATFORM_UNITS:
            raise PllswayInputError(f"subject {self.subject!r}: trials mix platform units "
                                    f"{units}; one subject needs one unit (mm or deg)")
        return units[0]
