"""The outputs of the demo cohort equal the reference outputs of tests/golden/.

They were written by an earlier version (tests/golden/README.md), so a restructuring that
must not change what users get is checked against them. On the machine that wrote them the
files are byte-identical. Elsewhere they are not: the demo cohort is synthesized anew on
the machine at hand, and the compiled kernel and BLAS order floating-point operations
differently on another CPU, so its records differ in their last written digits and the fit
carries that forward. How far it carries it depends on the quantity, so:

* text, booleans, nulls, integers, keys, row lengths and column order match exactly; a
  number written inside a free text (`TEXT_KEYS`: warnings, notes, reasons) is not compared
  there: it restates a field that is compared, and a change in its last printed digit
  would fail the text;
* numbers match to a relative `RTOL` (1e-6): the largest difference measured between two
  CPUs (an Intel machine that wrote the files, and an AMD EPYC) outside the two kinds below
  was 1.7e-7 (S7's E_a_mm and AR coefficients), far below any printed precision;
* the adequacy statistics (`ILL_CONDITIONED`) to 1e-2: they weigh the phases by their
  variances under the AR model of the quiet record, and the demo's quiet records are so
  smooth (innovations of ~1e-6 mm against ~5 mm of sway) that this model, and with it the
  weights, moves far more than its inputs: 9e-4 between the two CPUs (S7's p_fit); the
  predicted half-widths of model.json's design_precision use the same noise model (its
  spectrum at each trial's frequency): 5e-4 between two CPUs (S1's tau_d of nls20);
* lock p-values (`lock_p`) to within a factor of 10: the same model is their null, and
  between the two CPUs they differed by up to a factor of 2.8 (S2, 4.6e-12 against 1.6e-12),
  as they do when the records are perturbed by 1e-12 of their size. The lock decision they
  lead to is the `locked` column, compared exactly.
"""

import csv
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cli

GOLDEN = Path(__file__).parent / "golden"
RTOL = 1e-6
#: Fields computed with the weights of the quiet record's AR model (see the docstring)
ILL_CONDITIONED = {"aicc_pll", "aicc_linear", "p_fit", "linear_tau_s", "linear_phase_deg",
                   "statistic_deg", "half_width_95"}
ILL_RTOL = 1e-2
#: The adequacy's bootstrap p-values (`pllsway.fit.model_comparison`, 199 sets): a count
#: of sets whose statistic passes the data's, under the same weights; a change of the
#: weights by 9e-4 can move a set or two across, 1 / 200 each: 0.02 allows four
BOOTSTRAP_P = {"p_pll", "p_linear"}
BOOTSTRAP_ATOL = 0.02
P_FACTOR = 10.0
#: Not compared: the version (a release changes it, not the results) and the input
#: hashes (sha256 of the cohort's CSV text, which differs in its last digits on another CPU;
#: the signals themselves are compared through everything fitted from them).
IGNORED_KEYS = {"pllsway_version", "inputs"}
#: Texts whose numbers are masked: free text restating numbers compared elsewhere
TEXT_KEYS = ("warnings", "notes", "reason", "basis_reason", "undetermined_reasons")
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _numbers_close(a, b, key) -> bool:
    if key == "lock_p":
        lo = min(a, b)
        return max(a, b) <= P_FACTOR * lo if lo > 0 else a == b
    if key in BOOTSTRAP_P:
        return bool(abs(a - b) <= BOOTSTRAP_ATOL)
    rtol = ILL_RTOL if key in ILL_CONDITIONED else RTOL
    return bool(np.isclose(a, b, rtol=rtol, atol=1e-12, equal_nan=True))


