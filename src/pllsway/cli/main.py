"""Command line of pllsway: demo, fit, simulate, synth.

Exit status (CONTRACT.md): 0 success; 2 bad input (one line on stderr naming the file and
the problem, nothing half-written); 3 a cohort fit where some subjects failed (the others
are written, the failures listed in DIR/errors.csv); 1 an internal error.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import time
import traceback
from pathlib import Path

import click
import numpy as np

from ..errors import PllswayInputError
from .._version import __version__
from .lab import register as register_import_commands
from ..fit.subject import TABLE_COLUMNS, FitOptions
from ..fit.paper import PaperOptions
from ..io.atomic import atomic_write_text
from ..io.cohort_folder import read_model_json, read_platform_csv, write_subject
from ..app.run import fit_cohort
from ..io.outputs import RUN_MARKER, csv_text, prepare_output_dir, write_json
from ..io.spec_table import demo_spec_path, read_spec_table
from ..fit.nls import NLSOptions
from ..signal.sinusoids import DEFAULT_COP_BAND_HZ
from ..study.synth import synthesize_subject
from ..fit.measure import LockCriterion

EXIT_BAD_INPUT = 2
EXIT_SOME_FAILED = 3
EXIT_INTERNAL = 1


def _fail(message: str, code: int):
    click.echo(f"pllsway: error: {message}", err=True)
    sys.exit(code)


def handle_errors(func):
    """Turn library errors into one clean line and the documented exit code."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except PllswayInputError as exc:
            _fail(str(exc), EXIT_BAD_INPUT)
        except KeyboardInterrupt:
            _fail("interrupted", 130)
        except (click.exceptions.Exit, click.ClickException, SystemExit):
            raise
        except Exception as exc:  # noqa: BLE001 - the last line of defence
            if os.environ.get("PLLSWAY_DEBUG"):
                traceback.print_exc()
            _fail(f"internal error: {type(exc).__name__}: {exc} "
                  f"(set PLLSWAY_DEBUG=1 for the traceback)", EXIT_INTERNAL)

    return wrapper


def _progress(items, desc):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return items
    total = len(items) if hasattr(items, "__len__") else None
    return tqdm(items, desc=desc, unit="subject", file=sys.stderr, disable=None, leave=False,
                total=total)


def format_table(rows) -> str:
    """Table I as aligned text (the paper's columns and precision)."""
    head = ["subject", "tau_d s", "F_q Hz", "A_q mm", "T_f s", "A_f", "Lock %", "E_theta deg",
            "E_a mm"]
    fmts = [None, "{:.2f}", "{:.2f}", "{:.1f}", "{:.2f}", "{:.1f}", "{:.0f}", "{:.1f}",
            "{:.1f}"]
    body = []
    for r in rows:
        cells = [str(r["subject"])]
        for col, f in zip(TABLE_COLUMNS[1:], fmts[1:]):
            v = r[col]
            cell = "-" if v is None or not np.isfinite(v) else f.format(v)
            lo, hi = r.get(f"{col}_lo"), r.get(f"{col}_hi")
            if cell != "-" and lo is not None and np.isfinite(lo) and np.isfinite(hi):
                cell += f" [{f.format(lo)}, {f.format(hi)}]"
            cells.append(cell)
        body.append(cells)
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))  # noqa: E731
    out = [line(head), line(["-" * w for w in widths])]
    for i, cells in enumerate(body):
        if len(body) > 2 and i == len(body) - 2:
            out.append(line(["-" * w for w in widths]))
        out.append(line(cells))
    return "\n".join(out)


def _key_values(items, flag, parse):
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise PllswayInputError(f"{flag} {item!r} must be KEY=VALUE")
        try:
            out[key.strip()] = parse(value)
        except ValueError:
            raise PllswayInputError(f"{flag} {item!r}: {value!r} is not valid") from None
    return out


