"""`python -m pllsway.cli`: the same as the `pllsway` command."""

from .main import main

main(prog_name="pllsway")
