"""Fit a whole cohort folder robustly: stream subjects, isolate failures, resume.

* Subjects are read, fitted and written one at a time (memory stays bounded), each output
  file atomically; table.csv is written last, from every subject's row.
* A subject whose input is bad fails alone: its error goes to errors.csv and the others go
  on. A bug (an unexpected exception) in one subject is recorded the same way, as an
  internal error. A failed subject's old outputs are removed, so none look current.
* `resume`: a subject whose model.json records the same input hashes, options and
  pllsway version is not fitted again; its table row is read back from model.json (JSON
  floats round-trip exactly, so table.csv is byte-identical to an uninterrupted run).
* Timestamps go only to pllsway-run.json, the provenance file, never into data files.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import shutil
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path

from .._threads import one_blas_thread
from .._version import __version__
from ..errors import (
    PllswayEnvironmentError,
    PllswayInputError,
    PllswayInternalError,
    environment_problem,
)
from ..fit.pipeline import estimate_with_intervals
from ..fit.subject import FitOptions
from ..io.atomic import atomic_write_text
from ..io.cohort_folder import read_subject, subject_folders
from ..io.fit_files import MODEL_FILE, write_subject_fit, write_table
from ..io.fit_folder import (
    ERRORS_FILE,
    LOCK_FILE,
    POPULATION_FILE,
    check_fit_output,
    check_subject_names,
    clear_fit_outputs,
    cohort_fields,
    has_fit_outputs,
    output_lock,
    stage_folder,
    swap_in,
)
from ..io.input_files import check_folder, check_input_file, read_json
from ..io.outputs import RUN_MARKER, prepare_output_dir, write_csv, write_run_marker
from ..io.participants import participants_file
from ..study.protocol_check import design_extra
from ..study.table import table_row, table_with_summary, warning_counts
from .workers import WorkerPool, share_tasks, share_when_it_pays, usable_cores

__all__ = ["CohortRun", "run_cohort", "input_hashes", "default_jobs", "nothing_fitted",
           "warm_fitting"]



@dataclass
class CohortRun:
    """Outcome of `run_cohort`.

    Attributes
    ----------
    rows : list of dict
        Table I rows (subjects, then mean and std).
    failures : list of dict
        ``{"subject", "kind", "error"}``; kind is "input" or "internal".
    resumed : list of str
        Subjects taken from a previous run.
    bootstrap_seconds : dict
        Wall time of each subject's bootstrap, s (provenance: pllsway-run.json only).
    warnings : dict
        `pllsway.study.table.warning_counts` of each subject.
    notes : list of str
        What the run could not do beyond the subjects (population.csv).
    """

    rows: list = field(default_factory=list)
    failures: list = field(default_factory=list)
    resumed: list = field(default_factory=list)
    bootstrap_seconds: dict = field(default_factory=dict)
    warnings: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)


def write_population(out: Path, subjects: list, pool: str | None) -> list:
    """Write (`pool` given) or remove (None) out/population.csv from the subjects'
    model.json; returns what could not be done, in words."""
    target = out / POPULATION_FILE
    if pool is None:
        target.unlink(missing_ok=True)
        return []
    from .comparisons import population_csv_text, population_table

    records = {s: read_json(out / s / MODEL_FILE) for s in subjects}
    try:
        table = population_table(records, pool)
    except PllswayInputError as exc:
        target.unlink(missing_ok=True)
        return [f"population.csv not written: {exc.problem}"]
    atomic_write_text(target, population_csv_text(table))
    return []


def input_hashes(folder: Path) -> dict:
    """sha256 of every input file of a subject folder, by file name, and of the cohort's
    participants table (``../participants.csv``) when there is one."""
    out = {}
    files = [(p.name, p) for p in sorted(check_folder(folder, "subject folder").iterdir())
             if p.is_file() and p.suffix in (".csv", ".toml") and not p.name.startswith(".")]
    table = participants_file(folder.parent)
    for name, p in files + ([("../" + table.name, table)] if table else []):
        with open(check_input_file(p), "rb") as fh:
            out[name] = "sha256:" + hashlib.file_digest(fh, "sha256").hexdigest()
    return out


def _resumable_model(model_path: Path, hashes: dict, options: FitOptions):
    try:
        d = read_json(model_path)
    except PllswayInputError:
        return None
    if not isinstance(d, dict):
        return None
    same = (d.get("inputs") == hashes and d.get("options") == json.loads(
        json.dumps(options.to_dict())) and d.get("pllsway_version") == __version__)
    if not same or not (model_path.parent / "trials.csv").is_file():
        return None
    return d


def _check_resumable(out: Path, read_options: dict) -> None:
    """Refuse to resume a run that read its records otherwise (the subjects it fitted came
    from other samples; the fit options are compared subject by subject)."""
    try:
        before = read_json(out / RUN_MARKER).get("read_options")
    except (PllswayInputError, AttributeError):
        return  # no earlier run to compare with: every subject is fitted
    if before is not None and before != read_options:
        raise PllswayInputError(
            f"resume: the earlier run in {out} read the records with {before}, this one with "
            f"{read_options}; run without resume to fit them again", parameter="resume")


def _clean_stale(out: Path) -> None:
    """Remove temporary files an interrupted run left behind."""
    for p in out.rglob(".*.tmp"):
        p.unlink(missing_ok=True)


@dataclass(frozen=True)
class _Task:
    """One subject's work, sent to a worker process (plain, picklable values only)."""

    folder: str
    out: str
    options: FitOptions
    resume: bool
    max_gap_s: float
    drop_bad_trials: bool
    despike: bool = False
    replicate_bar: bool = False  # a progress bar over the bootstrap replicates (serial runs)


