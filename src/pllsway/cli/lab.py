"""Commands that read lab files: `pllsway import` and `pllsway quiet`."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from ..errors import PllswayInputError
from ..io.atomic import atomic_write_bytes, atomic_write_text
from ..io.c3d import C3DOptions
from ..io.cohort_folder import read_model_json
from ..io.delimited import DelimitedOptions
from ..app.importer import DEFAULT_NAME_HZ, ImportOptions, _read, import_subject
from ..io.matlab import MatOptions
from ..io.outputs import json_text
from ..fit.quiet import DEFAULT_QUIET_BAND_HZ, analyse_quiet
from ..signal.segment import parse_segment, segment_recording


def reader_options(func):
    """Options shared by every command that reads lab files."""
    opts = [
        click.option("--format", "fmt", type=click.Choice(["auto", "c3d", "mat", "csv"]),
                     default="auto", show_default=True, help="File format (auto: detect)."),
        click.option("--sep", default=None, help="Delimited: separator (default: detect; "
                     "'\\t' for tab, 'whitespace')."),
        click.option("--skiprows", type=int, default=0, show_default=True,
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
        click.option("--fs", type=float, default=None,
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
        click.option("--min-force", type=float, default=20.0, show_default=True,
                     help="C3D: vertical force (N) below which CoP is undefined."),
        click.option("--fs-out", type=float, default=100.0, show_default=True,
                     help="C3D: analysis rate, Hz (anti-aliased resampling)."),
        click.option("--platform-channel", default=None, help="C3D: analog channel label."),
        click.option("--platform-marker", default=None, help="C3D: LABEL:AXIS of a marker."),
    ]
    for opt in reversed(opts):
        func = opt(func)
    return func


def build_import_options(kw, *, segment="auto", name_hz=DEFAULT_NAME_HZ, name_hz_scale=1.0,
                         max_gap=0.0, condition=None) -> ImportOptions:
    """ImportOptions from the shared reader options."""
    sep = kw["sep"]
    if sep == "\\t":
        sep = "\t"
    return ImportOptions(
        fmt=kw["fmt"], segment=parse_segment(segment), name_hz=name_hz or None,
        name_hz_scale=name_hz_scale,
        max_gap_s=max_gap, condition=condition,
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


def register(main, handle_errors):  # noqa: C901 - one flat list of command definitions
    """Add the commands to the `main` group."""

    @main.command("import")
    @click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
    @click.option("--subject", required=True, help="Subject id (the folder name).")
    @click.option("--out", "out", required=True, type=click.Path(path_type=Path),
                  help="Cohort folder to add the subject to.")
    @click.option("--segment", default="auto", show_default=True,
                  help="auto: cut still / moving parts from the platform; none: whole file "
                       "is the trial; START:END: the trial span in s.")
    @click.option("--name-hz", default=DEFAULT_NAME_HZ, show_default=True,
                  help="Regex with one numeric group for a frequency claimed by a file "
                       "name, checked against the measured one; '' to skip.")
    @click.option("--name-hz-scale", type=float, default=1.0, show_default=True,
                  help="Factor from the --name-hz number to Hz (f2 meaning 0.2 Hz: 0.1).")
    @click.option("--max-gap", type=float, default=0.0, show_default=True,
                  help="Longest run of undefined samples (s) to interpolate; longer fails.")
    @click.option("--condition", default=None, help="Condition recorded in subject.toml "
                  "(e.g. eyes-closed); import conditions as separate subjects to fit apart.")
    @click.option("--force", is_flag=True, help="Replace an existing subject folder.")
    @reader_options
    @handle_errors
    def import_cmd(files, subject, out, segment, name_hz, name_hz_scale, max_gap, condition,
                   force, **kw):
        """Turn lab files of one subject (C3D, MAT, delimited) into a cohort subject."""
        options = build_import_options(kw, segment=segment, name_hz=name_hz,
                                       name_hz_scale=name_hz_scale, max_gap=max_gap,
                                       condition=condition)
        report = import_subject(files, subject, out, options, force=force)
        for w in report.warnings:
            click.echo(f"pllsway: warning: {w}", err=True)
        for name, measured, claimed in report.trials:
            extra = f" (name: {claimed:g} Hz)" if claimed else ""
            click.echo(f"{subject}: trial {name}: platform at {measured:.4g} Hz{extra}")
        click.echo(f"{subject}: quiet standing from {report.quiet_from or 'nothing'}; "
                   f"wrote {report.folder}")

    @main.command("quiet")
    @click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
    @click.option("--band", nargs=2, type=float, default=DEFAULT_QUIET_BAND_HZ,
                  show_default=True, metavar="LO HI", help="Oscillator search band, Hz.")
    @click.option("--json", "json_out", type=click.Path(path_type=Path), default=None,
                  help="Also write the results as JSON.")
    @reader_options
    @handle_errors
    def quiet_cmd(files, band, json_out, **kw):
        """Quiet-standing analysis: QS oscillator by cross-correlation, SNR, AR, PSD peaks."""
        options = build_import_options(kw, name_hz="")
        results = {}
        head = (f"{'file':<28} {'F_q Hz':>7} {'A_q mm':>7} {'rho':>5} {'SNR dB':>7} "
                f"{'edge':>5} {'dist':>5} {'AR':>3}  PSD peaks Hz")
        click.echo(head)
        for f in files:
            for i, rec in enumerate(_read(Path(f), options)):
                cop = rec.cop_mm
                if rec.platform is not None:
                    seg = segment_recording(rec.platform, rec.fs)
                    if seg.trial is not None:
                        if seg.quiet is None:
                            continue
                        cop = cop[seg.quiet[0]:seg.quiet[1]]
                a = analyse_quiet(cop, rec.fs, band=tuple(band))
                key = f"{Path(f).name}" + (f"[{i}]" if i else "")
                results[key] = a.to_dict()
                peaks = ", ".join(f"{p:.3f}" for p in a.psd_peaks_hz)
                click.echo(f"{key:<28} {a.f_q_hz:7.3f} {a.A_q_mm:7.2f} {a.rho:5.2f} "
                           f"{a.snr_db:7.1f} {'yes' if a.at_band_edge else 'no':>5} "
                           f"{a.distinctness:5.2f} {a.ar_order:3d}  {peaks}")
        if not results:
            raise PllswayInputError("no quiet-standing part in the files given")
        if json_out:
            atomic_write_text(json_out, json_text(results))

    @main.command("design")
    @click.argument("quiet", type=click.Path(path_type=Path))
    @click.option("--model", "model_path", type=click.Path(path_type=Path), default=None,
                  help="A fitted model.json: suggest stimuli inside its hold-in range.")
    @click.option("--amplitudes", default="0.5,1.5", show_default=True,
                  help="Platform amplitudes of the suggested trials, comma separated.")
    @reader_options
    @handle_errors
    def design_cmd(quiet, model_path, amplitudes, **kw):
        """Stimulus design: the paper's two PSD peaks, and a well-conditioned set of trials."""

        from ..study.design import psd_peaks, suggest_stimuli

        if kw["cop_col"] is None and kw["time_col"] is None:
            kw.update(time_col="time_s", cop_col="cop_mm")  # a cohort quiet.csv
        recs = _read(Path(quiet), build_import_options(kw, name_hz=""))
        rec = recs[0]
        peaks, power = psd_peaks(rec.cop_mm, rec.fs)
        click.echo("the paper's protocol: the two largest quiet-standing PSD peaks in "
                   "0.3-1.1 Hz: " + ", ".join(f"{p:.3f} Hz" for p in peaks))
        if model_path is None:
            click.echo("pass --model model.json for trials spread over the hold-in range")
            return
        _, model = read_model_json(model_path)
        try:
            amps = tuple(float(a) for a in amplitudes.split(","))
        except ValueError:
            raise PllswayInputError(f"--amplitudes {amplitudes!r} must be numbers") from None
        click.echo("suggested trials (lambda spread over -0.75..0.75 at each amplitude):")
        click.echo(f"{'f Hz':>7} {'A':>6} {'lambda':>7}")
        for row in suggest_stimuli(model.f_q_hz, model.A_f, amplitudes=amps):
            click.echo(f"{row['f_hz']:7.3f} {row['amplitude']:6.2f} {row['lambda']:7.2f}")

    @main.command("capture-map")
    @click.option("--model", "model_path", required=True, type=click.Path(path_type=Path),
                  help="model.json of a fitted subject.")
    @click.option("--out", "out", required=True, type=click.Path(path_type=Path),
                  help="Folder for capture_map.png, .svg and .csv.")
    @click.option("--freqs", nargs=3, type=float, default=None, metavar="LO HI N",
                  help="Frequency grid, Hz (default F_q +- 0.6 Hz, 41 points).")
    @click.option("--amplitudes", "amps", nargs=3, type=float, default=(0.1, 2.0, 12),
                  show_default=True, metavar="LO HI N", help="Amplitude grid.")
    @handle_errors
    def capture_cmd(model_path, out, freqs, amps):
        """Map where a fitted model locks (frequency x amplitude) against eq. 16."""

        import numpy as np

        from ..app import plotting
        from ..model.capture import capture_map, check_claims
        from ..io.outputs import prepare_output_dir, write_csv

        _, model = read_model_json(model_path)
        f_lo, f_hi, f_n = freqs or (max(0.05, model.f_q_hz - 0.6), model.f_q_hz + 0.6, 41)
        if not (0 < f_lo < f_hi and f_n >= 2 and 0 < amps[0] < amps[1] and amps[2] >= 1):
            raise PllswayInputError("--freqs and --amplitudes need 0 < LO < HI and N >= 2")
        prepare_output_dir(out, force=True)
        from tqdm import tqdm

        cmap = capture_map(model, np.linspace(f_lo, f_hi, int(f_n)),
                           np.linspace(amps[0], amps[1], int(amps[2])),
                           progress=lambda c: tqdm(c, desc="simulating", file=sys.stderr,
                                                   disable=None, leave=False))
        write_csv(out / "capture_map.csv", cmap.rows(),
                  ("f_platform_hz", "A_platform", "locked", "theta_deg", "mean_freq_hz",
                   "hold_in"))
        fig = plotting.plot_capture_map(cmap)
        atomic_write_bytes(out / "capture_map.png", plotting.figure_bytes(fig, "png", dpi=120))
        atomic_write_bytes(out / "capture_map.svg", plotting.figure_bytes(fig, "svg"))
        for c in check_claims(cmap):
            click.echo(f"claim {c['claim']}: {'pass' if c['passed'] else 'fail'} ({c['detail']})")
        click.echo(f"wrote {out}/capture_map.png, .svg, .csv")

    @main.command("report")
    @click.argument("fit_dir", type=click.Path(path_type=Path))
    @click.option("--cohort", type=click.Path(path_type=Path), default=None,
                  help="The cohort folder (default: the one the fit recorded).")
    @handle_errors
    def report_cmd(fit_dir, cohort):
        """Write FIT_DIR/report.html: Table I, the paper's figures, every subject."""
        from ..app.report import build_report

        path = build_report(fit_dir, cohort=cohort)
        click.echo(f"wrote {path}")

    return import_cmd, quiet_cmd
