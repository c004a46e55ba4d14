"""docs/data-dictionary.md lists every key and column a fit writes (method paper and nls,
with intervals), so no output goes undocumented."""

import csv
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "data-dictionary.md").read_text(encoding="utf-8")
GOLDEN = ROOT / "tests" / "golden"
#: Names the document spells in backticks (a cell may hold several: `p1_s`, `p2_rad`).
NAMED = set(re.findall(r"`([^`\s]+)`", DOC))


def _model_files():
    return sorted(GOLDEN.glob("*/*/model.json"))


@pytest.mark.parametrize("path", _model_files(), ids=lambda p: f"{p.parent.parent.name}-"
                         f"{p.parent.name}")
def test_every_model_json_key_is_documented(path):
    d = json.loads(path.read_text(encoding="utf-8"))
    missing = [k for k in d if k not in NAMED]
    missing += [f"details.{k}" for k in d["details"] if k not in NAMED]
    missing += [f"options.{k}" for k in d["options"] if k not in NAMED]
    missing += [f"adequacy.{k}" for k in d["adequacy"] if f'"{k}"' not in DOC]
    assert missing == []


@pytest.mark.parametrize("name", ["trials.csv", "table.csv"])
def test_every_column_is_documented(name):
    files = sorted(GOLDEN.rglob(name))
    assert files, "no golden file to check"
    cols = set()
    for f in files:
        with open(f, newline="", encoding="utf-8") as fh:
            cols |= set(next(csv.reader(fh)))
    # interval columns of table.csv are listed as one run: tau_d_s_lo, tau_d_s_hi, ...
    listed = NAMED | set(re.findall(r"\b(\w+_(?:lo|hi))\b", DOC))
    assert sorted(cols - listed) == []
