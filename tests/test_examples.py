"""The gallery's examples (examples/, executed by `make docs`): each shows its output under
the code that makes it."""

from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parents[1] / "examples").glob("plot_*.py"))


def _code_blocks(text: str) -> list:
    """The code of each cell after the docstring (sphinx-gallery splits at ``# %%``)."""
    body = text.split('"""', 2)[2]
    cells = body.split("\n# %%")
    return [c for c in cells if any(ln.strip() and not ln.lstrip().startswith("#")
                                    for ln in c.splitlines())]


def test_there_are_examples():
    assert len(EXAMPLES) >= 10


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_each_example_has_two_code_cells_so_its_output_follows_its_code(path):
    # with a single code block sphinx-gallery puts the block's output (figure, printout)
    # above the code; from two blocks on, each block's output follows it
    assert len(_code_blocks(path.read_text(encoding="utf-8"))) >= 2, path.name