def _replicate_bar(subject: str):
    """Wraps a replicate range in a terminal progress bar (shown only on a terminal)."""
    from tqdm import tqdm

    return lambda items: tqdm(items, desc=f"{subject}: bootstrap", unit="replicate",
                              disable=None, leave=False)


@one_blas_thread
def _fit_one(task: _Task) -> dict:
    """Fit and write one subject in a single BLAS thread (see `_fit_one_here`): BLAS
    reductions split over threads round differently, so serial, process-pool and Dask runs
    give the same bytes."""
    return _fit_one_here(task)


def _fit_one_here(task: _Task) -> dict:
    """Fit and write one subject; returns its row, or its failure. Runs in any process."""
    folder, out = Path(task.folder), Path(task.out)
    try:
        hashes = input_hashes(folder)  # inside: an unreadable file fails this subject only
        if task.resume:
            d = _resumable_model(out / folder.name / "model.json", hashes, task.options)
            if d is not None:
                return {"subject": folder.name, "row": table_row(d), "resumed": True,
                        "warnings": warning_counts(d)}
        data = read_subject(folder, max_gap_s=task.max_gap_s,
                            drop_bad_trials=task.drop_bad_trials, despike=task.despike,
                            **task.options.frequency_range)
        bar = _replicate_bar(folder.name) if task.replicate_bar else None
        fit = estimate_with_intervals(data, task.options, progress=bar)
        d = write_subject_fit(out, fit, hashes, design_extra(fit, data))
        res = {"subject": folder.name, "row": table_row(d), "warnings": warning_counts(d)}
        if fit.ci is not None:
            res["bootstrap_seconds"] = round(fit.ci.seconds, 1)
        return res
    except PllswayInputError as exc:  # named by the subject's folder when not by a file
        failure = {"subject": folder.name, "kind": "input",
                   "error": str(exc.with_source(folder))}
    except OSError as exc:  # a file that cannot be read is the input's problem
        problem = environment_problem(exc)
        if problem:
            failure = {"subject": folder.name, "kind": "environment", "error": problem}
        else:
            failure = {"subject": folder.name, "kind": "input",
                       "error": f"{exc.filename or folder}: {exc.strerror or exc}"}
    except Exception as exc:  # noqa: BLE001 - one subject's bug must not stop the others
        failure = {"subject": folder.name, "kind": "internal",
                   "error": f"internal error: {type(exc).__name__}: {exc}"}
    shutil.rmtree(out / folder.name, ignore_errors=True)  # no stale outputs that look current
    return {"subject": folder.name, "failure": failure}


#: Seconds to connect to a Dask scheduler, and to finish its handshake: a port that
#: accepts connections but does not speak Dask (an HTTP server, a silent listener) would
#: otherwise hold the run past the connect timeout.
DASK_CONNECT_TIMEOUT_S = 10.0
DASK_HANDSHAKE_DEADLINE_S = 20.0


