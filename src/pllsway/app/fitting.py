"""Fitting from Python: `fit_subject`, `fit_cohort` and the options by name (`fit_options`).

A script or a notebook reads a cohort (`pllsway.read_cohort`), fits it (`fit_cohort`),
looks at the results (`pllsway.app.results.CohortFit`: ``.table``, ``.trials``,
``.subjects``, ``.summary()``, the plots of each `SubjectFit`), saves them (`CohortFit.save`:
exactly the files ``pllsway fit`` writes) and reads them back (`pllsway.read_fit`). The
command line is a thin layer over these functions.

Examples
--------
>>> import pllsway
>>> fit = pllsway.fit_cohort("demo-output/cohort")          # doctest: +SKIP
>>> fit.table[["tau_d_s", "f_q_hz", "A_f"]]                  # doctest: +SKIP
>>> fit.subjects["S1"].plot_phase()                           # doctest: +SKIP
"""

from __future__ import annotations

import difflib
import os
from dataclasses import replace
from pathlib import Path

from .._threads import one_blas_thread
from ..errors import PllswayInputError
from ..fit.data import SubjectData
from ..fit.lock import LockCriterion
from ..fit.nls import NLSOptions
from ..fit.paper import PaperOptions
from ..fit.pipeline import estimate_with_intervals
from ..fit.subject import FitOptions
from ..io.cohort import Cohort, read_cohort
from ..io.cohort_folder import read_subject
from ..options import FIT_OPTIONS, OPTION_NAMES, options_of
from ..study.protocol_check import design_extra
from ..study.table import check_table_subjects
from .results import CohortFit, SubjectFit, read_fit
from .run import default_jobs, input_hashes, nothing_fitted, run_cohort, warm_fitting
from .workers import WorkerPool, check_jobs, share_tasks

__all__ = ["fit_options", "fit_subject", "fit_cohort"]

#: The keyword of each option by the key model.json records it under.
_OPTION_OF_KEY = {o.key: o.name for o in FIT_OPTIONS if o.key != o.name and o.part != "nls"}


