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

import hashlib
import json
import shutil
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from .._validation import PllswayInputError
from .._version import __version__
from ..cohort import (
    TABLE_COLUMNS,
    FitOptions,
    fit_subject,
    table_row_from_model,
    table_with_summary,
)
from .cohort_folder import read_cohort, read_subject
from .outputs import RUN_MARKER, prepare_output_dir, write_csv, write_json

__all__ = ["CohortRun", "fit_cohort", "input_hashes", "ERRORS_FILE"]

ERRORS_FILE = "errors.csv"


@dataclass
class CohortRun:
    """Outcome of `fit_cohort`.

    Attributes
    ----------
    rows : list of dict
        Table I rows (subjects, then mean and std).
    failures : list of dict
        ``{"subject", "kind", "error"}``; kind is "input" or "internal".
    resumed : list of str
        Subjects taken from a previous run.
    """

    rows: list = field(default_factory=list)
    failures: list = field(default_factory=list)
    resumed: list = field(default_factory=list)


def input_hashes(folder: Path) -> dict:
    """sha256 of every input file of a subject folder, by file name."""
    out = {}
    for p in sorted(folder.iterdir()):
        if p.is_file() and (p.suffix in (".csv", ".toml")) and not p.name.startswith("."):
            out[p.name] = "sha256:" + hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _resumable_row(model_path: Path, hashes: dict, options: FitOptions):
    try:
        d = json.loads(model_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    same = (d.get("inputs") == hashes and d.get("options") == json.loads(
        json.dumps(options.to_dict())) and d.get("pllsway_version") == __version__)
    if not same or not (model_path.parent / "trials.csv").is_file():
        return None
    return table_row_from_model(d)


def _clean_stale(out: Path) -> None:
    """Remove temporary files an interrupted run left behind."""
    for p in out.rglob(".*.tmp"):
        p.unlink(missing_ok=True)


def _write_subject(out: Path, fit, hashes: dict) -> None:
    sub = out / fit.subject
    model = fit.model_dict()
    model["inputs"] = hashes
    write_json(sub / "model.json", model)
    write_csv(sub / "trials.csv", fit.trial_rows(), fit.trial_columns)


def fit_cohort(cohort, out, options: FitOptions, *, force=False, resume=False,
               max_gap_s=0.0, drop_bad_trials=False, progress=None,
               command="fit") -> CohortRun:
    """Fit every subject of `cohort` into `out` (see the module docstring)."""
    cohort, out = Path(cohort), Path(out)
    subjects = read_cohort(cohort)
    created = not out.exists()
    prepare_output_dir(out, force=force or resume)
    _clean_stale(out)
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    # the marker first: an interrupted run leaves a folder that pllsway may write again
    write_json(out / RUN_MARKER, {"pllsway_version": __version__, "command": command,
                                  "cohort": str(cohort), "started_utc": started,
                                  "status": "running"})
    run = CohortRun()
    rows = []
    for folder in (progress(subjects) if progress else subjects):
        hashes = input_hashes(folder)
        if resume:
            row = _resumable_row(out / folder.name / "model.json", hashes, options)
            if row is not None:
                rows.append(row)
                run.resumed.append(folder.name)
                continue
        try:
            data = read_subject(folder, max_gap_s=max_gap_s, lowest_hz=options.cop_band[0],
                                drop_bad_trials=drop_bad_trials)
            fit = fit_subject(data, options)
            _write_subject(out, fit, hashes)
            rows.append(fit.table_row())
        except PllswayInputError as exc:
            run.failures.append({"subject": folder.name, "kind": "input", "error": str(exc)})
        except Exception as exc:  # noqa: BLE001 - one subject's bug must not stop the others
            run.failures.append({"subject": folder.name, "kind": "internal",
                                 "error": f"internal error: {type(exc).__name__}: {exc}"})
        if run.failures and run.failures[-1]["subject"] == folder.name:
            shutil.rmtree(out / folder.name, ignore_errors=True)
    if not rows:
        first = run.failures[0]["error"] if run.failures else "no subject"
        if created:  # nothing to show: leave nothing behind
            shutil.rmtree(out, ignore_errors=True)
        raise PllswayInputError(f"no subject could be fitted; first failure: {first}",
                                source=cohort)
    run.rows = table_with_summary(rows)
    write_csv(out / "table.csv", run.rows, TABLE_COLUMNS)
    errors = out / ERRORS_FILE
    if run.failures:
        write_csv(errors, run.failures, ("subject", "kind", "error"))
    elif errors.exists():
        errors.unlink()
    write_json(out / RUN_MARKER, {
        "pllsway_version": __version__, "command": command, "cohort": str(cohort),
        "options": options.to_dict(), "started_utc": started,
        "finished_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "status": "finished", "subjects": [r["subject"] for r in rows],
        "resumed": run.resumed,
        "failed": [f["subject"] for f in run.failures]})
    return run