def _dask_client(client_class, scheduler: str):
    """A connected Dask client, or one PllswayInputError within the deadline."""
    import threading

    box: dict = {}

    def connect():
        try:
            box["client"] = client_class(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
        except Exception as exc:  # noqa: BLE001 - reported below, in the caller's thread
            box["error"] = exc

    # a daemon thread: one stuck in a handshake does not keep the process alive
    thread = threading.Thread(target=connect, name="pllsway-dask-connect", daemon=True)
    thread.start()
    thread.join(DASK_HANDSHAKE_DEADLINE_S)
    if "client" in box:
        return box["client"]
    why = (f"{type(box['error']).__name__}: {box['error']}" if "error" in box else
           f"no Dask handshake within {DASK_HANDSHAKE_DEADLINE_S:g} s")
    raise PllswayInputError(f"cannot reach the Dask scheduler {scheduler!r} ({why})",
                            parameter="scheduler")


def warm_fitting() -> None:
    """In a new worker: import and load what a subject's fit runs (scipy's optimisers, the
    compiled extraction, simulation and eq.-15 descent), by fitting a short synthetic
    subject both ways, so that a worker says it is ready (`pllsway.app.workers`) only when
    its first subject costs what the others do (a cold first subject took ~2 s, which the
    run then waited for)."""
    from dataclasses import replace as with_

    from ..io.spec_table import demo_spec_path, read_spec_table
    from ..study.synth import synthesize_subject

    spec = with_(read_spec_table(demo_spec_path())[0], quiet_s=20.0, trial_s=20.0)
    data, _ = synthesize_subject(spec, 50.0, seed=0)
    for method in ("paper", "nls"):
        estimate_with_intervals(data, FitOptions(method=method))


def _run_tasks(tasks, jobs, scheduler, progress, workers=None, adaptive=False):
    """Results of `_fit_one` for every task, in task order: here, here and in a pool of
    workers (`pllsway.app.workers.share_tasks`: `workers` when given, else ``jobs - 1``
    processes of its own, started at once, or, `adaptive`, once they pay:
    `pllsway.app.workers.share_when_it_pays`), or on a Dask cluster."""
    wrap = progress or (lambda items: items)
    if scheduler:
        return _run_on_dask(tasks, scheduler, wrap)
    if adaptive and workers is None and jobs > 1 and len(tasks) > 1:
        results = dict(wrap(share_when_it_pays(tasks, _fit_one, jobs - 1, warm=warm_fitting)))
        return [results[i] for i in range(len(tasks))]
    if workers is None and (jobs <= 1 or len(tasks) <= 1):
        # in this process alone the bootstrap can show its own bar (workers' would interleave)
        return [_fit_one(replace(t, replicate_bar=progress is not None)) for t in wrap(tasks)]
    with contextlib.ExitStack() as stack:
        if workers is None:
            workers = stack.enter_context(WorkerPool(min(jobs, len(tasks)) - 1,
                                                     warm=warm_fitting))
        results = dict(wrap(share_tasks(tasks, _fit_one, pool=workers)))
    return [results[i] for i in range(len(tasks))]


def _run_on_dask(tasks, scheduler: str, wrap):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise PllswayInputError(f"scheduler={scheduler!r} needs the 'distributed' "
                                f"package (pip install distributed)",
                                parameter="scheduler") from None
    client = _dask_client(Client, scheduler)
    with client:
        futures = client.map(_fit_one, tasks, pure=False)
        for _ in wrap(as_completed(futures)):
            pass
        return client.gather(futures)


def default_jobs(n_subjects: int | None = None) -> int:
    """Processes that fit by default, at most: every core this process may run on
    (`usable_cores`), at most one a subject. By default the subjects are fitted here until
    the pool pays, at the measured cost of a subject and of a worker's start
    (`pllsway.app.workers.share_when_it_pays`), so a cohort too small to pay for it is
    fitted here alone.

    Parameters
    ----------
    n_subjects : int, optional
        Subjects to fit (None: every core).
    """
    cores = usable_cores()
    return cores if n_subjects is None else max(1, min(cores, n_subjects))


def _claim_output(out: Path, resume: bool, read_options) -> None:
    """Check an earlier run may be resumed, or clear what it wrote."""
    if resume:
        _check_resumable(out, read_options)
    else:  # a fresh fit: no subject of an earlier one is left beside the new ones
        clear_fit_outputs(out)
    _clean_stale(out)


def _collect(results) -> tuple:
    """The run's record (failures, warnings, resumed, bootstrap times) and the rows."""
    run, rows = CohortRun(), []
    for res in results:
        if "failure" in res:
            run.failures.append(res["failure"])
            continue
        rows.append(res["row"])
        run.warnings[res["subject"]] = res["warnings"]
        if "bootstrap_seconds" in res:
            run.bootstrap_seconds[res["subject"]] = res["bootstrap_seconds"]
        if res.get("resumed"):
            run.resumed.append(res["subject"])
    return run, rows


def nothing_fitted(failures: list, cohort) -> None:
    """Raise what made every subject fail: a bug (`PllswayInternalError`) when one of the
    failures was, else the environment's error when all were, else the input's."""
    first = failures[0]["error"] if failures else "no subject"
    if failures and all(f["kind"] == "environment" for f in failures):
        raise PllswayEnvironmentError(f"no subject could be fitted: {first}")
    bug = next((f for f in failures if f["kind"] == "internal"), None)
    if bug is not None:
        what = bug["error"].removeprefix("internal error: ")
        raise PllswayInternalError(f"no subject could be fitted (subject {bug['subject']}: "
                                   f"{what})")
    raise PllswayInputError(f"no subject could be fitted; first failure: {first}",
                            source=cohort)


def run_cohort(cohort, out, options: FitOptions, *, force=False, resume=False,
               max_gap_s=0.0, drop_bad_trials=False, despike=False, progress=None,
               command="fit",
               jobs: int | None = None, scheduler: str | None = None,
               workers=None, pool: str | None = None) -> CohortRun:
    """Fit every subject of `cohort` into `out` (see the module docstring).

    Parameters
    ----------
    pool : {"condition", "group"}, optional
        Also write population.csv: the population estimates per level
        (`pllsway.app.comparisons.population_table`).
    jobs : int, optional
        Processes that fit, this one included; 1 fits in this process alone. The others
        are workers that take subjects once they have started (`pllsway.app.workers`).
        Default: `default_jobs` at most, started only once they pay for their start, as
        measured on the subjects fitted so far (`pllsway.app.workers.share_when_it_pays`).
    scheduler : str, optional
        Address of a Dask scheduler; the subjects then run on its cluster. The results are
        the same files, byte for byte, however the work is spread.
    workers : pllsway.app.workers.WorkerPool, optional
        Workers started ahead, used instead of `jobs` (and left running).
    """
    cohort, out = Path(cohort), Path(out)
    if jobs is not None and int(jobs) < 1:
        raise PllswayInputError(f"jobs={jobs} must be >= 1", parameter="jobs")
    subjects = subject_folders(cohort)
    adaptive = jobs is None and workers is None  # a pool only once it pays
    jobs = default_jobs(len(subjects)) if jobs is None else int(jobs)
    if workers is not None:  # the processes that fit: this one and the workers given
        jobs = workers.workers + 1
    check_subject_names(f.name for f in subjects)
    existed = out.exists()
    created = not existed or out.is_dir() and not any(out.iterdir())  # nothing to keep
    read_options = {"max_gap_s": float(max_gap_s), "drop_bad_trials": bool(drop_bad_trials),
                    "despike": bool(despike)}
    check_fit_output(out, cohort, force=force)
    prepare_output_dir(out, force=True)
    args = (cohort, subjects, options, resume, read_options, progress, command, jobs,
            scheduler, workers, pool, adaptive)
    failed_first_run = False
    try:
        with output_lock(out):  # what follows (clean-up included) happens only to our run
            try:
                return _run_or_rerun(out, args)
            except Exception:
                # a failed first run leaves nothing behind (an interrupted one resumes)
                failed_first_run = created
                if created:
                    for p in out.iterdir():
                        if p.name != LOCK_FILE:
                            shutil.rmtree(p) if p.is_dir() else p.unlink()
                raise
    finally:
        if failed_first_run and not existed and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # the run made it: an empty folder the user made stays


def _run_or_rerun(out: Path, args) -> CohortRun:
    """The run into `out`, or, over earlier results, into a sibling folder that is swapped
    in only when the run succeeds (a failed rerun leaves the earlier results as they
    were)."""
    resume = args[3]
    if resume or not has_fit_outputs(out):
        return _run_locked(out, *args)
    stage = stage_folder(out)
    try:
        run = _run_locked(stage, *args, final=out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    swap_in(stage, out)
    return run


def _run_locked(out, cohort, subjects, options, resume, read_options, progress, command,
                jobs, scheduler, workers, pool, adaptive=False, *, final=None) -> CohortRun:
    """`run_cohort` once it holds the lock on `out` (the folder written: `final` itself,
    or its stage, whose results go to `final`)."""
    final = out if final is None else final
    max_gap_s, drop_bad_trials = read_options["max_gap_s"], read_options["drop_bad_trials"]
    _claim_output(out, resume, read_options)
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    # the marker first: an interrupted run leaves a folder that pllsway may write again;
    # the cohort's path is given from the final folder, where the marker ends up
    write_run_marker(out, command, **cohort_fields(cohort, final), read_options=read_options,
                     started_utc=started, status="running")
    tasks = [_Task(str(f), str(out), options, resume, float(max_gap_s), bool(drop_bad_trials),
                   bool(read_options.get("despike", False)))
             for f in subjects]
    run, rows = _collect(_run_tasks(tasks, jobs, scheduler, progress, workers, adaptive))
    if not rows:
        nothing_fitted(run.failures, cohort)
    run.rows = table_with_summary(rows)
    write_table(out, run.rows)
    run.notes += write_population(out, [r["subject"] for r in rows], pool)
    errors = out / ERRORS_FILE
    if run.failures:
        write_csv(errors, run.failures, ("subject", "kind", "error"))
    elif errors.exists():
        errors.unlink()
    write_run_marker(
        out, command, **cohort_fields(cohort, final), options=options.to_dict(),
        read_options=read_options, started_utc=started,
        finished_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        status="finished", jobs=jobs, scheduler=scheduler, pool=pool,
        subjects=[r["subject"] for r in rows], resumed=run.resumed,
        failed=[f["subject"] for f in run.failures],
        bootstrap_seconds=run.bootstrap_seconds)
    return run
