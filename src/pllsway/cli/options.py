"""What the commands share: exit codes, error handling, progress bars, option decorators.

Library errors name the parameter they are about (``cop_band=...``); `cli_message` says it
with the flag that sets it (``--cop-band ...``), from the one table `FLAGS`.
"""

from __future__ import annotations

import functools
import math
import os
import re
import sys
import traceback
from pathlib import Path

import click

from .._checks import MAX_AXIS_VALUES
from ..defaults import (
    DEFAULT_COP_BAND_HZ,
    DEFAULT_MAX_AR_ORDER,
    DEFAULT_NAME_HZ,
    DEFAULT_REPORT_FORMATS,
    DEFAULT_RHO_THRESHOLD,
    REPORT_FORMATS,
)
from ..errors import (
    PllswayEnvironmentError,
    PllswayInputError,
    PllswayInternalError,
    environment_problem,
)
from ..options import FIT_OPTIONS

#: Library parameters and the flags that set them: the one table from which every message
#: of the library is said in the command line's words (`cli_message`, `say_flags`). The
#: options of a fit come from their description (`pllsway.options.FIT_OPTIONS`); the rest
#: are the readers', the commands' and the Python API's other arguments.
FLAGS = {o.name: o.flag for o in FIT_OPTIONS if o.flag} | {
    "jobs": "--jobs", "scheduler": "--scheduler", "fmt": "--format",
    "tilt_convention": "--tilt-sign", "out": "--out", "dpi": "--dpi",
    "max_gap_s": "--max-gap", "encoding": "--encoding",
    "skiprows": "--skiprows", "amplitudes": "--amplitudes", "freqs_hz": "--freqs",
    "formats": "--formats", "force": "--force", "drop_bad_trials": "--drop-bad-trials",
    "despike": "--despike", "resume": "--resume", "targets": "--target",
    "max_amplitude": "--max-amplitude", "min_amplitude": "--min-amplitude",
    "trials": "--trials", "protocol": "--protocol",
    "subject": "--subject", "segment": "--segment", "name_hz": "--name-hz",
    "sep": "--sep", "time_col": "--time-col",
    "time_unit": "--time-unit", "cop_col": "--cop-col", "platform_col": "--platform-col",
    "cop_unit": "--cop-unit", "platform_unit": "--platform-unit", "fs": "--fs",
    "fs_var": "--fs-var", "plate": "--plate", "ap_axis": "--ap-axis",
    "platform_channel": "--platform-channel", "platform_marker": "--platform-marker",
    "cohort": "--cohort", "missing_records": "--skip-missing-records",
    "by": "--by", "levels": "--levels", "paired": "--paired", "covariate": "--covariate",
}

