"""Commands that read lab files: `pllsway import`, `pllsway quiet` and `pllsway design`."""

from __future__ import annotations

from pathlib import Path

import click

from ..defaults import (
    DEFAULT_MAX_AR_ORDER,
    DEFAULT_NAME_HZ,
    DEFAULT_QUIET_BAND_HZ,
    TILT_CONVENTIONS,
)
from ..errors import PllswayInputError
from ..io.atomic import atomic_write_text
from ..io.outputs import check_output_file, json_text
from .options import (
    FINITE,
    OUT_PATH,
    build_import_options,
    handle_errors,
    reader_options,
)

__all__ = ["import_cmd", "quiet_cmd", "design_cmd", "design_next_cmd"]


@click.command("import")
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--subject", required=True, help="Subject id (the folder name).")
@click.option("-o", "--out", "out", required=True, type=OUT_PATH,
              help="Cohort folder to add the subject to.")
@click.option("--segment", default="auto", show_default=True,
              help="auto: cut still / moving parts from the platform; none: whole file "
                   "is the trial; START:END: the trial span in s.")
@click.option("--name-hz", default=DEFAULT_NAME_HZ, show_default=True,
              help="Regex with one numeric group for a frequency claimed by a file "
                   "name, checked against the measured one; '' to skip.")
@click.option("--name-hz-scale", type=FINITE, default=1.0, show_default=True,
              help="Factor from the --name-hz number to Hz (f2 meaning 0.2 Hz: 0.1).")
@click.option("--max-gap", type=FINITE, default=0.0, show_default=True,
              help="Longest run of undefined samples (s) to interpolate; longer fails.")
@click.option("--condition", default=None, help="Condition recorded in subject.toml "
              "(e.g. eyes-closed); import each condition as its own subject folder.")
@click.option("--participant", default=None, help="Participant recorded in subject.toml "
              "(default: the subject id); one participant's conditions share it.")
@click.option("--group", default=None, help="Group recorded in subject.toml (e.g. patients); "
              "or give it once per participant in the cohort's participants.csv.")
@click.option("--tilt-sign", type=click.Choice(TILT_CONVENTIONS), default=None,
              help="Tilting platform: what a positive angle does (toes-up: raises the toes); "
                   "default: what the files state, else unknown, with a warning.")
@click.option("--force", is_flag=True, help="Replace an existing subject folder.")
@reader_options
@handle_errors
def import_cmd(files, subject, out, segment, name_hz, name_hz_scale, max_gap, condition,
               participant, group, tilt_sign, force, **kw):
    """Turn lab files of one subject (C3D, MAT, delimited) into a cohort subject."""
    from ..app.importer import import_subject

    options = build_import_options(kw, segment=segment, name_hz=name_hz,
                                   name_hz_scale=name_hz_scale, max_gap=max_gap,
                                   condition=condition, tilt_convention=tilt_sign,
                                   participant=participant, group=group)
    report = import_subject(files, subject, out, options, force=force)
    for w in report.warnings:
        click.echo(f"pllsway: warning: {w}", err=True)
    for name, measured, claimed in report.trials:
        extra = f" (name: {claimed:g} Hz)" if claimed else ""
        at = (f"platform at {measured:.4g} Hz" if measured is not None else
              "platform frequency not measured (a --segment given by hand)")
        click.echo(f"{subject}: trial {name}: {at}{extra}")
    click.echo(f"{subject}: quiet standing from {report.quiet_from or 'nothing'}; "
               f"wrote {report.folder}")

@click.command("quiet")
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--band", nargs=2, type=FINITE, default=DEFAULT_QUIET_BAND_HZ,
              show_default=True, metavar="LO HI", help="Oscillator search band, Hz.")
@click.option("--json", "json_out", type=OUT_PATH, default=None,
              help="Also write the results as JSON.")
@reader_options
@handle_errors
def quiet_cmd(files, band, json_out, **kw):
    """Quiet-standing analysis: QS oscillator by cross-correlation, SNR, AR, PSD peaks."""
    from ..app.importer import read_recordings
    from ..fit.quiet import analyse_quiet
    from ..signal.segment import segment_recording

    options = build_import_options(kw, name_hz="")
    if json_out:
        check_output_file(json_out, inputs=[(f, "FILES") for f in files])
    results = {}
    head = (f"{'file':<28} {'F_q Hz':>7} {'A_q mm':>7} {'rho':>5} {'SNR dB':>7} "
            f"{'edge':>5} {'dist':>5} {'AR':>3}  PSD peaks Hz")
    lines = [head]  # printed once every file is read: an error leaves no half table
    for f in files:
        for i, rec in enumerate(read_recordings(Path(f), options)):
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
            lines.append(f"{key:<28} {a.f_q_hz:7.3f} {a.A_q_mm:7.2f} {a.rho:5.2f} "
                         f"{a.snr_db:7.1f} {'yes' if a.at_band_edge else 'no':>5} "
                         f"{a.distinctness:5.2f} {a.ar_order:3d}  {peaks}")
    if not results:
        raise PllswayInputError("no quiet-standing part in the files given")
    capped = [k for k, r in results.items() if r["ar_order"] >= DEFAULT_MAX_AR_ORDER]
    lines += ["edge: yes when F_q lies within one DFT bin of an edge of --band (no distinct "
              "peak: widen the band); dist: rho_max at F_q over its median across the band "
              "(1: no peak, above 2: a clear one); AR: the order of the noise model (AIC)"]
    if capped:
        lines.append(f"AR order at its cap ({DEFAULT_MAX_AR_ORDER}) for {', '.join(capped)}: "
                     f"the noise may want more (a strong drift or a narrow peak); the model "
                     f"is the best of order {DEFAULT_MAX_AR_ORDER} or less")
    click.echo("\n".join(lines))
    if json_out:
        atomic_write_text(json_out, json_text(results))