def fit_options(method: str = "paper", **options) -> FitOptions:
    """`FitOptions` from flat keywords (`OPTION_NAMES`), e.g. ``fit_options("nls",
    replicates=200, cop_band=(0.3, 1.2))``. The key under which model.json records an
    option is accepted too (``lock_rho_threshold=0.3`` is ``rho_threshold=0.3``), so that
    the options of one fit can be passed back from its file.

    Raises
    ------
    PllswayInputError
        For a keyword that is no option, naming it and listing those there are.

    Examples
    --------
    >>> fit_options("nls", replicates=40, refine=False).nls.refine
    False
    """
    options = {_OPTION_OF_KEY.get(k, k): v for k, v in options.items()}
    unknown = sorted(set(options) - set(OPTION_NAMES))
    if unknown:
        close = difflib.get_close_matches(unknown[0], OPTION_NAMES, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise PllswayInputError(f"unknown option {unknown[0]!r}{hint} The options are "
                                f"{', '.join(OPTION_NAMES)}", parameter=unknown[0])
    parts = {"lock": LockCriterion, "paper": PaperOptions, "nls": NLSOptions}
    built = {part: cls(**{o.name: options.pop(o.name) for o in options_of(part)
                          if o.name in options})
             for part, cls in parts.items()}
    if "cop_band" in options:
        options["cop_band"] = tuple(options["cop_band"])
    return FitOptions(method=method, **built, **options)


def _check_run_arguments(cohort, out, jobs, **flags) -> None:
    """The arguments of `fit_cohort` that are not options of the fit, checked as the
    command line's are: a string "no" is not False, 2.7 processes are not 2."""
    if cohort is None:
        raise PllswayInputError("cohort=None: give a cohort folder, a Cohort or SubjectData "
                                "objects", parameter="cohort")
    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise PllswayInputError(f"out={out!r} must be a folder's path", parameter="out")
    for name, value in flags.items():
        if not isinstance(value, bool):
            raise PllswayInputError(f"{name}={value!r} must be True or False",
                                    parameter=name)
    if jobs is not None:
        check_jobs(jobs)


def _subjects_of(cohort):
    """(the subjects: SubjectData or subject folders, the Cohort or None)."""
    if isinstance(cohort, Cohort):
        return list(cohort.folders), cohort
    try:
        items = [cohort] if isinstance(cohort, SubjectData) else list(cohort)
    except TypeError:
        items = []
    if not items or not all(isinstance(x, SubjectData) for x in items):
        raise PllswayInputError("cohort must be a cohort folder, a Cohort, or SubjectData "
                                "objects", parameter="cohort")
    return items, None


def _name(item) -> str:
    """The subject id of a SubjectData or of a subject folder."""
    return item.subject if isinstance(item, SubjectData) else Path(item).name


@one_blas_thread
def _fit_in_memory(item, options: FitOptions, cohort: Cohort | None = None, progress=None):
    """SubjectFit of a SubjectData or of a subject folder (read as `cohort` reads its
    subjects; None: with the defaults), in one BLAS thread as a cohort run fits (so the
    numbers are the same bytes as ``pllsway fit``'s)."""
    if isinstance(item, SubjectData):
        est = estimate_with_intervals(item, options, progress=progress)
        return SubjectFit.from_estimate(est, data=item, extra=design_extra(est, item))
    read: dict = ({} if cohort is None else
                  {"max_gap_s": cohort.max_gap_s, "drop_bad_trials": cohort.drop_bad_trials,
                   "despike": cohort.despike})
    data = read_subject(item, **read, **options.frequency_range)
    est = estimate_with_intervals(data, options, progress=progress)
    return SubjectFit.from_estimate(est, inputs=input_hashes(item), source=item, data=data,
                                    extra=design_extra(est, data))


def fit_subject(subject, method: str = "paper", *, options: FitOptions | None = None,
                progress=None, **kwargs) -> SubjectFit:
    """Fit one subject: its trials measured, its model identified and evaluated.

    Parameters
    ----------
    subject : SubjectData or path-like
        The subject's records, or its folder in a cohort.
    method : {"paper", "nls"}
        "paper": eq. 17-26 as published; "nls": a joint fit of eq. 15, refined on
        simulations of the full model.
    options : FitOptions, optional
        Every option at once (then `method` and `kwargs` are not used).
    progress : callable, optional
        Wraps the bootstrap's replicates (a progress bar, e.g. ``tqdm``).
    **kwargs
        Options by name (`OPTION_NAMES`), e.g. ``replicates=200`` for intervals.

    Returns
    -------
    SubjectFit
    """
    options = options or fit_options(method, **kwargs)
    return _fit_in_memory(subject if isinstance(subject, SubjectData) else Path(subject),
                          options, progress=progress)


def _fit_all_in_memory(items, options, cohort, progress, jobs):
    """(fits, failures) of `items`, in their order: here alone, or here and in a pool of
    ``jobs - 1`` workers (`pllsway.app.workers.share_tasks`) at once."""
    tasks = [(item, options, cohort) for item in items]
    jobs = default_jobs(len(tasks)) if jobs is None else check_jobs(jobs)
    wrap = progress or (lambda x: x)
    if jobs <= 1 or len(tasks) <= 1:
        results = [_fit_task(t) for t in wrap(tasks)]
    else:
        with WorkerPool(min(jobs, len(tasks)) - 1, warm=warm_fitting) as pool:
            done = dict(wrap(share_tasks(tasks, _fit_task, _fit_task_there, pool=pool)))
        results = [done[i] for i in range(len(tasks))]
    fits = [r if r.data is not None or not isinstance(item, SubjectData) else
            replace(r, data=item) for r, item in zip(results, items) if isinstance(r, SubjectFit)]
    return fits, [r for r in results if not isinstance(r, SubjectFit)]


def _fit_task(task):
    """One subject of `_fit_all_in_memory`: its `SubjectFit`, or its failure (a dict)."""
    item, options, cohort = task
    try:
        return _fit_in_memory(item, options, cohort)
    except PllswayInputError as exc:
        return {"subject": _name(item), "kind": "input", "error": str(exc)}


def _fit_task_there(task):
    """`_fit_task` in a worker: the fit comes back without the records (the caller has them
    or their folder), so that only the results cross between processes."""
    fit = _fit_task(task)
    return replace(fit, data=None) if isinstance(fit, SubjectFit) else fit


def fit_cohort(cohort, method: str = "paper", *, out=None, options: FitOptions | None = None,
               jobs: int | None = 1, scheduler: str | None = None, force: bool = False,
               resume: bool = False, max_gap_s: float = 0.0, drop_bad_trials: bool = False,
               despike: bool = False, progress=None, command: str = "fit", workers=None,
               pool: str | None = None, **kwargs) -> CohortFit:
    """Fit every subject of a cohort: Table I, every trial, every subject's model.

    Parameters
    ----------
    cohort : path-like, Cohort, SubjectData or list of SubjectData
        A cohort folder (`read_cohort`), or subjects already in memory (from
        `pllsway.study.synth.synthesize_subject`, or read and edited).
    method : {"paper", "nls"}
        "paper": eq. 17-26 as published; "nls": a joint fit of eq. 15, refined on
        simulations of the full model, that says what the design does not determine.
    out : path-like, optional
        Write the fit there as it goes (one subject at a time, atomically; the files of
        ``pllsway fit``) and return it read back. Without `out` the fit stays in memory;
        `CohortFit.save` writes the same files later.
    options : FitOptions, optional
        Every option at once (then `method` and `kwargs` are not used).
    jobs : int or None
        Processes that fit, this one included, with or without `out` (1, the default: this
        process alone; None: every core, at most one a subject, as ``pllsway fit`` does,
        `pllsway.app.run.default_jobs`). The results are the same whatever the number. A
        script that fits with more than one must do so under ``if __name__ ==
        "__main__":``, as for any process pool of spawned workers (a notebook need not):
        that is why the default is one.
    scheduler : str, optional
        A Dask scheduler's address (with `out`).
    workers : pllsway.app.workers.WorkerPool, optional
        Workers started ahead, used instead of `jobs` (with `out`).
    force, resume : bool
        With `out`: write into a folder that holds other files; skip subjects whose
        outputs are current.
    max_gap_s : float
        Interpolate runs of undefined samples up to this length, s (default 0: refuse).
    drop_bad_trials : bool
        Leave out a trial file that fails validation, with a note.
    despike : bool
        Replace CoP spikes by the line between their neighbours, with a note (default:
        keep them, and say where they are).
    progress : callable, optional
        Wraps the iterable of subjects (a progress bar, e.g. ``tqdm``).
    pool : {"condition", "group"}, optional
        Also estimate each level's population values of tau_d, F_q and A_f
        (`CohortFit.population`), written as population.csv with `out` or by `save`.
    **kwargs
        Options by name (`OPTION_NAMES`), e.g. ``replicates=200``, ``cop_band=(0.3, 1.2)``.

    Returns
    -------
    CohortFit

    Raises
    ------
    PllswayInputError
        For a bad option, a cohort that cannot be read, or when no subject could be fitted.
        A subject whose input is bad fails alone: it is listed in ``failures``.
    """
    _check_run_arguments(cohort, out, jobs, force=force, resume=resume,
                         drop_bad_trials=drop_bad_trials, despike=despike)
    if pool not in (None, "condition", "group"):
        raise PllswayInputError(f"pool={pool!r} must be None, 'condition' or 'group'",
                                parameter="pool")
    options = options or fit_options(method, **kwargs)
    if out is not None:
        if isinstance(cohort, Cohort):
            cohort = cohort.path
        if not isinstance(cohort, (str, Path)):
            raise PllswayInputError("out= needs a cohort folder; fit subjects in memory "
                                    "without out= and save the result", parameter="out")
        run = run_cohort(cohort, out, options, force=force, resume=resume,
                         max_gap_s=max_gap_s, drop_bad_trials=drop_bad_trials, despike=despike,
                         progress=progress, command=command, jobs=jobs, scheduler=scheduler,
                         workers=workers, pool=pool)
        fit = read_fit(out)
        return replace(fit, failures=list(run.failures), resumed=list(run.resumed),
                       notes=list(run.notes))
    if isinstance(cohort, (str, Path)):
        cohort = read_cohort(cohort, max_gap_s=max_gap_s, drop_bad_trials=drop_bad_trials,
                             despike=despike)
    items, opened = _subjects_of(cohort)
    check_table_subjects(_name(x) for x in items)  # before any is fitted
    fits, failures = _fit_all_in_memory(items, options, opened, progress, jobs)
    if not fits:
        nothing_fitted(failures, opened.path if opened else None)
    return CohortFit.from_subjects(fits, failures, opened.path if opened else None, pool=pool)
