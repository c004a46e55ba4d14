"""A cohort folder, opened: its subjects listed, each read when asked for.

`read_cohort` opens the folder (`pllsway.io.cohort_folder` reads and writes its files; the
format is docs/input-format.md); a `Cohort` is what `pllsway.fit_cohort` takes.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import PllswayInputError
from ..fit.data import SubjectData
from .cohort_folder import read_subject, subject_folders

__all__ = ["Cohort", "SubjectRecords", "read_cohort"]


@dataclass(frozen=True)
class Cohort:
    """A cohort folder: one folder per subject (docs/input-format.md).

    Subjects are read when asked for (``cohort["S1"]``, iteration), so a large cohort
    never sits in memory whole.

    Attributes
    ----------
    path : Path
        The cohort folder.
    folders : tuple of Path
        Its subject folders, sorted by name.
    max_gap_s : float
        Runs of undefined samples up to this length are interpolated when a subject is
        read, s (0: refused).
    drop_bad_trials : bool
        Leave out a trial file that fails validation, with a note.
    despike : bool
        Replace CoP spikes by interpolation when a subject is read (`read_subject`).
    """

    path: Path
    folders: tuple
    max_gap_s: float = 0.0
    drop_bad_trials: bool = False
    despike: bool = False

    @property
    def subjects(self) -> SubjectRecords:
        """The subjects by id (folder name), as `pllsway.CohortFit.subjects` holds their
        fits: ``list(cohort.subjects)`` are the ids, ``cohort.subjects["S1"]`` reads one."""
        return SubjectRecords(self)

    @property
    def ids(self) -> list:
        """The subject ids (folder names), sorted."""
        return [f.name for f in self.folders]

    def __len__(self) -> int:
        return len(self.folders)

    def read(self, subject: str, *, lowest_hz: float | None = None,
             highest_hz: float | None = None) -> SubjectData:
        """One subject's records (`pllsway.io.cohort_folder.read_subject`).

        Parameters
        ----------
        subject : str
            Its folder name.
        lowest_hz : float, optional
            Lowest CoP search frequency, Hz (trials too short for it are refused).
        highest_hz : float, optional
            Highest search frequency, Hz (trials sampled below twice it are refused).
        """
        names = self.ids
        if subject not in names:
            raise PllswayInputError(f"no subject {subject!r} (there are {', '.join(names)})",
                                    source=self.path, parameter="subject")
        return read_subject(self.path / subject, max_gap_s=self.max_gap_s,
                            lowest_hz=lowest_hz, highest_hz=highest_hz,
                            drop_bad_trials=self.drop_bad_trials, despike=self.despike)

    def __getitem__(self, subject: str) -> SubjectData:
        return self.read(subject)

    def __iter__(self):
        return (self.read(s) for s in self.ids)

    def __repr__(self) -> str:
        shown = ", ".join(self.ids[:6]) + (", ..." if len(self) > 6 else "")
        return f"Cohort({str(self.path)!r}, {len(self)} subjects: {shown})"


class SubjectRecords(Mapping):
    """A cohort's subjects by id, each read when looked up (`Cohort.subjects`)."""

    def __init__(self, cohort: Cohort):
        self._cohort = cohort

    def __getitem__(self, subject: str) -> SubjectData:
        return self._cohort.read(subject)

    def __iter__(self) -> Iterator[str]:
        return iter(self._cohort.ids)

    def __len__(self) -> int:
        return len(self._cohort)

    def __contains__(self, subject) -> bool:
        return subject in self._cohort.ids

    def __repr__(self) -> str:
        return f"<{len(self)} subjects of {self._cohort!r}, read when looked up>"


def read_cohort(path, *, max_gap_s: float = 0.0, drop_bad_trials: bool = False,
                despike: bool = False) -> Cohort:
    """Open a cohort folder (its subjects are read on use).

    Parameters
    ----------
    path : path-like
        The cohort folder: one folder per subject with quiet.csv, trial_<name>.csv files
        and an optional subject.toml.
    max_gap_s : float, optional
        Interpolate runs of undefined samples up to this length, s (default 0: refuse
        them, since an interpolated stretch is not data).
    drop_bad_trials : bool, optional
        Leave out a trial file that fails validation, with a note, instead of failing the
        subject.
    despike : bool, optional
        Replace the CoP samples found to be spikes by the line between their neighbours,
        with a note (default: keep them and say where they are;
        `pllsway.signal.artifacts`).

    Returns
    -------
    Cohort
    """
    folder = Path(path)
    return Cohort(path=folder, folders=tuple(subject_folders(folder)),
                  max_gap_s=float(max_gap_s), drop_bad_trials=bool(drop_bad_trials),
                  despike=bool(despike))
