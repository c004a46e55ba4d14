"""Commands about data: `pllsway info FILE` and `pllsway datasets list|fetch`."""

from __future__ import annotations

from pathlib import Path

import click

from .options import build_import_options, handle_errors, reader_options, say_flags

__all__ = ["info_cmd", "datasets_group"]


@click.command("info")
@click.argument("file", type=click.Path(path_type=Path))
@reader_options
@handle_errors
def info_cmd(file, **kw):
    """Show a lab file's columns or channels, units, rate and duration (nothing is written)."""
    from ..app.describe import describe_file

    opt = build_import_options(kw, name_hz="")
    text = describe_file(file, fmt=opt.fmt, delimited=opt.delimited).to_text()
    click.echo(say_flags(text))


@click.group("datasets")
def datasets_group():
    """Public recordings for examples and tests, fetched on first use and checked by hash."""


@datasets_group.command("list")
def datasets_list():
    """List the data sets: files, size, licence, origin, and whether they are cached."""
    from ..io import datasets

    for name, d in datasets.DATASETS.items():
        reg = datasets.files(name)
        size = sum(b for _, b, _ in reg.values()) / 1e6
        cached = sum((datasets.cache_folder() / name / f).is_file() for f in reg)
        click.echo(f"{name}: {len(reg)} files, {size:.1f} MB, {cached} cached\n"
                   f"  {d.description}\n  licence {d.licence}; origin {d.origin}\n"
                   f"  cite: {d.citation}")
    click.echo(f"cache: {datasets.cache_folder()} (set {datasets.CACHE_ENV} to move it; "
               f"{datasets.ORIGIN_ENV} names a local stand-in for the origins)")


@datasets_group.command("fetch")
@click.argument("name")
@click.option("--pattern", default="*", show_default=True,
              help="Only the files whose names match this shell pattern.")
@handle_errors
def datasets_fetch(name, pattern):
    """Fetch data set NAME (or some of its files) into the cache and print its folder."""
    from ..io import datasets

    click.echo(datasets.fetch(name, pattern))
