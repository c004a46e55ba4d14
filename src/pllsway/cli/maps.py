"""Commands that draw: `pllsway capture-map` and `pllsway report`."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from .._checks import check_stimulus_axis
from ..errors import PllswayInputError
from ..io.outputs import csv_text, prepare_output_dir
from .options import (
    OUT_PATH,
    dpi_option,
    format_list,
    formats_option,
    handle_errors,
    number_list,
    progress,
    use_file_backend,
)

__all__ = ["capture_cmd", "report_cmd"]


@click.command("capture-map")
@click.option("--model", "model_path", required=True, type=click.Path(path_type=Path),
              help="model.json of a fitted subject.")
@click.option("-o", "--out", "out", required=True, type=OUT_PATH,
              help="Folder for capture_map.png, .svg and .csv.")
@click.option("--freqs", default=None, metavar="LIST",
              help="Frequency grid, Hz: LO:HI:N or a comma list (default F_q +- 0.6 Hz, "
                   "41 points).")
@click.option("--amplitudes", "amps", default="0.1:2:12", show_default=True, metavar="LIST",
              help="Amplitude grid (mm, or deg for a tilt model): LO:HI:N or a comma list.")
@dpi_option
@handle_errors
def capture_cmd(model_path, out, freqs, amps, dpi):
    """Map where a fitted model locks (frequency x amplitude) against eq. 16."""

    use_file_backend()
    from ..app import plotting
    from ..io.fit_files import read_model_json
    from ..io.fit_folder import write_files_swapped
    from ..model.capture import CLAIM_NAMES, capture_map, default_freq_range, paper_claims

    _, model = read_model_json(model_path)
    F = (np.asarray(number_list(freqs, "--freqs")) if freqs else
         np.linspace(*default_freq_range(model.f_q_hz), 41))
    A = check_stimulus_axis(number_list(amps, "--amplitudes"), "amplitudes",
                            kind="amplitude")
    F = check_stimulus_axis(F, "freqs_hz", kind="frequency")
    if F.size < 2:
        raise PllswayInputError("--freqs needs 2+ frequencies")
    prepare_output_dir(out, force=True)  # after the checks: a refused grid writes nothing
    cmap = capture_map(model, F, A,
                       progress=lambda c: progress(c, "simulating", unit="block"))
    table = csv_text(cmap.rows(), ("f_platform_hz", "A_platform", "locked", "theta_deg",
                                   "mean_freq_hz", "hold_in"))
    fig = plotting.plot_capture_map(cmap)
    # the three files as one: a killed run leaves the earlier three or the new three
    write_files_swapped(out, {"capture_map.csv": table.encode("utf-8"),
                              "capture_map.png": plotting.figure_bytes(fig, "png", dpi=dpi),
                              "capture_map.svg": plotting.figure_bytes(fig, "svg", dpi=dpi)})
    _, claims = paper_claims(model)
    click.echo("the paper's observations A-D on this model (decided on pllsway's fixed claims "
               "grid, as in the report):")
    for c in claims:
        click.echo(f"claim {c['claim']} ({CLAIM_NAMES[c['claim']]}): "
                   f"{'pass' if c['passed'] else 'fail'} ({c['detail']})")
    click.echo(f"wrote {out}/capture_map.png, .svg, .csv")


@click.command("report")
@click.argument("fit_dir", type=click.Path(path_type=Path))
@click.option("--cohort", type=click.Path(path_type=Path), default=None,
              help="The cohort folder (default: the one the fit recorded).")
@click.option("--skip-missing-records", is_flag=True, default=False,
              help="Write the report without Fig. 1 and Fig. 3 when the records (the "
                   "cohort folder or a subject's folder) are not found, instead of exiting "
                   "with status 2.")
@dpi_option
@formats_option
@handle_errors
def report_cmd(fit_dir, cohort, skip_missing_records, dpi, formats):
    """Write FIT_DIR/report.html: Table I, the paper's figures, every subject.

    The records the fit was made from are found through the fit folder's run marker (from
    the fit folder, then at the absolute path), or given by --cohort.
    """
    formats = format_list(formats)
    use_file_backend()
    from ..app.report import build_report

    path = build_report(fit_dir, cohort=cohort, dpi=dpi, formats=formats,
                        missing_records="skip" if skip_missing_records else "fail",
                        progress=lambda parts: progress(parts, "drawing", unit="part"))
    click.echo(f"wrote {path}")