@click.command("design")
@click.argument("quiet", type=click.Path(path_type=Path))
@click.option("--model", "model_path", type=click.Path(path_type=Path), default=None,
              help="A fitted model.json to design for (default: a prior from the quiet "
                   "record and population ranges).")
@click.option("--trials", type=click.IntRange(3, 40), default=6, show_default=True,
              help="Trials of the optimised protocol.")
@click.option("--duration", "duration_s", type=click.FloatRange(5, 3600), default=60.0,
              show_default=True, help="Length of each trial, s.")
@click.option("--max-amplitude", type=click.FloatRange(0, None, min_open=True), default=2.0,
              show_default=True, help="Largest platform amplitude (mm, deg for a tilt).")
@click.option("--min-amplitude", type=click.FloatRange(0, None, min_open=True), default=None,
              help="Smallest platform amplitude [default: max / 4].")
@click.option("--protocol", "protocol_path", type=click.Path(path_type=Path), default=None,
              help="A protocol CSV (f_hz, amplitude[, duration_s, repeats]) to judge too.")
@click.option("-o", "--out", type=click.Path(path_type=Path), default=None,
              help="Write the optimised protocol here (protocol.csv).")
@reader_options
@handle_errors
def design_cmd(quiet, model_path, trials, duration_s, max_amplitude, min_amplitude,
               protocol_path, out, **kw):
    """Experiment design: the paper's kind of protocol, the spread rule and an optimised
    protocol side by side, with the precision each is predicted to give."""
    from ..app.design import design_report
    from ..app.importer import read_recordings

    if out is not None:
        given = ((quiet, "QUIET"), (model_path, "--model"), (protocol_path, "--protocol"))
        check_output_file(out, inputs=[(p, o) for p, o in given if p])
    recs = read_recordings(Path(quiet), build_import_options(kw, name_hz=""))
    text, csv_text = design_report(
        recs[0].cop_mm, recs[0].fs, model=model_path, trials=trials, duration_s=duration_s,
        max_amplitude=max_amplitude, min_amplitude=min_amplitude, protocol=protocol_path)
    click.echo(text)
    if out is not None:
        atomic_write_text(out, csv_text)
        click.echo(f"wrote {out}")


def _target(text: str) -> tuple:
    key, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if not sep or not number > 0:
        raise click.BadParameter(f"{text!r} must be KEY=HALF_WIDTH, e.g. tau_d_s=0.01 (A_f "
                                 f"relative: 0.1 is 10 %)", param_hint="--target")
    return key.strip(), number


@click.command("design-next")
@click.argument("subject", type=click.Path(path_type=Path))
@click.option("--target", "targets", multiple=True, metavar="KEY=HW",
              help="A 95 % half-width to reach (tau_d_s, f_q_hz, A_f relative, A_q_mm, g1-g3); "
                   "repeat it [default: tau_d_s=0.01 f_q_hz=0.01 A_f=0.1].")
@click.option("--max-amplitude", type=click.FloatRange(0, None, min_open=True), default=2.0,
              show_default=True, help="Largest platform amplitude (mm, deg for a tilt).")
@click.option("--min-amplitude", type=click.FloatRange(0, None, min_open=True), default=None,
              help="Smallest platform amplitude [default: max / 4].")
@click.option("--duration", "duration_s", type=click.FloatRange(5, 3600), default=60.0,
              show_default=True, help="Length of the next trial, s.")
@handle_errors
def design_next_cmd(subject, targets, max_amplitude, min_amplitude, duration_s):
    """During an experiment: fit a subject's trials so far and propose the next one, or
    say that the targets are met."""
    from ..app.design import next_trial

    chosen = dict(_target(t) for t in targets) or None
    out = next_trial(subject, targets=chosen, max_amplitude=max_amplitude,
                     min_amplitude=min_amplitude, duration_s=duration_s)
    click.echo(out["reason"])
    if not out["stop"]:
        click.echo(f"f_hz={out['f_hz']:.4g} amplitude={out['amplitude']:.4g} "
                   f"duration_s={out['duration_s']:g}")
