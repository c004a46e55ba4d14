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
@click.option("--share", default=None, metavar="KEYS",
              help="Instead: fit each participant's conditions together with these phase "
                   "parameters shared (some of tau_d_s,f_q_hz,A_f) and test each for a "
                   "difference between conditions (parametric bootstrap); -o gets "
                   "shared.csv.")
@click.option("--population", is_flag=True,
              help="Instead: each --by level's population mean and between-subject sd of "
                   "tau_d, F_q and A_f from all its subjects' locked trials together (a "
                   "hierarchical fit); -o gets population.csv.")
@click.option("--replicates", type=click.IntRange(min=0), default=None,
              help="Bootstrap replicates a participant of --share  [default: 199; 0: "
                   "estimates only].")
@click.option("--seed", type=SEED, default=0, show_default=True,
              help="Seed of random permutations (and of a covariate's or --share's "
                   "bootstrap).")
@click.option("--figure", type=click.Path(path_type=Path), default=None,
              help="Also draw gain and phase per frequency and level (PNG or SVG).")
@click.option("-o", "--out", required=True, type=click.Path(path_type=Path),
              help="comparisons.csv to write.")
@handle_errors
def compare_cmd(fit_dir, by, levels, paired, locked_only, covariate, mixed, share,
                population, replicates, seed, figure, out):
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
    if population:
        return _population(read_fit(fit_dir), by, out, {
            "--levels": levels is not None, "--paired/--unpaired": paired is not None,
            "--locked-only": locked_only, "--covariate": covariate is not None,
            "--mixed": mixed, "--figure": figure is not None, "--share": share is not None,
            "--replicates": replicates is not None})
    if share is not None:
        return _share(read_fit(fit_dir), by, share, replicates, seed, _levels(levels), out,
                      {"--paired/--unpaired": paired is not None,
                       "--locked-only": locked_only, "--covariate": covariate is not None,
                       "--mixed": mixed, "--figure": figure is not None})
    if replicates is not None:
        raise PllswayInputError("--replicates is --share's (the comparisons' p-values are "
                                "permutation tests)")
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


def _share_keys(text: str) -> tuple:
    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    from ..fit.nls import PHASE_PARAMETERS

    bad = [k for k in keys if k not in PHASE_PARAMETERS]
    if not keys or bad:
        raise PllswayInputError(f"--share {text!r}: name some of "
                                f"{','.join(PHASE_PARAMETERS)}, separated by commas")
    return keys


def _share(fit, by, text, replicates, seed, levels, out, others: dict):
    """`compare --share`: shared.csv of every participant with two or more conditions."""
    from tqdm import tqdm

    from ..io.atomic import atomic_write_text
    from ..io.outputs import csv_text

    given = [flag for flag, on in others.items() if on]
    if given:
        raise PllswayInputError(f"--share fits the locked trials of each participant's "
                                f"conditions; {', '.join(given)} do not apply to it")
    if by != "condition":
        raise PllswayInputError("--share fits a participant's conditions together: --by "
                                "must be condition")
    keys = _share_keys(text)

    def bar(participant):
        return lambda it: tqdm(it, desc=f"participant {participant}", leave=False,
                               unit="replicate")

    table = fit.share(keys, replicates=replicates, seed=seed, levels=levels, progress=bar)
    atomic_write_text(out, csv_text(table.to_dict("records"), tuple(table.columns)))
    for note in table.attrs.get("notes", []):
        click.echo(f"note: {note}")
    tested = table[table["p_differs"].notna()]
    for row in tested.itertuples():
        click.echo(f"{row.participant}: {row.parameter} differs between {row.condition}? "
                   f"p = {row.p_differs:.3g} (Holm {row.p_adjusted:.3g})")
    untested = table[table["shared"] & table["p_differs"].isna()]["participant"].nunique()
    if untested:
        click.echo(f"{untested} participant(s) not tested: the reason column of {out} says "
                   f"why")
    click.echo(f"wrote {out}")


def _population(fit, by, out, others: dict):
    """`compare --population`: population.csv from every level's trials together."""
    from ..io.atomic import atomic_write_text
    from ..io.outputs import csv_text

    given = [flag for flag, on in others.items() if on]
    if given:
        raise PllswayInputError(f"--population fits the locked trials of each --by level's "
                                f"subjects; {', '.join(given)} do not apply to it")
    table = fit.population(by, estimator="hierarchical")
    atomic_write_text(out, csv_text(table.to_dict("records"), tuple(table.columns)))
    for note in table.attrs.get("notes", []):
        click.echo(f"note: {note}")
    for r in table.to_dict("records"):
        if r["estimate"] is None or r["estimate"] != r["estimate"]:  # None or NaN
            click.echo(f"{r['level']:>10} {r['parameter']:>8}  -  ({r['reason']})")
        else:
            click.echo(f"{r['level']:>10} {r['parameter']:>8}  {r['estimate']:.4g} "
                       f"[{r['ci_lower']:.4g}, {r['ci_upper']:.4g}], between-subject sd "
                       f"{r['sd_between']:.3g}{' (of ln A_f)' if r['parameter'] == 'A_f' else ''}")
    click.echo(f"wrote {out}")
