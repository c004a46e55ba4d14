"""Command line of pllsway: the group, and the commands demo, fit, simulate, synth.

The lab-file commands (import, quiet, design) are in `pllsway.cli.lab`, the map and report
commands in `pllsway.cli.maps`; what they share in `pllsway.cli.options`.

Exit status (docs/conventions.md): 0 success; 2 bad input (one line on stderr naming the file and
the problem, nothing half-written); 3 a cohort fit where some subjects failed (the others
are written, the failures listed in DIR/errors.csv); 1 an internal error.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import click

from .._version import __version__
from ..defaults import AR_METHODS, CI_METHODS, METHODS
from ..errors import PllswayInputError
from ..io.atomic import atomic_write_text
from ..io.outputs import (
    RUN_MARKER,
    check_output_file,
    csv_text,
    prepare_output_dir,
    write_json,
    write_run_marker,
)
from . import compare, data, lab, maps
from .options import (
    EXIT_INTERNAL,
    EXIT_SOME_FAILED,
    FINITE,
    OUT_PATH,
    SEED,
    OneLineGroup,
    ar_option,
    band_option,
    despike_option,
    drop_option,
    force_option,
    gap_option,
    handle_errors,
    jobs_option,
    key_values,
    progress,
    resume_option,
    rho_option,
    scheduler_option,
    use_file_backend,
)

if TYPE_CHECKING:  # the numerical code is imported when a command runs, not for --help
    from ..fit.subject import FitOptions


def _fit_options(method, cop_band, rho_threshold, ar_order, *, fix=(), bound=(),
                 lock_test=None, lock_alpha=0.05, ci=False, replicates=200, level=0.95,
                 seed=0, refine=True, lock_surrogates=0, ci_method="percentile",
                 ar_method=None) -> FitOptions:
    from ..fit.lock import LockCriterion
    from ..fit.nls import NLSOptions
    from ..fit.subject import FitOptions

    if (fix or bound) and method != "nls":
        raise PllswayInputError("--fix and --bound apply to --method nls only")
    if ci and replicates < 2:
        raise PllswayInputError(f"--replicates {replicates} must be >= 2")
    nls = NLSOptions(fixed=key_values(fix, "--fix", float),
                     bounds=key_values(bound, "--bound",
                                       lambda v: tuple(float(x) for x in v.split(":"))),
                     refine=refine)
    return FitOptions(method=method, cop_band=tuple(cop_band),
                      lock=LockCriterion(rho_threshold=rho_threshold),
                      ar_order=_ar_order(ar_order), ar_method=ar_method, nls=nls,
                      lock_test=lock_test,
                      lock_alpha=lock_alpha, replicates=replicates if ci else 0, level=level,
                      seed=seed, lock_surrogates=lock_surrogates, ci_method=ci_method)


def _ar_order(text: str):
    """--ar-order as the library takes it: "aic" or an integer (checked by FitOptions)."""
    try:
        return int(text)
    except ValueError:
        return text


def run_fit(cohort: Path, out: Path, options: FitOptions, *, force: bool, command: str,
            resume: bool = False, max_gap: float = 0.0, drop_bad_trials: bool = False,
            despike: bool = False, jobs: int | None = None, scheduler: str | None = None,
            workers=None, pool: str | None = None):
    """Fit every subject of `cohort` into `out`: a `pllsway.app.results.CohortFit`."""
    from ..app.fitting import fit_cohort

    return fit_cohort(cohort, out=out, options=options, force=force, resume=resume,
                      max_gap_s=max_gap,
                      drop_bad_trials=drop_bad_trials, despike=despike, jobs=jobs,
                      scheduler=scheduler,
                      progress=lambda items: progress(items, "fitting"), command=command,
                      workers=workers, pool=pool)


def _report_failures(run):
    """Print the failures; exit 3 when subjects failed on input, 1 on an internal error."""
    if not run.failures:
        return
    for f in run.failures:
        click.echo(f"pllsway: subject {f['subject']} failed: {f['error']}", err=True)
    click.echo(f"pllsway: {len(run.failures)} subject(s) failed; see errors.csv", err=True)
    internal = any(f["kind"] == "internal" for f in run.failures)
    sys.exit(EXIT_INTERNAL if internal else EXIT_SOME_FAILED)


@click.group(cls=OneLineGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="pllsway")
def main():
    """pllsway: the phase-locked-loop model of sway under periodic platform motion."""


@main.command()
@click.argument("cohort", type=click.Path(path_type=Path))
@click.option("-o", "--out", "out", required=True, type=OUT_PATH,
              help="Output folder (model.json and trials.csv per subject, table.csv).")
@click.option("--method", type=click.Choice(METHODS), default="paper",
              show_default=True,
              help="'paper': eq. 17-26 as published; 'nls': tau_d, F_q, A_f fitted jointly to "
                   "simulations of the full model (docs/nls.md).")
@click.option("--fix", multiple=True, metavar="KEY=VALUE",
              help="nls: hold a parameter (tau_d_s, f_q_hz, A_f, tau_f_s); repeatable.")
@click.option("--bound", multiple=True, metavar="KEY=LO:HI",
              help="nls: bounds of a parameter (tau_d_s, f_q_hz, A_f); repeatable.")
@click.option("--refine/--no-refine", default=True, show_default=True,
              help="nls: refit the phase parameters on simulations of the full model "
                   "(ripple, filters and transients included; docs/nls.md); --no-refine "
                   "keeps the steady-state fit of eq. 15.")
@click.option("--lock-test", type=click.Choice(["paper", "pvalue"]), default=None,
              help="Lock criterion: the paper's (default for paper) or the noise p-value (lock_p) "
                   "(default for nls).")
@click.option("--lock-alpha", type=FINITE, default=0.05, show_default=True,
              help="p-value below which a trial counts as locked (--lock-test pvalue).")
@click.option("--lock-surrogates", type=int, default=0, show_default=True,
              help="lock_p from K surrogate records per trial; 0: from the exact null "
                   "distribution (the limit of infinitely many).")
@click.option("--ci", is_flag=True, help="Confidence intervals by parametric bootstrap.")
@click.option("--replicates", type=int, default=200, show_default=True,
              help="Bootstrap replicates (with --ci).")
@click.option("--level", type=FINITE, default=0.95, show_default=True,
              help="Coverage of the intervals (with --ci).")
@click.option("--ci-method", type=click.Choice(CI_METHODS), default="percentile",
              show_default=True,
              help="Percentile or bias-corrected percentile intervals (bc holds A_f far "
                   "better: docs/nls.md).")
@click.option("--seed", type=SEED, default=0, show_default=True,
              help="Seed of the lock surrogates and the bootstrap.")
@click.option("--ar-method", type=click.Choice(AR_METHODS), default=None,
              help="Estimator of the noise model: the paper's yule-walker (default for "
                   "paper) or burg (default for nls; right for drifting sway, docs/noise.md).")
@band_option
@rho_option
@ar_option
@force_option
@resume_option
@gap_option
@drop_option
@despike_option
@jobs_option
@scheduler_option
@click.option("--pool", type=click.Choice(("condition", "group")), default=None,
              help="Also write population.csv: each condition's or group's population "
                   "values of tau_d, F_q and A_f over its subjects (docs/statistics.md).")
@handle_errors
def fit(cohort, out, method, fix, bound, refine, lock_test, lock_alpha, lock_surrogates, ci,
        replicates, level, ci_method, seed, ar_method, cop_band, rho_threshold, ar_order,
        force, resume, max_gap, drop_bad_trials, despike, jobs, scheduler, pool):
    """Fit every subject of COHORT (a cohort folder: docs/conventions.md) and print Table I."""
    options = _fit_options(method, cop_band, rho_threshold, ar_order, fix=fix, bound=bound,
                           lock_test=lock_test, lock_alpha=lock_alpha, ci=ci,
                           replicates=replicates, level=level, seed=seed, refine=refine,
                           lock_surrogates=lock_surrogates, ci_method=ci_method,
                           ar_method=ar_method)
    if max_gap < 0:
        raise PllswayInputError(f"--max-gap {max_gap:g} must be >= 0")
    if scheduler and jobs:
        raise PllswayInputError("--jobs and --scheduler conflict: the Dask cluster decides "
                                "how many workers run")
    run = run_fit(cohort, out, options, force=force, command="fit", resume=resume,
                  max_gap=max_gap, drop_bad_trials=drop_bad_trials, despike=despike,
                  jobs=jobs, scheduler=scheduler, pool=pool)
    click.echo(run.format_table())
    if pool is not None and not run.notes:
        _echo_population(run.population(pool), out)
    for note in run.notes:
        click.echo(f"pllsway: warning: {note}", err=True)
    for line in run.warning_summary(f"{out}/SUBJECT/model.json"):
        click.echo(line, err=True)
    seconds = run.run.get("bootstrap_seconds") or {}
    if seconds:
        click.echo(f"bootstrap: {options.replicates} replicates per subject, "
                   f"{sum(seconds.values()):.0f} s of fitting in all "
                   f"(per subject: {out / RUN_MARKER})", err=True)
    if run.resumed:
        click.echo(f"resumed {len(run.resumed)} subject(s) from the previous run", err=True)
    _report_failures(run)


def _echo_population(table, out: Path) -> None:
    """A few lines of population.csv."""
    click.echo(f"population ({out / 'population.csv'}):")
    for r in table.to_dict("records"):
        if r["estimate"] is None or r["estimate"] != r["estimate"]:
            click.echo(f"  {r['level']:>10} {r['parameter']:>8}  -  ({r['reason']})")
        else:
            click.echo(f"  {r['level']:>10} {r['parameter']:>8}  {r['estimate']:.4g} "
                       f"[{r['ci_lower']:.4g}, {r['ci_upper']:.4g}]  sd between "
                       f"{r['sd_between']:.3g}  n {r['n_subjects']}")


def run_synth(specs, out: Path, *, seed: int, fs: float, force: bool):
    """Write a synthetic cohort folder from subject specifications."""
    from ..io.cohort_folder import write_subject
    from ..study.synth import synthesize_subject

    prepare_output_dir(out, force=force)
    for i, spec in enumerate(progress(specs, "synthesising")):
        data, truth = synthesize_subject(spec, fs, seed=[seed, i])
        write_subject(out / spec.subject, data,
                      metadata={"generator": f"pllsway {__version__} synth", "seed": seed,
                                "truth": {k: v for k, v in truth.items() if k != "trials"}})
        write_json(out / spec.subject / "truth.json", truth)
    write_run_marker(out, "synth", seed=seed, fs_hz=fs, subjects=[s.subject for s in specs])


@main.command()
@click.argument("params", required=False, type=click.Path(path_type=Path))
@click.option("-o", "--out", "out", required=True, type=OUT_PATH,
              help="Cohort folder to write.")
@click.option("--seed", type=SEED, default=2010, show_default=True, help="Random seed.")
@click.option("--fs", type=FINITE, default=100.0, show_default=True, help="Sampling rate, Hz.")
@force_option
@handle_errors
def synth(params, out, seed, fs, force):
    """Write a synthetic cohort from a table of model parameters (default: the demo)."""
    from ..io.spec_table import demo_spec_path, read_spec_table

    specs = read_spec_table(params or demo_spec_path())
    run_synth(specs, out, seed=seed, fs=fs, force=force)
    click.echo(f"wrote {len(specs)} subject(s) to {out}")


@main.command()
@click.option("-o", "--out", "out", default=Path("demo-output"), show_default=True,
              type=OUT_PATH, help="Folder for the cohort and the fit.")
@click.option("--seed", type=SEED, default=2010, show_default=True, help="Random seed.")
@click.option("--report/--no-report", default=True, show_default=True,
              help="Write report.html with the figures at the end.")
@force_option
@handle_errors
def demo(out, seed, report, force):
    """Generate the bundled nine-subject cohort, fit it, print Table I."""
    from ..fit.subject import FitOptions
    from ..io.spec_table import demo_spec_path, read_spec_table

    t0 = time.perf_counter()
    prepare_output_dir(out, force=force)
    write_run_marker(out, "demo")
    specs = read_spec_table(demo_spec_path())
    with _drawing_workers(report, len(specs)) as workers:
        run_synth(specs, out / "cohort", seed=seed, fs=100.0, force=True)
        run = run_fit(out / "cohort", out / "fit", FitOptions(), force=True, command="demo",
                      workers=workers)
        click.echo("Table I of the demo cohort (method 'paper'):")
        click.echo(run.format_table())
        for line in run.warning_summary(f"{out / 'fit'}/SUBJECT/model.json"):
            click.echo(line, err=True)
        if report:
            from ..app.report import build_report

            path = build_report(out / "fit", cohort=out / "cohort", workers=workers,
                                progress=lambda parts: progress(parts, "drawing", unit="part"))
            click.echo(f"report: {path}")
    click.echo(f"outputs in {out / 'fit'}; {time.perf_counter() - t0:.1f} s")
    _report_failures(run)


def _drawing_workers(report: bool, n_subjects: int):
    """The demo's workers, started now when its report of `n_subjects` is to be drawn by
    more than one process: they start while the cohort is synthesised, on the cores that
    work leaves idle, then fit and draw beside this process; else a context that gives
    None."""
    from contextlib import nullcontext

    if not report:
        return nullcontext()
    use_file_backend()
    from ..app.report import drawing_workers, report_jobs
    from ..defaults import DEFAULT_REPORT_FORMATS

    jobs = report_jobs(n_subjects, DEFAULT_REPORT_FORMATS)
    return drawing_workers(jobs - 1, fitting=True) if jobs > 1 else nullcontext()


@main.command()
@click.option("--model", "model_path", required=True, type=click.Path(path_type=Path),
              help="model.json of a fitted subject.")
@click.option("--platform", "platform_path", required=True, type=click.Path(path_type=Path),
              help="CSV with time_s and platform_mm (or platform_deg for a tilt model).")
@click.option("-o", "--out", "out", required=True, type=OUT_PATH,
              help="Output CSV (time_s, platform_mm, cop_mm).")
@click.option("--noise", is_flag=True, help="Add the model's AR noise (seeded).")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the noise.")
@handle_errors
def simulate(model_path, platform_path, out, noise, seed):
    """Drive a fitted model with a platform signal."""
    from ..io.cohort_folder import read_platform_csv
    from ..io.fit_files import read_model_json

    check_output_file(out, inputs=((model_path, "--model"), (platform_path, "--platform")))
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


for _command in (lab.import_cmd, lab.quiet_cmd, lab.design_cmd, lab.design_next_cmd,
                 compare.compare_cmd, maps.capture_cmd,
                 maps.report_cmd, data.info_cmd, data.datasets_group):
    main.add_command(_command)

#: An example for every command's --help (tests/cli/test_data.py runs those that use the
#: demo's files as written).
EXAMPLES = {
    "demo": ["pllsway demo -o demo-output"],
    "fit": ["pllsway fit demo-output/cohort -o fit",
            "pllsway fit demo-output/cohort -o fit-nls --method nls --ci --replicates 100"],
    "synth": ["pllsway synth -o cohort --seed 1"],
    "simulate": ["pllsway simulate --model fit/S1/model.json --platform platform.csv "
                 "-o cop.csv --noise"],
    "import": ["pllsway info s001-yo-f2.brute --sep '\\t' --skiprows 1 --encoding latin-1",
               "pllsway import s001-yo-f*.brute --subject s001-yo --participant s001 "
               "--condition yo -o cohort --sep '\\t' --skiprows 1 --encoding latin-1 "
               "--time-col 0 --platform-col 1 --cop-col 7"],
    "quiet": ["pllsway quiet BDS00001.txt --time-col 'Time[s]' --cop-col 'COPx[cm]'"],
    "design": ["pllsway design cohort/S1/quiet.csv --model fit/S1/model.json "
               "-o protocol.csv"],
    "design-next": ["pllsway design-next cohort/S1 --max-amplitude 2 --target tau_d_s=0.01"],
    "compare": ["pllsway compare fit --by condition --levels eyes-open,eyes-closed "
                "-o comparisons.csv",
                "pllsway compare fit --by group --unpaired --figure responses.png "
                "-o comparisons.csv"],
    "capture-map": ["pllsway capture-map --model fit/S1/model.json -o map "
                    "--amplitudes 0.1:2:12"],
    "report": ["pllsway report fit"],
    "info": ["pllsway info trial.csv", "pllsway info walk.c3d"],
    "datasets": ["pllsway datasets list", "pllsway datasets fetch mosickosci-tilt"],
}
#: The same for the subcommands of a group, by "group subcommand".
SUB_EXAMPLES = {
    "datasets list": ["pllsway datasets list"],
    "datasets fetch": ["pllsway datasets fetch mosickosci-tilt",
                       "pllsway datasets fetch mosickosci-tilt --pattern 's001-*.brute'"],
}


def _epilog(lines) -> str:
    return "\b\nExamples:\n" + "\n".join(f"  {x}" for x in lines)


for _name, _lines in EXAMPLES.items():
    main.commands[_name].epilog = _epilog(_lines)
for _name, _lines in SUB_EXAMPLES.items():
    _group, _sub = _name.split()
    _cmd = main.commands[_group]
    assert isinstance(_cmd, click.Group), _group
    _cmd.commands[_sub].epilog = _epilog(_lines)