def _fit_options(method, cop_band, rho_threshold, ar_order, *, fix=(), bound=(),
                 lock_test=None, lock_alpha=0.05, ci=False, replicates=200, level=0.95,
                 seed=0, refine=False, surrogates=0, ci_method="percentile") -> FitOptions:
    order = "aic" if ar_order == "aic" else _int_option(ar_order, "--ar-order")
    if (fix or bound or refine) and method != "nls":
        raise PllswayInputError("--fix, --bound and --refine apply to --method nls only")
    nls = NLSOptions(fixed=_key_values(fix, "--fix", float),
                     bounds=_key_values(bound, "--bound",
                                        lambda v: tuple(float(x) for x in v.split(":"))),
                     refine=refine)
    return FitOptions(method=method, cop_band=tuple(cop_band),
                      lock=LockCriterion(rho_threshold=rho_threshold),
                      paper=PaperOptions(ar_order=order), nls=nls, lock_test=lock_test,
                      lock_alpha=lock_alpha, replicates=replicates if ci else 0, level=level,
                      seed=seed, surrogates=surrogates, ci_method=ci_method)


def _int_option(value, name):
    try:
        v = int(value)
    except ValueError:
        raise PllswayInputError(f"{name}={value!r} must be 'aic' or a positive integer") from None
    if v < 1:
        raise PllswayInputError(f"{name}={value!r} must be 'aic' or a positive integer")
    return v


def run_fit(cohort: Path, out: Path, options: FitOptions, *, force: bool, command: str,
            resume: bool = False, max_gap: float = 0.0, drop_bad_trials: bool = False,
            jobs: int | None = None, scheduler: str | None = None):
    """Fit every subject of `cohort` into `out` (see `pllsway.io.cohort_run`)."""
    return fit_cohort(cohort, out, options, force=force, resume=resume, max_gap_s=max_gap,
                      drop_bad_trials=drop_bad_trials, jobs=jobs, scheduler=scheduler,
                      progress=lambda items: _progress(items, "fitting"), command=command)


def _report_failures(run):
    """Print the failures; exit 3 when subjects failed on input, 1 on an internal error."""
    if not run.failures:
        return
    for f in run.failures:
        click.echo(f"pllsway: subject {f['subject']} failed: {f['error']}", err=True)
    click.echo(f"pllsway: {len(run.failures)} subject(s) failed; see errors.csv", err=True)
    internal = any(f["kind"] == "internal" for f in run.failures)
    sys.exit(EXIT_INTERNAL if internal else EXIT_SOME_FAILED)


band_option = click.option(
    "--cop-band", nargs=2, type=float, default=DEFAULT_COP_BAND_HZ, show_default=True,
    metavar="LO HI", help="CoP frequency search band, Hz (drift dominates below 0.3 Hz).")
rho_option = click.option(
    "--rho-threshold", type=float, default=0.2, show_default=True,
    help="Phase lock needs the CoP's rho_max above this (paper: 0.2).")
ar_option = click.option(
    "--ar-order", default="aic", show_default=True,
    help="AR noise order, or 'aic' to choose it by Akaike's criterion (up to 12).")
force_option = click.option("--force", is_flag=True,
                            help="Write into an output folder that holds other files.")
resume_option = click.option("--resume", is_flag=True,
                             help="Fit only subjects whose outputs are missing, failed or "
                                  "out of date (inputs, options or version changed).")
gap_option = click.option("--max-gap", type=float, default=0.0, show_default=True,
                          help="Interpolate runs of empty/NaN samples up to this many "
                               "seconds (default: refuse them).")
jobs_option = click.option("--jobs", type=int, default=None,
                           help="Worker processes (default: every core; 1: in this process).")
scheduler_option = click.option("--scheduler", default=None, metavar="ADDRESS",
                                help="Run the subjects on a Dask cluster (tcp://host:port).")
drop_option = click.option("--drop-bad-trials", is_flag=True,
                           help="Leave out trial files that fail validation (recorded as a "
                                "warning in model.json) instead of failing the subject.")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="pllsway")
def main():
    """pllsway: the phase-locked-loop model of sway under periodic platform motion."""


@main.command()
@click.argument("cohort", type=click.Path(path_type=Path))
@click.option("--out", "out", required=True, type=click.Path(path_type=Path),
              help="Output folder (model.json and trials.csv per subject, table.csv).")
