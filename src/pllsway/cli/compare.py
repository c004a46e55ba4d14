"""`pllsway compare`: two conditions or groups of a fitted cohort, frequency by frequency."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import PllswayInputError
from .options import SEED, handle_errors, use_file_backend

__all__ = ["compare_cmd"]


def _levels(text: str | None):
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise PllswayInputError(f"--levels {text!r} must be two levels separated by a comma "
                                f"(A,B: B is compared against A)")
    return tuple(parts)


@click.command("compare")
@click.argument("fit_dir", type=click.Path(path_type=Path))
@click.option("--by", type=click.Choice(("condition", "group")), default="condition",
              show_default=True, help="Compare conditions (subject.toml) or groups "
              "(subject.toml or participants.csv).")
@click.option("--levels", default=None, metavar="A,B",
              help="The two levels; B is compared against A (default: the two there are).")
@click.option("--paired/--unpaired", default=None,
              help="Within participants (sign flips) or between them (label permutations); "
                   "default: paired when participants have both levels.")
@click.option("--locked-only", is_flag=True,
              help="Use only the trials that locked (default: every trial).")
@click.option("--covariate", default=None, metavar="NAME",
              help="A participants.csv column: add its correlation with gain and phase.")
@click.option("--mixed", is_flag=True,
              help="Level effects from a linear mixed model (participant random intercept, "
                   "Wald tests) instead of permutation tests.")
@click.option("--seed", type=SEED, default=0, show_default=True,
              help="Seed of random permutations (and of a covariate's bootstrap).")
@click.option("--figure", type=click.Path(path_type=Path), default=None,
              help="Also draw gain and phase per frequency and level (PNG or SVG).")
@click.option("-o", "--out", required=True, type=click.Path(path_type=Path),
              help="comparisons.csv to write.")
@handle_errors
def compare_cmd(fit_dir, by, levels, paired, locked_only, covariate, mixed, seed, figure,
                out):
    """Compare two conditions or groups of a fitted cohort at every platform frequency:
    gain ratio, phase difference and the complex response, with permutation p-values, the
    95 % intervals that invert them, and Holm's adjustment (docs/statistics.md)."""
    from ..app.comparison_tables import Comparison
    from ..app.results import read_fit
    from ..io.atomic import atomic_write_text
    from ..io.outputs import check_output_file, csv_text

    check_output_file(out)
    if figure is not None:
        check_output_file(figure)
        if figure.suffix.lower() not in (".png", ".svg", ".pdf"):
            raise PllswayInputError("--figure must end in .png, .svg or .pdf", source=figure)
    fit = read_fit(fit_dir)
    table = fit.compare(by, levels=_levels(levels), paired=paired,
                        trials="locked" if locked_only else "all", covariate=covariate,
                        seed=seed, mixed=mixed)
    text = csv_text(table.to_dict("records"), tuple(table.columns))
    fig = fit.plot_responses(by, trials="locked" if locked_only else "all") if figure else None
    atomic_write_text(out, text)
    if fig is not None:
        use_file_backend()
        from ..app.figstyle import figure_bytes
        from ..io.atomic import atomic_write_bytes

        atomic_write_bytes(figure, figure_bytes(fig, figure.suffix.lower().lstrip(".")))
    click.echo(Comparison.from_frame(table).summary())
    click.echo(f"wrote {out}" + (f" and {figure}" if figure else ""))
