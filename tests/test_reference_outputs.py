"""The outputs of the demo cohort equal the reference outputs of tests/golden/.

They were written by an earlier version (tests/golden/README.md), so a restructuring that
must not change what users get is checked against them. On the machine that wrote them the
files are byte-identical; elsewhere numbers may differ by round-off, because the compiled
kernel and BLAS may order floating-point operations differently on another CPU. So: text,
booleans, nulls, keys and column order must match exactly, and numbers to a relative 1e-9,
far below any printed precision and far above round-off (about 1e-16 per operation) carried
through a fit.
"""

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cli

GOLDEN = Path(__file__).parent / "golden"
RTOL = 1e-9
#: Not compared: the version (a release changes it, not the results) and the input
#: hashes (sha256 of the cohort's CSV text, which round-off on another CPU may change in the
#: ninth digit; the signals themselves are compared through everything fitted from them).
IGNORED_KEYS = {"pllsway_version", "inputs"}


def _close(a, b, where):
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{where}: keys {list(b)}"
        for k in a:
            if k not in IGNORED_KEYS:
                _close(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: length"
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert isinstance(b, (int, float)) and not isinstance(b, bool), where
        assert np.isclose(a, b, rtol=RTOL, atol=1e-12), f"{where}: {a!r} != {b!r}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def _cell(text):
    try:
        return float(text)
    except ValueError:
        return text


def _compare(expected: Path, got: Path):
    if expected.read_bytes() == got.read_bytes():
        return
    if expected.suffix == ".json":
        _close(json.loads(expected.read_text()), json.loads(got.read_text()), expected.name)
        return
    with open(expected, newline="") as a, open(got, newline="") as b:
        rows_a, rows_b = list(csv.reader(a)), list(csv.reader(b))
    assert rows_a[0] == rows_b[0] and len(rows_a) == len(rows_b), expected
    for i, (ra, rb) in enumerate(zip(rows_a[1:], rows_b[1:])):
        _close([_cell(c) for c in ra], [_cell(c) for c in rb], f"{expected}: row {i + 1}")


def _files(folder: Path):
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def test_demo_fit_matches_the_reference(demo_fit):
    ref = GOLDEN / "demo"
    written = [p for p in _files(demo_fit / "fit") if p.suffix in (".json", ".csv")
               and p.name != "pllsway-run.json"]
    assert written == _files(ref)
    for rel in written:
        _compare(ref / rel, demo_fit / "fit" / rel)


@pytest.mark.parametrize("subject", ["S1", "S5", "S8"])
def test_nls_bootstrap_fit_matches_the_reference(demo_fit, tmp_path, subject):
    one = tmp_path / "cohort"
    shutil.copytree(demo_fit / "cohort" / subject, one / subject)
    run_cli("fit", one, "--out", tmp_path / "fit", "--method", "nls", "--ci",
            "--replicates", 20, "--jobs", 1)
    for name in ("model.json", "trials.csv"):
        _compare(GOLDEN / "nls20" / subject / name, tmp_path / "fit" / subject / name)