def _close(a, b, where, key=None):
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{where}: keys {list(b)}"
        for k in a:
            if k not in IGNORED_KEYS:
                _close(a[k], b[k], f"{where}.{k}", k)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{where}: length"
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{where}[{i}]", key)
    elif isinstance(a, float) or isinstance(b, float):
        assert not isinstance(a, bool) and not isinstance(b, bool), where
        assert isinstance(a, (int, float)) and isinstance(b, (int, float)), where
        assert _numbers_close(a, b, key), f"{where}: {a!r} != {b!r}"
    elif isinstance(a, str) and isinstance(b, str) and any(f".{t}" in where
                                                           for t in TEXT_KEYS):
        assert _NUMBER.sub("#", a) == _NUMBER.sub("#", b), f"{where}: {a!r} != {b!r}"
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
        assert len(ra) == len(rb) == len(rows_a[0]), f"{expected}: row {i + 1} length"
        for key, x, y in zip(rows_a[0], ra, rb):
            _close(_cell(x), _cell(y), f"{expected}: row {i + 1}, {key}", key)


def _files(folder: Path):
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def test_demo_fit_matches_the_reference(demo_fit):
    ref = GOLDEN / "demo"
    written = [p for p in _files(demo_fit / "fit") if p.suffix in (".json", ".csv")
               and p.name != "pllsway-run.json"]
    assert written == _files(ref)
    for rel in written:
        _compare(ref / rel, demo_fit / "fit" / rel)


#: What is not compared of a subject whose phase parameters trade off: S1's (correlation
#: 1.000, flagged) bootstrap replicates end anywhere along a flat valley of the cost, so its
#: intervals follow round-off: they moved by up to 24 % between two CPUs (the lower bound of
#: E_theta, 1.24 against 1.63 deg) and by as much when the eq.-15 fit's search changed
#: while its point estimates moved by 4e-7. Its point fit is compared.
CHAOTIC_INTERVALS = {"S1"}


def _without_intervals(path: Path, out: Path) -> Path:
    """A copy of a model.json without "ci", or of a trials.csv without the interval
    columns (*_lo_deg, *_hi_deg)."""
    if path.suffix == ".json":
        d = json.loads(path.read_text())
        d.pop("ci", None)
        out.write_text(json.dumps(d))
        return out
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, h in enumerate(rows[0]) if not h.endswith(("_lo_deg", "_hi_deg"))]
    with open(out, "w", newline="") as f:
        csv.writer(f).writerows([[r[i] for i in keep] for r in rows])
    return out


@pytest.mark.parametrize("subject", ["S1", "S5", "S8"])
def test_nls_bootstrap_fit_matches_the_reference(demo_fit, tmp_path, subject):
    one = tmp_path / "cohort"
    shutil.copytree(demo_fit / "cohort" / subject, one / subject)
    run_cli("fit", one, "--out", tmp_path / "fit", "--method", "nls", "--ci",
            "--replicates", 20, "--jobs", 1)
    for name in ("model.json", "trials.csv"):
        expected, got = GOLDEN / "nls20" / subject / name, tmp_path / "fit" / subject / name
        if subject in CHAOTIC_INTERVALS:
            expected = _without_intervals(expected, tmp_path / f"expected-{name}")
            got = _without_intervals(got, tmp_path / f"got-{name}")
        _compare(expected, got)


def test_the_comparison_fails_where_a_number_or_text_changed():
    """The tolerances above still see a change: a number moved by 1e-5, an adequacy
    statistic by 2 %, a p-value by a factor of 20, or a word of a text."""
    _close({"E_a_mm": 1.0, "lock_p": 1e-6, "aicc_pll": 10.0, "reason": "AICc 1.5 against 2"},
           {"E_a_mm": 1.0 + 1e-7, "lock_p": 5e-6, "aicc_pll": 10.05,
            "reason": "AICc 1.6 against 2"}, "same")
    for changed in ({"E_a_mm": 1.0 + 1e-5}, {"lock_p": 2e-5}, {"aicc_pll": 10.2},
                    {"reason": "AICc 1.5 versus 2"}, {"subject": "S2"}):
        with pytest.raises(AssertionError):
            _close({"E_a_mm": 1.0, "lock_p": 1e-6, "aicc_pll": 10.0,
                    "reason": "AICc 1.5 against 2", "subject": "S1"},
                   {"E_a_mm": 1.0, "lock_p": 1e-6, "aicc_pll": 10.0,
                    "reason": "AICc 1.5 against 2", "subject": "S1", **changed}, "changed")