@click.option("--method", type=click.Choice(["paper", "nls"]), default="paper",
              show_default=True,
              help="'paper': eq. 17-26 as published; 'nls': tau_d, F_q, A_f fitted jointly to "
                   "eq. 15 (docs/nls.md).")
@click.option("--fix", multiple=True, metavar="KEY=VALUE",
              help="nls: hold a parameter (tau_d_s, f_q_hz, A_f, tau_f_s); repeatable.")
@click.option("--bound", multiple=True, metavar="KEY=LO:HI",
              help="nls: bounds of a parameter (tau_d_s, f_q_hz, A_f); repeatable.")
@click.option("--refine", is_flag=True,
              help="nls: refit the phase parameters on simulations of the full model "
                   "(ripple and transients included; docs/nls.md).")
@click.option("--lock-test", type=click.Choice(["paper", "pvalue"]), default=None,
              help="Lock criterion: the paper's (default for paper) or the noise p-value (lock_p) "
                   "(default for nls).")
@click.option("--lock-alpha", type=float, default=0.05, show_default=True,
              help="p-value below which a trial counts as locked (--lock-test pvalue).")
@click.option("--lock-surrogates", type=int, default=0, show_default=True,
              help="lock_p from K surrogate records per trial; 0: from the exact null "
                   "distribution (the limit of infinitely many).")
@click.option("--ci", is_flag=True, help="Confidence intervals by parametric bootstrap.")
@click.option("--replicates", type=int, default=200, show_default=True,
              help="Bootstrap replicates (with --ci).")
@click.option("--level", type=float, default=0.95, show_default=True,
              help="Coverage of the intervals (with --ci).")
@click.option("--ci-method", type=click.Choice(["percentile", "bc"]), default="percentile",
              show_default=True,
              help="Percentile or bias-corrected percentile intervals (bc holds A_f far "
                   "better: docs/nls.md).")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the lock surrogates and the bootstrap.")
@band_option
@rho_option
@ar_option
@force_option
@resume_option
@gap_option
@drop_option
@jobs_option
@scheduler_option
@handle_errors
def fit(cohort, out, method, fix, bound, refine, lock_test, lock_alpha, lock_surrogates, ci,
        replicates, level, ci_method, seed, cop_band, rho_threshold, ar_order, force, resume,
        max_gap, drop_bad_trials, jobs, scheduler):
    """Fit every subject of COHORT (folder format of CONTRACT.md) and print Table I."""
    options = _fit_options(method, cop_band, rho_threshold, ar_order, fix=fix, bound=bound,
                           lock_test=lock_test, lock_alpha=lock_alpha, ci=ci,
                           replicates=replicates, level=level, seed=seed, refine=refine,
                           surrogates=lock_surrogates, ci_method=ci_method)
    if max_gap < 0:
        raise PllswayInputError(f"--max-gap {max_gap:g} must be >= 0")
    if scheduler and jobs:
        raise PllswayInputError("--jobs and --scheduler conflict: the Dask cluster decides "
                                "how many workers run")
    run = run_fit(cohort, out, options, force=force, command="fit", resume=resume,
                  max_gap=max_gap, drop_bad_trials=drop_bad_trials, jobs=jobs,
                  scheduler=scheduler)
    click.echo(format_table(run.rows))
    if run.bootstrap_seconds:
        click.echo(f"bootstrap: {options.replicates} replicates per subject, "
                   f"{sum(run.bootstrap_seconds.values()):.0f} s of fitting in all "
                   f"(per subject: {out / RUN_MARKER})", err=True)
    if run.resumed:
        click.echo(f"resumed {len(run.resumed)} subject(s) from the previous run", err=True)
    _report_failures(run)


