"""The whole fit of one subject: the point estimate, then the intervals its options ask for.

This is what a cohort run does for each subject, and what a script calls for one.
"""

from __future__ import annotations

from .._threads import one_blas_thread
from .bootstrap import bootstrap_fit
from .data import SubjectData
from .subject import FitOptions, SubjectEstimate, estimate_subject

__all__ = ["estimate_with_intervals"]


@one_blas_thread
def estimate_with_intervals(data: SubjectData, options: FitOptions | None = None, *,
                progress=None) -> SubjectEstimate:
    """Measure, identify and evaluate one subject, and bootstrap it when asked.

    Parameters
    ----------
    data : SubjectData
        The subject's records.
    options : FitOptions, optional
        Every option of the fit; ``options.replicates > 0`` asks for bootstrap intervals
        (`pllsway.fit.bootstrap.bootstrap_fit`).
    progress : callable, optional
        Wraps the bootstrap's replicate range (a progress bar).

    Returns
    -------
    SubjectEstimate
        The point estimate (`pllsway.fit.subject.estimate_subject`), with ``ci`` set when
        intervals were asked for and could be computed, and a note when they could not.
    """
    options = options or FitOptions()
    return bootstrap_fit(data, estimate_subject(data, options), progress=progress)