#: A parameter named in a library message: its name in backticks (``pass `time_col` ``).
_NAMED = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*)`")


def say_flags(text: str) -> str:
    """`text` with every parameter it names in backticks said as its flag (`FLAGS`);
    a name with no flag keeps its backticks."""
    return _NAMED.sub(lambda m: FLAGS.get(m.group(1), m.group(0)), text)


class _Finite(click.ParamType):
    """A float option: a finite number (nan and inf are refused at the command line)."""

    name = "float"

    def convert(self, value, param, ctx):
        v = click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return v


#: The type of every float option.
FINITE = _Finite()


class _OutPath(click.Path):
    """An output path: not empty ("" is the current folder to pathlib, and a fit given
    ``-o ""`` wrote into it)."""

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip():
            self.fail("must not be empty", param, ctx)
        return super().convert(value, param, ctx)


#: The type of every output file or folder option.
OUT_PATH = _OutPath(path_type=Path)

#: The type of every random seed: a whole number >= 0 (numpy's SeedSequence needs it).
SEED = click.IntRange(min=0)


def restart_in_utf8_mode() -> None:
    """Run this command again in Python's UTF-8 mode when the locale is not UTF-8.

    Under ``LANG=C`` (or ``LC_ALL=C``) with ``PYTHONUTF8=0`` Python decodes file names as
    ASCII, so a non-ASCII path became text that could not be written into model.json
    (UnicodeEncodeError), and what was written depended on the locale. In UTF-8 mode names,
    files and the terminal are UTF-8 whatever the locale; the arguments are passed on as the
    bytes they were given.
    """
    if sys.flags.utf8_mode or not sys.executable:
        return
    if sys.getfilesystemencoding().lower().replace("-", "") == "utf8":
        return
    argv = [os.fsencode(a) for a in sys.argv[1:]]
    os.execv(sys.executable, [os.fsencode(sys.executable), b"-X", b"utf8", b"-m",
                              b"pllsway.cli", *argv])


#: Options that take two numbers, which may also be given as one "LO,HI" (the way every
#: list option is written: ``--amplitudes 0.5,1.5``).
PAIR_OPTIONS = ("--cop-band",)


def split_pairs(args: list) -> list:
    """`args` with each pair option's "LO,HI" (or ``--cop-band=LO,HI``) as two values.

    Examples
    --------
    >>> split_pairs(["fit", "c", "--cop-band", "0.05,0.6"])
    ['fit', 'c', '--cop-band', '0.05', '0.6']
    >>> split_pairs(["--cop-band=0.05,0.6", "--cop-band", "0.1", "0.5"])
    ['--cop-band', '0.05', '0.6', '--cop-band', '0.1', '0.5']
    """
    out: list = []
    it = iter(args)
    for a in it:
        name, eq, given = str(a).partition("=")
        if name in PAIR_OPTIONS:
            value = given if eq else next(it, None)
            out.append(name)
            if value is None:
                break
            value = str(value)
            out += value.split(",", 1) if value.count(",") == 1 else [value]
        else:
            out.append(a)
    return out


class OneLineGroup(click.Group):
    """The command group: a usage error (a missing argument, an unknown option, a bad
    value) is one line, ``pllsway: error: ... (see 'pllsway CMD --help')``, exit 2, like
    every other error, instead of click's three (usage, hint, error). A pair option may be
    written "LO,HI" (`split_pairs`)."""

    def parse_args(self, ctx, args):
        return super().parse_args(ctx, split_pairs(args))

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True,
             **extra):
        if args is None and standalone_mode:
            restart_in_utf8_mode()
            terminate_as_interrupt()
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, **extra)
        try:
            code = super().main(args, prog_name, complete_var, False, **extra)
        except click.exceptions.NoArgsIsHelpError as exc:  # bare "pllsway": the help
            click.echo(exc.format_message(), err=True)
            sys.exit(exc.exit_code)
        except click.UsageError as exc:
            where = exc.ctx.command_path if exc.ctx is not None else "pllsway"
            _fail(f"{exc.format_message()} (see '{where} --help')", exc.exit_code)
        except click.ClickException as exc:
            _fail(exc.format_message(), exc.exit_code)
        except Terminated:
            _fail("terminated (SIGTERM)", EXIT_TERMINATED)
        except click.exceptions.Abort:
            _fail("interrupted", 130)
        sys.exit(code if isinstance(code, int) else 0)


class Terminated(KeyboardInterrupt):
    """SIGTERM, as `terminate_as_interrupt` raises it: a KeyboardInterrupt, so that every
    clean-up an interrupt runs (the lock, the stage, the workers) runs for it too."""


def terminate_as_interrupt() -> None:
    """Make SIGTERM (what timeout, systemd, docker and Slurm send) end the command as
    Ctrl-C does, with its own line and exit status 143 (128 + 15)."""
    import signal

    def raise_terminated(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: the clean-up runs undisturbed
        raise Terminated

    try:
        signal.signal(signal.SIGTERM, raise_terminated)
    except ValueError:  # pragma: no cover - not the main thread (an embedding program)
        pass


def cli_message(exc: PllswayInputError) -> str:
    """The error's message in the command line's words: the parameter it is about
    (``exc.parameter``) and every parameter it names in backticks said as the flags that set
    them (`FLAGS`); the file and field it names are kept."""
    problem = say_flags(exc.problem)
    flag = FLAGS.get(exc.parameter) if exc.parameter else None
    if flag is not None and flag not in problem:
        for prefix in (f"{exc.parameter}=", f"{exc.parameter} "):
            if problem.startswith(prefix):
                problem = f"{flag} {problem[len(prefix):]}"
                break
        else:
            problem = f"{flag}: {problem}"
    return str(PllswayInputError(problem, source=exc.source, field=exc.field))


EXIT_BAD_INPUT = 2
EXIT_SOME_FAILED = 3
EXIT_INTERNAL = 1
EXIT_ENVIRONMENT = 4
EXIT_TERMINATED = 143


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
            _fail(cli_message(exc), EXIT_BAD_INPUT)
        except Terminated:
            _fail("terminated (SIGTERM)", EXIT_TERMINATED)
        except KeyboardInterrupt:
            _fail("interrupted", 130)
        except (click.exceptions.Exit, click.ClickException, SystemExit):
            raise
        except PllswayInternalError as exc:
            _fail(f"internal error: {exc} (set PLLSWAY_DEBUG=1 for the traceback)",
                  EXIT_INTERNAL)
        except (MemoryError, OSError, PllswayEnvironmentError) as exc:
            problem = environment_problem(exc)
            if problem is not None:
                _fail(f"environment: {problem}", EXIT_ENVIRONMENT)
            if not isinstance(exc, OSError):  # pragma: no cover - MemoryError is above
                raise
            _fail(f"{exc.filename or 'a file'}: {exc.strerror or exc}", EXIT_BAD_INPUT)
        except Exception as exc:  # noqa: BLE001 - the last line of defence
            if os.environ.get("PLLSWAY_DEBUG"):
                traceback.print_exc()
            _fail(f"internal error: {type(exc).__name__}: {exc} "
                  f"(set PLLSWAY_DEBUG=1 for the traceback)", EXIT_INTERNAL)

    return wrapper


def progress(items, desc, unit="subject"):
    """A terminal progress bar over `items` (none when stderr is not a terminal)."""
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return items
    total = len(items) if hasattr(items, "__len__") else None
    return tqdm(items, desc=desc, unit=unit, file=sys.stderr, disable=None, leave=False,
                total=total)


def use_file_backend() -> None:
    """Draw with matplotlib's Agg backend: figures go to files, no display is needed."""
    import matplotlib

    matplotlib.use("Agg")


def key_values(items, flag, parse):
    """``{KEY: parse(VALUE)}`` from repeated ``KEY=VALUE`` options of `flag`."""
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


def number_list(text: str, flag: str) -> tuple:
    """A list of numbers as every command takes it: ``0.5,1,1.5`` (the values) or
    ``LO:HI:N`` (N values evenly spaced from LO to HI).

    Examples
    --------
    >>> number_list("0.5,1.5", "--amplitudes"), number_list("0.1:0.4:4", "--amplitudes")
    ((0.5, 1.5), (0.1, 0.2, 0.3, 0.4))
    """
    import numpy as np

    try:
        if ":" in text:
            lo, hi, count = text.split(":")
            n = int(count)
            if not (float(lo) < float(hi) and 2 <= n <= MAX_AXIS_VALUES):
                raise ValueError
            return tuple(round(float(x), 12) for x in np.linspace(float(lo), float(hi), n))
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise PllswayInputError(f"{flag} {text!r} must be numbers separated by commas "
                                f"(0.5,1.5) or LO:HI:N with LO < HI and 2 <= N <= "
                                f"{MAX_AXIS_VALUES}") from None
    if not all(np.isfinite(values)):
        raise PllswayInputError(f"{flag} {text!r} must be finite numbers")
    return values


def parse_segment(text: str):
    """Parse the --segment option: "auto", "none" or "START:END" in seconds."""
    if text in ("auto", "none"):
        return text
    try:
        a, b = (float(x) for x in text.split(":"))
    except ValueError:
        raise PllswayInputError(f"--segment {text!r} must be auto, none or START:END (s)") from None
    if not (0 <= a < b and math.isfinite(b)):
        raise PllswayInputError(f"--segment {text!r}: need 0 <= START < END, both finite")
    return (a, b)


band_option = click.option(
    "--cop-band", nargs=2, type=FINITE, default=DEFAULT_COP_BAND_HZ, show_default=True,
    metavar="LO HI", help="CoP frequency search band, Hz (drift dominates below 0.3 Hz); "
                          "'LO HI' or 'LO,HI'.")
rho_option = click.option(
    "--rho-threshold", type=FINITE, default=DEFAULT_RHO_THRESHOLD, show_default=True,
    help="Phase lock needs the CoP's rho_max above this (paper: 0.2).")
ar_option = click.option(
    "--ar-order", default="aic", show_default=True,
    help=f"AR noise order, or 'aic' to choose it by Akaike's criterion (up to "
         f"{DEFAULT_MAX_AR_ORDER}).")
dpi_option = click.option("--dpi", type=click.IntRange(50, 1200), default=300,
                          show_default=True,
                          help="Resolution of PNG figures, dots per inch (300: print quality; "
                               "100 is enough for a screen).")


def format_list(text: str) -> tuple:
    """The --formats option: figure formats separated by commas, or "none".

    Examples
    --------
    >>> format_list("png,pdf"), format_list("none")
    (('png', 'pdf'), ())
    """
    if text.strip().lower() == "none":
        return ()
    formats = tuple(dict.fromkeys(f.strip().lower() for f in text.split(",")))
    bad = [f for f in formats if f not in REPORT_FORMATS]
    if bad:
        raise PllswayInputError(f"--formats {text!r}: {bad[0]!r} is not one of "
                                f"{', '.join(REPORT_FORMATS)} (or none)")
    return formats


formats_option = click.option(
    "--formats", default=",".join(DEFAULT_REPORT_FORMATS), show_default=True,
    metavar="png,svg,pdf|none",
    help="Figure files to write beside the report (figures.pdf: every figure a page). PNG "
         "alone draws each figure once; SVG and PDF draw it again, and PDF in one process.")
force_option = click.option("--force", is_flag=True,
                            help="Write into an output folder that holds other files.")
resume_option = click.option("--resume", is_flag=True,
                             help="Fit only subjects whose outputs are missing, failed or "
                                  "out of date (inputs, options or version changed).")
gap_option = click.option("--max-gap", type=FINITE, default=0.0, show_default=True,
                          help="Interpolate runs of empty/NaN samples up to this many "
                               "seconds (default: refuse them).")
jobs_option = click.option("--jobs", type=int, default=None,
                           help="Processes that fit, this one included (default: up to "
                                "every core, at most one a subject, the workers started only "
                                "once the subjects fitted so far say they pay for their "
                                "start; 1: in this process alone).")
scheduler_option = click.option("--scheduler", default=None, metavar="ADDRESS",
                                help="Run the subjects on a Dask cluster (tcp://host:port).")
drop_option = click.option("--drop-bad-trials", is_flag=True,
                           help="Leave out trial files that fail validation (recorded as a "
                                "warning in model.json) instead of failing the subject.")
despike_option = click.option("--despike", is_flag=True,
                              help="Replace CoP spikes (sensor glitches, found against the "
                                   "record's own scale) by the line between their "
                                   "neighbours; without it they are kept and said where "
                                   "they are (docs/robustness.md).")


def reader_options(func):
    """Options shared by every command that reads lab files."""
    opts = [
        click.option("--format", "fmt", type=click.Choice(["auto", "c3d", "mat", "csv"]),
                     default="auto", show_default=True, help="File format (auto: detect)."),
        click.option("--sep", default=None, help="Delimited: separator (default: detect; "
                     "'\\t' for tab, 'whitespace')."),
        click.option("--skiprows", type=click.IntRange(min=0), default=0, show_default=True,
                     help="Delimited: lines before the header."),
        click.option("--encoding", default="utf-8", show_default=True,
                     help="Delimited: text encoding (latin-1 for many lab exports)."),
        click.option("--time-col", default=None, help="Delimited: time column (name or "
                     "0-based index)."),
        click.option("--platform-col", default=None,
                     help="Delimited: platform column; none for quiet standing."),
        click.option("--cop-col", default=None, help="Delimited: AP CoP column."),
        click.option("--time-unit", type=click.Choice(["s", "ms"]), default=None,
                     help="Delimited: time unit (default: from the header)."),
        click.option("--cop-unit", type=click.Choice(["mm", "cm", "m"]), default=None,
                     help="CoP unit (default: from the header; MAT: mm)."),
        click.option("--platform-unit", type=click.Choice(["mm", "cm", "m", "deg"]),
                     default=None, help="Platform unit; deg for a tilting platform."),
        click.option("--fs", type=FINITE, default=None,
                     help="Sampling rate, Hz, when the file has no time column or fs."),
        click.option("--quiet-var", default="Q", show_default=True, help="MAT: quiet CoP."),
        click.option("--platform-var", default="U", show_default=True,
                     help="MAT: platform, samples x trials."),
        click.option("--cop-var", default="Y", show_default=True,
                     help="MAT: CoP, samples x trials."),
        click.option("--fs-var", default="fs", show_default=True, help="MAT: sampling rate."),
        click.option("--plate", type=int, default=None, help="C3D: force plate (1-based)."),
        click.option("--ap-axis", type=click.Choice(["x", "-x", "y", "-y"]), default=None,
                     help="C3D: the plate axis that points anterior."),
        click.option("--min-force", type=FINITE, default=20.0, show_default=True,
                     help="C3D: vertical force (N) below which CoP is undefined."),
        click.option("--fs-out", type=FINITE, default=100.0, show_default=True,
                     help="C3D: analysis rate, Hz (anti-aliased resampling)."),
        click.option("--platform-channel", default=None, help="C3D: analog channel label."),
        click.option("--platform-marker", default=None, help="C3D: LABEL:AXIS of a marker."),
    ]
    for opt in reversed(opts):
        func = opt(func)
    return func


def build_import_options(kw, *, segment="auto", name_hz=DEFAULT_NAME_HZ, name_hz_scale=1.0,
                         max_gap=0.0, condition=None, tilt_convention=None,
                         participant=None, group=None):
    """`pllsway.app.importer.ImportOptions` from the shared reader options."""
    from ..app.importer import ImportOptions
    from ..io.c3d import C3DOptions
    from ..io.delimited import DelimitedOptions
    from ..io.matlab import MatOptions

    sep = kw["sep"]
    if sep == "\\t":
        sep = "\t"
    return ImportOptions(
        fmt=kw["fmt"], segment=parse_segment(segment), name_hz=name_hz or None,
        name_hz_scale=name_hz_scale,
        max_gap_s=max_gap, condition=condition, tilt_convention=tilt_convention,
        participant=participant, group=group,
        delimited=DelimitedOptions(
            sep=sep, skiprows=kw["skiprows"], encoding=kw["encoding"], time_col=kw["time_col"],
            platform_col=kw["platform_col"], cop_col=kw["cop_col"], time_unit=kw["time_unit"],
            cop_unit=kw["cop_unit"], platform_unit=kw["platform_unit"], fs=kw["fs"]),
        mat=MatOptions(quiet_var=kw["quiet_var"], platform_var=kw["platform_var"],
                       cop_var=kw["cop_var"], fs_var=kw["fs_var"],
                       cop_unit=kw["cop_unit"] or "mm",
                       platform_unit=kw["platform_unit"] or "mm", fs=kw["fs"]),
        c3d=C3DOptions(plate=kw["plate"], ap_axis=kw["ap_axis"], min_force_n=kw["min_force"],
                       fs_out=kw["fs_out"], platform_channel=kw["platform_channel"],
                       platform_marker=kw["platform_marker"],
                       platform_unit=kw["platform_unit"]),
    )