def run_synth(specs, out: Path, *, seed: int, fs: float, force: bool):
    """Write a synthetic cohort folder from subject specifications."""
    prepare_output_dir(out, force=force)
    for i, spec in enumerate(_progress(specs, "synthesising")):
        data, truth = synthesize_subject(spec, fs, seed=[seed, i])
        write_subject(out / spec.subject, data,
                      metadata={"generator": f"pllsway {__version__} synth", "seed": seed,
                                "truth": {k: v for k, v in truth.items() if k != "trials"}})
        write_json(out / spec.subject / "truth.json", truth)
    write_json(out / RUN_MARKER, {"pllsway_version": __version__, "command": "synth",
                                  "seed": seed, "fs_hz": fs,
                                  "subjects": [s.subject for s in specs]})


@main.command()
@click.argument("params", required=False, type=click.Path(path_type=Path))
@click.option("--out", "out", required=True, type=click.Path(path_type=Path),
              help="Cohort folder to write.")
@click.option("--seed", type=int, default=2010, show_default=True, help="Random seed.")
@click.option("--fs", type=float, default=100.0, show_default=True, help="Sampling rate, Hz.")
@force_option
@handle_errors
def synth(params, out, seed, fs, force):
    """Write a synthetic cohort from a table of model parameters (default: the demo)."""
    specs = read_spec_table(params or demo_spec_path())
    run_synth(specs, out, seed=seed, fs=fs, force=force)
    click.echo(f"wrote {len(specs)} subject(s) to {out}")


@main.command()
@click.option("--out", "out", default=Path("demo-output"), show_default=True,
              type=click.Path(path_type=Path), help="Folder for the cohort and the fit.")
@click.option("--seed", type=int, default=2010, show_default=True, help="Random seed.")
@click.option("--report/--no-report", default=True, show_default=True,
              help="Write report.html with the figures at the end.")
@force_option
@handle_errors
def demo(out, seed, report, force):
    """Generate the bundled nine-subject cohort, fit it, print Table I."""
    t0 = time.perf_counter()
    prepare_output_dir(out, force=force)
    atomic_write_text(out / RUN_MARKER, json.dumps({"pllsway_version": __version__,
                                                    "command": "demo"}) + "\n")
    run_synth(read_spec_table(demo_spec_path()), out / "cohort", seed=seed, fs=100.0,
              force=True)
    run = run_fit(out / "cohort", out / "fit", FitOptions(), force=True, command="demo")
    click.echo("Table I of the demo cohort (method 'paper'):")
    click.echo(format_table(run.rows))
    if report:
        from ..app.report import build_report

        click.echo(f"report: {build_report(out / 'fit', cohort=out / 'cohort')}")
    click.echo(f"outputs in {out / 'fit'}; {time.perf_counter() - t0:.1f} s")
    _report_failures(run)


@main.command()
@click.option("--model", "model_path", required=True, type=click.Path(path_type=Path),
              help="model.json of a fitted subject.")
@click.option("--platform", "platform_path", required=True, type=click.Path(path_type=Path),
              help="CSV with time_s and platform_mm (or platform_deg for a tilt model).")
@click.option("--out", "out", required=True, type=click.Path(path_type=Path),
              help="Output CSV (time_s, platform_mm, cop_mm).")
@click.option("--noise", is_flag=True, help="Add the model's AR noise (seeded).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the noise.")
@handle_errors
def simulate(model_path, platform_path, out, noise, seed):
    """Drive a fitted model with a platform signal."""
    d, model = read_model_json(model_path)
    if model.g is None:
        raise PllswayInputError("g is null (undetermined by the fit): the model gives no "
                                "amplitude", source=model_path, field="g")
    u, fs, unit = read_platform_csv(platform_path)
    model_unit = d.get("platform_unit", "mm")
    if unit != model_unit:
        raise PllswayInputError(f"the platform is in {unit} but the model was fitted in "
                                f"{model_unit} (A_f per {model_unit})", source=platform_path,
                                field=f"platform_{unit}")
    r = model.simulate(u, fs, noise=noise, seed=seed)
    col = f"platform_{unit}"
    rows = [{"time_s": t, col: p, "cop_mm": c} for t, p, c in zip(r.time, u, r.cop)]
    atomic_write_text(out, csv_text(rows, ("time_s", col, "cop_mm")))
    click.echo(f"wrote {out} ({u.size} samples at {fs:g} Hz)")


register_import_commands(main, handle_errors)

